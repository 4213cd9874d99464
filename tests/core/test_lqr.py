"""DLQR: closed forms, refused assumptions (named), coordinate invariance."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla

from umpc_cli.core.linalg import spectral_radius
from umpc_cli.core.synthesis.lqr import dlqr
from umpc_cli.errors import AssumptionError


@pytest.mark.parametrize(("a", "b", "q", "r"), [(2.0, 1.0, 1.0, 1.0), (0.5, 2.0, 3.0, 0.1),
                                                (-1.5, 0.3, 1.0, 2.0)])
def test_scalar_closed_form(a: float, b: float, q: float, r: float) -> None:
    """Scalar DARE b²P² + (r(1 − a²) − qb²)P − qr = 0, positive root; K = −abP/(r + b²P)."""
    beta = r * (1 - a * a) - q * b * b
    P = (-beta + np.sqrt(beta * beta + 4 * b * b * q * r)) / (2 * b * b)
    K = -a * b * P / (r + b * b * P)
    res = dlqr(np.array([[a]]), np.array([[b]]), np.array([[q]]), np.array([[r]]))
    assert res.P[0, 0] == pytest.approx(P, rel=1e-10)
    assert res.K[0, 0] == pytest.approx(K, rel=1e-10)
    assert res.rho == pytest.approx(abs(a + b * K), rel=1e-10)
    assert res.rho < 1 and res.residual < 1e-10


def test_scalar_textbook_value() -> None:
    # a = 2, b = q = r = 1: P² − 4P − 1 = 0 → P = 2 + √5, K = −2P/(1 + P)
    res = dlqr(np.array([[2.0]]), np.array([[1.0]]), np.eye(1), np.eye(1))
    assert res.P[0, 0] == pytest.approx(2 + np.sqrt(5))
    assert res.K[0, 0] == pytest.approx(-2 * (2 + np.sqrt(5)) / (3 + np.sqrt(5)))


def test_not_stabilizable_names_the_mode() -> None:
    A = np.diag([2.0, 0.5])
    B = np.array([[0.0], [1.0]])  # the unstable mode λ = 2 is not actuated
    with pytest.raises(AssumptionError, match=r"λ = 2\b") as exc:
        dlqr(A, B, np.eye(2), np.eye(1))
    assert exc.value.check == "(A, B) stabilizable"
    assert "uncontrollable" in exc.value.message


def test_uncontrollable_but_stable_mode_is_fine() -> None:
    A = np.diag([0.5, 2.0])
    B = np.array([[0.0], [1.0]])  # uncontrollable mode 0.5 is stable: stabilizable
    res = dlqr(A, B, np.eye(2), np.eye(1))
    assert res.rho < 1


def test_scipy_silent_non_stabilizing_case_is_refused() -> None:
    """A = diag(1, ½), Q = diag(0, 1): the unit-circle mode is not seen by Q. SciPy
    returns a DARE solution whose closed loop keeps the eigenvalue 1; dlqr refuses it
    as not detectable before solving."""
    A, B, Q, R = np.diag([1.0, 0.5]), np.array([[1.0], [1.0]]), np.diag([0.0, 1.0]), np.eye(1)
    P = sla.solve_discrete_are(A, B, Q, R)
    K = -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A)
    assert spectral_radius(A + B @ K) == pytest.approx(1.0)  # what SciPy silently gives
    with pytest.raises(AssumptionError, match="not detectable") as exc:
        dlqr(A, B, Q, R)
    assert exc.value.check == "(Q^1/2, A) detectable"
    assert "λ = 1" in exc.value.message


@pytest.mark.parametrize(("Q", "R", "check"), [
    (np.array([[1.0, 0.5], [0.0, 1.0]]), np.eye(1), "Q symmetric"),
    (np.diag([1.0, -1.0]), np.eye(1), "Q ⪰ 0"),
    (np.eye(2), np.zeros((1, 1)), "R ≻ 0"),
])
def test_bad_weights_are_named(Q: np.ndarray, R: np.ndarray, check: str) -> None:
    A, B = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]])
    with pytest.raises(AssumptionError) as exc:
        dlqr(A, B, Q, R)
    assert exc.value.check == check


def test_gain_is_invariant_under_change_of_coordinates() -> None:
    """x = T x̃: Ã = T⁻¹AT, B̃ = T⁻¹B, Q̃ = TᵀQT give K̃ = KT and P̃ = TᵀPT."""
    A, B = np.array([[1.0, 1.0], [0.0, 1.0]]), np.array([[0.5], [1.0]])
    Q, R = np.eye(2), 0.01 * np.eye(1)
    T = np.array([[2.0, 1.0], [-0.5, 3.0]])
    Ti = np.linalg.inv(T)
    base = dlqr(A, B, Q, R)
    moved = dlqr(Ti @ A @ T, Ti @ B, T.T @ Q @ T, R)
    np.testing.assert_allclose(moved.K, base.K @ T, rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(moved.P, T.T @ base.P @ T, rtol=1e-8, atol=1e-10)
    assert moved.rho == pytest.approx(base.rho, rel=1e-9)


def test_solution_satisfies_the_riccati_equation() -> None:
    rng = np.random.default_rng(5)
    A = rng.normal(size=(4, 4))
    B = rng.normal(size=(4, 2))
    Q, R = np.eye(4), np.diag([1.0, 2.0])
    res = dlqr(A, B, Q, R)
    P, K = res.P, res.K
    np.testing.assert_allclose(K, -np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A))
    lhs = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A) + Q
    np.testing.assert_allclose(lhs, P, rtol=1e-8, atol=1e-8)
    assert np.all(np.linalg.eigvalsh(P) > 0)
    assert spectral_radius(A + B @ K) == pytest.approx(res.rho) and res.rho < 1
