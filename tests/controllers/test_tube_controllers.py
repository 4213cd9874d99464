"""Chapter-3 online problems: Theorem 3.2, (3.36), the region cache, closed loop (Ex. 3.1)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.distributions import VerticesOf
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.simulation.summary import summarize
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.verification.domain import effective_domain
from umpc_cli.spec import load_problem

CFG = Path(__file__).resolve().parents[2] / "configs" / "thesis"
TUBES = ["tube-tvcs", "tube-chisci", "tube-rigid", "tube-mayne-langson"]
OK = SolveStatus.OPTIMAL.code


@pytest.fixture(scope="module")
def ex1():
    return load_problem(CFG / "ch3_ex1_double_integrator.yaml")


@pytest.fixture(scope="module")
def designs(ex1):
    return {m: design_function(m)(ex1.with_method(m)) for m in TUBES}


def _solve(ctrl, X):
    ctrl.reset(X, [np.random.default_rng(0)] * len(X))
    return ctrl.step(0, X)


def _domain_samples(ctrl, count: int, rng: np.random.Generator) -> np.ndarray:
    """Random states of C_N (convex combinations of the exact polygon's vertices)."""
    D = effective_domain(ctrl.qp.G_p, ctrl.qp.G, ctrl.qp.h)
    lam = rng.dirichlet(np.ones(len(D.vertices)) * 0.3, size=count)
    return 0.98 * lam @ D.vertices


def test_v0_and_control_at_x0_match_independent_recomputation(designs, ex1):
    """papers.md §2: V₁₀⁰([48.5, −8.4]) = 6579.11, z₀⁰ = [45.5868, −6.1941], κ = 0.7516."""
    r = _solve(build_controller(designs["tube-tvcs"]), ex1.x0[None, :])
    assert r.status[0] == OK
    assert r.value[0] == pytest.approx(6579.11, abs=0.01)
    assert r.z[0] == pytest.approx([45.5868, -6.1941], abs=1e-4)
    assert r.u[0, 0] == pytest.approx(0.7516, abs=1e-4)


@pytest.mark.parametrize("method", ["tube-tvcs", "tube-chisci", "tube-rigid"])
def test_shifted_solution_feasible_for_every_vertex_of_W(designs, method):
    """Theorem 3.2: from the optimizer at x, the shifted candidate (3.37) is feasible at
    x⁺ = Ax + Bκ(x) + w for every vertex w of W (condensed: d⁺ = (z₁, c₁..c_{N−1}, 0))."""
    d = designs[method]
    ctrl = build_controller(d)
    p = d.problem
    X = _domain_samples(ctrl, 40, np.random.default_rng(1))
    r = _solve(ctrl, X)
    assert np.all(r.status == OK)
    n, m = p.n, p.m
    A_K = p.A + p.B @ d.K
    for i, x in enumerate(X):
        sol = ctrl.cache.regions  # any cached region serves as a check of the cache too
        assert sol
        z0, u = r.z[i], r.u[i]
        c = u - d.K @ x  # c₀ = u − Kx
        # the full c sequence from a fresh solve of this state
        res = ctrl.solve_qp(ctrl.parameters(x[None, :])[0])
        dvec = res.x
        cs = dvec[n:] if method != "tube-chisci" else dvec
        assert cs[:m] == pytest.approx(c, abs=1e-6)
        z1 = A_K @ z0 + p.B @ cs[:m]
        shifted_c = np.concatenate([cs[m:], np.zeros(m)])
        for w in p.W.vertices():
            xp = p.A @ x + p.B @ u + w
            cand = shifted_c if method == "tube-chisci" else np.concatenate([z1, shifted_c])
            slack = ctrl.qp.G @ cand - (ctrl.qp.h - ctrl.qp.G_p @ xp)
            assert slack.max() <= 1e-7, (method, i, slack.max())


def test_control_law_is_Kx_inside_X_f(designs):
    """(3.36): for x ∈ X_f, z₀⁰ = 0, v₀⁰ = 0, V = 0 and κ_N(x) = Kx."""
    d = designs["tube-tvcs"]
    Xf = d.sets["X_f"]
    rng = np.random.default_rng(2)
    V = Xf.vertices()
    X = rng.dirichlet(np.ones(len(V)), size=50) @ V
    r = _solve(build_controller(d), X)
    assert np.all(r.status == OK)
    assert np.abs(r.z).max() <= 1e-8
    assert r.value == pytest.approx(0.0, abs=1e-10)
    assert r.u == pytest.approx(X @ d.K.T, abs=1e-8)


@pytest.mark.parametrize("method", TUBES)
def test_region_cache_agrees_with_proxsuite(designs, method):
    """Cached critical regions give the same optimizer as a fresh checked QP solve."""
    d = designs[method]
    ctrl = build_controller(d)
    X = _domain_samples(ctrl, 60, np.random.default_rng(3))
    ctrl.reset(X, [np.random.default_rng(0)] * len(X))
    r1 = ctrl.step(0, X)
    ctrl.reset(X, [np.random.default_rng(0)] * len(X))
    r2 = ctrl.step(0, X)  # second pass: mostly cache hits
    assert ctrl.cache.hits > 0
    ref = build_controller(d)
    ref.use_regions = False
    ref.reset(X, [np.random.default_rng(0)] * len(X))
    r3 = ref.step(0, X)
    ok = (r1.status == OK) & (r3.status == OK)
    assert ok.mean() > 0.9
    assert r2.u[ok] == pytest.approx(r3.u[ok], abs=1e-6)
    assert r1.u[ok] == pytest.approx(r3.u[ok], abs=1e-6)


@pytest.mark.parametrize("vertices", [False, True], ids=["uniform", "vertices"])
def test_example_3_1_closed_loop(designs, ex1, vertices):
    """1000 runs × 20 steps: no violation (tol 1e-7), all runs in X_f by step 10 or 11 and
    in X_O a few steps later (the thesis says 11 and 12), the decrease (3.39) holds."""
    d = designs["tube-tvcs"]
    dist = VerticesOf(ex1.W.vertices()) if vertices else None
    res = run_closed_loop(d, ex1.x0, steps=20, runs=1000, seed=0, disturbance=dist)
    s = summarize(d, res, seed=0, x0=ex1.x0)
    assert np.all(res.status == OK)
    assert s.state_violation_rate.max() == 0 and s.input_violation_rate.max() == 0
    assert s.entry_step["X_f"] in (10, 11)
    # measured: X_O (ε = 1e-4) by step 13 with uniform w, 18 with vertex w (the worst case
    # keeps states on X_O's boundary longer); the thesis reports 12 (docs/errata.md)
    assert s.entry_step["X_f"] < s.entry_step["X_O"] <= (18 if vertices else 13)
    assert s.closed_loop_checks[0]["ok"]


def test_comparison_orders_as_thesis_figures_3_1_and_3_3(designs):
    """Area of C_N: tvcs = chisci > rigid > mayne-langson (Fig. 3.1); averaged value from
    [48, −7] lowest for tvcs at every step (Fig. 3.3)."""
    area = {}
    for m, d in designs.items():
        c = build_controller(d)
        area[m] = effective_domain(c.qp.G_p, c.qp.G, c.qp.h).area
    assert area["tube-tvcs"] == pytest.approx(area["tube-chisci"], rel=1e-9)
    assert area["tube-chisci"] > area["tube-rigid"] > area["tube-mayne-langson"]
    assert area["tube-tvcs"] == pytest.approx(430.451, abs=1e-3)
    x0 = np.array([48.0, -7.0])
    mean = {}
    for m in ("tube-tvcs", "tube-rigid", "tube-mayne-langson"):
        res = run_closed_loop(designs[m], x0, steps=20, runs=300, seed=5)
        assert np.all(res.status == OK)
        mean[m] = res.value.mean(axis=0)
    active = mean["tube-tvcs"] > 1e-9
    assert np.all(mean["tube-tvcs"][active] < mean["tube-rigid"][active])
    assert np.all(mean["tube-tvcs"][active] < mean["tube-mayne-langson"][active])
    assert np.all(mean["tube-tvcs"] <= mean["tube-rigid"] + 1e-9)


def test_simulation_is_seeded_and_independent_of_chunking(designs, ex1):
    d = designs["tube-tvcs"]
    a = run_closed_loop(d, ex1.x0, steps=8, runs=30, seed=11)
    b = run_closed_loop(d, ex1.x0, steps=8, runs=30, seed=11)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    parts = [run_closed_loop(d, ex1.x0, steps=8, runs=k, seed=11, first_run=f)
             for f, k in ((0, 7), (7, 23))]
    # the same runs in other chunks: equal up to the critical-region test tolerance (a state
    # within 1e-9 of a region boundary may be served by either neighbouring region)
    assert np.allclose(np.concatenate([p.x for p in parts]), a.x, rtol=0, atol=1e-7)
    c = run_closed_loop(d, ex1.x0, steps=8, runs=30, seed=12)
    assert not np.array_equal(c.x, a.x)


def test_ac9_closed_loop_feasible_and_converges():
    """Example 3.2: x₀ feasible, 20 steps with w on the unit 2-ball, no violation, X_f reached;
    V₂₀⁰(x₀) ≈ 1.4119·10⁷ (papers.md §3)."""
    p = load_problem(CFG / "ch3_ex2_ac9.yaml")
    d = design_function("tube-tvcs")(p)
    res = run_closed_loop(d, p.x0, steps=20, runs=5, seed=0)
    s = summarize(d, res, seed=0, x0=p.x0)
    assert np.all(res.status == OK)
    assert res.value[0, 0] == pytest.approx(1.4119e7, rel=1e-4)
    assert s.state_violation_rate.max() == 0 and s.input_violation_rate.max() == 0
    assert s.entry_step["X_f"] is not None and s.entry_step["X_f"] <= 15
    z_norm = np.linalg.norm(res.z[0], axis=1)
    assert z_norm[0] == pytest.approx(110.6, abs=0.1)
    assert z_norm[-1] <= 1e-6
