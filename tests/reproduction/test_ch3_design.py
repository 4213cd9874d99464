"""Reproduction of the chapter-3 offline designs: Example 3.1 (double integrator,
thesis §3.5.2) and Example 3.2 (AC9), against the computed numbers of papers.md §2, §3, §9.

Tolerances: the thesis numbers are deterministic (no Monte Carlo here); they are printed
to 4 digits, so comparisons are at half a unit of the last printed digit. X_O is the
ε-outer approximation (ε = 10⁻⁴), which may exceed the true mRPI support by ε‖y‖₁.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.linalg import spectral_radius
from umpc_cli.core.sets.invariant import certify_rpi, mrpi_outer
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design, design_function
from umpc_cli.spec import load_problem

ROOT = Path(__file__).resolve().parents[2]
EX31 = ROOT / "configs" / "thesis" / "ch3_ex1_double_integrator.yaml"
AC9 = ROOT / "configs" / "thesis" / "ch3_ex2_ac9.yaml"


@pytest.fixture(scope="module")
def ex31() -> Design:
    problem = load_problem(EX31)
    return design_function(problem.method)(problem)


@pytest.fixture(scope="module")
def ac9() -> Design:
    problem = load_problem(AC9)
    return design_function(problem.method)(problem)


def rows_match(A: np.ndarray, expected: np.ndarray, atol: float) -> None:
    """Each row of ``A`` matches exactly one row of ``expected`` (order-free)."""
    assert A.shape == expected.shape
    used = set()
    for r in A:
        d = np.abs(expected - r).max(axis=1)
        j = int(np.argmin(d))
        assert d[j] <= atol, f"row {r} has no match in {expected}"
        used.add(j)
    assert len(used) == expected.shape[0]


# --- Example 3.1 --------------------------------------------------------------------------


def test_ex31_gains(ex31: Design) -> None:
    np.testing.assert_allclose(ex31.K, [[-0.6609, -1.3261]], atol=5e-5)
    np.testing.assert_allclose(ex31.P, [[2.0066, 0.5099], [0.5099, 1.2682]], atol=5e-5)
    eig = np.sort(np.abs(np.linalg.eigvals(ex31.problem.A + ex31.problem.B @ ex31.K)))
    np.testing.assert_allclose(eig, [0.0132, 0.3303], atol=5e-5)


def test_ex31_every_check_passes(ex31: Design) -> None:
    failed = [c.name for c in ex31.checks if not c.ok]
    assert not failed
    names = " | ".join(c.name for c in ex31.checks)
    for needle in ("Assumption 3.2", "Lyapunov", "(3.16)", "certificate", "(3.18)", "(3.20)"):
        assert needle in names


def test_ex31_terminal_set_has_the_five_facets(ex31: Design) -> None:
    X_f = ex31.sets["X_f"]
    assert X_f.n_facets == 5
    np.testing.assert_allclose(X_f.b, 1.0)  # normalized rᵀx ≤ 1 (3.15)
    expected = np.array([[0, 0.5], [0.66085, 1.32606], [-0.66085, -1.32606],
                         [0.54142, 0.26168], [-0.54142, -0.26168]])
    rows_match(X_f.A, expected, atol=5e-6)
    assert ex31.info["X_f_iterations"] == 2


def test_ex31_rpi_certificate_independent(ex31: Design) -> None:
    p = ex31.problem
    cert = certify_rpi(p.A + p.B @ ex31.K, ex31.sets["X_f"], p.W)
    assert cert.worst >= 0.0  # strictly certified (max_rpi's δ-tightened rerun)
    assert cert.worst < 1e-6  # X_f is maximal up to that tightening: some facet tight


def test_ex31_mrpi_support_3_16(ex31: Design) -> None:
    eta = ex31.data["eta"]
    h = ex31.sets["X_O"].support(eta)
    # rows: ±e₁/100, ±e₂/100, e₂/2, ±1·u  (papers.md §2)
    np.testing.assert_allclose(h, [0.0025, 0.0025, 0.0025, 0.0025, 0.125, 0.2974, 0.2974],
                               atol=1e-4)
    check = next(c for c in ex31.checks if "(3.16)" in c.name)
    assert check.value == pytest.approx(0.297, abs=5e-4) and check.value < 1


def test_ex31_tightenings_by_hand(ex31: Design) -> None:
    p = ex31.problem
    A_K = p.A + p.B @ ex31.K
    eta = ex31.data["eta"]
    f, g = ex31.tightening["f"], ex31.tightening["g"]
    assert f.shape == (p.N, 7)  # k = 0..N−1 × n_Y
    hand = np.zeros_like(f)
    for k in range(1, p.N):
        hand[k] = sum(0.1 * np.abs(eta @ np.linalg.matrix_power(A_K, j)).sum(axis=1)
                      for j in range(k))
    np.testing.assert_allclose(f, hand, rtol=1e-12, atol=1e-15)
    r = ex31.sets["X_f"].A
    g_hand = sum(0.1 * np.abs(r @ np.linalg.matrix_power(A_K, j)).sum(axis=1)
                 for j in range(p.N))
    np.testing.assert_allclose(g, g_hand, rtol=1e-12)
    assert g.max() < 1 and f.max() < 1


def test_ex31_qp_size_is_table_3_2(ex31: Design) -> None:
    N, n, m, n_f, n_Y = 10, 2, 1, 5, 7
    assert ex31.qp_size == {"variables": (N + 1) * n + N * m, "equalities": N * n,
                            "inequalities": 2 * n_f + N * n_Y}


def solve_at(design: Design, x: list[float]):  # noqa: ANN201
    ctrl = build_controller(design)
    X = np.atleast_2d(np.asarray(x, dtype=float))
    ctrl.reset(X, [np.random.default_rng(0)])
    return ctrl.step(0, X)


def test_ex31_online_value_at_x0(ex31: Design) -> None:
    r = solve_at(ex31, [48.5, -8.4])
    assert r.status[0] == SolveStatus.OPTIMAL.code
    assert r.value[0] == pytest.approx(6579.11, abs=0.01)
    np.testing.assert_allclose(r.z[0], [45.5868, -6.1941], atol=5e-5)
    assert r.u[0, 0] == pytest.approx(0.7516, abs=5e-5)


def test_ex31_online_domain(ex31: Design) -> None:
    assert solve_at(ex31, [48.0, -7.0]).value[0] == pytest.approx(6569.46, abs=0.01)
    assert solve_at(ex31, [49.5, -8.4]).status[0] == SolveStatus.OPTIMAL.code
    assert solve_at(ex31, [60.0, -10.0]).status[0] != SolveStatus.OPTIMAL.code


def test_ex31_inside_terminal_set_value_is_zero(ex31: Design) -> None:
    """Theorem 3.1 (3.29), (3.31), (3.36): for x ∈ X_f, V⁰ = 0, z₀⁰ = 0 and κ(x) = Kx."""
    V = ex31.sets["X_f"].vertices()
    for x in (0.9 * V[0], 0.5 * V[2], np.zeros(2)):
        r = solve_at(ex31, list(x))
        assert r.value[0] == pytest.approx(0.0, abs=1e-6)
        np.testing.assert_allclose(r.z[0], 0.0, atol=1e-6)
        np.testing.assert_allclose(r.u[0], ex31.K @ x, atol=1e-6)


@pytest.mark.parametrize("method", ["tube-chisci", "tube-rigid", "tube-mayne-langson"])
def test_ex31_other_tube_methods(ex31: Design, method: str) -> None:
    problem = ex31.problem.with_method(method)
    d = design_function(method)(problem)
    assert all(c.ok for c in d.checks)
    np.testing.assert_allclose(d.K, ex31.K)
    if method == "tube-chisci":  # same X_f and tightenings as this chapter (Table 3.1)
        np.testing.assert_allclose(d.tightening["f"], ex31.tightening["f"])
        assert d.sets["X_f"].n_facets == 5
        return
    # §3.5.1: Z_f ⊕ S ⊆ X_f, i.e. h(Z_f, r_i) + h(S, r_i) ≤ 1 on X_f's rows
    r = ex31.sets["X_f"].A
    S, Z_f = d.sets["S"], d.sets["Z_f"]
    assert np.all(Z_f.support(r) + S.support(r) <= 1 + 1e-7)
    A_K = problem.A + problem.B @ d.K
    assert certify_rpi(A_K, S, problem.W).worst >= -1e-7
    # S̃_N ⊆ S: the time-varying tightenings never exceed the rigid ones
    assert np.all(ex31.tightening["f"] <= d.tightening["h_S"][None, :] + 1e-12)


# --- Example 3.2 (AC9) ---------------------------------------------------------------------


def test_ac9_design(ac9: Design) -> None:
    failed = [c.name for c in ac9.checks if not c.ok]
    assert not failed
    p = ac9.problem
    assert spectral_radius(p.A + p.B @ ac9.K) == pytest.approx(0.77764, abs=5e-6)
    assert ac9.sets["X_f"].n_facets == 30
    # papers.md §3 says "after 5 iterations", §9 "after 4" (another count of the same
    # run); this implementation reports the step at which no new row was added
    assert ac9.info["X_f_iterations"] in (4, 5)
    assert ac9.tightening["g"].max() == pytest.approx(0.655, abs=5e-4)
    assert ac9.tightening["f"].shape == (20, 28)


def test_ac9_gain_entries(ac9: Design) -> None:
    K = ac9.K
    for (i, j), v in {(0, 4): -0.5601, (0, 5): 1.2904, (1, 6): -1.5802, (2, 8): 0.0318,
                      (3, 0): 1.4702, (3, 3): -1.3958, (3, 9): -2.6952}.items():
        assert K[i, j] == pytest.approx(v, abs=5e-5)


def test_ac9_mrpi_supports(ac9: Design) -> None:
    p = ac9.problem
    res = mrpi_outer(p.A + p.B @ ac9.K, p.W, 1e-4)
    np.testing.assert_allclose(
        res.set.support(np.eye(10)),
        [9.284, 26.75, 35.624, 31.989, 21.165, 33.997, 1.501, 4.497, 1.072, 17.62], atol=1e-2)
    np.testing.assert_allclose(res.set.support(ac9.K), [32.768, 1.949, 0.032, 10.483],
                               atol=1e-3)


def test_ac9_x0_is_feasible_with_the_reported_value(ac9: Design) -> None:
    r = solve_at(ac9, list(ac9.problem.x0))
    assert r.status[0] == SolveStatus.OPTIMAL.code
    assert r.value[0] == pytest.approx(1.4119e7, rel=5e-5)
    assert np.linalg.norm(r.z[0]) == pytest.approx(110.6, abs=0.05)
