"""The method-agnostic MWPS certificate: Clopper–Pearson, chunks, (7.8), missions_needed."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from umpc_cli.core.distributions import Gaussian, UniformOnSet
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.basic import Box
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.registry import design_function, registered_methods
from umpc_cli.core.verification.mwps import (
    MissionCounts,
    certificate,
    certify,
    combine,
    mission_outcomes,
    missions_needed,
    run_chunk,
    run_missions,
    stagewise,
    stagewise_level,
)
from umpc_cli.core.verification.stats import clopper_pearson_lower
from umpc_cli.errors import BadInputError


def box(lower, upper) -> HPolytope:  # noqa: ANN001
    n = len(lower)
    return HPolytope(np.vstack([np.eye(n), -np.eye(n)]),
                     np.concatenate([upper, -np.asarray(lower, dtype=float)]))


SAFE = box([-10, -2], [2, 2])


def test_certificate_all_successes_closed_form() -> None:
    c = certificate(300, 300, 0.99, 0.95)
    assert c.lower_bound == pytest.approx(0.01 ** (1 / 300), rel=1e-10)  # (1 − conf)^(1/n)
    assert c.certified and c.estimate == 1.0
    assert not certificate(300, 300, 0.99, 0.99).certified
    with pytest.raises(BadInputError):
        certificate(5, 4, 0.99, 0.5)
    with pytest.raises(BadInputError):
        certificate(1, 4, 1.0, 0.5)


def test_clopper_pearson_one_sided_against_scipy() -> None:
    """The lower bound equals scipy's exact one-sided binomial-test interval."""
    for k, n in [(0, 10), (1, 10), (7, 10), (10, 10), (140, 150), (9990, 10000)]:
        ci = stats.binomtest(k, n, alternative="greater").proportion_ci(
            confidence_level=0.99, method="exact")
        assert clopper_pearson_lower(k, n, 0.99) == pytest.approx(ci.low, abs=1e-12)
        assert ci.high == 1.0


@pytest.mark.parametrize("p", [0.5, 0.9, 0.93, 0.99, 0.999])
def test_clopper_pearson_one_sided_coverage(p: float) -> None:
    """Exact coverage Σ_k Binom(k; n, p)·1[lower(k) ≤ p] ≥ 99 % (no simulation)."""
    n = 150
    k = np.arange(n + 1)
    lower = np.array([clopper_pearson_lower(int(j), n, 0.99) for j in k])
    cover = float(stats.binom.pmf(k, n, p)[lower <= p].sum())
    assert cover >= 0.99 - 1e-12


def test_stagewise_bound_7_8() -> None:
    assert stagewise_level(0.8863, 11) == pytest.approx((10 + 0.8863) / 11)
    assert stagewise_level(0.8863, 11) > 0.9896  # close to one: hard constraints
    counts = MissionCounts(100, 90, np.array([100, 95, 92]))
    r = stagewise(counts, 0.8)
    assert r["boole_mwps_bound"] == pytest.approx(1 - 0.05 - 0.08)
    assert r["stage_probabilities"] == [1.0, 0.95, 0.92]
    assert r["stage_lower"][1] < 0.95 < r["stage_upper"][1]


@pytest.mark.parametrize(("est", "thr", "conf"), [(0.99, 0.95, 0.99), (0.9986, 0.99, 0.95),
                                                  (0.8, 0.5, 0.999)])
def test_missions_needed_is_the_first_certifying_count(est: float, thr: float, conf: float) -> None:
    M = missions_needed(est, thr, conf)

    def ok(m: int) -> bool:
        return clopper_pearson_lower(round(est * m), m, conf) >= thr

    assert ok(M) and not ok(M - 1)
    assert missions_needed(thr, thr, conf) is None
    assert missions_needed(0.5, 0.9, conf) is None


def test_mission_outcomes_ignore_x0() -> None:
    x = np.array([[[5.0, 0], [0, 0], [1, 1]], [[0, 0], [3, 0], [0, 0]]])
    ok, inside = mission_outcomes(x, SAFE)
    assert ok.tolist() == [True, False]
    assert inside.tolist() == [[True, True], [False, True]]


def _small_mwps_problem(pools: str) -> Problem:
    return Problem(
        name="small", A=np.array([[1.0, 1], [0, 1]]), B=np.array([[0.5], [1]]), X=SAFE,
        U=None, mixed=None, W=None, distribution=Gaussian(np.zeros(2), 0.04 * np.eye(2)),
        Q=np.eye(2), R=np.array([[0.1]]), N=4, method="smpc-mwps",
        options={"mission": {"length": 4, "S0": 0.6, "gamma": 0.95, "beta": 1e-3,
                             "estimate_samples": 50, "pools": pools}})


def test_chunks_resumable_and_independent_of_chunk_size() -> None:
    d = design_function("smpc-mwps")(_small_mwps_problem("per-mission"))
    x0 = np.array([1.9, 1.95])  # near the corner: about half the missions fail at s_1
    a = run_missions(d, x0, missions=24, length=4, seed=3, chunk=24, safe_set=SAFE)
    b = run_missions(d, x0, missions=24, length=4, seed=3, chunk=7, safe_set=SAFE)
    assert (a.successes, a.stage_safe.tolist()) == (b.successes, b.stage_safe.tolist())
    assert len(b.chunk_successes) == 4 and sum(b.chunk_successes) == b.successes
    parts = [run_chunk(d, x0, index=i, chunk=7, missions=24, length=4, seed=3, safe_set=SAFE)
             for i in (3, 1, 0, 2)]  # any order, e.g. after an interruption
    assert combine(sorted(parts, key=lambda p: -p.missions)).successes == b.successes
    assert 0 < a.successes < 24  # the case has signal
    c = run_missions(d, x0, missions=24, length=4, seed=4, chunk=24, safe_set=SAFE)
    assert c.stage_safe.tolist() != a.stage_safe.tolist() or c.successes != a.successes


def test_progress_and_bad_arguments() -> None:
    d = design_function("smpc-mwps")(_small_mwps_problem("shared"))
    seen = []
    counts = run_missions(d, np.array([-1.0, 0]), missions=5, length=4, seed=0, chunk=2,
                          safe_set=SAFE, progress=lambda done, total: seen.append((done, total)))
    assert seen == [(2, 5), (4, 5), (5, 5)] and not counts.independent
    with pytest.raises(BadInputError):
        run_missions(d, np.zeros(2), missions=0, length=4, seed=0, chunk=2, safe_set=SAFE)


def test_certificate_of_a_chapter_3_design() -> None:
    """Method-agnostic: tube-tvcs on Example 3.1 (robust, so every mission is safe)."""
    if "tube-tvcs" not in registered_methods():
        pytest.skip("tube-tvcs design not registered yet")
    X = box([-100, -100], [100, 2])
    W = Box(np.full(2, -0.1), np.full(2, 0.1))
    p = Problem(name="ex3.1", A=np.array([[1.0, 1], [0, 1]]), B=np.array([[0.5], [1]]), X=X,
                U=box([-1], [1]), mixed=None, W=W, distribution=UniformOnSet(W), Q=np.eye(2),
                R=np.array([[0.01]]), N=9, method="tube-tvcs")
    d = design_function("tube-tvcs")(p)
    counts = run_missions(d, np.array([-5.0, -2]), missions=200, length=12, seed=0, chunk=100,
                          safe_set=X)
    assert counts.successes == 200 and counts.independent
    cert = certify(counts, 0.99, 0.95)
    assert cert.certified and cert.lower_bound == pytest.approx(0.01 ** (1 / 200))
    assert not certify(counts, 0.99, 0.99).certified
