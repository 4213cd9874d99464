"""Chunk identity and integrity: a stored chunk is merged only when its key, run range,
shapes, checksum and counts all check out; anything else is recomputed and said so."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import umpc_cli.core.simulation.missions as missions
import umpc_cli.distributed.tasks as tasks
from umpc_cli.cli.app import main

from . import CH7, EX1, chunk_files, rewrite_chunk, same_artifacts

MWPS = ["verify-mwps", str(CH7), "--missions", "6000"]
SIM = ["simulate", str(EX1), "--runs", "2500", "--steps", "6"]


def _interrupt(monkeypatch: pytest.MonkeyPatch, module, name: str, after: int) -> list[int]:  # noqa: ANN001
    """Make ``module.name`` raise KeyboardInterrupt on its (after+1)-th call."""
    calls: list[int] = []
    real = getattr(module, name)

    def wrapped(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls.append(kwargs.get("first_run", kwargs.get("index")))
        if len(calls) > after:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, wrapped)
    return calls


@pytest.fixture(scope="module")
def mwps_ref(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("mwps-ref")
    assert main([*MWPS, "-o", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def sim_ref(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("sim-ref")
    assert main([*SIM, "-o", str(out), "--quiet"]) == 0
    return out


def _partial(monkeypatch: pytest.MonkeyPatch, args: list[str], out: Path, module, name: str,  # noqa: ANN001
             chunks: int) -> list[Path]:
    _interrupt(monkeypatch, module, name, chunks)
    assert main([*args, "-o", str(out), "--quiet"]) == 130
    monkeypatch.undo()
    return chunk_files(out, args[0])


def _resume(monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str], args: list[str],
            out: Path, module, name: str) -> tuple[list[int], str]:  # noqa: ANN001
    calls = _interrupt(monkeypatch, module, name, 99)
    capsys.readouterr()
    assert main([*args, "-o", str(out)]) == 0
    monkeypatch.undo()
    return calls, capsys.readouterr().err.replace("\n", " ")


def _edit_successes(value: int):  # noqa: ANN202
    def edit(a: dict) -> None:
        a["successes"] = np.array(value)
    return edit


@pytest.mark.parametrize(("case", "reason"), [
    ("successes-forged", "not authenticated"),
    ("successes-forged-with-key", "successes = -100 outside"),
    ("successes-edited", "checksum mismatch"),
    ("no-record", "no chunk record"),
    ("foreign-seed", "another run's chunk"),
    ("garbage", "unreadable"),
])
def test_tampered_mission_chunk_is_recomputed(case: str, reason: str, mwps_ref: Path,
                                              tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    files = _partial(monkeypatch, MWPS, out, missions, "run_chunk", 2)
    assert len(files) == 2
    victim = files[1]
    if case == "successes-forged":
        rewrite_chunk(victim, _edit_successes(-100))
    elif case == "successes-forged-with-key":
        rewrite_chunk(victim, _edit_successes(-100), sign=True)
    elif case == "successes-edited":
        rewrite_chunk(victim, _edit_successes(-100), reseal=False)
    elif case == "no-record":
        with np.load(victim) as d:
            arrays = {k: d[k] for k in d.files if k != "__chunk__"}
        np.savez(victim, **arrays)
    elif case == "foreign-seed":
        other = tmp_path / "seed1"
        foreign = _partial(monkeypatch, [*MWPS, "--seed", "1"], other, missions, "run_chunk", 2)
        shutil.copy(foreign[1], victim)
    else:
        victim.write_bytes(victim.read_bytes()[:100])
    calls, err = _resume(monkeypatch, capsys, MWPS, out, missions, "run_chunk")
    assert calls == [1, 2]  # the bad chunk and the missing one
    assert "recomputed 1 stored chunk" in err and reason in err, err
    same_artifacts(mwps_ref, out, "certificate.json")
    assert not (out / ".chunks").exists()


def test_truncated_simulation_chunk_is_recomputed(sim_ref: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    files = _partial(monkeypatch, SIM, out, tasks, "run_closed_loop", 2)

    def half(a: dict) -> None:
        for k, v in a.items():
            if v.ndim and v.shape[0] == 1000:
                a[k] = v[:500]

    rewrite_chunk(files[0], half, sign=True)  # sealed, but 500 of its 1000 runs
    rewrite_chunk(files[1], half, record={"runs": 500}, sign=True)  # and claims so
    calls, err = _resume(monkeypatch, capsys, SIM, out, tasks, "run_closed_loop")
    assert calls == [0, 1000, 2000]
    assert "recomputed 2 stored chunk" in err, err
    assert "x has shape (500, 7, 2)" in err and "wrong runs" in err, err
    same_artifacts(sim_ref, out, "simulation.json", "trajectories.npz")


def test_resumed_simulation_equals_uninterrupted(sim_ref: Path, tmp_path: Path,
                                                 monkeypatch: pytest.MonkeyPatch,
                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Bitwise arrays and equal JSON (controller counts included) after a resume."""
    out = tmp_path / "run"
    _partial(monkeypatch, SIM, out, tasks, "run_closed_loop", 1)
    calls, err = _resume(monkeypatch, capsys, SIM, out, tasks, "run_closed_loop")
    assert calls == [1000, 2000] and "recomputed" not in err
    same_artifacts(sim_ref, out, "simulation.json", "trajectories.npz")


def test_replaced_samples_file_starts_a_fresh_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                                  ) -> None:
    """The key covers the content of the files a spec reads, not only its bytes."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(EX1.read_text().replace("distribution: {type: uniform}",
                                            "distribution: {type: samples, file: w.npy}"))
    rng = np.random.default_rng(3)
    np.save(tmp_path / "w.npy", rng.uniform(-0.1, 0.1, (500, 2)))
    args = ["simulate", str(spec), "--runs", "2500", "--steps", "4"]
    out = tmp_path / "run"
    assert len(_partial(monkeypatch, args, out, tasks, "run_closed_loop", 2)) == 2
    np.save(tmp_path / "w.npy", rng.uniform(-0.05, 0.05, (500, 2)))
    calls = _interrupt(monkeypatch, tasks, "run_closed_loop", 99)
    assert main([*args, "-o", str(out), "--quiet"]) == 0
    assert calls == [0, 1000, 2000]
    ref = tmp_path / "ref"
    assert main([*args, "-o", str(ref), "--quiet"]) == 0
    same_artifacts(ref, out, "simulation.json", "trajectories.npz")


def test_the_key_is_stable_across_loads_and_changes_with_the_numbers() -> None:
    from umpc_cli.artifacts.identity import problem_identity
    from umpc_cli.spec import load_problem

    a, b = load_problem(EX1), load_problem(EX1)
    assert problem_identity(a) == problem_identity(b)
    assert problem_identity(load_problem(EX1, seed=1)) != problem_identity(a)
    assert problem_identity(load_problem(EX1, disturbance="vertices")) != problem_identity(a)
