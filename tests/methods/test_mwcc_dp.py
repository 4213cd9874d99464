"""Tests of ``mwcc-dp`` (thesis ch. 6): grid, kernels, Lemma 6.1, Proposition 6.1, the LP.

Reproduction tests use the configs in ``configs/thesis/ch6_*.yaml``; Monte Carlo rates are
compared with the grid's values inside a 99% Clopper–Pearson interval widened by the
discretization error the design reports (the change of the MWPS on a finer grid).
"""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.special import ndtr
from scipy.stats import multivariate_normal

from umpc_cli.core.controllers.base import Controller, StepResult
from umpc_cli.core.controllers.methods.mwcc_dp import MWCCDPController
from umpc_cli.core.distributions import Gaussian, Moments
from umpc_cli.core.problem import Problem
from umpc_cli.core.seeding import CONTROLLER_STREAM, RunStreams
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.methods.mwcc_dp import build_model, design_mwcc_dp
from umpc_cli.core.synthesis.mwcc_dp.evaluate import (
    GridPolicy,
    evaluate_controller,
    evaluate_policy,
    unconstrained_dp,
)
from umpc_cli.core.synthesis.mwcc_dp.grid import make_input_grid, make_state_grid
from umpc_cli.core.synthesis.mwcc_dp.lagrangian import LagrangianModel, solve_lagrangian
from umpc_cli.core.synthesis.mwcc_dp.occupation_lp import solve_occupation_lp
from umpc_cli.core.synthesis.mwcc_dp.transitions import build_kernel, noise_model
from umpc_cli.core.verification.stats import clopper_pearson
from umpc_cli.errors import AssumptionError

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "thesis"


def box(lo: list[float] | float, hi: list[float] | float) -> HPolytope:
    lo, hi = np.atleast_1d(lo).astype(float), np.atleast_1d(hi).astype(float)
    n = lo.size
    return HPolytope(np.vstack([np.eye(n), -np.eye(n)]), np.concatenate([hi, -lo]))


def walk_problem(var: float, x0: float, N: int, risk: float, states: int, inputs: int = 21,
                 umax: float = 0.1, x_ref: float | None = None, **grid) -> Problem:
    """``s⁺ = s + a + w`` on 𝕊 = [−1, 1] (the chapter-6 dynamics)."""
    return Problem("walk", np.eye(1), np.eye(1), box(-1, 1), box(-umax, umax), None, None,
                   Gaussian(np.zeros(1), var * np.eye(1)), np.eye(1), np.eye(1), P=np.eye(1),
                   x_ref=None if x_ref is None else np.array([x_ref]), N=N, method="mwcc-dp",
                   options={"mission": {"length": N, "risk": risk},
                            "grid": {"states": states, "inputs": inputs, **grid}},
                   x0=np.array([x0]))


def load(name: str) -> Problem:
    from umpc_cli.spec.to_problem import load_problem

    return load_problem(CONFIGS / f"{name}.yaml")


def monte_carlo(design, policy: str, runs: int, seed: int) -> tuple[int, np.ndarray]:
    """Missions of the closed loop with the true (continuous) dynamics: successes, costs."""
    p = design.problem
    N = design.data["N"]
    ctrl = MWCCDPController(design, policy)
    rng = np.random.default_rng(seed)
    X = np.repeat(p.x0[None, :], runs, axis=0)
    ctrl.reset(X, RunStreams(seed, 0, runs, CONTROLLER_STREAM))
    ref = np.zeros(p.n) if p.x_ref is None else p.x_ref
    ok, cost = np.ones(runs, bool), np.zeros(runs)
    L = np.linalg.cholesky(p.distribution.cov)
    for k in range(N):
        r = ctrl.step(k, X)
        assert np.all(r.status == SolveStatus.OPTIMAL.code)
        D = X - ref
        cost += np.einsum("ri,ij,rj->r", D, p.Q, D) + np.einsum("ri,ij,rj->r", r.u, p.R, r.u)
        X = X @ p.A.T + r.u @ p.B.T + rng.standard_normal((runs, p.n)) @ L.T
        ok &= p.X.contains(X)
    D = X - ref
    return int(ok.sum()), cost + np.einsum("ri,ij,rj->r", D, design.P, D)


# --- grid and kernels --------------------------------------------------------------------


