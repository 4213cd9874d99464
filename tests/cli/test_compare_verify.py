"""`umpc compare` and `umpc verify-mwps` through the real entry point."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from . import run

CFG = Path(__file__).resolve().parents[2] / "configs" / "thesis"
EX31 = CFG / "ch3_ex1_double_integrator.yaml"


def test_verify_mwps_exit_codes_and_certificate(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "verify-mwps", EX31, "-o", tmp_path / "a", "--missions", "300",
                       "--threshold", "0.95", "--json")
    assert code == 0
    doc = json.loads(out)
    for key in ("missions", "successes", "estimate", "confidence", "lower_bound", "threshold",
                "certified", "design", "umpc_version", "kind", "spec_sha256"):
        assert key in doc
    assert doc["kind"] == "mwps-certificate" and doc["certified"] is True
    assert doc["successes"] == 300 and 0.95 < doc["lower_bound"] < 1.0
    assert doc["procedure"] == "clopper-pearson" and doc["decision"] == "certified"
    assert doc["upper_bound"] == 1.0 and "fixed before the data" in doc["guarantee"]
    assert "missions_needed" not in doc and doc["method_guarantee"] is None
    assert json.loads((tmp_path / "a" / "certificate.json").read_text()) == doc
    code, out, _ = run(capsys, "verify-mwps", EX31, "-o", tmp_path / "b", "--missions", "300",
                       "--threshold", "0.9999", "--json")
    doc = json.loads(out)
    assert code == 1 and doc["certified"] is False and doc["decision"] == "undecided"
    assert (tmp_path / "b" / "certificate.json").exists()
    code, _, err = run(capsys, "verify-mwps", EX31, "-o", tmp_path, "--missions", "30",
                       "--max-missions", "100", "--threshold", "0.9")
    assert code == 2 and "--max-missions" in err


def test_verify_mwps_needs_a_threshold_for_methods_without_guarantee(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "verify-mwps", EX31, "-o", tmp_path, "--missions", "10")
    assert code == 2 and "--threshold" in err


def test_verify_mwps_missions_auto(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "verify-mwps", EX31, "-o", tmp_path, "--missions", "auto",
                       "--threshold", "0.99", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["decision"] == "certified"
    assert doc["procedure"] == "beta-binomial-mixture-cs"
    # all successes, prior Beta(99, 1), checks every 50: M(0.99) = 99/(99 + S)/0.99^S ≥ 100
    # first holds at S = 700 (4.947 ≥ ln 100 = 4.605; S = 650 gives 4.509)
    assert doc["missions"] == 700 and doc["sequential"]["missions_per_check"] == 50
    assert 0.99 <= doc["lower_bound"] < 0.991 and doc["upper_bound"] == 1.0
    assert doc["certifies"]["x0"] == [48.5, -8.4] and doc["certifies"]["mission_seed"] == 0
    assert doc["certifies"]["length"] == 20 and doc["certifies"]["inputs_sha256"] == {}
    assert doc["certifies"]["disturbance"]["distribution"] == {"type": "uniform"}
    code, out, _ = run(capsys, "verify-mwps", EX31, "-o", tmp_path, "--missions", "auto",
                       "--threshold", "0.99", "--max-missions", "100", "--json")
    doc = json.loads(out)
    assert code == 1 and doc["decision"] == "undecided" and doc["missions"] == 100
    assert doc["lower_bound"] < 0.99 <= doc["upper_bound"]


def test_bad_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "verify-mwps", EX31, "-o", tmp_path, "--missions", "many",
                       "--threshold", "0.9")
    assert code == 2 and "--missions" in err
    code, _, err = run(capsys, "simulate", EX31, "-o", tmp_path, "--policy", "lp")
    assert code == 2 and "--policy" in err
    code, _, err = run(capsys, "compare", EX31, "-o", tmp_path, "--methods", "tube-tvcs,nope")
    assert code == 2 and "nope" in err


def test_compare_domains_and_value_functions(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "compare", EX31, "-o", tmp_path, "--methods",
                       "tube-tvcs,tube-rigid,tube-mayne-langson", "--x0", "48,-7", "--runs",
                       "50", "--json")
    assert code == 0
    doc = json.loads(out)
    m = doc["methods"]
    assert doc["kind"] == "comparison" and doc["x0"] == [48.0, -7.0] and doc["runs"] == 50
    areas = {k: v["domain"]["area"] for k, v in m.items()}
    assert areas["tube-tvcs"] > areas["tube-rigid"] > areas["tube-mayne-langson"]
    for v in m.values():
        assert len(v["mean_cost_per_step"]) == 20
        assert {"variables", "equalities", "inequalities"} <= set(v["qp_size"])
        assert {"median", "p95"} <= set(v["solve_time_s"])
        assert len(v["domain"]["support"]["values"]) == 4
    tv, rg = m["tube-tvcs"]["mean_cost_per_step"], m["tube-rigid"]["mean_cost_per_step"]
    assert all(a <= b + 1e-9 for a, b in zip(tv, rg, strict=True))


def test_compare_reports_infeasible_start_per_method(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    """x₀ = [48.5, −8.4] is in C_N of tube-tvcs but not of the rigid-tube methods: the
    refusal is that method's result (exit 1, issue 19), the other method still runs."""
    code, out, _ = run(capsys, "compare", EX31, "-o", tmp_path, "--methods",
                       "tube-tvcs,tube-mayne-langson", "--runs", "20", "--json")
    assert code == 1
    m = json.loads(out)["methods"]
    assert m["tube-tvcs"]["status"] == "ok" and m["tube-mayne-langson"]["status"] == "refused"
    assert m["tube-tvcs"]["mean_cost_per_step"] is not None
    assert m["tube-mayne-langson"]["mean_cost_per_step"] is None
    assert "outside the feasible set" in m["tube-mayne-langson"]["note"]


def test_simulate_reports_remaining_mwps_estimates(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """smpc-mwps: Ŝ_k of (7.22) and the target S_k = γ_k Ŝ_k ≈ 0.99 (thesis §7.6) per step."""
    code, out, _ = run(capsys, "simulate", CFG / "ch7_mwps_double_integrator.yaml", "-o",
                       tmp_path, "--runs", "300", "--json")
    assert code == 0
    r = json.loads(out)["solver"]["controller"]["remaining_mwps"]
    assert r["estimate_mean"][0] is None and r["target_mean"][0] == pytest.approx(0.98)
    assert all(0.985 <= t <= 0.99 + 1e-12 for t in r["target_mean"][1:])
    assert all(lo <= m <= hi for lo, m, hi in zip(r["interval_lower_mean"][1:],
                                                r["estimate_mean"][1:],
                                                r["interval_upper_mean"][1:], strict=True))


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    from umpc_cli import __version__

    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"umpc {__version__}"
