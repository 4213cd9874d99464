"""smpc-ppi (thesis ch. 4): Chebyshev ellipsoid, Trodden LP, PPI sets, DC-DC reproduction."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import norm

from umpc_cli.core.distributions import Gaussian
from umpc_cli.core.sets.basic import Box
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis import ppi
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.verification.stats import clopper_pearson, clopper_pearson_vec
from umpc_cli.errors import AssumptionError
from umpc_cli.spec import load_problem

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "thesis"
design = design_function("smpc-ppi")


@pytest.fixture(scope="module")
def dcdc():
    p = load_problem(CONFIGS / "ch4_dcdc.yaml")
    return p, design(p)


@pytest.fixture(scope="module")
def dcdc_mc(dcdc):
    p, d = dcdc
    return run_closed_loop(d, p.x0, steps=25, runs=10_000, seed=0)


# --- Chebyshev ellipsoid (4.12), (4.22) --------------------------------------------------

@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.floats(0.01, 0.99), st.integers(1, 4))
def test_chebyshev_support_closed_form(seed, eps, n):
    rng = np.random.default_rng(seed)
    L = rng.standard_normal((n, n)) + 2 * np.eye(n)
    Sigma, mu = L @ L.T, rng.standard_normal(n)
    E = ppi.chebyshev_ellipsoid(mu, Sigma, eps)
    Y = rng.standard_normal((5, n))
    closed = Y @ mu + np.sqrt(n * np.einsum("ki,ij,kj->k", Y, Sigma, Y) / eps)  # (4.22)
    np.testing.assert_allclose(E.support(Y), closed, rtol=1e-12)
    # the maximizer lies on the boundary (x−μ)ᵀΣ⁻¹(x−μ) = n/ε and attains the value
    y = Y[0]
    x = mu + np.sqrt(n / eps) * Sigma @ y / np.sqrt(y @ Sigma @ y)
    assert (x - mu) @ np.linalg.solve(Sigma, x - mu) == pytest.approx(n / eps, rel=1e-9)
    assert y @ x == pytest.approx(closed[0], rel=1e-9)


def test_chebyshev_coverage_is_at_least_one_minus_eps():
    rng = np.random.default_rng(3)
    E = ppi.chebyshev_ellipsoid([0.005, 0.005], 1e-4 * np.eye(2), 0.2)
    w = rng.standard_normal((20_000, 2)) * 0.01 + 0.005
    inside = np.einsum("ki,ij,kj->k", w - E.center, np.linalg.inv(E.shape), w - E.center)
    assert np.mean(inside <= E.radius**2) >= 0.8


# --- Trodden LP (4.23) -------------------------------------------------------------------

@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.floats(-0.95, 0.95), st.floats(-0.95, 0.95), st.floats(0.05, 2.0),
       st.floats(0.05, 2.0), st.sampled_from([4, 8]))
def test_trodden_diagonal_box_gives_exact_mrpi(a1, a2, w1, w2, r):
    """A_K diagonal, box W: the mRPI set is the box w_i/(1−|a_i|); Trodden's LP on the
    ±e_i (and diagonal) normals returns its template hull exactly."""
    A_K = np.diag([a1, a2])
    W = Box([-w1, -w2], [w1, w2])
    P = ppi.template_normals(2, r)
    res = ppi.trodden_lp(A_K, P, W.support(P))
    mrpi = Box(-np.array([w1 / (1 - abs(a1)), w2 / (1 - abs(a2))]),
               np.array([w1 / (1 - abs(a1)), w2 / (1 - abs(a2))]))
    np.testing.assert_allclose(res.q, mrpi.support(P), rtol=1e-6, atol=1e-9)


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.floats(0.05, 0.95))
def test_trodden_result_is_rpi_for_the_ellipsoid(seed, rho):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((2, 2))
    A_K = rho * M / max(np.abs(np.linalg.eigvals(M)).max(), 1e-9)
    E = ppi.chebyshev_ellipsoid(0.1 * rng.standard_normal(2), np.diag(rng.random(2) + 0.1), 0.3)
    if ppi.origin_margin(E) <= 0:
        return
    P = ppi.template_normals(2, 24)
    try:
        res = ppi.trodden_lp(A_K, P, E.support(P))
    except AssumptionError:  # a non-normal A_K may admit no RPI set on 24 normals
        return
    assert ppi.ppi_margins(A_K, res.R, E).min() >= -1e-7 * max(1.0, np.abs(res.q).max())


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.floats(0.05, 0.97), st.sampled_from([12, 33, 66]))
def test_row_generation_equals_the_full_lp(seed, rho, r):
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((2, 2))
    A_K = rho * M / max(np.abs(np.linalg.eigvals(M)).max(), 1e-9)
    E = ppi.chebyshev_ellipsoid(0.01 * rng.standard_normal(2), np.diag(rng.random(2) + 0.1), 0.2)
    P = ppi.template_normals(2, r)
    try:
        full = ppi.trodden_lp(A_K, P, E.support(P), rows="all")
    except AssumptionError:
        with pytest.raises(AssumptionError):
            ppi.trodden_lp(A_K, P, E.support(P), rows="auto")
        return
    auto = ppi.trodden_lp(A_K, P, E.support(P), rows="auto")
    np.testing.assert_allclose(auto.q, full.q, rtol=1e-6, atol=1e-8 * np.abs(full.q).max())


def test_trodden_lp_unbounded_for_unstable_A_K():
    A_K = np.array([[1.1, 0.0], [0.0, 0.5]])
    P = ppi.template_normals(2, 8)
    with pytest.raises(AssumptionError, match="A_K not stable") as exc:
        ppi.trodden_lp(A_K, P, np.full(8, 0.1))
    assert exc.value.check == "Trodden LP bounded"


def test_template_normals_n3_reproducible_and_rpi():
    P1 = ppi.template_normals(3, 30, np.random.default_rng(0))
    P2 = ppi.template_normals(3, 30, np.random.default_rng(0))
    np.testing.assert_array_equal(P1, P2)
    np.testing.assert_allclose(np.linalg.norm(P1, axis=1), 1.0)
    A_K = np.diag([0.5, -0.3, 0.7]) + 0.1 * np.triu(np.ones((3, 3)), 1)
    E = ppi.chebyshev_ellipsoid(np.zeros(3), np.eye(3) * 1e-2, 0.2)
    res = ppi.trodden_lp(A_K, P1, E.support(P1))
    assert res.R.is_bounded()
    assert ppi.ppi_margins(A_K, res.R, E).min() >= -1e-7


# --- DC-DC converter, thesis §4.5 (papers.md §4.2) -------------------------------------

def test_dcdc_sets_match_recomputed_numbers(dcdc):
    p, d = dcdc
    assert d.ok, [c for c in d.checks if not c.ok]
    R = d.sets["R_x"]
    h = R.support(np.array([[1, 0], [0, 1], [-1, 0], [0, -1]], float))
    np.testing.assert_allclose(h, [0.28595, 0.14501, 0.21871, 0.11023], rtol=1e-3)
    Z, V = d.sets["Z"], d.sets["V"]
    np.testing.assert_allclose(Z.b, [1.7140, 2.8550, 1.7813, 2.8898], rtol=1e-3)
    np.testing.assert_allclose(V.b, [0.3671, 0.3650], rtol=1e-3)
    assert d.sets["Z_f"].n_facets == 6
    assert d.info["V_N0_z0"] == pytest.approx(464.88, rel=1e-3)
    assert d.qp_size == {"variables": 32, "equalities": 22, "inequalities": 62}


def test_dcdc_decrease_holds_only_up_to_rounding(dcdc):
    p, d = dcdc
    c = next(c for c in d.checks if c.name.startswith("terminal decrease"))
    assert c.ok and -1e-4 < c.value < 0  # printed 4-digit P: −6.06e-5 (papers.md §9)
    exact = design(replace(p, P=None, K=None, K_f=None))  # DARE's P and K
    c2 = next(c for c in exact.checks if c.name.startswith("terminal decrease"))
    assert c2.value > -1e-9


def test_printed_A_fails_cleanly():
    p = load_problem(CONFIGS / "ch4_dcdc_printed_A.yaml")
    with pytest.raises(AssumptionError, match=r"Trodden LP unbounded: A_K not stable") as exc:
        design(p)
    assert exc.value.check == "Trodden LP bounded"
    assert exc.value.context["rho"] == pytest.approx(1.78, abs=0.01)
    schur = exc.value.context["checks"][0]
    assert schur.name.startswith("A_K Schur") and not schur.ok


def test_moments_are_required(dcdc):
    p, _ = dcdc
    with pytest.raises(AssumptionError) as exc:
        design(replace(p, distribution=None))
    assert exc.value.check == "disturbance.distribution"


def test_infeasible_start_is_a_status_not_an_exception(dcdc):
    p, d = dcdc
    far = np.array([30.0, -40.0])
    d2 = design(replace(p, x0=far))
    assert not next(c for c in d2.checks if c.name.startswith("z_0 = x_0")).ok
    r = run_closed_loop(d2, far, steps=3, runs=4, seed=0)
    assert np.all(r.status[:, 0] == SolveStatus.INFEASIBLE.code)
    assert np.all(np.isfinite(r.u))


def _analytic_gaussian_rates(d, z, steps, scale=1.0):
    """Pr(x_k ∉ X) per step for Gaussian w: s_k ~ N(μ_k, Σ_k) by (4.10)–(4.11), summed over
    the rows of X (a union bound, exact to leading order here)."""
    p = d.problem
    A_K = p.A + p.B @ d.K
    mu_w, S_w = p.distribution.mean, p.distribution.cov * scale**2
    mu, S = np.zeros(2), np.zeros((2, 2))
    out = []
    for k in range(1, steps + 1):
        mu, S = A_K @ mu + mu_w, A_K @ S @ A_K.T + S_w
        a, b = p.X.A, p.X.b
        sd = np.sqrt(np.einsum("ki,ij,kj->k", a, S, a))
        out.append(norm.sf((b - a @ (z[k] + mu)) / sd).sum())
    return np.array(out)


def test_dcdc_monte_carlo_rates(dcdc, dcdc_mc):
    """10⁴ runs × 25 steps, Gaussian w with the moments (4.31). Per-step rates lie in the
    99% Clopper–Pearson interval of the exact Gaussian probability (≤ 3·10⁻¹⁴), so the
    thesis's 2 % average over steps 1–9 is far outside what the stated data can give."""
    p, d = dcdc
    r = dcdc_mc
    viol_x = ~p.X.contains(r.x[:, 1:])  # k = 1..25 (x0 ∉ X is not counted, (4.2))
    viol_u = ~p.U.contains(r.u, tol=1e-9)
    assert viol_u.sum() == 0
    assert np.all(r.status == SolveStatus.OPTIMAL.code)
    counts = viol_x.sum(axis=0)
    lo, hi = clopper_pearson_vec(counts, r.x.shape[0])
    exact = _analytic_gaussian_rates(d, r.z[0], 24)
    assert exact[:9].max() < 1e-13
    assert np.all((lo[:24] <= exact) & (exact <= hi[:24]))
    assert np.all(hi <= d.info["eps_x"])  # chance constraint (4.2) met at every step
    avg = clopper_pearson(int(viol_x[:, :9].sum()), viol_x[:, :9].size)
    assert avg.upper < 0.02  # the thesis's 2 % is excluded
    # the nominal rides the tightened bound x₁ = 1.714 for k = 1..9 (papers.md §4.2)
    np.testing.assert_allclose(r.z[0, 1:10, 0], d.sets["Z"].b[0], rtol=1e-6)


