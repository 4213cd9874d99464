"""KKT checker: accepts a hand-solved optimum, rejects perturbations and sign errors."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.solvers.kkt import KKTChecker, kkt_residuals

INF = np.inf


def _box_projection():
    """min ½‖x − p‖²  s.t.  −1 ≤ x ≤ 1 with p = (2, −3, 0.5): x* = (1, −1, 0.5).

    Stationarity x − p + z = 0 gives z* = p − x* = (1, −2, 0): z > 0 on the active upper
    bound, z < 0 on the active lower bound.
    """
    p = np.array([2.0, -3.0, 0.5])
    H, g = np.eye(3), -p
    A, b = np.zeros((0, 3)), np.zeros(0)
    C, l, u = np.eye(3), -np.ones(3), np.ones(3)
    x = np.array([1.0, -1.0, 0.5])
    z = np.array([1.0, -2.0, 0.0])
    return H, g, A, b, C, l, u, x, np.zeros(0), z


def test_accepts_true_optimum():
    res = kkt_residuals(*_box_projection())
    assert max(res) < 1e-14


def test_rejects_perturbed_point():
    H, g, A, b, C, l, u, x, y, z = _box_projection()
    res = kkt_residuals(H, g, A, b, C, l, u, x + 1e-3, y, z)
    assert max(res) > 1e-6
    assert res[0] > 1e-6  # x + 1e-3 leaves the box in the first coordinate


def test_rejects_interior_perturbation_by_stationarity():
    H, g, A, b, C, l, u, x, y, z = _box_projection()
    x2 = x.copy()
    x2[2] += 1e-3  # still feasible, but Hx + g + z ≠ 0 there
    primal, dual, _ = kkt_residuals(H, g, A, b, C, l, u, x2, y, z)
    assert primal == 0.0
    assert dual > 1e-6


def test_rejects_wrong_sign_on_infinite_bound():
    H, g, A, b, C, l, u, x, y, z = _box_projection()
    u = np.array([1.0, 1.0, INF])
    z2 = z.copy()
    z2[2] = 0.5  # pushes an infinite upper bound: a sign violation
    _, dual, _ = kkt_residuals(H, g - np.array([0, 0, 0.5]), A, b, C, l, u, x, y, z2)
    assert dual >= 0.5 / 4.0


def test_rejects_complementarity_violation():
    # z > 0 on an inactive upper bound, with g shifted so stationarity still holds
    H, g, A, b, C, l, u, x, y, z = _box_projection()
    z2 = z.copy()
    z2[2] = 0.25
    primal, dual, gap = kkt_residuals(H, g - np.array([0, 0, 0.25]), A, b, C, l, u, x, y, z2)
    assert primal == 0.0 and dual < 1e-14
    assert gap > 1e-6


def test_equality_residual_and_empty_inequalities():
    # min ½‖x‖² s.t. x1 + x2 = 2: x = (1, 1), y = −1 (Hx + Aᵀy = 0)
    H, g = np.eye(2), np.zeros(2)
    A, b = np.array([[1.0, 1.0]]), np.array([2.0])
    C, l, u = np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    ok = kkt_residuals(H, g, A, b, C, l, u, np.ones(2), np.array([-1.0]), np.zeros(0))
    assert max(ok) < 1e-15
    bad = kkt_residuals(H, g, A, b, C, l, u, np.array([1.0, 1.1]), np.array([-1.0]),
                        np.zeros(0))
    assert bad[0] > 1e-3


def test_recover_duals_from_primal_point():
    H, g, A, b, C, l, u, x, _, z = _box_projection()
    chk = KKTChecker(H, A, C)
    y2, z2 = chk.recover_duals(g, l, u, x, active_tol=1e-9)
    np.testing.assert_allclose(z2, z, atol=1e-12)
    assert max(chk.residuals(g, b, l, u, x, y2, z2)) < 1e-12


def test_recover_duals_with_equalities_and_bounds():
    """min ½‖x − p‖² s.t. x₁ + x₂ + x₃ = 0, −1 ≤ x ≤ 1, p = (2, −3, 0.5).

    x = clip(p − y·1) with y = 0.5 sums to 0: x* = (1, −1, 0); stationarity
    x − p + 1·y + z = 0 gives z* = p − x* − y = (0.5, −2.5, 0). The equality rows come
    first in the checker's stacked matrix, so the inequality rows start at n + n_eq.
    """
    p = np.array([2.0, -3.0, 0.5])
    H, g = np.eye(3), -p
    A, b = np.ones((1, 3)), np.zeros(1)
    C, l, u = np.eye(3), -np.ones(3), np.ones(3)
    x = np.array([1.0, -1.0, 0.0])
    chk = KKTChecker(H, A, C)
    y, z = chk.recover_duals(g, l, u, x, active_tol=1e-9)
    np.testing.assert_allclose(y, [0.5], atol=1e-12)
    np.testing.assert_allclose(z, [0.5, -2.5, 0.0], atol=1e-12)
    assert max(chk.residuals(g, b, l, u, x, y, z)) < 1e-12
