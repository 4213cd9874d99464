"""A call is its command: ``umpc.design/simulate/verify_mwps`` with a spec file and ``out``
run the command's pipeline and return its result object (``.verdict``, ``.path``); without
``out`` they write nothing and give the same numbers; the long-call keywords reach the run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import umpc

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"


def test_design_with_out_is_the_command(tmp_path: Path) -> None:
    stages: list[str] = []
    d = umpc.design(EX31, out=tmp_path, on_stage=lambda stage, detail: stages.append(stage))
    assert d.path == tmp_path / "design.json" and "tube-tvcs design" in stages
    on_disk = json.loads(d.path.read_text())
    assert on_disk == d.to_dict() and on_disk["spec_file"] == str(EX31.resolve())
    assert on_disk["verdict"]["ok"] is True and d.verdict == on_disk["verdict"]
    assert "design" in json.loads((tmp_path / "manifest.json").read_text())["sets"]
    d.require_ok()
    far = tmp_path / "far.yaml"  # x₀ outside the feasible set: a ✗ is a result, written
    far.write_text(EX31.read_text().replace("x0: [48.5, -8.4]", "x0: [99.0, 1.0]"))
    bad = umpc.design(far, out=tmp_path / "bad")
    assert (tmp_path / "bad" / "design.json").exists() and not bad.ok
    assert bad.verdict["ok"] is False
    with pytest.raises(umpc.errors.AssumptionError, match="check '"):
        bad.require_ok()
    with pytest.raises(umpc.errors.TimeLimitError, match="stage"):
        umpc.design(EX31, time_limit=1e-3)


def test_simulate_a_spec_with_and_without_out(tmp_path: Path) -> None:
    seen: list[tuple[str, int]] = []

    class Bar:
        def __init__(self, description: str, total: int) -> None:
            seen.append((description, total))

        def __enter__(self):  # noqa: ANN204
            return lambda n=1: seen.append(("advance", n))

        def __exit__(self, *exc: object) -> None:
            return None

    sim = umpc.simulate(EX31, runs=20, steps=5, seed=3, out=tmp_path, progress=Bar)
    assert sim.path == tmp_path / "simulation.json" and sim.design.method == "tube-tvcs"
    assert json.loads(sim.path.read_text()) == sim.summary and sim.verdict["ok"] is True
    npz = np.load(tmp_path / "trajectories.npz")
    np.testing.assert_array_equal(sim.x, npz["x"])
    np.testing.assert_array_equal(sim.w, npz["w"])
    assert seen[0] == ("simulating runs", 20) and sum(n for k, n in seen[1:]) == 20
    alone = umpc.simulate(EX31, runs=20, steps=5, seed=3)  # designed here, nothing written
    assert alone.path is None
    np.testing.assert_allclose(alone.x, sim.x, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(alone.w, sim.w)
    with pytest.raises(umpc.errors.BadInputError, match="method and policy"):
        umpc.simulate(alone.design, method="tube-rigid")
    with pytest.raises(umpc.errors.BadInputError, match="reference and redesign"):
        umpc.simulate(alone.design, reference="1")
    with pytest.raises(umpc.errors.BadInputError, match="x0"):
        umpc.simulate(EX31, x0=[48.0, -7.0], out=tmp_path / "x")


def test_verify_mwps_of_a_spec_with_out(tmp_path: Path) -> None:
    cert = umpc.verify_mwps(EX31, missions=60, threshold=0.9, out=tmp_path)
    assert isinstance(cert, dict) and cert.path == tmp_path / "certificate.json"
    assert json.loads(cert.path.read_text()) == dict(cert)
    assert cert.certified and cert.verdict["ok"] is True and cert.design.method == "tube-tvcs"
    again = umpc.verify_mwps(cert.design, missions=60, threshold=0.9)
    assert again.path is None
    assert (again["successes"], again["lower_bound"]) == (cert["successes"], cert["lower_bound"])
    with pytest.raises(umpc.errors.BadInputError, match="--missions"):
        umpc.verify_mwps(EX31, missions="many", threshold=0.9, out=tmp_path)


def test_a_bug_inside_a_command_stays_an_internal_error(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
        capsys: pytest.CaptureFixture[str]) -> None:
    """The API's guard turns an argument error into BadInputError (exit 2) for Python
    callers; a command is one such call, and an unexpected TypeError inside it stays an
    InternalError (exit 3), as before the commands went through the API."""
    from umpc_cli.cli.app import main

    def broken(problem: object) -> None:
        raise TypeError("a bug")

    monkeypatch.setattr("umpc_cli.pipeline.stages.make_design", broken)
    assert main(["design", str(EX31), "-o", str(tmp_path), "--quiet"]) == 3
    assert "InternalError" in capsys.readouterr().err
    with pytest.raises(umpc.errors.BadInputError, match="invalid argument"):
        umpc.design(EX31)
