"""smpc-prs (thesis ch. 5, reconstructed): robust recursive feasibility, chance constraints."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from umpc_cli.core.distributions import Gaussian, TruncatedGaussian, VerticesOf, contains
from umpc_cli.core.sets.basic import Box
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.methods.smpc_prs import prs_ellipsoid
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.verification.stats import clopper_pearson, clopper_pearson_vec
from umpc_cli.errors import AssumptionError
from umpc_cli.spec import load_problem

CONFIGS = Path(__file__).resolve().parents[2] / "configs" / "thesis"
design = design_function("smpc-prs")


@pytest.fixture(scope="module")
def prs():
    p = load_problem(CONFIGS / "ch5_prs.yaml")
    d = design(p)
    ocp = d.data["ocp"]
    return p, d, ocp, ocp.qp(p)


@pytest.fixture(scope="module")
def feasible_states(prs):
    """States of C_N sampled in X, with their optimal solutions."""
    p, d, ocp, qp = prs
    rng = np.random.default_rng(0)
    out = []
    for x in rng.uniform([-2, -3], [2, 3], size=(400, 2)):
        res = ocp.solve(qp, x)
        if res.ok:
            out.append((x, res.x, res.value))
    assert len(out) >= 30
    return out


def test_design_checks_pass(prs):
    p, d, ocp, _ = prs
    assert d.ok, [c for c in d.checks if not c.ok]
    assert d.info["prs_basis"].startswith("Gaussian quantile")
    alpha = d.tightening["alpha"]
    assert np.all(np.diff(alpha, axis=0) >= -1e-12)  # k−1 worst-case steps accumulate
    assert d.qp_size["equalities"] == p.N * p.n


def test_prs_ellipsoid_coverage(prs):
    p, *_ = prs
    eps = 0.2
    E, _ = prs_ellipsoid(p.distribution, p.W, eps)
    w = p.distribution.sample(np.random.default_rng(1), 40_000)
    k = int(contains(E, w).sum())
    assert clopper_pearson(k, len(w)).upper >= 1 - eps  # not significantly below p


def test_recursive_feasibility_for_every_vertex_of_W(prs, feasible_states):
    """The shifted solution is feasible at x⁺ = Ax + Bκ(x) + w for every vertex w of W,
    and the value decreases by at least ℓ(z₀⁰, v₀⁰) (exponential-stability argument)."""
    p, d, ocp, qp = prs
    V = p.W.vertices()
    n, m, N = p.n, p.m, p.N
    for x, y, val in feasible_states:
        z0, v0 = y[:n], y[(N + 1) * n:(N + 1) * n + m]
        u = v0 + d.K @ (x - z0)
        stage = z0 @ p.Q @ z0 + v0 @ p.R @ v0
        cand = ocp.shifted(y)
        for w in V:
            xp = p.A @ x + p.B @ u + w
            assert ocp.violation(cand, xp) <= 1e-8
            res = ocp.solve(qp, xp)
            assert res.ok
            assert res.value <= val - stage + 1e-6 * max(1.0, val)


def test_inside_X_f_the_law_is_Kx(prs):
    p, d, ocp, qp = prs
    X_f = d.sets["X_f"]
    rng = np.random.default_rng(2)
    xs = rng.uniform(-0.3, 0.3, size=(200, 2))
    xs = xs[X_f.contains(xs)][:10]
    assert len(xs) > 0
    for x in xs:
        res = ocp.solve(qp, x)
        assert res.ok and res.value == pytest.approx(0.0, abs=1e-7)


@pytest.mark.slow
def test_closed_loop_chance_constraints_and_feasibility(prs):
    """10³ runs × 25 steps: the QP is feasible at every step of every run, inputs never
    leave U (hard), and every per-step state violation rate is ≤ ε_x = 0.2 (99% CP)."""
    p, d, *_ = prs
    r = run_closed_loop(d, p.x0, steps=25, runs=1000, seed=0)
    assert np.all(r.status == SolveStatus.OPTIMAL.code)
    assert (~p.U.contains(r.u, tol=1e-9)).sum() == 0
    counts = (~p.X.contains(r.x[:, 1:])).sum(axis=0)
    lo, hi = clopper_pearson_vec(counts, 1000)
    assert np.all(lo <= d.info["eps_x"])
    assert counts.max() > 0  # the chance constraint is active in this example


def test_worst_case_disturbances_keep_feasibility(prs):
    p, d, *_ = prs
    r = run_closed_loop(d, p.x0, steps=25, runs=100, seed=3,
                        disturbance=VerticesOf(p.W.vertices()))
    assert np.all(r.status == SolveStatus.OPTIMAL.code)
    assert (~p.U.contains(r.u, tol=1e-9)).sum() == 0


def test_needs_bounded_W_and_a_bounded_law(prs):
    p, *_ = prs
    with pytest.raises(AssumptionError):
        design(replace(p, W=None))
    g = Gaussian(np.zeros(2), 1e-3 * np.eye(2))
    with pytest.raises(AssumptionError) as exc:
        design(replace(p, distribution=g))
    assert exc.value.check == "supp ω ⊆ W"


def test_asymmetric_truncation_falls_back_to_worst_case(prs):
    p, *_ = prs
    tg = TruncatedGaussian(Gaussian(np.array([0.05, 0.0]), 1e-3 * np.eye(2)), p.W)
    E, basis = prs_ellipsoid(tg, p.W, 0.2)
    assert E is None and basis.startswith("worst case")
    box = Box([-0.1, -0.1], [0.1, 0.1])
    tg2 = TruncatedGaussian(Gaussian(np.zeros(2), 1e-3 * np.eye(2)), box)
    assert prs_ellipsoid(tg2, box, 0.2)[0] is not None
