"""``umpc.simulate(design, plant=f)`` / ``umpc.verify_mwps(..., plant=f)``: a plant of the
user's own in place of x⁺ = Ax + Bu + w (issue 21, item 7)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import umpc

A = np.array([[1.0, 1.0], [0.0, 1.0]])
B = np.array([[0.5], [1.0]])


def _spec(method: str = "tube-rigid", **extra: object) -> umpc.Spec:
    d = {"version": 1, "name": "di-plant",
         "system": {"A": A.tolist(), "B": B.tolist()},
         "constraints": {"state": {"box": {"lower": [-10, -10], "upper": [10, 2]}},
                         "input": {"box": {"lower": [-1], "upper": [1]}}},
         "disturbance": {"set": {"box": {"lower": [-0.1, -0.1], "upper": [0.1, 0.1]}}},
         "cost": {"Q": [[1, 0], [0, 1]], "R": 0.01}, "horizon": 10,
         "controller": {"method": method}, "simulation": {"x0": [5.0, -1.0]}} | extra
    return umpc.Spec.from_dict(d)


@pytest.fixture(scope="module")
def design() -> umpc.Design:
    return umpc.design(_spec())


def linear(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
    return A @ x + B @ u + w


def test_the_model_as_a_plant_gives_the_models_runs(design: umpc.Design) -> None:
    ref = umpc.simulate(design, runs=12, steps=8, seed=3)
    per_run = umpc.simulate(design, runs=12, steps=8, seed=3, plant=linear)
    batch = umpc.simulate(design, runs=12, steps=8, seed=3, plant_vectorized=True,
                          plant=lambda X, U, W, k: X @ A.T + U @ B.T + W)
    for sim in (per_run, batch):
        assert np.array_equal(sim.x, ref.x) and np.array_equal(sim.u, ref.u)
        assert np.array_equal(sim.w, ref.w)
        assert sim.summary["state_violation_rate"] == ref.summary["state_violation_rate"]
        assert sim.summary["plant"] == "user"
        assert "linear model only" in sim.summary["plant_guarantee"]
    assert "plant" not in ref.summary


def test_the_plant_is_what_moves_the_state(design: umpc.Design) -> None:
    calls: list[int] = []

    def biased(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
        calls.append(k)
        return A @ x + B @ np.clip(u, -0.5, 0.5) + w + np.array([0.0, 0.01])

    sim = umpc.simulate(design, runs=3, steps=6, seed=0, plant=biased)
    assert calls == [k for k in range(6) for _ in range(3)]  # per run, every step
    want = (sim.x[:, :-1] @ A.T + np.clip(sim.u, -0.5, 0.5) @ B.T + sim.w
            + np.array([0.0, 0.01]))
    np.testing.assert_allclose(sim.x[:, 1:], want, rtol=0, atol=1e-12)
    ref = umpc.simulate(design, runs=3, steps=6, seed=0)
    assert not np.allclose(sim.x, ref.x)


def test_a_plant_cannot_alter_the_recorded_trajectory(design: umpc.Design) -> None:
    def vandal(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
        nxt = A @ x + B @ u + w
        x[:] = 1e6
        u[:] = 1e6
        return nxt

    ref = umpc.simulate(design, runs=2, steps=4, seed=1)
    sim = umpc.simulate(design, runs=2, steps=4, seed=1, plant=vandal)
    assert np.array_equal(sim.x, ref.x) and np.array_equal(sim.u, ref.u)


def test_the_model_checks_are_not_claims_for_a_user_plant() -> None:
    tvcs = umpc.design(_spec("tube-tvcs"))
    ref = umpc.simulate(tvcs, runs=4, steps=5, seed=0)
    assert [c["name"] for c in ref.summary["closed_loop_checks"]]  # cost decrease (3.39)
    sim = umpc.simulate(tvcs, runs=4, steps=5, seed=0, plant=linear)
    assert sim.summary["closed_loop_checks"] == []


@pytest.mark.parametrize(("plant", "vectorized", "says"), [
    (lambda x, u, w, k: 1 / 0, False, "raised ZeroDivisionError: division by zero"),
    (lambda x, u, w, k: x[:1], False, "returned shape (1,); expected (2,)"),
    (lambda x, u, w, k: np.array([np.nan, 0.0]) if k == 2 else A @ x + B @ u, False,
     "step k=2, run 0 returned non-finite values [nan, 0.0]"),
    (lambda x, u, w, k: "next", False, "returned str 'next'; expected an array of shape (2,)"),
    (lambda X, U, W, k: A @ X[0], True, "returned shape (2,); expected (3, 2)"),
    (lambda X, U, W, k: np.where(np.arange(3)[:, None] == 1, np.inf, X), True,
     "vectorized [<lambda>] at step k=0 (run 1) returned non-finite values [inf, inf]"),
])
def test_a_bad_plant_is_a_plant_error_naming_the_call(design: umpc.Design, plant: object,
                                                       vectorized: bool, says: str) -> None:
    with pytest.raises(umpc.errors.PlantError) as exc:
        umpc.simulate(design, runs=3, steps=4, seed=0, plant=plant,
                      plant_vectorized=vectorized)
    assert says in str(exc.value) and "plant(" in str(exc.value)
    assert exc.value.exit_code == 2


def test_plant_arguments_are_checked(design: umpc.Design) -> None:
    with pytest.raises(umpc.errors.BadInputError, match="expected a callable"):
        umpc.simulate(design, runs=2, steps=2, plant=np.eye(2))
    with pytest.raises(umpc.errors.BadInputError, match="plant_vectorized goes with plant"):
        umpc.simulate(design, runs=2, steps=2, plant_vectorized=True)
    with pytest.raises(umpc.errors.BadInputError, match="runs in-process"):
        umpc.simulate(design, runs=2, steps=2, plant=linear, workers=2)
    with pytest.raises(umpc.errors.BadInputError, match="runs in-process"):
        umpc.verify_mwps(design, missions=2, threshold=0.5, plant=linear,
                         scheduler="tcp://127.0.0.1:1")


def test_verify_mwps_certifies_the_users_plant(design: umpc.Design) -> None:
    ref = umpc.verify_mwps(design, missions=50, threshold=0.9, length=10)
    same = umpc.verify_mwps(design, missions=50, threshold=0.9, length=10, plant=linear)
    assert same["successes"] == ref["successes"] == 50 and same["plant"] == "user"
    assert "empirical bound for the user's plant" in same["guarantee"]
    assert "plant" not in ref

    def pushed(x: np.ndarray, u: np.ndarray, w: np.ndarray, k: int) -> np.ndarray:
        return A @ x + B @ u + w + np.array([0.0, 1.5])  # beyond |u| ≤ 1: x₂ over 2

    worse = umpc.verify_mwps(design, missions=50, threshold=0.9, length=10, plant=pushed)
    assert worse["successes"] < 50 and not worse.certified


def test_a_spec_file_with_out_writes_the_users_runs(tmp_path) -> None:  # noqa: ANN001
    spec = tmp_path / "s.yaml"
    s = _spec()
    spec.write_text(json.dumps(s.data))
    sim = umpc.simulate(spec, runs=3, steps=4, seed=0, plant=linear, out=tmp_path / "o")
    doc = json.loads((tmp_path / "o" / "simulation.json").read_text())
    assert doc["plant"] == "user" and sim.path == tmp_path / "o" / "simulation.json"
