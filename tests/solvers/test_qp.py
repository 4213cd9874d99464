"""DenseQP / SparseQP: known solutions, infeasibility, fallbacks, HiGHS agreement."""

from __future__ import annotations

import numpy as np
import proxsuite
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from umpc_cli.core.solvers.highs_qp import HighsQP
from umpc_cli.core.solvers.kkt import kkt_residuals
from umpc_cli.core.solvers.proxsuite_qp import (
    PROXSUITE_STATUS,
    ProxSettings,
    map_proxsuite_status,
)
from umpc_cli.core.solvers.qp import DenseQP, SparseQP
from umpc_cli.core.status import SolveStatus

INF = np.inf
E0 = np.zeros((0, 3))


@pytest.mark.parametrize("cls", [DenseQP, SparseQP])
@pytest.mark.parametrize("warm", [True, False])
def test_projection_onto_box(cls, warm):
    """min ½‖x − p‖² over [−1, 1]³ is clip(p); z = p − x (upper-active z > 0)."""
    qp = cls(np.eye(3), E0, np.eye(3), warm_start=warm)
    for p in ([2.0, -3.0, 0.5], [0.1, 0.2, -5.0], [-2.0, 4.0, 1.0]):
        p = np.array(p)
        r = qp.solve(-p, np.zeros(0), -np.ones(3), np.ones(3))
        assert r.status is SolveStatus.OPTIMAL and r.fallbacks == 0
        np.testing.assert_allclose(r.x, np.clip(p, -1, 1), atol=1e-6)  # = tol.optimality
        np.testing.assert_allclose(r.z, p - np.clip(p, -1, 1), atol=1e-6)
        assert r.value == pytest.approx(0.5 * r.x @ r.x - p @ r.x, abs=1e-9)
        assert max(r.residuals) <= 1e-6
    assert qp.stats["solves"] == 3 and qp.stats["status_counts"] == {"optimal": 3}


def test_equality_only():
    """min ½‖x‖² s.t. 1ᵀx = 3 → x = (1, 1, 1), y = −1."""
    qp = DenseQP(np.eye(3), np.ones((1, 3)), np.zeros((0, 3)))
    r = qp.solve(np.zeros(3), np.array([3.0]), np.zeros(0), np.zeros(0))
    assert r.ok
    np.testing.assert_allclose(r.x, np.ones(3), atol=1e-8)
    np.testing.assert_allclose(r.y, [-1.0], atol=1e-8)


def test_inequality_only_and_one_sided_bounds():
    """min ½‖x − p‖² s.t. x1 ≤ 1 (no lower), x2 ≥ −1 (no upper), x3 free-ish row."""
    qp = DenseQP(np.eye(3), E0, np.eye(3))
    l = np.array([-INF, -1.0, -INF])
    u = np.array([1.0, INF, INF])
    p = np.array([5.0, -5.0, 7.0])
    r = qp.solve(-p, np.zeros(0), l, u)
    assert r.ok
    np.testing.assert_allclose(r.x, [1.0, -1.0, 7.0], atol=1e-8)
    assert r.z[0] > 0 > r.z[1] and abs(r.z[2]) < 1e-9
    p = np.array([-5.0, 5.0, 0.0])  # now no bound is active
    r = qp.solve(-p, np.zeros(0), l, u)
    np.testing.assert_allclose(r.x, p, atol=1e-8)


@pytest.mark.parametrize("warm", [True, False])
def test_infeasible_is_a_status(warm):
    """x1 + x2 + x3 = 5 with x ∈ [−1, 1]³ is empty; then a feasible solve works again."""
    qp = DenseQP(np.eye(3), np.ones((1, 3)), np.eye(3), warm_start=warm)
    r = qp.solve(np.zeros(3), np.array([5.0]), -np.ones(3), np.ones(3))
    assert r.status is SolveStatus.INFEASIBLE
    assert r.x is None and r.y is None and r.z is None and r.value is None
    assert r.solver == "highs" and r.fallbacks == (2 if warm else 1)
    r = qp.solve(np.zeros(3), np.array([1.5]), -np.ones(3), np.ones(3))
    assert r.ok
    np.testing.assert_allclose(r.x, np.full(3, 0.5), atol=1e-8)
    s = qp.stats
    assert s["status_counts"] == {"infeasible": 1, "optimal": 1}
    assert s["fallbacks"] == (2 if warm else 1) + r.fallbacks


def test_crossed_bounds_are_infeasible_without_solving():
    qp = DenseQP(np.eye(3), E0, np.eye(3))
    r = qp.solve(np.zeros(3), np.zeros(0), np.array([0.0, 2.0, 0.0]), np.ones(3))
    assert r.status is SolveStatus.INFEASIBLE and r.x is None