def test_two_percent_needs_four_times_the_noise(dcdc):
    """The thesis's 2 % over steps 1–9 appears with σ ≈ 3.98× the stated one."""
    p, d = dcdc
    scale = 3.98
    dist = Gaussian(p.distribution.mean, p.distribution.cov * scale**2)
    r = run_closed_loop(d, p.x0, steps=10, runs=10_000, seed=1, disturbance=dist)
    viol = ~p.X.contains(r.x[:, 1:10])  # k = 1..9
    iv = clopper_pearson(int(viol.sum()), viol.size)
    exact = _analytic_gaussian_rates(d, r.z[0], 9, scale).mean()
    assert exact == pytest.approx(0.02, abs=1e-3)
    assert iv.lower <= exact <= iv.upper
    assert iv.lower <= 0.02 <= iv.upper


def test_one_qp_per_step_for_all_runs(dcdc):
    p, d = dcdc
    from umpc_cli.core.controllers.base import build_controller

    ctrl = build_controller(d)
    run_closed_loop(d, p.x0, steps=7, runs=500, seed=2, controller=ctrl)
    assert ctrl.solver.stats["solves"] == 7


def test_reproducible_with_the_same_seed(dcdc):
    p, d = dcdc
    a = run_closed_loop(d, p.x0, steps=10, runs=50, seed=5)
    b = run_closed_loop(d, p.x0, steps=10, runs=50, seed=5)
    c = run_closed_loop(d, p.x0, steps=10, runs=50, seed=6)
    np.testing.assert_array_equal(a.x, b.x)
    np.testing.assert_array_equal(a.u, b.u)
    assert not np.array_equal(a.x, c.x)