def test_box_safe_set_faces_are_cell_faces() -> None:
    g = make_state_grid(box([-1, -2], [1, 2]), [41, 30], [0.3, 0.5])
    for d, (lo, hi) in enumerate([(-1, 1), (-2, 2)]):
        e = g.axis_edges(d)
        assert np.min(np.abs(e - lo)) < 1e-12 and np.min(np.abs(e - hi)) < 1e-12
    assert not g.straddle.any()
    pts = g.points
    assert np.array_equal(g.safe, np.all(np.abs(pts) <= [1, 2], axis=1))
    assert g.shape == (41, 30)


def test_polytope_safe_set_reports_straddling_cells() -> None:
    S = HPolytope(np.array([[1.0, 1.0], [-1, 0], [0, -1]]), np.array([1.0, 0, 0]))  # triangle
    g = make_state_grid(S, 20, 0.2)
    assert g.straddle.sum() > 0 and g.safe.sum() > 0


@settings(max_examples=50, deadline=None, derandomize=True)
@given(st.lists(st.floats(-2, 2), min_size=2, max_size=2))
def test_locate_is_nearest_grid_point(x: list[float]) -> None:
    g = make_state_grid(box([-1, -1], [1, 1]), [13, 9], 0.4)
    i = g.locate(np.array([x]))[0]
    d = np.linalg.norm(g.points - np.array(x), axis=1)
    assert d[i] <= d.min() + 1e-12


def test_kernel_rows_are_cell_integrals_1d() -> None:
    g = make_state_grid(box(-1, 1), 51, 0.3)
    ig = make_input_grid(box(-0.1, 0.1), 3, 1)
    K = build_kernel(g, ig, np.eye(1), np.eye(1), noise_model(
        Gaussian(np.zeros(1), np.array([[0.04]])), None, 1), np.array([0.3]))
    row = K.T0[2].toarray().ravel()  # from x0 = 0.3 with u = 0.1
    e = g.axis_edges(0).copy()
    e[0], e[-1] = -np.inf, np.inf
    exact = np.diff(ndtr((e - 0.4) / 0.2))
    kept = np.abs(e[:-1] - 0.4) < 6 * 0.2 + 2 * g.h[0]
    assert np.allclose(row[kept], exact[kept], atol=1e-15)
    assert abs(row.sum() - 1) < 1e-8  # 6σ truncation only


def test_correlated_gaussian_kernel_matches_bivariate_cdf() -> None:
    cov = np.array([[0.04, 0.03], [0.03, 0.09]])
    g = make_state_grid(box([-1, -1], [1, 1]), [15, 15], 0.5)
    nm = noise_model(Gaussian(np.zeros(2), cov), None, 2)
    assert not nm.diagonal
    ig = make_input_grid(box(0, 0), 1, 1)
    K = build_kernel(g, ig, np.eye(2), np.zeros((2, 1)), nm, np.array([0.1, -0.2]))
    row = K.T0[0].toarray().reshape(g.shape)
    mvn = multivariate_normal(mean=[0.1, -0.2], cov=cov)
    e0, e1 = g.axis_edges(0), g.axis_edges(1)
    for a, b in [(7, 7), (8, 6), (5, 9), (7, 4)]:
        p = mvn.cdf([e0[a + 1], e1[b + 1]], lower_limit=[e0[a], e1[b]])
        assert abs(row[a, b] - p) < 1e-5, (a, b, row[a, b], p)
    assert abs(row.sum() - 1) < 1e-6


# --- Lemma 6.1 ---------------------------------------------------------------------------


def _walk_mwps(x0: float, sigma: float, N: int, nodes: int = 400) -> float:
    """Reference MWPS of ``x⁺ = x + w`` on [−1, 1] by Gauss–Legendre quadrature of (6.5)."""
    y, wy = np.polynomial.legendre.leggauss(nodes)  # nodes on [−1, 1] = 𝕊
    V = np.ones_like(y)
    phi = np.exp(-0.5 * ((y[None, :] - y[:, None]) / sigma) ** 2) / (sigma * np.sqrt(2 * np.pi))
    for _ in range(N - 1):
        V = phi @ (wy * V)
    k0 = np.exp(-0.5 * ((y - x0) / sigma) ** 2) / (sigma * np.sqrt(2 * np.pi))
    return float(k0 @ (wy * V))


