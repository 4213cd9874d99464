"""``constraints.input_rate`` (a set on Δu_k = u_k − u_{k−1}), ``cost.R_delta`` and
``simulation.u_prev``: the state augmented to ξ = (x, u_{k−1}) with input Δu
(:mod:`umpc_cli.core.rate`), designed by every tube method and nominal."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from umpc_cli.cli.app import main
from umpc_cli.core.rate import RateLift
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.spec import load_problem

MOTOR = Path(__file__).parents[2] / "configs" / "examples" / "dc_motor_rate.yaml"


def _motor() -> dict[str, Any]:
    return yaml.safe_load(MOTOR.read_text())


def _write(tmp_path: Path, d: dict[str, Any], name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(yaml.safe_dump(d))
    return p


def test_the_augmented_problem(tmp_path: Path) -> None:
    """ξ⁺ = [A B; 0 I] ξ + [B; I] Δu + [E; 0] d, X × U, Δ, Q_ξ = diag(Q, R), R_ξ = R_delta."""
    d = _motor()
    d["simulation"]["u_prev"] = [0.5]
    p = load_problem(_write(tmp_path, d))
    base = p.plant
    n, m = base.n, base.m
    assert (p.n, p.m) == (n + m, m) and p.rate is not None
    np.testing.assert_allclose(p.A, np.block([[base.A, base.B], [np.zeros((m, n)), np.eye(m)]]))
    np.testing.assert_allclose(p.B, np.vstack([base.B, np.eye(m)]))
    np.testing.assert_allclose(p.E, np.vstack([base.E, np.zeros((m, 1))]))
    np.testing.assert_allclose(p.Q, np.diag([10, 0.1, 0.1]))
    np.testing.assert_allclose(p.R, [[1.0]])
    np.testing.assert_allclose(p.x0, [1.2, 0, 0.5])
    assert p.U.contains(np.array([0.2])) and not p.U.contains(np.array([0.21]))
    assert p.X.contains(np.array([5.0, 2.9, 1.0])) and not p.X.contains(np.array([0, 0, 1.01]))
    labels = p.stage_constraints().labels
    assert sum(lab.startswith("output[") for lab in labels) == 2
    # the output row |θ| ≤ 1.5 reads ξ's x-block: C_ξ = [C D]
    C, D, b = p.output_rows()
    np.testing.assert_allclose(C, [[1, 0, 0], [-1, 0, 0]])


def test_lift_trajectories() -> None:
    lift = RateLift(None, HPolytope(np.array([[1.0], [-1.0]]), np.array([0.2, 0.2])),  # type: ignore[arg-type]
                    np.eye(1), np.array([0.1]))
    u = np.array([[[0.1], [0.4], [0.3]]])
    np.testing.assert_allclose(lift.du(u)[0, :, 0], [0.0, 0.3, -0.1])
    np.testing.assert_allclose(lift.rate_excess(u)[0], [-0.2, 0.1, -0.1], atol=1e-15)
    x = np.zeros((1, 4, 2))
    np.testing.assert_allclose(lift.xi(x, u)[0, :, 2], [0.1, 0.1, 0.4, 0.3])


def test_the_closed_loop_keeps_the_rate_limit(tmp_path: Path) -> None:
    """tube-tvcs under worst-case draws: every Δu_k within ±0.2, u within ±1, |θ| ≤ 1.5,
    counted in simulation.json; without the rate limit the same motor slews faster."""
    args = ["--runs", "20", "--steps", "30", "--quiet", "--disturbance", "vertices"]
    assert main(["simulate", str(MOTOR), "-o", str(tmp_path / "r"), *args]) == 0
    doc = json.loads((tmp_path / "r" / "simulation.json").read_text())
    assert doc["input_rate_violation_rate"] == [0.0] * 30
    assert doc["chance_constraints"]["input_rate"]["met"]
    assert doc["verdict"]["ok"] and doc["x0"] == [1.2, 0.0]
    assert doc["names"]["states"] == ["angle", "speed"]
    t = np.load(tmp_path / "r" / "trajectories.npz")
    assert t["x"].shape == (20, 31, 2) and t["u"].shape == (20, 30, 1)
    du = np.diff(np.concatenate([np.zeros((20, 1)), t["u"][..., 0]], axis=1), axis=1)
    assert np.abs(du).max() <= 0.2 + 1e-12 and np.abs(du).max() > 0.19  # binds
    assert np.abs(t["u"]).max() <= 1.0 and np.abs(t["x"][..., 0]).max() <= 1.5
    free = _motor()
    del free["constraints"]["input_rate"]
    assert main(["simulate", str(_write(tmp_path, free)), "-o", str(tmp_path / "f"),
                 *args]) == 0
    u = np.load(tmp_path / "f" / "trajectories.npz")["u"][..., 0]
    assert np.abs(np.diff(np.concatenate([np.zeros((20, 1)), u], axis=1))).max() > 0.3
    assert main(["design", str(MOTOR), "-o", str(tmp_path / "r"), "--quiet"]) == 0
    design = json.loads((tmp_path / "r" / "design.json").read_text())
    assert design["rate"]["set"] == {"A": [[1.0], [-1.0]], "b": [0.2, 0.2]}
    assert len(design["K"][0]) == 3  # the gain of ξ
    assert main(["report", str(tmp_path / "r"), "--quiet"]) == 0


@pytest.mark.parametrize("method", ["tube-chisci", "tube-mayne-langson", "tube-rigid", "nominal"])
def test_every_tube_method_and_nominal(tmp_path: Path, method: str) -> None:
    out = tmp_path / method
    assert main(["simulate", str(MOTOR), "--method", method, "-o", str(out), "--runs", "10",
                 "--steps", "25", "--quiet", "--disturbance", "vertices"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    assert max(doc["input_rate_violation_rate"]) == 0.0


def test_the_api_controller_remembers_the_last_input() -> None:
    import umpc

    ctrl = umpc.design(umpc.load_spec(MOTOR)).controller()
    x = np.array([1.2, 0.0])
    ctrl.reset(x)
    u_prev, p = 0.0, umpc.load_spec(MOTOR).problem().plant
    for _ in range(8):
        u = float(ctrl(x)[0])
        assert abs(u - u_prev) <= 0.2 + 1e-12
        x = p.A @ x + p.B @ np.array([u])
        u_prev = u
    assert u_prev != 0.0


BAD = [
    (lambda d: d["constraints"].update(input_rate={"box": {"lower": [0.1], "upper": [0.2]}}),
     "constraints.input_rate.box.lower", "must be < 0"),
    (lambda d: d["constraints"].update(input_rate={"box": {"lower": [-1, -1], "upper": [1, 1]}}),
     "constraints.input_rate.box.lower", "expected 1 entries"),
    (lambda d: d["cost"].update(R_delta=[[1, 0], [0, 1]]), "cost.R_delta", "expected 1 rows"),
    (lambda d: d["cost"].update(R_delta=0.0), "cost.R_delta", "positive definite"),
    (lambda d: d["cost"].pop("R_delta"), "cost.R_delta", "required with constraints.input_rate"),
    (lambda d: d["simulation"].update(u_prev=[1.5]), "simulation.u_prev", "outside"),
    (lambda d: d["simulation"].update(u_prev=[0, 0]), "simulation.u_prev", "expected 1 entries"),
    (lambda d: (d["constraints"].pop("input_rate"), d["cost"].pop("R_delta")),
     "simulation.u_prev", "used only with constraints.input_rate"),
    (lambda d: d["cost"].update(P=[[1, 0], [0, 1]]), "cost.P", "give lqr"),
    (lambda d: d["feedback"].update(K=[[-1, -1]]) if "feedback" in d
     else d.update(feedback={"K": [[-1, -1]]}), "feedback.K", "give lqr"),
    (lambda d: d["simulation"].update(x0={"uniform": {"box": {"lower": [0, 0],
                                                              "upper": [0.1, 0.1]}}}),
     "simulation.x0", "not lifted"),
]


@pytest.mark.parametrize(("edit", "field", "message"), BAD)
def test_bad_rate_fields_are_exit_2_before_any_work(tmp_path: Path, capsys, edit,  # noqa: ANN001
                                                    field: str, message: str) -> None:
    d = copy.deepcopy(_motor())
    edit(d)
    spec = _write(tmp_path, d)
    for cmd in ("validate", "simulate"):
        argv = [cmd, str(spec)] + (["-o", str(tmp_path / "o")] if cmd != "validate" else [])
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert field in err and message in err, err
        assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("method", ["smpc-ppi", "smpc-prs", "smpc-mwps", "mwcc-dp"])
def test_methods_without_hard_augmented_sets_refuse(tmp_path: Path, capsys,  # noqa: ANN001
                                                    method: str) -> None:
    d = _motor()
    del d["constraints"]["output"]
    d["controller"] = {"method": method}
    assert main(["validate", str(_write(tmp_path, d))]) == 2
    err = capsys.readouterr().err
    assert "constraints.input_rate" in err and "ξ = (x, u_{k−1})" in err, err


def test_export_refuses_a_rate_design(tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "d"
    assert main(["design", str(MOTOR), "-o", str(out), "--quiet"]) == 0
    assert main(["export", str(out), "-o", str(tmp_path / "e")]) == 2
    assert "rate-augmented" in capsys.readouterr().err
    assert not (tmp_path / "e").exists()


def test_a_setpoint_with_a_rate_limit(tmp_path: Path) -> None:
    """reference r = 1 rad on the rate-limited motor (tube-rigid, the tracking MPC on ξ):
    the angle settles within 2 % under worst-case draws, no rate or output violation."""
    d = _motor()
    d["reference"] = {"r": [1.0]}
    d["controller"] = {"method": "tube-rigid"}
    d["simulation"]["x0"] = [0.0, 0.0]
    out = tmp_path / "t"
    assert main(["simulate", str(_write(tmp_path, d)), "-o", str(out), "--runs", "10",
                 "--steps", "40", "--quiet", "--disturbance", "vertices"]) == 0
    doc = json.loads((out / "simulation.json").read_text())
    seg = doc["tracking"]["segments"][0]
    assert seg["settling_step"]["unsettled_runs"] == 0 and seg["offset"]["to_r"][0] < 0.02
    assert max(doc["input_rate_violation_rate"]) == 0.0
    assert max(doc["output_violation_rate"]) == 0.0
