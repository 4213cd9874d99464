"""Output feedback in closed loop: the true plant, noise v drawn per run, the estimator
inside the controller. Ex. 3.1 with y = x₁ + v, |v| ≤ 0.1 (configs/examples/
ex31_output_feedback.yaml) under vertex w and v: no true-state violation, e never leaves
E; without the tightening by E the true state violates (the test bites)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import umpc
from umpc_cli.cli.app import main

from .test_spec import EX31_OF, ex31_of, write

TUBES = ["tube-tvcs", "tube-rigid", "tube-mayne-langson", "tube-chisci"]


def worst_case() -> dict[str, Any]:
    d = ex31_of()
    d["measurement"]["noise"]["distribution"] = {"type": "vertices"}
    return d


@pytest.mark.parametrize("method", TUBES)
def test_tubes_keep_the_true_state_in_the_constraints(tmp_path: Path, method: str) -> None:
    spec = write(tmp_path, worst_case())
    out = tmp_path / "o"
    assert main(["simulate", str(spec), "-o", str(out), "--method", method, "--runs", "100",
                 "--steps", "50", "--disturbance", "vertices", "--quiet"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    assert max(doc["state_violation_rate"]) == 0 and max(doc["input_violation_rate"]) == 0
    assert doc["solver"]["status_counts"] == {"optimal": 5000}
    est = doc["estimation"]
    assert est["error_outside"] == 0 and est["observer"] == "kalman"
    assert est["noise_max_abs"][0] == pytest.approx(0.1)  # vertex noise: ±0.1 exactly
    assert est["max_abs_error"][0] > 0.1  # the error is real, not zero
    tr = np.load(out / "trajectories.npz")
    assert tr["xhat"].shape == tr["x"].shape and tr["v"].shape == (100, 50, 1)
    np.testing.assert_array_equal(tr["xhat"][:, 0], tr["x"][:, 0])  # x̂₀ = x₀


def test_design_json_holds_the_estimator_and_both_tubes(tmp_path: Path) -> None:
    out = tmp_path / "d"
    assert main(["design", str(EX31_OF), "-o", str(out), "--method", "tube-rigid",
                 "--quiet"]) == 0
    doc = json.loads((out / "design.json").read_text())
    of = doc["output_feedback"]
    C, L, A_LC = (np.array(of[k]) for k in ("C", "L", "A_LC"))
    A = np.array(doc["system"]["A"])
    np.testing.assert_allclose(A_LC, A - L @ C)
    assert of["rho_A_LC"] == pytest.approx(np.abs(np.linalg.eigvals(A_LC)).max())
    assert of["gain"] == "kalman" and "E" in of and "state" in of["tightening"]
    assert {"E", "S"} <= set(doc["sets"])  # the estimation-error and the control-error tube
    assert doc["sets_info"]["E"]["certified_margin"] >= 0
    names = [c["name"] for c in doc["checks"]]
    assert "A − LC Schur" in names and any(n.startswith("E robustly") for n in names)


def test_nominal_is_certainty_equivalence_and_says_so(tmp_path: Path) -> None:
    d = umpc.design(EX31_OF, method="nominal")
    assert "E" not in d.sets and d.ok
    ce = [c for c in d.checks if "certainty equivalence" in c.name]
    assert ce and "no guarantee" in ce[0].name and "may violate" in ce[0].detail


def test_the_tightening_by_e_is_what_keeps_x_inside(tmp_path: Path, monkeypatch) -> None:  # noqa: ANN001
    """|x₂| ≤ 3 and x₀ = (15, 0): the tubes ride the velocity bound; with the rows of X not
    tightened by E (h(E, ·) replaced by 0) the TRUE velocity crosses it under vertex v."""
    import umpc_cli.core.output_feedback as of

    d = worst_case()
    d["constraints"]["state"] = {"box": {"lower": [-100, -3], "upper": [100, 3]}}
    d["simulation"]["x0"] = [15, 0]
    spec = write(tmp_path, d)

    def worst(method: str) -> float:
        sim = umpc.simulate(umpc.design(spec, method=method), runs=60, steps=30,
                            disturbance="vertices")
        return max(sim.summary["state_violation_rate"])

    assert worst("tube-tvcs") == 0 and worst("tube-rigid") == 0
    real = of.tightened_rows
    monkeypatch.setattr(of, "tightened_rows",
                        lambda base, E: {k: 0 * v for k, v in real(base, E).items()})
    assert worst("tube-tvcs") > 0 and worst("tube-rigid") > 0


def test_the_api_controller_reads_y_and_keeps_the_estimate() -> None:
    d = umpc.design(EX31_OF, method="tube-rigid")
    p = d.core.problem.plant
    ctrl = d.controller()
    x = np.array([10.0, 0.0])
    with pytest.raises(umpc.errors.BadInputError, match="reset"):
        ctrl.step(np.array([[10.0]]))
    ctrl.reset(x)
    rng = np.random.default_rng(3)
    xh = x.copy()
    L, C = d.core.problem.output_feedback.L, p.measurement.C
    for _ in range(20):
        y = C @ x + rng.uniform(-0.1, 0.1, 1)
        u = ctrl(y)
        np.testing.assert_allclose(ctrl.estimate[0], xh)
        xh = p.A @ xh + p.B @ u + L @ (y - C @ xh)  # the observer of docs/api.md
        x = p.A @ x + p.B @ u + rng.uniform(-0.1, 0.1, 2)
    assert np.all(p.X.A @ x <= p.X.b)
    with pytest.raises(umpc.errors.BadInputError, match="measurements y with 1 entries"):
        ctrl(np.array([1.0, 2.0]))


def test_noise_is_seeded_and_reproducible(tmp_path: Path) -> None:
    d = umpc.design(EX31_OF, method="tube-tvcs")
    a = umpc.simulate(d, runs=5, steps=10, seed=7)
    b = umpc.simulate(d, runs=5, steps=10, seed=7)
    c = umpc.simulate(d, runs=5, steps=10, seed=8)
    np.testing.assert_array_equal(a.v, b.v)
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.v, c.v)
    assert np.all(np.abs(a.v) <= 0.1)


def test_a_reused_design_is_the_same_output_feedback_design(tmp_path: Path) -> None:
    out = tmp_path / "o"
    argv = ["simulate", str(EX31_OF), "-o", str(out), "--runs", "20", "--steps", "10",
            "--quiet"]
    assert main(argv) == 0
    first = json.loads((out / "simulation.json").read_text())
    assert main([*argv, "--runs", "30"]) == 0  # reuses the kept design (other runs)
    again = json.loads((out / "simulation.json").read_text())
    assert again["estimation"]["error_outside"] == 0
    np.testing.assert_allclose(again["state_violation_rate"], 0)
    assert again["estimation"]["observer"] == first["estimation"]["observer"]


def test_without_measurement_nothing_changes(tmp_path: Path) -> None:
    d = ex31_of()
    d.pop("measurement")
    sim = umpc.simulate(umpc.design(write(tmp_path, d), method="tube-rigid"), runs=3, steps=5)
    assert sim.xhat is None and "estimation" not in sim.summary


def test_verify_mwps_certifies_the_true_state_with_the_noise_named(tmp_path: Path) -> None:
    out = tmp_path / "m"
    assert main(["verify-mwps", str(EX31_OF), "-o", str(out), "--method", "tube-rigid",
                 "--missions", "50", "--threshold", "0.9", "--quiet"]) == 0
    cert = json.loads((out / "certificate.json").read_text())
    space = cert["certifies"]
    assert space["measurement"]["noise"]["set"] == {"box": {"lower": [-0.1], "upper": [0.1]}}
    assert np.array(space["observer"]["L"]).shape == (2, 1) and cert["decision"] == "certified"


def test_the_report_draws_both_tubes(tmp_path: Path) -> None:
    out = tmp_path / "r"
    for cmd in ("design", "simulate"):
        assert main([cmd, str(EX31_OF), "-o", str(out), "--method", "tube-rigid", "--runs",
                     "10", "--steps", "12", "--quiet"] if cmd == "simulate" else
                    [cmd, str(EX31_OF), "-o", str(out), "--method", "tube-rigid",
                     "--quiet"]) == 0
    tr = np.load(out / "trajectories.npz")
    assert "plan_nominal" in tr and np.isfinite(tr["plan_nominal"][0]).all()
    assert main(["report", str(out), "--quiet"]) == 0
    html = (out / "report.html").read_text()
    assert "tube of the true state" in html and "estimation-error set" in html


def test_compare_gives_the_domain_of_the_estimate_and_refuses_smpc(tmp_path: Path) -> None:
    out = tmp_path / "c"
    main(["compare", str(EX31_OF), "-o", str(out), "--methods", "tube-tvcs,smpc-mwps",
          "--runs", "5", "--steps", "5", "--quiet"])
    doc = json.loads((out / "comparison.json").read_text())
    assert doc["methods"]["tube-tvcs"]["domain"]["area"] > 0  # C_N of x̂₀ = x₀
    assert doc["methods"]["smpc-mwps"]["status"] == "refused"
    assert "measurement" in doc["methods"]["smpc-mwps"]["reason"]
