"""``feedback.offset_free`` (issue 21, item 5): integrating disturbances in the estimator, their
estimate in the target calculation, zero steady offset on a plant the model does not know."""

from __future__ import annotations

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import umpc
from umpc_cli.core.problem import DisturbanceModel
from umpc_cli.core.synthesis import offset_free as of
from umpc_cli.errors import AssumptionError

ROOT = Path(__file__).resolve().parents[2]
MOTOR = ROOT / "configs/examples/dc_motor_offset_free.yaml"

A = np.array([[0.6, 0.2], [0.0, 0.5]])
B = np.array([[0.0], [1.0]])


def _stable(model: object, method: str = "nominal", **extra: object) -> dict:
    return {"version": 1, "name": "stable-offset-free",
            "system": {"A": A.tolist(), "B": B.tolist()},
            "constraints": {"state": {"box": {"lower": [-5, -5], "upper": [5, 5]}},
                            "input": {"box": {"lower": [-2], "upper": [2]}}},
            "disturbance": {"set": {"box": {"lower": [-0.01, -0.01], "upper": [0.01, 0.01]}}},
            "cost": {"Q": [[1, 0], [0, 1]], "R": 0.1}, "horizon": 8,
            "feedback": {"offset_free": {"disturbance_model": model}},
            "reference": {"r": [1.0], "outputs": [0]},
            "controller": {"method": method}, "simulation": {"x0": [0.0, 0.0]}} | extra


