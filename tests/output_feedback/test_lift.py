"""The output-feedback lift (core/output_feedback.py) on hand-checkable cases, and the
certificate of the estimation-error set E (core/synthesis/output_feedback.py)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from umpc_cli.core.output_feedback import error_disturbance, lift, observation_set
from umpc_cli.core.problem import Measurement, Problem
from umpc_cli.core.sets.basic import Box
from umpc_cli.core.sets.invariant import certify_rpi
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.errors import AssumptionError
from umpc_cli.spec import load_problem

from .test_spec import EX31_OF


def _box(lo: list[float], hi: list[float]) -> HPolytope:
    return Box(np.array(lo), np.array(hi)).to_hpolytope()


def _problem() -> Problem:
    """A 2-state problem with a box X, a mixed row and y = x₁ + v, |v| ≤ 0.2."""
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    return Problem(
        name="t", A=A, B=np.array([[0.5], [1.0]]), X=_box([-5, -2], [5, 3]),
        U=_box([-1], [1]), mixed=(np.array([[1.0, 1.0]]), np.array([[0.5]]), np.array([4.0])),
        W=Box(np.array([-0.1, -0.1]), np.array([0.1, 0.1])), distribution=None,
        Q=np.eye(2), R=np.eye(1),
        measurement=Measurement(np.array([[1.0, 0.0]]), Box(np.array([-0.2]), np.array([0.2]))))


def test_lift_tightens_every_row_on_x_by_the_support_of_E() -> None:
    base = _problem()
    E = _box([-0.3, -0.4], [0.3, 0.4])  # any polytope: the algebra is by support values
    L = np.array([[0.8], [0.3]])
    p = lift(base, L, E, gain="given", rho=0.5)
    # X ⊖ E for a box: each bound moves in by the half-width along its axis
    half = np.abs(base.X.A) @ [0.3, 0.4]  # h(E, ±e_i) = the half-width along axis i
    np.testing.assert_allclose(half, np.where(base.X.A[:, 0] != 0, 0.3, 0.4))
    np.testing.assert_allclose(p.X.b, base.X.b - half)
    # the mixed row x₁ + x₂ + 0.5u ≤ 4: h(E, (1, 1)) = 0.7
    np.testing.assert_allclose(p.mixed[2], [4.0 - 0.7])
    np.testing.assert_array_equal(p.U.b, base.U.b)  # inputs are applied exactly
    # W̄ = L (CE ⊕ V): C E = [−0.3, 0.3], V = [−0.2, 0.2], so CE ⊕ V = [−0.5, 0.5]
    np.testing.assert_allclose(p.W.support(np.array([[1.0, 0.0], [0.0, -1.0]])),
                               [0.8 * 0.5, 0.3 * 0.5])
    assert p.E is L and p.q == 1  # a flat disturbance-input image, w = L d̄
    assert p.plant is base and p.output_feedback.base is base
    np.testing.assert_allclose(p.output_feedback.A_L, base.A - L @ base.measurement.C)
    assert p.x0 is base.x0 and p.Q is base.Q  # x̂₀ = x₀, the same cost


def test_certainty_equivalence_changes_nothing_but_the_lift() -> None:
    base = _problem()
    p = lift(base, np.array([[0.8], [0.3]]), None)
    assert p.X is base.X and p.W is base.W and p.plant is base
    assert p.output_feedback.E is None


def test_error_disturbance_and_observation_sets() -> None:
    base = _problem()
    L = np.array([[0.8], [0.3]])
    We = error_disturbance(base, L)  # W ⊕ (−L V)
    d = np.array([[1.0, 2.0], [-1.0, 0.5], [0.0, -1.0]])
    np.testing.assert_allclose(We.support(d), base.W.support(d) + 0.2 * np.abs(d @ L).ravel())
    exact = replace(base, measurement=Measurement(base.measurement.C))
    assert error_disturbance(exact, L) is exact.W
    D = observation_set(np.array([[1.0, 1.0]]), _box([-0.3, -0.4], [0.3, 0.4]), None)
    np.testing.assert_allclose(D.support(np.array([[1.0], [-1.0]])), [0.7, 0.7])


@pytest.mark.parametrize("method", ["tube-rigid", "tube-tvcs"])
def test_the_error_set_is_certified_and_a_hair_short_one_is_refused(method: str,
                                                                    monkeypatch) -> None:  # noqa: ANN001
    from umpc_cli.core.synthesis import output_feedback as ofs

    base = load_problem(EX31_OF).with_method(method)
    d = ofs.design(base, design_function(method))
    E = d.sets["E"]
    A_L = d.problem.output_feedback.A_L
    W_e = error_disturbance(base, d.problem.output_feedback.L)
    margin = certify_rpi(A_L, E, W_e).worst
    assert margin >= 0 and d.sets_info["E"]["certified_margin"] == margin
    assert any(c.name.startswith("E robustly positively invariant") and c.ok for c in d.checks)
    # E shrunk by 1 − 1e-9 is not RPI: the design must refuse it, not pass on a tolerance
    real = ofs.error_set
    monkeypatch.setattr(ofs, "error_set", lambda *a, **k: (
        (lambda S, info: (HPolytope(S.A, S.b * (1 - 1e-9)), info))(*real(*a, **k))))
    with pytest.raises(AssumptionError, match="E robustly positively invariant"):
        ofs.design(base, design_function(method))


def test_a_noise_law_outside_its_set_is_refused() -> None:
    from umpc_cli.core.distributions import Gaussian
    from umpc_cli.core.synthesis import output_feedback as ofs

    base = load_problem(EX31_OF)
    meas = replace(base.measurement, noise=Gaussian(np.zeros(1), np.eye(1) * 0.01))
    with pytest.raises(AssumptionError, match="noise law supported in V"):
        ofs.design(replace(base, measurement=meas), design_function("tube-rigid"))
