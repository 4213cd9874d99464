"""Ctrl-C during Monte Carlo: exit 130, finished chunks kept, the same command resumes to the
same numbers as an uninterrupted run; nothing half-written."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import umpc_cli.distributed.tasks as tasks
from umpc_cli.cli.app import main

EX31 = Path(__file__).resolve().parents[2] / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def _interrupt_after(monkeypatch: pytest.MonkeyPatch, chunks: int) -> list[int]:
    calls: list[int] = []
    real = tasks.run_closed_loop

    def flaky(*args, **kwargs):  # noqa: ANN002, ANN003, ANN202
        calls.append(kwargs["first_run"])
        if len(calls) > chunks:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(tasks, "run_closed_loop", flaky)
    return calls


def test_interrupted_simulation_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    args = ["simulate", str(EX31), "--runs", "2500", "--steps", "6", "--quiet"]
    ref = tmp_path / "ref"
    assert main([*args, "-o", str(ref)]) == 0
    out = tmp_path / "run"
    calls = _interrupt_after(monkeypatch, 2)
    assert main([*args, "-o", str(out)]) == 130
    assert "resume" in capsys.readouterr().err
    assert not (out / "simulation.json").exists() and not (out / "trajectories.npz").exists()
    assert len(list((out / ".chunks").rglob("chunk-*.npz"))) == 2
    monkeypatch.undo()
    calls = _interrupt_after(monkeypatch, 99)
    assert main([*args, "-o", str(out)]) == 0
    assert calls == [2000]  # only the missing chunk was computed
    assert not (out / ".chunks").exists()
    a, b = np.load(ref / "trajectories.npz"), np.load(out / "trajectories.npz")
    for key in ("x", "u", "w", "status"):
        assert np.array_equal(a[key], b[key])
    da = json.loads((ref / "simulation.json").read_text())
    db = json.loads((out / "simulation.json").read_text())
    assert da["state_violation_rate"] == db["state_violation_rate"]
    assert da["mean_cost"] == db["mean_cost"]


def test_changed_seed_does_not_reuse_chunks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch
                                            ) -> None:
    out = tmp_path / "run"
    _interrupt_after(monkeypatch, 1)
    args = ["simulate", str(EX31), "--runs", "2500", "--steps", "4", "--quiet", "-o", str(out)]
    assert main(args) == 130
    monkeypatch.undo()
    calls = _interrupt_after(monkeypatch, 99)
    assert main([*args, "--seed", "7"]) == 0
    assert calls == [0, 1000, 2000]  # another seed: a fresh run, old chunks untouched


def test_interrupted_comparison_resumes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    """``compare`` keeps each method's finished chunks on Ctrl-C, as the README's exit-code
    table says of every Monte Carlo command, and the same command computes only the rest."""
    args = ["compare", str(EX31), "--methods", "tube-tvcs,tube-chisci", "--runs", "2500",
            "--steps", "5", "--quiet"]
    ref = tmp_path / "ref"
    assert main([*args, "-o", str(ref)]) == 0
    out = tmp_path / "run"
    _interrupt_after(monkeypatch, 4)  # tvcs's 3 chunks, then one of chisci's
    assert main([*args, "-o", str(out)]) == 130
    assert "resume" in capsys.readouterr().err
    assert not (out / "comparison.json").exists()
    assert len(list((out / ".chunks").rglob("chunk-*.npz"))) == 4
    monkeypatch.undo()
    calls = _interrupt_after(monkeypatch, 99)
    assert main([*args, "-o", str(out)]) == 0
    assert calls == [1000, 2000]  # only chisci's two missing chunks were computed
    assert not (out / ".chunks").exists()

    def doc(folder: Path) -> dict:
        d = json.loads((folder / "comparison.json").read_text())
        for key in ("created", "timings_s"):
            d.pop(key, None)
        for entry in d["methods"].values():
            entry.pop("solve_time_s")
        return d

    assert doc(ref) == doc(out)
