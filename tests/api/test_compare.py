"""``umpc.compare``: the same comparison.json as ``umpc compare`` on the same spec and seed,
per-method status and reason, the verdict, and the writing rules of ``out``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import umpc
from umpc_cli.cli.app import main

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"

VARYING = {"created", "solve_time_s", "timings_s"}  # wall-clock numbers, not results


def _results(doc: object) -> object:
    """The document without what depends on the clock."""
    if isinstance(doc, dict):
        return {k: _results(v) for k, v in doc.items() if k not in VARYING}
    if isinstance(doc, list):
        return [_results(v) for v in doc]
    return doc


def _cli(tmp: Path, *argv: str) -> tuple[int, dict]:
    code = main(["compare", str(EX31), "-o", str(tmp), *argv])
    return code, json.loads((tmp / "comparison.json").read_text())


def test_compare_writes_the_cli_document(tmp_path: Path) -> None:
    """Ex. 3.1 from x₀ = (48, −7), 30 runs, seed 4: every method, every step, the same."""
    methods = ["tube-tvcs", "tube-rigid"]
    code, cli = _cli(tmp_path / "cli", "--methods", ",".join(methods), "--runs", "30",
                     "--seed", "4", "--x0", "48,-7")
    res = umpc.compare(EX31, methods, runs=30, seed=4, x0=[48, -7], out=tmp_path / "api")
    assert code == 0 and res.verdict["ok"] is True
    assert res.path == tmp_path / "api" / "comparison.json"
    on_disk = json.loads(res.path.read_text())
    assert on_disk == res.document
    assert _results(on_disk) == _results(cli)
    assert list(res.methods) == methods and res.status == dict.fromkeys(methods, "ok")
    assert res.document["seed"] == 4 and res.document["runs"] == 30
    # the numbers are not all equal by accident: another seed moves the costs
    other = umpc.compare(EX31, methods, runs=30, seed=5, x0=[48, -7])
    assert other.methods["tube-tvcs"]["closed_loop_cost"] != \
        res.methods["tube-tvcs"]["closed_loop_cost"]


def test_a_refused_method_is_a_result(tmp_path: Path) -> None:
    """x₀ = (48.5, −8.4) is outside tube-mayne-langson's C_N: refused with its reason, the
    other method still runs, the verdict negative (the CLI's exit 1), nothing written."""
    res = umpc.compare(umpc.load_spec(EX31), ["tube-tvcs", "tube-mayne-langson"], runs=10)
    assert res.path is None
    assert res.status == {"tube-tvcs": "ok", "tube-mayne-langson": "refused"}
    assert "outside the feasible set" in res.reason["tube-mayne-langson"]
    assert res.reason["tube-tvcs"] == ""
    assert res.verdict["ok"] is False
    assert any("tube-mayne-langson" in r["claim"] + r["detail"] for r in res.verdict["reasons"])
    code, cli = _cli(tmp_path / "cli", "--methods", "tube-tvcs,tube-mayne-langson",
                     "--runs", "10")
    assert code == 1 and _results(cli) == _results(res.document)
    saved = res.save(tmp_path / "later")
    assert _results(json.loads(saved.read_text())) == _results(cli)
    manifest = json.loads((tmp_path / "later" / "manifest.json").read_text())
    assert "compare" in json.dumps(manifest)


def test_compare_checks_its_options() -> None:
    with pytest.raises(umpc.errors.BadInputError, match="at least one"):
        umpc.compare(EX31, [])
    with pytest.raises(umpc.errors.BadInputError, match="list of method names"):
        umpc.compare(EX31, "tube-tvcs,tube-rigid")
    with pytest.raises(umpc.errors.BadInputError, match="nope"):
        umpc.compare(EX31, ["tube-tvcs", "nope"])
    with pytest.raises(umpc.errors.BadInputError, match="runs"):
        umpc.compare(EX31, ["tube-tvcs"], runs=0)
    with pytest.raises(umpc.errors.BadInputError, match="x0"):
        umpc.compare(EX31, ["tube-tvcs"], x0=[1.0, 2.0, 3.0])
    with pytest.raises(umpc.errors.BadInputError, match="from a file"):
        umpc.compare(umpc.Spec.from_dict(umpc.load_spec(EX31).data), ["tube-tvcs"])