def _walk_grid_mwps(x0: float, sigma: float, N: int, states: int) -> float:
    p = Problem("w", np.eye(1), np.eye(1), box(-1, 1), box(0, 0), None, None,
                Gaussian(np.zeros(1), sigma**2 * np.eye(1)), np.eye(1), np.eye(1), P=np.eye(1),
                N=N, options={"grid": {"states": states, "inputs": 1, "margin": 0.0}},
                x0=np.array([x0]))
    m = build_model(p)
    act = np.zeros((N, m.grid.n_x), dtype=np.int64)
    pol = GridPolicy.deterministic(act, 0, act, 1)
    return evaluate_policy(m.kernel, m.grid.safe, m.cost, pol).mwps


@settings(max_examples=20, deadline=None, derandomize=True)
@given(st.floats(-0.9, 0.9), st.floats(0.05, 0.5))
def test_lemma_6_1_one_step_is_exact(x0: float, sigma: float) -> None:
    exact = ndtr((1 - x0) / sigma) - ndtr((-1 - x0) / sigma)
    assert abs(_walk_grid_mwps(x0, sigma, 1, 41) - exact) < 1e-8


def test_lemma_6_1_random_walk_converges_to_closed_form() -> None:
    ref = _walk_mwps(0.3, 0.3, 4)
    errs = [abs(_walk_grid_mwps(0.3, 0.3, 4, n) - ref) for n in (50, 100, 200)]
    assert errs[2] < 1e-4
    assert errs[0] / errs[1] > 3 and errs[1] / errs[2] > 3  # second order in h


# --- brute force on a tiny grid: Proposition 6.1 and the LP ------------------------------


def _tiny():
    p = walk_problem(0.16, 0.4, 2, 0.1, 7, inputs=2, umax=0.3, x_ref=0.5, margin=0.4)
    m = build_model(p)
    act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
    return p, m, act, a0


def _brute_force(m) -> list[tuple[float, float, tuple]]:
    """(cost, MWPS) of every deterministic Markov policy on (x, b), by the forward recursion
    of the functional state F_k (6.10) — independent of the backward code."""
    K, c, safe = m.kernel, m.cost, m.grid.safe
    T = K.T.toarray().reshape(K.n_x, K.n_u, K.n_x)
    T0 = K.T0.toarray()
    S, U = np.flatnonzero(safe), np.flatnonzero(~safe)
    out = []
    for u0 in range(K.n_u):
        F1 = T0[u0]
        for a_s in itertools.product(range(K.n_u), repeat=S.size):
            for a_f in itertools.product(range(K.n_u), repeat=U.size):
                a = np.empty(K.n_x, dtype=int)
                a[S], a[U] = a_s, a_f
                F2 = np.einsum("j,jl->l", F1, T[np.arange(K.n_x), a])
                cost = c.ell0[u0] + F1 @ c.ell[np.arange(K.n_x), a] + F2 @ c.ell_N
                F1s = np.where(safe, F1, 0.0)
                mwps = np.einsum("j,jl->l", F1s, T[np.arange(K.n_x), a])[safe].sum()
                out.append((float(cost), float(mwps), (u0, a_s, a_f)))
    return out


@pytest.fixture(scope="module")
def tiny():
    p, m, act, a0 = _tiny()
    return p, m, act, a0, _brute_force(m)


def test_proposition_6_1_affine_penalty_equals_brute_force(tiny) -> None:
    p, m, act, a0, bf = tiny
    v_unc = evaluate_policy(m.kernel, m.grid.safe, m.cost,
                            GridPolicy.deterministic(act, a0, act, m.kernel.n_u))
    lm = LagrangianModel(m.kernel, m.grid.safe, m.cost, m.N, act, v_unc.C_failed)
    for lam, delta in [(0.0, 0.0), (0.7, 1.0), (3.0, -2.0), (25.0, 0.5)]:
        d = lm.dp(lam)  # ζ(V) = −λV; any ζ = λ(1 − V) + Δ differs by a constant
        best = min(c + lam * (1 - v) + delta for c, v, _ in bf)
        assert abs(d.cost + lam * (1 - d.mwps) + delta - best) < 1e-12
        ev = evaluate_policy(m.kernel, m.grid.safe, m.cost, d.policy)
        assert abs(ev.cost - d.cost) < 1e-12 and abs(ev.mwps - d.mwps) < 1e-12


def _hull_value(bf: list[tuple[float, float, tuple]], alpha: float) -> float:
    """Lower convex envelope of the deterministic (MWPS, cost) points at MWPS = α."""
    pts = np.array([(v, c) for c, v, _ in bf])
    lo, hi = pts[pts[:, 0] < alpha], pts[pts[:, 0] >= alpha]
    best = hi[:, 1].min()
    for vl, cl in lo:
        t = (alpha - vl) / (hi[:, 0] - vl)
        best = min(best, float(np.min(cl + t * (hi[:, 1] - cl))))
    return best