@pytest.mark.parametrize("warm", [True, False])
def test_forced_failure_falls_back_and_is_counted(warm):
    """max_iter = 1 makes proxsuite stop early: (the cold object, then) HiGHS answers."""
    rng = np.random.default_rng(3)
    M = rng.standard_normal((6, 6))
    H = M @ M.T + np.eye(6)
    C = rng.standard_normal((10, 6))
    one = ProxSettings(max_iter=1)
    qp = DenseQP(H, np.zeros((0, 6)), C, warm_start=warm, warm_settings=one,
                 cold_settings=one)
    g = rng.standard_normal(6) * 10
    r = qp.solve(g, np.zeros(0), np.full(10, -INF), np.full(10, 0.1))
    assert r.status is SolveStatus.OPTIMAL
    assert r.solver == "highs" and r.fallbacks == (2 if warm else 1)
    assert qp.stats["fallbacks"] == r.fallbacks
    assert qp.stats["fallback_by"] == {"proxsuite-cold": int(warm), "highs": 1}
    ref = DenseQP(H, np.zeros((0, 6)), C).solve(g, np.zeros(0), np.full(10, -INF),
                                                np.full(10, 0.1))
    np.testing.assert_allclose(r.x, ref.x, atol=1e-5)


def test_unknown_or_failed_proxsuite_status_maps_to_error():
    assert map_proxsuite_status("SOMETHING_NEW") is SolveStatus.ERROR
    assert map_proxsuite_status(proxsuite.proxqp.PROXQP_NOT_RUN) is SolveStatus.ERROR


def test_status_mapping_is_complete():
    """Every QPSolverOutput member has an explicit entry (a new one would fail here)."""
    names = set(proxsuite.proxqp.QPSolverOutput.__members__)
    assert names == set(PROXSUITE_STATUS)
    for name, member in proxsuite.proxqp.QPSolverOutput.__members__.items():
        assert map_proxsuite_status(member) is PROXSUITE_STATUS[name]
    assert map_proxsuite_status(proxsuite.proxqp.PROXQP_SOLVED) is SolveStatus.OPTIMAL
    assert (map_proxsuite_status(proxsuite.proxqp.PROXQP_PRIMAL_INFEASIBLE)
            is SolveStatus.INFEASIBLE)


def _random_qp(seed: int, n: int, n_eq: int, n_in: int):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, n))
    H = M @ M.T + 0.1 * np.eye(n)
    A = rng.standard_normal((n_eq, n))
    C = rng.standard_normal((n_in, n))
    x0 = rng.standard_normal(n)  # a feasible point by construction
    b = A @ x0
    Cx0 = C @ x0
    l = Cx0 - rng.uniform(0.0, 1.0, n_in)
    u = Cx0 + rng.uniform(0.0, 1.0, n_in)
    l[rng.random(n_in) < 0.3] = -INF
    u[rng.random(n_in) < 0.3] = INF
    g = 5 * rng.standard_normal(n)
    return H, g, A, b, C, l, u


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12), n_eq=st.integers(0, 3),
       n_in=st.integers(0, 25))
def test_highs_agrees_with_proxsuite(seed, n, n_eq, n_in):
    n_eq = min(n_eq, n - 1) if n > 1 else 0
    H, g, A, b, C, l, u = _random_qp(seed, n, n_eq, n_in)
    r = DenseQP(H, A, C).solve(g, b, l, u)
    assert r.ok
    h = HighsQP(H, A, C).solve(g, b, l, u)
    assert h.status is SolveStatus.OPTIMAL
    scale = 1 + np.abs(r.x).max()
    np.testing.assert_allclose(h.x, r.x, atol=1e-5 * scale)
    # HiGHS's own multipliers (converted to proxsuite's convention) pass the check
    assert max(kkt_residuals(H, g, A, b, C, l, u, h.x, h.y, h.z)) <= 1e-5


def test_warm_sequence_matches_cold():
    """A sequence of slowly changing QPs: warm and cold answers agree step by step."""
    H, g, A, b, C, l, u = _random_qp(11, 10, 2, 30)
    rng = np.random.default_rng(5)
    warm, cold = DenseQP(H, A, C, warm_start=True), DenseQP(H, A, C)
    for _ in range(50):
        g = g + 0.1 * rng.standard_normal(g.size)
        rw, rc = warm.solve(g, b, l, u), cold.solve(g, b, l, u)
        assert rw.ok and rc.ok
        np.testing.assert_allclose(rw.x, rc.x, atol=1e-6 * (1 + np.abs(rc.x).max()))
    assert warm.stats["solves"] == 50


def test_sparse_backend_accepts_scipy_matrices():
    import scipy.sparse as sp

    H, g, A, b, C, l, u = _random_qp(2, 8, 2, 12)
    r = SparseQP(sp.csc_matrix(H), sp.csc_matrix(A), sp.csc_matrix(C)).solve(g, b, l, u)
    ref = DenseQP(H, A, C).solve(g, b, l, u)
    assert r.ok and ref.ok
    np.testing.assert_allclose(r.x, ref.x, atol=1e-6)
