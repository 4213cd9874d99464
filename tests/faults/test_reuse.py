"""Issue 26.5: simulate, verify-mwps, compare and export reuse the design an earlier command
kept in ``-o`` when its key (spec content, method, options, umpc version) is theirs and it
is authenticated; a changed spec, option or version, a forged or foreign file, or
``--redesign`` designs again — and the artifacts are those of a fresh design."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import umpc_cli
import umpc_cli.pipeline.stages as stages
from umpc_cli.artifacts import keys
from umpc_cli.cli.app import main

from . import CH7, EX1, same_artifacts

SIM = ["--runs", "20", "--steps", "5", "--quiet"]


@pytest.fixture(autouse=True)
def _own_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Each test with its own key file (never the user's)."""
    monkeypatch.delenv(keys.KEY_ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    keys._file_key.cache_clear()
    yield
    keys._file_key.cache_clear()


@pytest.fixture
def designs(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """The methods designed afresh (each call of the pipeline's make_design)."""
    calls: list[str] = []
    real = stages.make_design

    def counted(problem):  # noqa: ANN001, ANN202
        calls.append(problem.method)
        return real(problem)

    monkeypatch.setattr(stages, "make_design", counted)
    return calls


def _run(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str]:
    capsys.readouterr()
    code = main(list(args))
    cap = capsys.readouterr()
    return code, cap.out + cap.err


def _kept(out: Path) -> list[Path]:
    return sorted((out / ".designs").glob("*.pkl"))


def _designed(tmp_path: Path, spec: Path = EX1) -> Path:
    out = tmp_path / "out"
    assert main(["design", str(spec), "-o", str(out), "--quiet"]) == 0
    return out


def test_simulate_reuses_the_design_and_says_so(tmp_path: Path, designs: list[str],
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path)
    assert designs == ["tube-tvcs"] and len(_kept(out)) == 1
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), "--runs", "20",
                      "--steps", "5")
    assert code == 0 and designs == ["tube-tvcs"], text
    assert f"design reused from {out / 'design.json'}" in " ".join(text.split()), text
    fresh = tmp_path / "fresh"
    assert main(["simulate", str(EX1), "-o", str(fresh), *SIM]) == 0
    assert designs == ["tube-tvcs", "tube-tvcs"]
    same_artifacts(fresh, out, "simulation.json", "trajectories.npz")


def test_redesign_forces_a_fresh_design(tmp_path: Path, designs: list[str],
                                        capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path)
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1], "--redesign")
    assert code == 0 and designs == ["tube-tvcs", "tube-tvcs"]
    assert "reused" not in text


def test_simulate_keeps_its_design_for_the_next_simulate(
        tmp_path: Path, designs: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "out"
    assert main(["simulate", str(EX1), "-o", str(out), *SIM]) == 0
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1])
    assert code == 0 and designs == ["tube-tvcs"], text
    assert f"design reused from {_kept(out)[0]}" in "".join(text.split("\n")), text


def test_a_changed_spec_is_designed_again(tmp_path: Path, designs: list[str],
                                          capsys: pytest.CaptureFixture[str]) -> None:
    spec = tmp_path / "ex1.yaml"
    shutil.copy(EX1, spec)
    out = _designed(tmp_path, spec)
    spec.write_text(spec.read_text().replace("horizon: 10", "horizon: 12"))
    assert "horizon: 12" in spec.read_text()
    code, text = _run(capsys, "simulate", str(spec), "-o", str(out), *SIM[:-1])
    assert code == 0 and designs == ["tube-tvcs", "tube-tvcs"], text
    assert "reused" not in text
    # a comment changes the spec's bytes only: its sha256 is part of the key all the same
    spec.write_text(spec.read_text() + "\n# a comment\n")
    assert main(["simulate", str(spec), "-o", str(out), *SIM]) == 0
    assert len(designs) == 3


@pytest.mark.parametrize("change", [["--method", "tube-rigid"], ["--disturbance", "vertices"],
                                    ["--seed", "7"]])
def test_a_changed_option_is_designed_again(tmp_path: Path, designs: list[str],
                                            change: list[str],
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path)
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1], *change)
    assert code == 0 and len(designs) == 2, text
    assert "reused" not in text
    # the first design is still kept beside the new one: back to the spec's options, reused
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1])
    assert code == 0 and len(designs) == 2 and "design reused" in text, text


