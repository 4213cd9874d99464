"""The method-agnostic MWPS certificate: Clopper–Pearson, chunks, (7.8), missions_needed."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from umpc_cli.core.distributions import Gaussian, UniformOnSet
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.basic import Box
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.simulation.missions import run_chunk, run_missions
from umpc_cli.core.synthesis.registry import design_function, registered_methods
from umpc_cli.core.verification.mwps import (
    MissionCounts,
    certificate,
    certify,
    combine,
    mission_outcomes,
    missions_needed,
    stagewise,
    stagewise_level,
)
from umpc_cli.core.verification.stats import clopper_pearson_lower, clopper_pearson_vec
from umpc_cli.errors import AssumptionError, BadInputError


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


def _lower_at_expected(est: float, M: np.ndarray, conf: float) -> np.ndarray:
    """The one-sided Clopper–Pearson lower bound at the expected count e·M (scipy)."""
    return stats.beta.ppf(1 - conf, est * M, M - est * M + 1)


@pytest.mark.parametrize(("est", "thr", "conf"), [
    (0.99, 0.95, 0.99), (0.9986, 0.99, 0.95), (0.8, 0.5, 0.999), (0.95, 0.9, 0.99),
    (0.9818, 0.9, 0.9), (0.9995, 0.999, 0.99), (0.55, 0.5, 0.9)])
def test_missions_needed_is_the_smallest_certifying_count(est: float, thr: float,
                                                          conf: float) -> None:
    """Against a brute-force scan of every M: the smallest one, and every larger M also
    certifies (the bound at the expected count increases with M)."""
    M = missions_needed(est, thr, conf)
    grid = np.arange(1, 3 * M + 10)
    lower = _lower_at_expected(est, grid, conf)
    assert np.all(np.diff(lower) > 0)
    assert M == int(grid[np.argmax(lower >= thr)])


@pytest.mark.parametrize(("thr", "conf"), [(0.9, 0.9), (0.9, 0.99), (0.99, 0.99),
                                           (0.999, 0.95), (0.5, 0.999),
                                           (0.4, 0.9), (0.6, 0.9), (0.87, 0.9)])  # 3, 5, 17
def test_missions_needed_all_successes_closed_form(thr: float, conf: float) -> None:
    """e = 1: the bound (1 − conf)^(1/M) ≥ q  ⟺  M ≥ ln(1 − conf)/ln q (including answers
    2ᵏ + 1, just past a doubling step)."""
    M = missions_needed(1.0, thr, conf)
    assert M == math.ceil(math.log(1 - conf) / math.log(thr) - 1e-12)
    # a threshold equal to the bound at M itself is cleared at M (≥, not >)
    exact = float(stats.beta.ppf(1 - conf, M, 1))
    assert missions_needed(1.0, exact, conf) == M


def test_missions_needed_none_cases_and_budget() -> None:
    assert missions_needed(0.9, 0.9, 0.99) is None
    assert missions_needed(0.5, 0.9, 0.99) is None
    # even at a low confidence, where a count equal to the threshold would clear it
    # (all-success bound 0.7^(1/4) = 0.915 ≥ 0.9 at M = 4), estimate = threshold is None
    assert missions_needed(0.9, 0.9, 0.3) is None
    M = missions_needed(0.95, 0.9, 0.99)
    assert missions_needed(0.95, 0.9, 0.99, max_missions=M) == M
    assert missions_needed(0.95, 0.9, 0.99, max_missions=M - 1) is None
    assert missions_needed(1.0, 0.5, 0.75) == 2 == missions_needed(1.0, 0.5, 0.75, 2)
    assert missions_needed(1.0, 0.5, 0.5) == 1 == missions_needed(1.0, 0.5, 0.5, 1)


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


# --- the certificate's fields, decisions and input checks ------------------------------------


def _exact_one_sided(k: int, n: int, conf: float) -> tuple[float, float]:
    """scipy's exact one-sided bounds: (lower of 'greater', upper of 'less')."""
    lo = stats.binomtest(k, n, alternative="greater").proportion_ci(conf, "exact").low
    hi = stats.binomtest(k, n, alternative="less").proportion_ci(conf, "exact").high
    return lo, hi


def test_certificate_fields_against_scipy() -> None:
    c = certificate(95, 100, 0.9, 0.8)
    lo, hi = _exact_one_sided(95, 100, 0.9)
    assert (c.lower_bound, c.upper_bound) == pytest.approx((lo, hi), abs=1e-12)
    assert (c.missions, c.successes, c.estimate, c.confidence, c.threshold) == (
        100, 95, 0.95, 0.9, 0.8)
    assert c.certified and c.decision == "certified" and c.procedure == "clopper-pearson"
    assert "≥ 0.9 " in c.guarantee and "≤ 0.1;" in c.guarantee  # α = 1 − confidence
    assert c.as_dict() == {
        "missions": 100, "successes": 95, "estimate": 0.95, "confidence": 0.9,
        "lower_bound": c.lower_bound, "upper_bound": c.upper_bound, "threshold": 0.8,
        "certified": True, "decision": "certified", "procedure": "clopper-pearson",
        "guarantee": c.guarantee}


