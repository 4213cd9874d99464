"""smpc-mwps with input (and mixed/output) rows in the scenario program (7.26): hard at
the applied input, robust over the N_k scenarios for the planned ones (issue 20.5)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import yaml

from umpc_cli.cli.app import main
from umpc_cli.spec import load_problem

SPEC = {
    "version": 1, "name": "mwps-1d-input", "system": {"A": 1, "B": 1},
    "constraints": {"state": {"box": {"lower": [-1], "upper": [0.3]}},
                    "input": {"box": {"lower": [-0.35], "upper": [0.35]}}},
    "disturbance": {"distribution": {"type": "gaussian", "mean": [0], "cov": 0.01}},
    "cost": {"Q": 1, "R": 1, "P": "lqr"}, "horizon": 10,
    "controller": {"method": "smpc-mwps",
                   "mission": {"length": 10, "S0": 0.98, "gamma": 1.0, "beta": 1.0e-6}},
    "simulation": {"x0": [-0.9], "steps": 10, "runs": 60, "seed": 0},
}


def _run(tmp_path: Path, spec: dict, name: str) -> tuple[dict, np.ndarray]:
    f = tmp_path / f"{name}.yaml"
    f.write_text(yaml.safe_dump(spec))
    out = tmp_path / name
    assert main(["simulate", str(f), "-o", str(out), "--quiet"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    return doc, np.load(out / "trajectories.npz")["u"]


def test_input_limits_hold_and_bind(tmp_path: Path) -> None:
    """From x₀ = −0.9 the unconstrained policy applies u₀ ≈ 0.55; with |u| ≤ 0.35 every
    applied input stays within the box and the first one sits on it."""
    doc, u = _run(tmp_path, SPEC, "limited")
    assert doc["solver"]["status_counts"] == {"optimal": 600}
    assert np.abs(u).max() <= 0.35 + 1e-9 and max(doc["input_violation_rate"]) == 0.0
    np.testing.assert_allclose(u[:, 0, 0], 0.35, atol=1e-6)
    free = {**SPEC, "constraints": {"state": SPEC["constraints"]["state"]}}
    _, u_free = _run(tmp_path, free, "free")
    assert u_free[:, 0, 0].min() > 0.5


def test_the_planned_inputs_are_tightened_by_the_scenarios(tmp_path: Path) -> None:
    """The rows of (7.26) for the inputs: ā_0 exactly, ā_τ (τ ≥ 1) with 𝓘_y = the scenario
    maxima of K ẽ_τ; the guarantee sentence of the design says so."""
    from umpc_cli.core.synthesis.methods.smpc_mwps import design as mwps_design

    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(SPEC))
    d = mwps_design(load_problem(f))
    rows = d.data["rows"]
    assert rows.labels == ("input[0]", "input[1]")
    np.testing.assert_allclose(rows.eta, np.array([[1.0], [-1.0]]) @ d.K)
    qp = d.data["qps"][3]
    assert qp.G_y.shape == (3 * 2, 3) and qp.G_ys.shape == (3 * 2, 1)
    np.testing.assert_allclose(qp.G_y[:2], [[1, 0, 0], [-1, 0, 0]])  # τ = 0: ā_0 itself
    assert "hard constraints of the scenario program (7.26)" in d.info["stage_rows"]["statement"]
    from umpc_cli.pipeline.certify import method_guarantee

    g = method_guarantee(d)
    assert "input rows are hard constraints" in g["statement"], g
    assert g["stage_rows"] == ["input[0]", "input[1]"]


def test_without_rows_the_program_is_the_thesis_one(tmp_path: Path) -> None:
    from umpc_cli.core.synthesis.methods.smpc_mwps import design as mwps_design

    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({**SPEC, "constraints": {"state": SPEC["constraints"]["state"]}}))
    d = mwps_design(load_problem(f))
    assert d.data["rows"] is None and "stage_rows" not in d.info
    assert all(qp.G_y is None for qp in d.data["qps"].values())


def test_the_plan_leaves_room_for_the_scenario_feedback(tmp_path: Path) -> None:
    """At k = 0 the planned ā_τ, τ ≥ 1, satisfy ā_τ + max_i K ẽ_τ⁽ⁱ⁾ ≤ 0.35 over the N_0
    scenarios (the rows' tightening), which is strictly tighter than the box."""
    from umpc_cli.core.controllers.base import build_controller
    from umpc_cli.core.seeding import CONTROLLER_STREAM, RunStreams
    from umpc_cli.core.synthesis.methods.smpc_mwps import design as mwps_design

    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(SPEC))
    d = mwps_design(load_problem(f))
    ctrl = build_controller(d)
    X = np.array([[-0.9], [-0.5]])
    ctrl.reset(X, RunStreams(0, 0, 2, CONTROLLER_STREAM))
    r = ctrl.step(0, X)
    assert np.all(r.status == 0)
    T = ctrl._tightening(0, ctrl.N_k[:, 0])  # (R, L, n_c + rows)
    room = T[:, :-1, 2]  # 𝓘_y of the row u ≤ 0.35 at τ = 1..L−1
    assert room.min() > 0.05
    assert np.all(ctrl.abar[:, 1:, 0] <= 0.35 - room + 1e-7)
    assert np.all(-ctrl.abar[:, 1:, 0] <= 0.35 - T[:, :-1, 3] + 1e-7)