def test_a_changed_method_option_in_the_spec_is_designed_again(
        tmp_path: Path, designs: list[str]) -> None:
    spec = tmp_path / "ex1.yaml"
    shutil.copy(EX1, spec)
    out = _designed(tmp_path, spec)
    text = spec.read_text()
    assert "mrpi_epsilon: 1.0e-4" in text or "mrpi_epsilon: 1e-4" in text, text
    spec.write_text(text.replace("mrpi_epsilon: 1.0e-4", "mrpi_epsilon: 1.0e-3")
                    .replace("mrpi_epsilon: 1e-4", "mrpi_epsilon: 1e-3"))
    assert main(["simulate", str(spec), "-o", str(out), *SIM]) == 0
    assert len(designs) == 2


def test_another_umpc_version_is_designed_again(tmp_path: Path, designs: list[str],
                                                monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path)
    monkeypatch.setattr(umpc_cli, "__version__", umpc_cli.__version__ + ".post1")
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1])
    assert code == 0 and len(designs) == 2, text
    assert "reused" not in text


def _forge(path: Path, edit) -> None:  # noqa: ANN001
    """Unpickle a kept design, change it with ``edit``, pickle it back with a record whose
    checksum is recomputed (a careful forger; the MAC it cannot recompute)."""
    import hashlib
    import pickle

    head, _, payload = path.read_bytes().partition(b"\n")
    rec = json.loads(head)
    design = pickle.loads(payload)  # noqa: S301 - the test's own file
    edit(design)
    payload = pickle.dumps(design)
    rec["payload_sha256"] = hashlib.sha256(payload).hexdigest()
    path.write_bytes(json.dumps(rec).encode() + b"\n" + payload)


def test_a_forged_design_is_never_used(tmp_path: Path, designs: list[str],
                                       capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path)
    ref = tmp_path / "ref"
    assert main(["simulate", str(EX1), "-o", str(ref), *SIM]) == 0
    (kept,) = _kept(out)
    _forge(kept, lambda d: d.K.__setitem__((0, 0), d.K[0, 0] * 0.5))  # a weaker gain
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1])
    assert code == 0 and designs == ["tube-tvcs"] * 3, text
    assert "not used (not authenticated" in text and "reused" not in text, text
    same_artifacts(ref, out, "simulation.json", "trajectories.npz")


def test_a_design_kept_under_another_key_is_not_trusted(
        tmp_path: Path, designs: list[str], monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path)  # kept under this machine's key ...
    monkeypatch.setenv(keys.KEY_ENV, "another machine")  # ... read under another one
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1])
    assert code == 0 and len(designs) == 2 and "not authenticated" in text, text


def test_an_edited_design_json_is_not_named_and_the_kept_design_is_checked(
        tmp_path: Path, designs: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """The manifest no longer vouches for design.json once it is edited: simulate then
    names the kept file it reused (authenticated on its own), never the edited one."""
    out = _designed(tmp_path)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["sets"]["design"]["design_key"] = "0" * 64
    (out / "manifest.json").write_text(json.dumps(manifest))
    code, text = _run(capsys, "simulate", str(EX1), "-o", str(out), *SIM[:-1])
    assert code == 0 and len(designs) == 1, text
    assert "design reused from" in text and "design.json" not in text.split("reused from")[1]


def test_verify_mwps_compare_and_export_reuse_it(tmp_path: Path, designs: list[str],
                                                capsys: pytest.CaptureFixture[str]) -> None:
    out = _designed(tmp_path, CH7)
    code, text = _run(capsys, "verify-mwps", str(CH7), "-o", str(out), "--missions", "50")
    assert code in (0, 1) and designs == ["smpc-mwps"] and "design reused" in text, text
    code, text = _run(capsys, "compare", str(EX1), "-o", str(tmp_path / "c"),
                      "--methods", "tube-tvcs,tube-rigid", "--runs", "5", "--steps", "3")
    assert code == 0 and designs == ["smpc-mwps", "tube-tvcs", "tube-rigid"], text
    code, text = _run(capsys, "compare", str(EX1), "-o", str(tmp_path / "c"),
                      "--methods", "tube-tvcs,tube-rigid", "--runs", "5", "--steps", "3")
    assert code == 0 and len(designs) == 3 and text.count("design reused") == 2, text
    ex1 = _designed(tmp_path / "e", EX1)
    code, text = _run(capsys, "export", str(ex1), "--max-regions", "5",
                      "--certify-seconds", "1")
    assert code == 0 and len(designs) == 4 and "design reused" in text, text
    code, text = _run(capsys, "export", str(ex1), "--max-regions", "5",
                      "--certify-seconds", "1", "--redesign")
    assert code == 0 and len(designs) == 5 and "design reused" not in text, text