def _solve(m, act, a0, alpha):
    v_unc = evaluate_policy(m.kernel, m.grid.safe, m.cost,
                            GridPolicy.deterministic(act, a0, act, m.kernel.n_u))
    lm = LagrangianModel(m.kernel, m.grid.safe, m.cost, m.N, act, v_unc.C_failed)
    lag = solve_lagrangian(lm, alpha)
    lp = solve_occupation_lp(m.kernel, m.grid.safe, m.cost, m.N, alpha, v_unc.C_failed, act,
                             lag.up.policy)
    return lag, lp, evaluate_policy(m.kernel, m.grid.safe, m.cost, lp.policy)


def test_lp_equals_brute_force_when_slack(tiny) -> None:
    p, m, act, a0, bf = tiny
    v = min(bf)[1]  # MWPS of the cheapest deterministic policy
    lag, lp, ev = _solve(m, act, a0, v - 0.05)
    assert lag.slack and abs(lp.cost - min(bf)[0]) < 1e-7 and abs(ev.cost - lp.cost) < 1e-7


def test_lp_is_the_convex_envelope_of_deterministic_policies_when_binding(tiny) -> None:
    p, m, act, a0, bf = tiny
    v_cheap, v_max = min(bf)[1], max(v for _, v, _ in bf)
    alpha = 0.5 * (v_cheap + v_max)
    lag, lp, ev = _solve(m, act, a0, alpha)
    best_det = min(c for c, v, _ in bf if v >= alpha)
    assert not lag.slack
    assert lp.cost <= best_det + 1e-9  # LP ≤ best deterministic policy
    assert abs(lp.cost - _hull_value(bf, alpha)) < 1e-7  # = best randomized (hull)
    assert abs(ev.cost - lp.cost) < 1e-6 and ev.mwps >= alpha  # extracted policy, no slack
    assert lp.policy_mwps == ev.mwps and lp.solved_at >= alpha
    assert abs(lag.mixture_cost - lp.cost) < 1e-7  # mixture of the λ* brackets ([40])
    assert lag.up.cost >= lp.cost - 1e-9 and lag.up.mwps >= alpha
    assert abs(lp.lam - lag.lam) < 1e-4 * (1 + lag.lam) or lag.low.lam <= lp.lam <= lag.up.lam