def biased(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
    """The model plus a constant state disturbance it does not know of."""
    return A @ x + B @ u + np.array([0.03, -0.02])


def motor(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
    """A DC motor with Coulomb friction, a load torque, a 10 % gain error and saturation
    (benchmarks/offset_free.py)."""
    theta, omega = float(x[0]), float(x[1])
    v = min(max(float(u[0]), -0.9), 0.9)
    h = 0.1 / 20
    for _ in range(20):
        theta, omega = theta + h * omega, omega + h * (
            (-omega + 1.8 * v) / 0.5 - 0.3 * np.tanh(omega / 0.05) - 0.2)
    return np.array([theta, omega])


def _offset(design: umpc.Design, plant, steps: int) -> dict:  # noqa: ANN001
    sim = umpc.simulate(design, runs=1, steps=steps, seed=0, plant=plant)
    assert sim.summary["tracking"]["infeasible_steps"] == 0
    return sim.summary["tracking"]["steady_offset"]


@pytest.fixture(scope="module")
def motor_designs() -> dict[str, umpc.Design]:
    spec = umpc.load_spec(MOTOR)
    data = copy.deepcopy(spec.data)
    del data["feedback"]["offset_free"]
    return {"offset-free": umpc.design(spec), "without": umpc.design(umpc.Spec.from_dict(data))}


def test_the_nonlinear_motor_settles_without_offset(motor_designs: dict) -> None:
    d = motor_designs["offset-free"]
    assert all(c.ok for c in d.checks)
    assert [c.name for c in d.checks if c.name.startswith("offset-free")] == [
        "offset-free: augmented system detectable", "offset-free: estimator A_a − L C_a Schur"]
    with_of = _offset(d, motor, 150)
    without = _offset(motor_designs["without"], motor, 150)
    assert with_of["relative"] <= 1e-6
    assert without["relative"] > 1e-3  # the load torque's offset, reported


def test_the_target_uses_the_estimated_output_disturbance() -> None:
    d = umpc.design(umpc.Spec.from_dict(_stable("output")))
    info = d.core.info["offset_free"]
    assert info["disturbance_model"] == "output" and info["n_d"] == 2
    np.testing.assert_allclose(info["Y_d"], [[1.0, 0.0]], atol=1e-12)  # y = x + d
    assert _offset(d, biased, 80)["relative"] <= 1e-6
    # n_d = 1 < p = 2 and the disturbance is not in range(B): an offset is left, and shown
    d_in = umpc.design(umpc.Spec.from_dict(_stable("input")))
    assert _offset(d_in, biased, 80)["relative"] > 1e-2


def test_the_d_hat_terms_matter(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the target's shift r − Y_d d̂ (or the input's + U_d d̂) the offset returns."""
    d = umpc.design(umpc.Spec.from_dict(_stable("output")))
    data = d.core.data["offset_free"]
    no_target = of.SteadyShift(data.shift.X_d, data.shift.U_d, 0.0 * data.shift.Y_d)
    monkeypatch.setitem(d.core.data, "offset_free", replace(data, shift=no_target))
    assert _offset(d, biased, 80)["relative"] > 1e-3


def test_the_augmented_model_and_the_shift_by_hand() -> None:
    dm = of.disturbance_model("input", A, B, np.eye(2))
    A_a, B_a, C_a = of.augmented(A, B, np.eye(2), dm)
    np.testing.assert_array_equal(A_a, [[0.6, 0.2, 0.0], [0.0, 0.5, 1.0], [0.0, 0.0, 1.0]])
    np.testing.assert_array_equal(B_a, [[0.0], [1.0], [0.0]])
    np.testing.assert_array_equal(C_a, [[1, 0, 0], [0, 1, 0]])
    assert of.offset_free_rank(A, np.eye(2), dm) == 3
    s = of.steady_shift(A, B, dm, np.eye(2), np.array([[1.0, 0.0]]), np.zeros((1, 1)))
    np.testing.assert_allclose((A - np.eye(2)) @ s.X_d + B @ s.U_d, -dm.Bd, atol=1e-12)
    np.testing.assert_allclose(s.Y_d, [[1.0, 0.0]] @ s.X_d, atol=1e-12)  # C_d = 0


def test_an_integrator_with_an_output_model_is_not_detectable() -> None:
    Ai = np.array([[1.0, 0.1], [0.0, 0.9]])
    dm = of.disturbance_model("output", Ai, B, np.eye(2))
    with pytest.raises(AssumptionError, match=r"rank \[\[A − I, B_d\], \[C, C_d\]\] = 3 < n "
                                              r"\+ n_d = 4") as exc:
        of.check_offset_free(Ai, np.eye(2), dm)
    assert exc.value.check == "feedback.offset_free"
    too_many = DisturbanceModel(np.eye(2, 3), np.eye(2, 3), "matrices")
    with pytest.raises(AssumptionError, match="n_d = 3 .* only p = 2"):
        of.check_offset_free(A, np.eye(2), too_many)


@pytest.mark.parametrize(("change", "field", "says"), [
    ({"system": {"A": [[1.0, 0.1], [0.0, 0.9]], "B": B.tolist()},
      "feedback": {"offset_free": {"disturbance_model": "output"}}},
     "feedback.offset_free.disturbance_model", "not detectable"),
    ({"feedback": {"offset_free": {"disturbance_model": {"Bd": [[1.0, 0.0, 0.0]],
                                                         "Cd": [[0.0]]}}}},
     "feedback.offset_free.disturbance_model.Bd", "expected 2 rows"),
    ({"reference": None}, "feedback.offset_free", "needs a setpoint"),
    ({"measurement": {"C": [[1.0, 0.0]]}, "feedback": {"L": [[0.5], [0.1]], "offset_free": {
        "disturbance_model": "input"}}}, "feedback.L", "the estimator is that of (x, d)"),
    ({"system": {"A": [[1.0, 0.1], [0.0, 0.9]], "B": B.tolist()},
      "measurement": {"C": [[1.0, 0.0]]},
      "feedback": {"offset_free": {"disturbance_model": "output"}}},
     "feedback.offset_free.disturbance_model", "not detectable"),
    ({"measurement": {"C": [[1.0, 0.0]]}, "feedback": {"offset_free": {"disturbance_model": {
        "Bd": [[0.0], [1.0]], "Cd": [[0.0], [0.0]]}}}},
     "feedback.offset_free.disturbance_model.Cd", "rows of measurement.C"),
    ({"controller": {"method": "tube-rigid"}}, "feedback.offset_free",
     "recursive-feasibility argument"),
])
def test_bad_offset_free_specs_are_exit_2_naming_the_field(change: dict, field: str,
                                                           says: str) -> None:
    d = _stable("input")
    d.update(change)
    d = {k: v for k, v in d.items() if v is not None}
    with pytest.raises(umpc.errors.SpecError) as exc:
        umpc.design(umpc.Spec.from_dict(d))
    assert exc.value.exit_code == 2
    assert any(i.path == field and says in i.message for i in exc.value.issues), \
        exc.value.issues


def test_the_command_line_designs_and_refuses_with_the_field(tmp_path: Path,
                                                              capsys) -> None:  # noqa: ANN001
    from umpc_cli.cli.app import main

    assert main(["design", str(MOTOR), "-o", str(tmp_path / "o"), "--quiet"]) == 0
    import json

    doc = json.loads((tmp_path / "o" / "design.json").read_text())
    assert doc["info"]["offset_free"]["disturbance_model"] == "input"
    bad = tmp_path / "output_model.yaml"
    bad.write_text(MOTOR.read_text().replace("{disturbance_model: input}",
                                             "{disturbance_model: output}"))
    capsys.readouterr()
    assert main(["validate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "feedback.offset_free.disturbance_model (line" in err and "not detectable" in err
    assert "Traceback" not in err


MEASURED = ROOT / "configs/examples/dc_motor_offset_free_measured.yaml"


def motors(X: np.ndarray, U: np.ndarray, W: np.ndarray, k: int) -> np.ndarray:
    """:func:`motor` for all runs at once (``plant_vectorized``)."""
    th, om = X[:, 0].copy(), X[:, 1].copy()
    v = np.clip(U[:, 0], -0.9, 0.9)
    h = 0.1 / 20
    for _ in range(20):
        th, om = th + h * om, om + h * ((-om + 1.8 * v) / 0.5 - 0.3 * np.tanh(om / 0.05) - 0.2)
    return np.column_stack([th, om])


def _bias(sim: umpc.Simulation, first: int, end: int, r: float) -> tuple[float, float]:
    """Mean over runs of the tail mean (last 10 % of the piece) of θ − r, and its standard
    error over runs."""
    tail = max(1, (end - first) // 10)
    dev = sim.x[:, end - tail + 1:end + 1, 0].mean(axis=1) - r
    return float(dev.mean()), float(dev.std(ddof=1) / np.sqrt(dev.size))


@pytest.fixture(scope="module")
def measured_runs() -> dict[str, umpc.Simulation]:
    spec = umpc.load_spec(MEASURED)
    data = copy.deepcopy(spec.data)
    del data["feedback"]["offset_free"]
    out = {}
    for label, s in (("offset-free", spec), ("without", umpc.Spec.from_dict(data))):
        out[label] = umpc.simulate(umpc.design(s), runs=40, steps=150, seed=0, plant=motors,
                                   plant_vectorized=True)
    return out


def test_offset_free_with_measurement_noise_has_no_bias(measured_runs: dict) -> None:
    """y = θ + v, v uniform on ±0.01, the nonlinear motor: the noise keeps each run's tail
    off r, but over runs the bias vanishes with the (x, d) estimator reading y; nominal's
    observer of x alone (no offset_free) is biased by the load torque."""
    sim = measured_runs["offset-free"]
    assert sim.verdict["ok"] and sim.summary["tracking"]["infeasible_steps"] == 0
    b, se = _bias(sim, 0, 150, 1.0)
    assert abs(b) <= max(4 * se, 1e-4) and se < 1e-3, (b, se)
    assert sim.summary["estimation"]["observer"] == "kalman of (x, d) (offset_free)"
    b0, se0 = _bias(measured_runs["without"], 0, 150, 1.0)
    assert abs(b0) > 1e-2 and abs(b0) > 20 * se0


def test_one_estimator_reads_y(measured_runs: dict) -> None:
    """The loop's only estimator is the augmented one: its x̂ is recorded, it is the filter
    ξ̂⁺ = A_a ξ̂ + B_a u + L (y − C_a ξ̂) run by hand on the recorded y, and design.json has no
    observer of x alone (no output_feedback block)."""
    sim = measured_runs["offset-free"]
    d = sim.design
    assert d.core.problem.output_feedback is None
    ofd = d.core.data["offset_free"]
    C = d.core.problem.measurement.C
    np.testing.assert_array_equal(ofd.C, C)
    assert ofd.L.shape == (3, 1)
    xi = np.array([0.0, 0.0, 0.0])
    for k in range(150):
        np.testing.assert_allclose(sim.xhat[0, k], xi[:2], atol=1e-9)
        y = C @ sim.x[0, k] + sim.v[0, k]
        xi = ofd.A_a @ xi + ofd.B_a @ sim.u[0, k] + ofd.L @ (y - ofd.C_a @ xi)
    np.testing.assert_allclose(sim.xhat[0, 150], xi[:2], atol=1e-9)
    e = sim.x - sim.xhat
    assert 0 < np.abs(e).max() < 0.5