def test_certificate_decisions_and_their_boundaries() -> None:
    refuted = certificate(50, 100, 0.99, 0.9)
    assert refuted.upper_bound < 0.9 and refuted.decision == "refuted"
    assert not refuted.certified
    undecided = certificate(90, 100, 0.99, 0.9)
    assert undecided.lower_bound < 0.9 < undecided.upper_bound
    assert undecided.decision == "undecided" and not undecided.certified
    lo, hi = _exact_one_sided(90, 100, 0.99)
    at_lower = certificate(90, 100, 0.99, certificate(90, 100, 0.99, 0.5).lower_bound)
    assert at_lower.certified and at_lower.decision == "certified"  # lower ≥ threshold
    at_upper = certificate(90, 100, 0.99, certificate(90, 100, 0.99, 0.5).upper_bound)
    assert at_upper.decision == "undecided"  # refuted needs upper < threshold
    assert at_lower.lower_bound == pytest.approx(lo) and at_upper.upper_bound == pytest.approx(hi)


def test_certificate_accepts_every_valid_count() -> None:
    none = certificate(0, 10, 0.99, 0.5)  # zero successes: lower 0, upper 1 − 0.01^(1/10)
    assert none.lower_bound == 0.0 and none.upper_bound == pytest.approx(1 - 0.01 ** 0.1)
    assert none.decision == "refuted"
    one = certificate(1, 1, 0.99, 0.005)  # one mission: lower = 1 − 0.99 = 0.01
    assert one.lower_bound == pytest.approx(0.01) and one.certified
    with pytest.raises(BadInputError, match="successes ≤ missions"):
        certificate(-1, 10, 0.99, 0.5)
    with pytest.raises(BadInputError, match="missions ≥ 1"):
        certificate(0, 0, 0.99, 0.5)
    for conf in (0.0, 1.0):
        with pytest.raises(BadInputError, match=r"confidence must lie in \(0, 1\)"):
            certificate(5, 10, conf, 0.5)


def test_coupled_missions_are_refused_with_the_fix() -> None:
    counts = MissionCounts(10, 10, np.full(3, 10), independent=False)
    with pytest.raises(AssumptionError, match="pools: per-mission") as exc:
        certify(counts, 0.99, 0.5)
    assert exc.value.check == "independent missions"
    assert "not independent" in exc.value.message


def test_combine_sums_per_stage_and_keeps_the_chunk_size() -> None:
    a = MissionCounts(4, 2, np.array([4, 3, 2]), (2,), 4)
    b = MissionCounts(3, 3, np.array([3, 3, 3]), (3,), 4, independent=False)
    c = combine([a, b])
    assert (c.missions, c.successes, c.chunk_successes, c.chunk_size) == (7, 5, (2, 3), 4)
    assert c.stage_safe.tolist() == [7, 6, 5] and not c.independent
    assert c.estimate == 5 / 7 and c.stage_probabilities.tolist() == [1.0, 6 / 7, 5 / 7]
    assert combine([a]).independent
    with pytest.raises(BadInputError, match="no mission chunks"):
        combine([])


def test_stagewise_uses_the_confidence_asked_for() -> None:
    counts = MissionCounts(100, 90, np.array([100, 95, 92]))
    r = stagewise(counts, 0.8, confidence=0.9)
    lo, hi = clopper_pearson_vec(np.array([100, 95, 92]), 100, 0.9)
    assert r["stage_lower"] == pytest.approx(lo.tolist()) and r["stage_upper"] == pytest.approx(
        hi.tolist())
    assert r["stagewise_level_needed"] == pytest.approx((2 + 0.8) / 3)
    assert r["min_stage_probability"] == 0.92
    assert set(r) == {"stage_probabilities", "stage_lower", "stage_upper", "boole_mwps_bound",
                      "stagewise_level_needed", "min_stage_probability"}


@pytest.fixture(scope="module")
def small_design():  # noqa: ANN201
    return design_function("smpc-mwps")(_small_mwps_problem("per-mission"))


def test_run_chunk_counts_per_stage_and_refuses_an_empty_chunk(small_design) -> None:  # noqa: ANN001
    x0 = np.array([1.9, 1.95])
    part = run_chunk(small_design, x0, index=3, chunk=7, missions=24, length=4, seed=3,
                     safe_set=SAFE)  # the last chunk: runs 21..23
    assert part.missions == 3 and part.chunk_size == 7 and part.stage_safe.shape == (4,)
    assert part.chunk_successes == (part.successes,) and part.independent
    with pytest.raises(BadInputError, match="chunk 4 is empty"):  # runs 28.. do not exist
        run_chunk(small_design, x0, index=4, chunk=7, missions=24, length=4, seed=3,
                  safe_set=SAFE)
    with pytest.raises(BadInputError, match="chunk 3 is empty"):  # first = 21 = missions
        run_chunk(small_design, x0, index=3, chunk=7, missions=21, length=4, seed=3,
                  safe_set=SAFE)


def test_run_missions_smallest_valid_arguments(small_design) -> None:  # noqa: ANN001
    one = run_missions(small_design, np.array([-1.0, 0]), missions=1, length=1, seed=0,
                       chunk=1, safe_set=SAFE)
    assert one.missions == 1 and one.stage_safe.shape == (1,)
    for bad in ({"missions": 0}, {"chunk": 0}, {"length": 0}):
        args = {"missions": 2, "chunk": 1, "length": 1, **bad}
        with pytest.raises(BadInputError, match="must be ≥ 1"):
            run_missions(small_design, np.zeros(2), seed=0, safe_set=SAFE, **args)
