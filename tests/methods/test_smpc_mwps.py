"""smpc-mwps (thesis ch. 7): sample sizes, tightening, the batch QP, Algorithm 2, §7.6."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from threadpoolctl import threadpool_limits

from umpc_cli.core.controllers.base import build_controller
from umpc_cli.core.distributions import Gaussian
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.solvers.batch import BatchQP
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.synthesis.methods.smpc_mwps import horizon_qp
from umpc_cli.core.synthesis.registry import design_function
from umpc_cli.core.synthesis.scenario import (
    SortedPool,
    campi_garatti_tail,
    d_k,
    error_map,
    error_samples,
    prefix_tightening,
    remaining_safe,
    sample_size,
    sample_size_campi_garatti,
    sample_size_printed_sum,
    sample_size_table,
    sample_size_thesis,
    scenario_tightening,
)
from umpc_cli.core.verification.mwps import certificate, certify, mission_outcomes
from umpc_cli.core.verification.stats import clopper_pearson
from umpc_cli.errors import AssumptionError

THESIS_SUCCESS = 0.9988  # §7.6, 10⁵ missions
INDEPENDENT_INPUTS = 0.9985  # papers.md §9: independent re-implementation, d_k = inputs
SAFE = HPolytope(np.vstack([np.eye(2), -np.eye(2)]), np.array([2.0, 2, 10, 2]))


def ch7_problem(**mission) -> Problem:
    """§7.6: double integrator, w ~ N(0, 0.04 I), safe set [−10, 2] × [−2, 2]."""
    opts = {"length": 11, "S0": 0.98, "gamma": 0.99, "beta": 1e-6, **mission}
    return Problem(
        name="ch7", A=np.array([[1.0, 1], [0, 1]]), B=np.array([[0.5], [1]]), X=SAFE, U=None,
        mixed=None, W=None, distribution=Gaussian(np.zeros(2), 0.04 * np.eye(2)),
        Q=np.eye(2), R=np.array([[0.1]]), N=11, method="smpc-mwps",
        options={"mission": opts}, x0=np.array([-8.0, 0]), steps=11, runs=100)


def simulate(problem: Problem, runs: int, seed: int = 0):
    design = design_function("smpc-mwps")(problem)
    ctrl = build_controller(design)
    with threadpool_limits(1):
        res = run_closed_loop(design, problem.x0, steps=problem.options["mission"]["length"],
                              runs=runs, seed=seed, controller=ctrl)
    return design, ctrl, res


# --- sample sizes ---------------------------------------------------------------------


@pytest.mark.parametrize(("eps", "d", "expected"), [
    (0.02, 11, math.ceil(100 * (math.log(1e6) + 11))),  # 2481.55 → 2482
    (0.01, 1, 2964), (0.02, 0, math.ceil(100 * math.log(1e6))),
])
def test_7_25_hand_values(eps: float, d: int, expected: int) -> None:
    assert sample_size_thesis(eps, 1e-6, d) == expected


# papers.md §5 table: (ε, d, exact C&G, thesis's printed sum)
TABLE = [(0.02, 11, 1710, 1794), (0.02, 10, 1624, 1710), (0.02, 5, 1162, 1261),
         (0.02, 1, 684, 824), (0.01, 11, 3431, 3599), (0.01, 10, 3260, 3431),
         (0.01, 5, 2334, 2532), (0.01, 1, 1375, 1655)]


@pytest.mark.parametrize(("eps", "d", "exact", "printed"), TABLE)
def test_campi_garatti_table(eps: float, d: int, exact: int, printed: int) -> None:
    assert sample_size_campi_garatti(eps, 1e-6, d) == exact
    assert sample_size_printed_sum(eps, 1e-6, d) == printed
    assert exact < sample_size_thesis(eps, 1e-6, d)  # (7.25) is sufficient, not tight


def _brute_tail(N: int, eps: float, d: int) -> float:
    return sum(math.comb(N, i) * eps**i * (1 - eps) ** (N - i) for i in range(d))


@pytest.mark.parametrize(("eps", "beta", "d"), [(0.1, 1e-3, 3), (0.2, 1e-2, 1), (0.05, 1e-4, 6)])
def test_campi_garatti_brute_force(eps: float, beta: float, d: int) -> None:
    N = next(N for N in range(d, 10_000) if _brute_tail(N, eps, d) <= beta)
    assert sample_size_campi_garatti(eps, beta, d) == N
    assert campi_garatti_tail(N, eps, d) == pytest.approx(_brute_tail(N, eps, d), rel=1e-9)


def test_d_k_readings() -> None:
    assert [d_k(11, k, 2, 1) for k in (0, 10)] == [11, 1]
    assert d_k(11, 0, 2, 1, "states-and-inputs") == 33  # 3(N − k), papers.md §9
    with pytest.raises(ValueError, match="reading"):
        d_k(11, 0, 2, 1, "neither")
    with pytest.raises(ValueError, match="bound"):
        sample_size(0.1, 1e-6, 2, "other")


def test_d_k_states_and_inputs_at_a_later_time() -> None:
    assert d_k(11, 3, 2, 1, "states-and-inputs") == (11 - 3) * 3
    assert d_k(11, 3, 2, 1) == 8
    assert d_k(11, 3, 2, 2) == 16  # (N̄ − k)·m with two inputs


def test_no_decision_variables_need_no_samples() -> None:
    """d = 0: the sum Σ_{i<0} is empty, B = 0 ≤ β at N = 0."""
    assert campi_garatti_tail(10, 0.1, 0) == 0.0
    assert sample_size_campi_garatti(0.1, 1e-3, 0) == 0
    assert sample_size(0.1, 1e-3, 2) == sample_size_thesis(0.1, 1e-3, 2)  # default: (7.25)


def test_smallest_n_grows_the_bracket_when_needed() -> None:
    from umpc_cli.core.synthesis.scenario import _smallest_n

    assert _smallest_n(lambda N: N >= 100, 1, 3) == 100  # the answer lies beyond hi
    assert _smallest_n(lambda N: N >= 7, 1, 64) == 7


def test_sample_size_is_the_first_n_with_the_tail_at_most_beta() -> None:
    """d = 1: B(N, ε, 1) = (1 − ε)^N. With β equal to B(N₀) itself, N₀ qualifies (≤ β)."""
    eps, N0 = 0.05, 200
    beta = campi_garatti_tail(N0, eps, 1)
    assert beta == pytest.approx(0.95 ** N0, rel=1e-10)
    assert sample_size_campi_garatti(eps, beta, 1) == N0
    beta_p = float(stats.binom.cdf(2, N0, eps) - stats.binom.pmf(0, N0, eps))
    assert sample_size_printed_sum(eps, beta_p, 2) == N0


def test_sample_size_table_per_epsilon_with_cap() -> None:
    """ε ≤ 0 (S_k = 1: no finite N) maps to the cap, and the cap clips large sizes."""
    eps = np.array([[0.02, 0.0], [-0.1, 0.01]])
    T = sample_size_table(eps, 1e-6, 11, "thesis", 3000)
    assert T.shape == (2, 2) and T.dtype == np.int64
    assert T.tolist() == [[2482, 3000], [3000, 3000]]  # (7.25) at ε = 0.01 is 4964 > cap
    assert sample_size_table(np.array([0.02]), 1e-6, 11, "campi-garatti", 10**6).tolist() == [
        1710]


def test_sample_size_argument_checks() -> None:
    assert sample_size_thesis(1.0, 0.5, 0) == math.ceil(2 * math.log(2))  # ε = 1 is valid
    for eps, beta, d, what in [(0.0, 0.1, 1, "ε = 1 − S_k must lie in"),
                               (1.5, 0.1, 1, "ε = 1 − S_k must lie in"),
                               (0.1, 0.0, 1, "β must lie in"), (0.1, 1.0, 1, "β must lie in"),
                               (0.1, 0.1, -1, "d must be ≥ 0")]:
        for f in (sample_size_thesis, sample_size_campi_garatti, sample_size_printed_sum):
            with pytest.raises(ValueError, match=what):
                f(eps, beta, d)


def test_remaining_safe_and_sorted_pool_count_equality_as_safe() -> None:
    """(7.24) is ``≤``: a rollout exactly on its slack is safe (ties between rollouts and
    slacks, as integer data make them, are not violations)."""
    Hs = np.array([[[1.0]], [[2.0]], [[3.0]]])
    slack = np.array([[[2.0]], [[0.5]], [[3.0]]])
    assert remaining_safe(Hs, slack[0]).tolist() == [True, True, False]
    out = SortedPool(Hs, direct_above=10.0).failures(slack)  # the sorted (light) path
    assert out.tolist() == [1, 3, 0] and np.issubdtype(out.dtype, np.integer)
    out = SortedPool(Hs, direct_above=0.0).failures(slack)  # the direct (heavy) path
    assert out.tolist() == [1, 3, 0] and np.issubdtype(out.dtype, np.integer)
    rng = np.random.default_rng(4)
    Hs = rng.integers(0, 5, size=(40, 3, 2)).astype(float)
    slack = rng.integers(2, 6, size=(15, 3, 2)).astype(float)
    direct = np.array([40 - remaining_safe(Hs, s).sum() for s in slack])
    np.testing.assert_array_equal(SortedPool(Hs).failures(slack), direct)


# --- error process and tightening -------------------------------------------------------


def test_error_map_is_the_recursion_7_20() -> None:
    rng = np.random.default_rng(1)
    A_K = np.array([[0.7, 0.3], [-0.2, 0.5]])
    W = rng.standard_normal((5, 4, 2))
    e, ref = np.zeros((5, 2)), []
    for t in range(4):
        e = e @ A_K.T + W[:, t]
        ref.append(e)
    np.testing.assert_allclose(error_samples(W, error_map(A_K, 4)), np.stack(ref, 1), atol=1e-14)


def test_tightening_is_the_rowwise_max_of_H() -> None:
    rng = np.random.default_rng(2)
    E = rng.standard_normal((50, 3, 2))
    C, c = SAFE.A, -SAFE.b
    H = np.array([[C @ E[i, t] + c for t in range(3)] for i in range(50)])  # H⁽ⁱ⁾ of (7.24)
    I = scenario_tightening(E, C, c)
    np.testing.assert_allclose(I, H.max(axis=0))
    np.testing.assert_allclose(prefix_tightening(E, C, c)[-1], I)
    np.testing.assert_allclose(prefix_tightening(E, C, c)[9], H[:10].max(axis=0))


@settings(max_examples=25, deadline=None, derandomize=True)
@given(st.integers(0, 10_000), st.floats(-0.5, 0.5))
def test_sorted_pool_counts_equal_direct_test(seed: int, shift: float) -> None:
    rng = np.random.default_rng(seed)
    Hs = rng.standard_normal((300, 4, 3))
    slack = 2.0 + shift + 0.5 * rng.standard_normal((20, 4, 3))
    slack[0] = -5.0  # a mission with every rollout failing (direct path)
    direct = np.array([300 - remaining_safe(Hs, s).sum() for s in slack])
    np.testing.assert_array_equal(SortedPool(Hs).failures(slack), direct)


def test_batch_qp_matches_dense_qp() -> None:
    p = ch7_problem()
    d = design_function("smpc-mwps")(p)
    qp = horizon_qp(p.A, p.B, p.Q, p.R, d.P, SAFE.A, 6)
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-9, 1, 200), rng.uniform(-1.5, 1.5, 200)])
    g = 2 * X @ qp.F.T
    U = -(-SAFE.b + 0.3 * rng.random((200, 6, 4))).reshape(200, -1) - X @ qp.G_s.T
    bq = BatchQP(2.0 * qp.H, qp.G, p.tolerances)
    Xb, status, _, _ = bq.solve(g, U, None)
    ref = DenseQP(2 * qp.H, np.zeros((0, 6)), qp.G)
    for i in range(200):
        r = ref.solve(g[i], np.zeros(0), np.full(24, -np.inf), U[i])
        assert status[i] == r.status.code
        if r.ok:
            np.testing.assert_allclose(Xb[i], r.x, atol=1e-5)
    assert bq.counts["dense"] < 100  # most answers come from verified guesses


# --- design ------------------------------------------------------------------------------


def test_design_reproduces_printed_data() -> None:
    d = design_function("smpc-mwps")(ch7_problem())
    np.testing.assert_allclose(d.K, [[-0.6167, -1.2703]], atol=5e-5)
    np.testing.assert_allclose(d.P, [[2.0599, 0.5916], [0.5916, 1.4228]], atol=5e-5)
    assert d.info["S"] == pytest.approx(0.8863, abs=5e-5)  # (7.16)
    assert d.tightening["N_k_at_S0"][0] == 2482  # (7.25), ε = 0.02, d = 11
    assert d.tightening["N_k_campi_garatti_inputs"][0] == 1710
    assert d.qp_size == {"variables": 11 + 24, "equalities": 24, "inequalities": 44}
    assert all(c.ok for c in d.checks)


@pytest.mark.parametrize(("key", "value"), [("gamma", 1.2), ("S0", 1.0), ("beta", 0.0)])
def test_design_rejects_bad_schedule(key: str, value: float) -> None:
    with pytest.raises(AssumptionError):
        design_function("smpc-mwps")(ch7_problem(**{key: value}))


# --- Algorithm 2 -------------------------------------------------------------------------


def test_lemma_7_1_remaining_mwps_conserved() -> None:
    """Under the fixed policy π⁰, E[1{s_1..k ∈ 𝕊} Ŝ_k] = MWPS(π⁰) (7.9), k = 1, 2, 4."""
    p = ch7_problem(S0=0.7, estimate_samples=300, length=6)
    d = design_function("smpc-mwps")(p)
    ctrl = build_controller(d)
    R = 3000
    rngs = [np.random.default_rng(np.random.SeedSequence(5, spawn_key=(i,))) for i in range(R)]
    X = np.tile(p.x0, (R, 1))
    ctrl.reset(X, rngs)
    with threadpool_limits(1):
        ctrl.step(0, X)
    wr = np.random.default_rng(7)
    traj = [X]
    for t in range(6):  # a_t = ā_t⁰ + K(s_t − s̄_t⁰)
        u = ctrl.abar[:, t] + (traj[-1] - ctrl.sbar[:, t]) @ d.K.T
        traj.append(traj[-1] @ p.A.T + u @ p.B.T + 0.2 * wr.standard_normal((R, 2)))
    ok, inside = mission_outcomes(np.stack(traj, 1), SAFE)
    mwps = ok.mean()
    assert mwps < 0.995  # the test has signal
    for k in (1, 2, 4):
        S_hat = ctrl._estimate(k, traj[k])
        lhs = (inside[:, :k].all(axis=1) * S_hat).mean()
        se = math.sqrt(mwps * (1 - mwps) / R)
        assert abs(lhs - mwps) < 4 * se, (k, lhs, mwps)


def _check_ch7(ctrl, res, missions: int, reference: float = THESIS_SUCCESS) -> float:
    ok, _ = mission_outcomes(res.x, SAFE)
    iv = clopper_pearson(int(ok.sum()), missions, 0.99)
    assert iv.lower <= reference <= iv.upper, iv
    S_k = ctrl.S_target[:, 1:]
    assert np.all(np.abs(S_k.mean(axis=0) - 0.99) < 0.006)  # "S_k ≈ 0.99 for all k ≥ 1"
    assert np.all(res.status == 0)
    return iv.estimate


def test_ch7_example_1e4_missions_shared_pools() -> None:
    _, ctrl, res = simulate(ch7_problem(pools="shared"), 10_000)
    _check_ch7(ctrl, res, 10_000)


@pytest.mark.slow
def test_ch7_example_1e5_missions_shared_pools() -> None:
    """10⁵ missions, d_k = inputs: agrees with the independent re-implementation (99.85 %,
    papers.md §9); the thesis's 99.88 % is not below this reading's 99 % interval and is
    below the states-and-inputs reading's (papers.md §9: 99.947 %)."""
    _, ctrl, res = simulate(ch7_problem(pools="shared"), 100_000)
    _check_ch7(ctrl, res, 100_000, reference=INDEPENDENT_INPUTS)
    ok, _ = mission_outcomes(res.x, SAFE)
    assert clopper_pearson(int(ok.sum()), 100_000, 0.99).lower < THESIS_SUCCESS
    _, _, res2 = simulate(ch7_problem(pools="shared", d_k="states-and-inputs"), 30_000, seed=1)
    ok2, _ = mission_outcomes(res2.x, SAFE)
    assert clopper_pearson(int(ok2.sum()), 30_000, 0.99).upper > THESIS_SUCCESS
    assert certificate(int(ok.sum()), 100_000, 0.99, 0.8863).certified
    assert not certificate(int(ok.sum()), 100_000, 0.99, 0.9999).certified


@pytest.mark.slow
def test_ch7_certificate_per_mission_pools() -> None:
    """Independent missions (own sample pools): the exact certificate of S = 0.8863."""
    from umpc_cli.core.simulation.missions import run_missions

    d = design_function("smpc-mwps")(ch7_problem())
    with threadpool_limits(1):
        counts = run_missions(d, np.array([-8.0, 0]), missions=300, length=11, seed=1,
                              chunk=150, safe_set=SAFE)
    assert counts.independent
    assert certify(counts, 0.99, 0.8863).certified
    assert not certify(counts, 0.99, 0.9999).certified


def test_shared_pools_are_not_certified() -> None:
    from umpc_cli.core.simulation.missions import run_missions

    d = design_function("smpc-mwps")(ch7_problem(pools="shared", length=3))
    counts = run_missions(d, np.array([-1.0, 0]), missions=20, length=3, seed=0, chunk=10,
                          safe_set=SAFE)
    with pytest.raises(AssumptionError, match="independent"):
        certify(counts, 0.99, 0.5)