def test_lp_policy_meets_alpha_when_highs_misses_the_row(tiny, monkeypatch) -> None:
    """HiGHS meets the MWPS row only within its feasibility tolerance: emulated by solving
    at α − 1e-8. The extracted policy is evaluated and the LP re-solved at a raised level,
    so the returned policy has MWPS ≥ α exactly (the test accepted α − 1e-7 before)."""
    from umpc_cli.core.synthesis.mwcc_dp import occupation_lp

    real = occupation_lp.solve_lp

    def sloppy(c, A_ub, b_ub, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
        return real(c, A_ub, b_ub + 1e-8, *args, **kwargs)  # row −MWPS ≤ −α + 1e-8

    monkeypatch.setattr(occupation_lp, "solve_lp", sloppy)
    p, m, act, a0, bf = tiny
    alpha = 0.5 * (min(bf)[1] + max(v for _, v, _ in bf))
    lag, lp, ev = _solve(m, act, a0, alpha)
    assert ev.mwps >= alpha and lp.policy_mwps == ev.mwps and lp.solved_at > alpha


# --- thesis toy example ------------------------------------------------------------------


def test_thesis_printed_density_does_not_match_its_variance() -> None:
    """§6.5 prints ρ = e^{−(·)²/0.002}/(0.01√(2π)); with σ = 0.01 the exponent is /0.0002
    (papers.md §8.4): the printed density integrates to √10, not 1."""
    x = np.linspace(-1, 1, 200001)
    printed = np.exp(-(x**2) / 0.002) / (0.01 * np.sqrt(2 * np.pi))
    fixed = np.exp(-(x**2) / 0.0002) / (0.01 * np.sqrt(2 * np.pi))
    dx = x[1] - x[0]
    assert abs(printed.sum() * dx - np.sqrt(10)) < 1e-6 and abs(fixed.sum() * dx - 1) < 1e-6


def test_toy_optimal_cost_is_2_2078() -> None:
    """Closed form of the §6.5 toy (s₀ = 0.95, σ = 0.01, a ∈ [−0.1, 0.1], N = 2).

    Unconstrained: at stage 1, ``min_a a² + (s₁+a)² + σ²`` has ``a = −s₁/2``, saturated at
    −0.1 for s₁ > 0.2 (s₁ ≈ 0.85 ± 0.01 here, so always). Then
    ``J₁(s₁) = s₁² + 0.01 + (s₁ − 0.1)² + σ²``, whose slope ≈ 3.2 at s₁ = 0.85 makes
    ``2a₀ + 3.2 > 0`` on [−0.1, 0.1]: a₀ = −0.1 too. So
    ``J* = s₀² + a₀² + E[s₁²] + a₁² + E[s₂²] = 0.9025 + 0.01 + (0.7225 + 10⁻⁴) + 0.01
    + (0.5625 + 2·10⁻⁴) = 2.2078``. P[s₁, s₂ ∈ [−1, 1]] ≥ 1 − 2Φ(−15) ≈ 1 ≥ 0.9: the MWCC
    is slack, so 2.2078 is also the constrained optimum.
    """
    d = design_mwcc_dp(load("ch6_toy"))
    dp = d.info["dp"]
    J = dp["policies"]["lp"]["cost"]
    J_fine = dp["refined"]["lp_cost"]
    err = 9 / 8 * abs(J - J_fine)  # Richardson estimate of the O(h²) error of J
    assert abs(J - 2.2078) <= 1.5 * err + 1e-12
    assert abs(J_fine - 2.2078) < abs(J - 2.2078)
    assert dp["policies"]["lp"]["mwps"] > 1 - 1e-8
    assert dp["policies"]["lagrangian"]["lambda"] == 0.0
    assert d.ok
    gap = next(c for c in d.checks if c.name == "LP cost ≤ Lagrangian cost")
    assert gap.ok and gap.value == dp["policies"]["lagrangian"]["cost"] - J >= 0.0


def test_lp_cost_check_fails_when_the_lp_policy_costs_more(monkeypatch) -> None:
    """The LP policy 1e-9 costlier than the Lagrangian one is a failed check (it passed on
    gap ≥ −1e-6·(1 + cost) before)."""
    from umpc_cli.core.synthesis.methods import mwcc_dp

    real = mwcc_dp.evaluate_policy

    def costlier(kernel, safe, cost, policy):  # noqa: ANN001, ANN202
        v = real(kernel, safe, cost, policy)
        return replace(v, cost=v.cost + 1e-9) if policy.name == "lp" else v

    monkeypatch.setattr(mwcc_dp, "evaluate_policy", costlier)
    d = design_mwcc_dp(load("ch6_toy"))
    gap = next(c for c in d.checks if c.name == "LP cost ≤ Lagrangian cost")
    assert not gap.ok and gap.value < 0


# --- binding 1-D case --------------------------------------------------------------------


@pytest.fixture(scope="module")
def binding():
    return design_mwcc_dp(load("ch6_binding"))


@pytest.mark.slow
def test_binding_constraint_lp_vs_lagrangian(binding) -> None:
    dp = binding.info["dp"]
    pol, err = dp["policies"], dp["discretization_error"]
    alpha = 1 - dp["risk"]
    e = err["mwps_refinement_change"]
    assert pol["unconstrained"]["mwps"] < alpha - 10 * e  # the unconstrained optimum violates
    # designed at ε′ < ε: 1 − ε is met on the grid, on a 3× finer grid and in Monte Carlo,
    # each on a margin (no tolerance below 1 − ε)
    assert dp["design_risk"] < dp["risk"]
    assert pol["lp"]["mwps"] >= 1 - dp["design_risk"] and pol["lp"]["mwps"] >= alpha
    assert dp["refined"]["lp"] >= alpha
    assert dp["margin"]["monte_carlo"]["lower_bound"] >= alpha
    # the optimum at ε itself misses 1 − ε off the grid (the reason for the margin) and is
    # cheaper than the claimed policy
    assert dp["at_risk"]["refined_mwps"] < alpha <= dp["at_risk"]["mwps"]
    assert dp["at_risk"]["cost"] < pol["lp"]["cost"]
    assert pol["lp"]["cost"] <= pol["lagrangian"]["cost"]
    assert pol["lp"]["cost"] > pol["unconstrained"]["cost"]
    assert abs(pol["lp"]["lp_value"] - pol["mixture"]["cost"]) < 1e-5
    assert binding.ok, [c for c in binding.checks if not c.ok]


@pytest.mark.slow
@pytest.mark.parametrize("policy", ["lp", "lagrangian", "unconstrained", "mixture"])
def test_binding_monte_carlo_agrees_with_grid(binding, policy: str) -> None:
    dp = binding.info["dp"]
    name = "lp" if policy == "mixture" else policy
    mwps = dp["policies"][policy]["mwps"]
    e = 9 / 8 * abs(dp["refined"][name] - dp["policies"][name]["mwps"]) + 1e-4
    runs = 100_000
    k, cost = monte_carlo(binding, policy, runs, seed=11)
    ci = clopper_pearson(k, runs, 0.99)
    assert ci.lower - e <= mwps <= ci.upper + e, (policy, k / runs, mwps, e)
    J = dp["policies"][policy]["cost"]
    J_fine = dp["refined"][name + "_cost"]
    half = 2.576 * cost.std() / np.sqrt(runs) + 9 / 8 * abs(J - J_fine)
    assert abs(cost.mean() - J) <= half, (policy, cost.mean(), J, half)


@pytest.mark.slow
def test_grid_refinement_optimum_converges() -> None:
    costs = []
    for n in (51, 101, 201, 401):
        m = build_model(walk_problem(0.01, 0.5, 10, 0.1, n, x_ref=0.9))
        act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
        v = evaluate_policy(m.kernel, m.grid.safe, m.cost,
                            GridPolicy.deterministic(act, a0, act, m.kernel.n_u))
        lag = solve_lagrangian(LagrangianModel(m.kernel, m.grid.safe, m.cost, m.N, act,
                                               v.C_failed), 0.9)
        costs.append(lag.mixture_cost)  # = LP optimum (strong duality, checked above)
    d = np.abs(np.diff(costs))
    assert d[1] < d[0] / 2 and d[2] < d[1] / 2, costs


# --- controller --------------------------------------------------------------------------


def test_controller_statuses_policies_and_reproducible_sampling(binding) -> None:
    x0 = binding.problem.x0
    X0 = np.repeat(x0[None], 200, axis=0)
    outs = []
    for _ in range(2):
        c = MWCCDPController(binding, "mixture")
        c.reset(X0, RunStreams(3, 0, 200, CONTROLLER_STREAM))
        outs.append((c.which.copy(), c.step(0, X0).u.copy()))
        assert np.all(c.step(1, X0).status == SolveStatus.OPTIMAL.code)
    assert np.array_equal(outs[0][0], outs[1][0]) and np.array_equal(outs[0][1], outs[1][1])
    frac = np.mean(outs[0][0] == 0)
    p = binding.data["p_up"]
    assert abs(frac - p) < 4 * np.sqrt(p * (1 - p) / 200) + 1e-9
    with pytest.raises(Exception, match="unknown mwcc-dp policy"):
        MWCCDPController(binding, "nope")


class _Saturated(Controller):
    """``u = clip(−κ x, −0.1, 0.1)``: a Markov controller to evaluate on the grid."""

    def __init__(self, kappa: float) -> None:
        self.kappa = kappa

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001
        pass

    def step(self, k: int, X: np.ndarray) -> StepResult:
        u = np.clip(-self.kappa * X, -0.1, 0.1)
        R = len(X)
        return StepResult(u, None, np.zeros(R, int), np.zeros(R), np.zeros(R))


def test_evaluate_controller_matches_grid_policy_and_monte_carlo() -> None:
    p = walk_problem(0.01, 0.5, 10, 0.1, 201, x_ref=0.9)
    m = build_model(p)
    act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
    unc = GridPolicy.deterministic(act, a0, act, m.kernel.n_u)
    v = evaluate_policy(m.kernel, m.grid.safe, m.cost, unc)

    def cost_fn(X: np.ndarray, U: np.ndarray | None) -> np.ndarray:
        c = ((X - 0.9) ** 2).sum(axis=1)
        return c if U is None else c + (U**2).sum(axis=1)

    class _Table(_Saturated):  # the unconstrained grid policy as a plain controller
        def step(self, k: int, X: np.ndarray) -> StepResult:
            i = m.grid.locate(X)
            a = np.where(np.all(X == p.x0, axis=1), a0, act[k, i])
            R = len(X)
            return StepResult(m.inputs.points[a], None, np.zeros(R, int), np.zeros(R),
                              np.zeros(R))

    mw, c = evaluate_controller(_Table(0), m.grid, p.A, p.B, m.noise, p.x0, m.N, cost_fn)
    assert abs(mw - v.mwps) < 1e-12 and abs(c - v.cost) < 1e-10
    mw, c = evaluate_controller(_Saturated(0.5), m.grid, p.A, p.B, m.noise, p.x0, m.N, cost_fn)
    rng = np.random.default_rng(5)
    X, ok, runs = np.full((100_000, 1), 0.5), np.ones(100_000, bool), 100_000
    for _ in range(m.N):
        X = X + np.clip(-0.5 * X, -0.1, 0.1) + 0.1 * rng.standard_normal(X.shape)
        ok &= np.abs(X[:, 0]) <= 1
    ci = clopper_pearson(int(ok.sum()), runs, 0.99)
    mw_fine, _ = evaluate_controller(_Saturated(0.5), m.grid.refine(3), p.A, p.B, m.noise,
                                     p.x0, m.N, cost_fn)
    e = 9 / 8 * abs(mw - mw_fine) + 1e-4
    assert ci.lower - e <= mw <= ci.upper + e, (ok.mean(), mw, e)


# --- 2-D ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_two_state_binding_example() -> None:
    """A coarse version of ``configs/thesis/ch6_2d.yaml`` (21 × 21 states, 5 inputs)."""
    p = load("ch6_2d")
    from dataclasses import replace

    p = replace(p, options={**p.options, "grid": {"states": 21, "inputs": 5}})
    d = design_mwcc_dp(p)
    dp = d.info["dp"]
    pol, alpha = dp["policies"], 1 - dp["risk"]
    e = dp["discretization_error"]["mwps_refinement_change"]
    assert pol["unconstrained"]["mwps"] < alpha - 5 * e
    assert pol["lp"]["mwps"] >= alpha  # designed at ε′ < ε
    assert pol["lp"]["cost"] <= pol["lagrangian"]["cost"]
    assert abs(pol["lp"]["lp_value"] - pol["mixture"]["cost"]) < 1e-5
    assert pol["lp"]["source"] == "occupation LP"
    k, _ = monte_carlo(d, "lp", 100_000, seed=2)
    ci = clopper_pearson(k, 100_000, 0.99)
    # h ≈ 1.7σ here: the grid is pre-asymptotic and the 2× refinement is the better estimate
    # of the true closed loop; its remaining error is taken as at most the last change.
    v_fine = dp["refined"]["lp"]
    e_lp = abs(v_fine - pol["lp"]["mwps"]) + 1e-4
    assert ci.lower - e_lp <= v_fine <= ci.upper + e_lp, (k, pol["lp"], v_fine, e_lp)
    assert ci.lower >= alpha  # the design is safe in closed loop, at 99 % confidence


# --- assumptions -------------------------------------------------------------------------


def test_rejects_what_the_grid_cannot_do() -> None:
    p = walk_problem(0.01, 0.5, 3, 0.1, 21)
    from dataclasses import replace

    three = replace(p, A=np.eye(3), B=np.ones((3, 1)), X=box([-1] * 3, [1] * 3))
    with pytest.raises(AssumptionError, match="n ≤ 2"):
        design_mwcc_dp(three)
    tri = HPolytope(np.array([[1.0], [-1.0], [2.0]]), np.array([0.1, 0.1, 0.1]))
    with pytest.raises(AssumptionError):  # U = [−0.1, 0.05] is a box: fine; a non-box U fails
        design_mwcc_dp(replace(p, B=np.eye(1, 2), R=np.eye(2),
                               U=HPolytope(np.array([[1.0, 1], [-1, 0], [0, -1]]),
                                           np.array([1.0, 1, 1]))))
    assert tri.dim == 1
    moments = Moments(np.zeros(1), 0.01 * np.eye(1), Gaussian(np.zeros(1), 0.01 * np.eye(1)))
    with pytest.raises(AssumptionError, match="disturbance"):
        design_mwcc_dp(replace(p, distribution=moments))
    v = 0.5  # infeasible risk: ε tiny with large noise
    with pytest.raises(AssumptionError, match="MWPS"):
        design_mwcc_dp(walk_problem(v, 0.0, 5, 1e-6, 41))


# --- the ε′ search: the finer grid's rows on demand, the Lagrangian passes reused --------------


def test_policy_kernel_rows_and_values_equal_the_full_kernel() -> None:
    """The finer grid's evaluation builds only the rows its policies reach: those rows are
    the full kernel's bit for bit, and every policy evaluates to the same cost and MWPS."""
    from umpc_cli.core.synthesis.methods.mwcc_dp import fine_kernel
    from umpc_cli.core.synthesis.mwcc_dp.evaluate import refine_policy

    p = walk_problem(1e-3, 0.8, 3, 0.1, 61, inputs=9)
    m, fine = build_model(p), build_model(p, refine=3)
    lazy = replace(fine, kernel=None)
    act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
    rng = np.random.default_rng(1)
    pols = [GridPolicy.deterministic(act, a0, act, m.kernel.n_u),
            GridPolicy.deterministic(rng.integers(0, 9, act.shape), 2,
                                     rng.integers(0, 9, act.shape), m.kernel.n_u)]
    mixed = 0.3 * pols[0].safe + 0.7 * pols[1].safe  # randomized: two inputs per cell
    pols.append(GridPolicy(mixed, pols[0].x0, act))
    refined = [refine_policy(q, m.grid, fine.grid) for q in pols]
    K = fine_kernel(lazy, refined)
    assert K.T.nnz < 0.7 * fine.kernel.T.nnz  # 3 of 9 inputs per cell, at most
    used = np.flatnonzero(np.diff(K.T.indptr))
    assert np.array_equal(K.T[used].toarray(), fine.kernel.T[used].toarray())
    for q in refined:
        a = evaluate_policy(K, fine.grid.safe, fine.cost, q)
        b = evaluate_policy(fine.kernel, fine.grid.safe, fine.cost, q)
        assert (a.cost, a.mwps) == (b.cost, b.mwps)


def test_policy_kernel_without_a_needed_row_changes_the_value() -> None:
    """The rows are the policies' own: leave the failed layer's out and the cost moves."""
    from umpc_cli.core.synthesis.mwcc_dp.transitions import policy_kernel

    p = walk_problem(1e-3, 0.95, 2, 0.1, 41, inputs=5)
    m = build_model(p)
    act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
    pol = GridPolicy.deterministic(act, a0, act, m.kernel.n_u)
    need = (pol.safe > 0).any(axis=0) & m.grid.safe[:, None]  # b = 1 rows only
    K = policy_kernel(m.grid, m.inputs, m.A, m.B, m.noise, m.x0, need)
    full = evaluate_policy(m.kernel, m.grid.safe, m.cost, pol)
    part = evaluate_policy(K, m.grid.safe, m.cost, pol)
    assert part.mwps == full.mwps and part.cost != full.cost


def test_lagrangian_second_level_reuses_the_passes_of_the_first() -> None:
    """Two levels on one model (the ε′ search): the second starts from the first's bracket,
    with fewer passes, and meets the same optimality test as a fresh solve."""
    p = walk_problem(1e-3, 0.9, 2, 0.1, 201, inputs=21, margin=0.16)
    m = build_model(p)
    act, a0, _, _ = unconstrained_dp(m.kernel, m.cost, m.N)
    v_unc = evaluate_policy(m.kernel, m.grid.safe, m.cost,
                            GridPolicy.deterministic(act, a0, act, m.kernel.n_u))
    lm = LagrangianModel(m.kernel, m.grid.safe, m.cost, m.N, act, v_unc.C_failed)
    a1 = 0.5 * (v_unc.mwps + safest_mwps(lm))
    a2 = a1 + 0.25 * (safest_mwps(lm) - a1)
    seen: list = []
    first = solve_lagrangian(lm, a1, seen=seen)
    assert first.passes == len(seen) and not first.slack
    again = solve_lagrangian(lm, a2, seen=seen)
    fresh = solve_lagrangian(lm, a2)
    assert again.passes < fresh.passes
    assert len(seen) == first.passes + again.passes
    for r in (again, fresh):
        assert r.low.mwps < a2 <= r.up.mwps
        assert r.mixture_cost - r.lower_bound <= 1e-6 * (1 + abs(r.mixture_cost))
    assert abs(again.mixture_cost - fresh.mixture_cost) <= 1e-5 * (1 + abs(fresh.mixture_cost))


def safest_mwps(lm: LagrangianModel) -> float:
    from umpc_cli.core.synthesis.mwcc_dp.lagrangian import safest

    return safest(lm).mwps
