"""The anytime-valid sequential certificate (beta-binomial mixture confidence sequence)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs
from scipy import stats

from umpc_cli.core.verification.sequential import (
    PROCEDURE,
    check_size,
    cs_bounds,
    log_mixture_martingale,
    prior_for,
    rejects,
    start,
    update,
)


def test_martingale_is_betabinomial_over_binomial_likelihood() -> None:
    """M_t(p) = BetaBin(S; t, a, b) / Bin(S; t, p): the binomial coefficients cancel."""
    for s, t, p, a, b in [(3, 10, 0.4, 1.0, 1.0), (990, 1000, 0.99, 99.0, 1.0),
                          (0, 5, 0.2, 2.0, 3.0), (7, 7, 0.9, 0.5, 0.5)]:
        ref = stats.betabinom.logpmf(s, t, a, b) - stats.binom.logpmf(s, t, p)
        assert float(log_mixture_martingale(s, t - s, p, a, b)) == pytest.approx(ref, rel=1e-10)


def test_bounds_hand_checked() -> None:
    # Beta(1, 1), 10 successes in 10: M(p) = 1/(11 p^10) < 100  ⟺  p > 1100^(−1/10)
    lo, hi = cs_bounds(10, 10, 0.01, 1.0, 1.0)
    assert lo == pytest.approx(1100 ** -0.1, abs=1e-12) and lo <= 1100 ** -0.1
    assert hi == 1.0
    lo, hi = cs_bounds(0, 10, 0.01, 1.0, 1.0)  # symmetric
    assert lo == 0.0 and hi == pytest.approx(1 - 1100 ** -0.1, abs=1e-12)
    assert hi >= 1 - 1100 ** -0.1
    assert cs_bounds(0, 0, 0.01, 1.0, 1.0) == (0.0, 1.0)


@pytest.mark.parametrize(("s", "t"), [(5, 10), (95, 100), (9990, 10000), (300, 400)])
def test_bounds_are_the_level_crossings(s: int, t: int) -> None:
    a, b = prior_for(0.99)
    lo, hi = cs_bounds(s, t, 0.01, a, b)
    assert 0.0 < lo < s / t < hi < 1.0
    level = math.log(100)
    for p, inside in [(lo, False), (hi, False), (lo + 1e-9, True), (hi - 1e-9, True)]:
        assert (float(log_mixture_martingale(s, t - s, p, a, b)) < level) == inside
    # anytime validity costs width: wider than the fixed-n two-sided CP interval at 99 %
    assert lo < stats.beta.ppf(0.005, s, t - s + 1) and hi > stats.beta.ppf(0.995, s + 1, t - s)


def test_rejects_agrees_with_bounds() -> None:
    rng = np.random.default_rng(3)
    q = 0.95
    a, b = prior_for(q)
    for _ in range(200):
        t = int(rng.integers(1, 3000))
        s = int(rng.binomial(t, rng.uniform(0.9, 1.0)))
        lo, hi = cs_bounds(s, t, 0.01, a, b)
        c, r = rejects(s, t - s, q, 0.01, a, b)
        assert bool(c) == (lo >= q) and bool(r) == (hi < q)


def test_decisions() -> None:
    st = start(0.99, 0.99, 10**6)
    assert st.decision is None and (st.lower, st.upper) == (0.0, 1.0)
    while not st.done:
        st = update(st, 50, 50)
    assert st.decision == "certified" and st.lower >= 0.99 and st.missions < 2000
    assert update(st, 0, 50) == st  # nothing changes once decided
    st = start(0.99, 0.99, 10**6)
    while not st.done:
        st = update(st, 45, 50)
    assert st.decision == "refuted" and st.upper < 0.99
    st = start(0.99, 0.99, 1000)
    while not st.done:
        st = update(st, 495, 500)  # estimate 0.99 = threshold: the budget runs out
    assert st.decision == "undecided" and st.missions == 1000 and st.lower < 0.99 < st.upper
    d = st.as_dict()
    assert d["procedure"] == PROCEDURE and d["decision"] == "undecided" and "0.01" in d["guarantee"]
    with pytest.raises(ValueError):
        update(start(0.9, 0.99, 10), 11, 10)
    with pytest.raises(ValueError):
        start(1.0, 0.99, 10)


def test_running_intersection() -> None:
    st = update(update(start(0.9, 0.99, 10**6), 100, 100), 0, 10)
    lo, _ = cs_bounds(100, 110, 0.01, *prior_for(0.9))
    assert st.lower > lo  # the first check's bound is kept


def test_check_size() -> None:
    assert check_size(0.9) == 10 and check_size(0.99) == 50 and check_size(0.999) == 500
    assert check_size(0.999999) == 2000 and check_size(0.5) == 10


def test_time_uniform_coverage_seeded() -> None:
    """P(∃ t ≤ 200 checks: p ∉ C_t) ≤ α (+ 3 σ) for α = 0.05, simulated; a fixed-n interval
    checked as often fails it (optional stopping), so the test can tell them apart."""
    rng = np.random.default_rng(0)
    p, alpha, reps, chunk, checks = 0.95, 0.05, 4000, 20, 200
    a, b = prior_for(0.9)
    f = rng.binomial(chunk, 1 - p, size=(reps, checks)).cumsum(axis=1)
    t = chunk * np.arange(1, checks + 1)
    c, r = rejects(t - f, f, p, alpha, a, b)
    miss = float((c | r).any(axis=1).mean())
    assert miss <= alpha + 3 * math.sqrt(alpha * (1 - alpha) / reps)
    s = t - f  # the same looks with a fixed-n Clopper–Pearson bound: optional stopping bites
    with np.errstate(invalid="ignore"):
        cp_lo = np.where(s > 0, stats.beta.ppf(alpha / 2, np.maximum(s, 1), t - s + 1), 0.0)
        cp_hi = np.where(s < t, stats.beta.ppf(1 - alpha / 2, s + 1, np.maximum(t - s, 1)), 1.0)
    assert float(((cp_lo > p) | (cp_hi < p)).any(axis=1).mean()) > 2 * alpha


# --- the interval's ends: outside C_t (safe side), inside [0, 1] ----------------------------


@settings(max_examples=150, deadline=None, derandomize=True)
@given(hs.integers(1, 10**6), hs.floats(0.0, 1.0), hs.sampled_from([0.5, 0.9, 0.99, 0.999]),
       hs.sampled_from([0.1, 0.01, 1e-4]))
def test_bounds_are_outside_the_confidence_sequence(t: int, frac: float, q: float,
                                                    alpha: float) -> None:
    """L_t and U_t are not in C_t = {p : M_t(p) < 1/α} (so C_t ⊆ [L_t, U_t]), each within
    a hair of the crossing, and 0 ≤ L_t ≤ S/t ≤ U_t ≤ 1."""
    s = int(round(frac * t))
    a, b = prior_for(q)
    lo, hi = cs_bounds(s, t, alpha, a, b)
    assert 0.0 <= lo <= s / t <= hi <= 1.0
    level = math.log(1 / alpha)

    def logm(p: float) -> float:
        return float(log_mixture_martingale(s, t - s, p, a, b))

    if lo > 0.0:
        assert logm(lo) >= level
        assert logm(min(lo + 1e-9, s / t)) < level or lo + 1e-9 > s / t
    if hi < 1.0:
        assert logm(hi) >= level
        assert logm(max(hi - 1e-9, s / t)) < level or hi - 1e-9 < s / t


def test_bounds_with_one_success_or_failure() -> None:
    """s = 1 of 10 under Beta(1, 1): M(p) = (1/110)/(p(1 − p)⁹) crosses 100 at a p > 0,
    so L > 0 (and symmetrically U < 1 for one failure)."""
    lo, hi = cs_bounds(1, 10, 0.01, 1.0, 1.0)
    assert 0.0 < lo < 0.1 < hi < 1.0
    assert lo * (1 - lo) ** 9 == pytest.approx(1 / 11000, rel=1e-9)
    lo2, hi2 = cs_bounds(9, 10, 0.01, 1.0, 1.0)
    assert (lo2, hi2) == pytest.approx((1 - hi, 1 - lo), abs=1e-12)


def test_upper_bound_near_one_stays_at_most_one() -> None:
    """10⁶ successes and 1 failure under Beta(1, 1): M(p) ≈ 10⁻¹²/(1 − p), so the upper
    crossing lies within ~10⁻¹⁴ of 1; the outward move must not leave [0, 1]."""
    lo, hi = cs_bounds(10**6, 10**6 + 1, 0.01, 1.0, 1.0)
    assert lo < 1.0 and hi <= 1.0


# --- decisions at the boundary, as_dict, validation ------------------------------------------


def test_decision_boundaries() -> None:
    """certified iff L ≥ q (equality certifies), refuted iff U < q (equality does not)."""
    from dataclasses import replace

    st0 = start(0.9, 0.99, 10**6)
    at_q = update(replace(st0, lower=0.9), 1, 2)  # this chunk's own L is far below 0.9
    assert at_q.lower == 0.9 and at_q.decision == "certified"
    at_u = update(replace(st0, upper=0.9), 2, 2)  # U = q: not below the threshold
    assert at_u.upper == 0.9 and at_u.decision is None and not at_u.done
    below = update(replace(st0, upper=0.9 - 1e-12), 2, 2)
    assert below.decision == "refuted"


def test_checks_count_and_budget() -> None:
    st = start(0.9, 0.99, 30)
    for i in range(1, 4):
        st = update(st, 9, 10)
        assert st.checks == i and st.missions == 10 * i and st.successes == 9 * i
    assert st.decision == "undecided"  # 30 missions spent, estimate 0.9 = threshold
    one = start(0.5, 0.9, 1)
    assert update(one, 1, 1).done  # max_missions = 1 is a valid budget


def test_as_dict_is_the_certificate_json_block() -> None:
    st = update(start(0.99, 0.95, 10**6), 50, 50)
    a, b = prior_for(0.99)
    d = st.as_dict()
    assert d["procedure"] == PROCEDURE == "beta-binomial-mixture-cs"
    assert d["decision"] == "undecided"  # still running: None is reported as undecided
    assert (d["lower_bound"], d["upper_bound"]) == (st.lower, st.upper)
    assert d["prior"] == {"a": a, "b": b} and d["checks"] == 1 and d["max_missions"] == 10**6
    assert "≥ 0.95" in d["guarantee"] and "≤ 0.05" in d["guarantee"]
    done = st
    while not done.done:
        done = update(done, 50, 50)
    assert done.as_dict()["decision"] == "certified"


def test_start_and_update_validation() -> None:
    for conf in (0.0, 1.0, 1.5):
        with pytest.raises(ValueError, match="confidence must lie in"):
            start(0.9, conf, 10)
    with pytest.raises(ValueError, match="max_missions must be"):
        start(0.9, 0.99, 0)
    with pytest.raises(ValueError, match="threshold in"):
        start(0.0, 0.99, 10)
    st = update(start(0.9, 0.99, 100), 0, 10)  # zero successes is a valid chunk
    assert st.successes == 0 and st.missions == 10
    with pytest.raises(ValueError, match="successes ≤ missions"):
        update(start(0.9, 0.99, 10), -1, 10)


def test_sequential_certificate_reports_the_state() -> None:
    from umpc_cli.core.verification.mwps import sequential_certificate
    from umpc_cli.errors import BadInputError

    for chunk_successes, decision in [(50, "certified"), (45, "refuted"), (495, "undecided")]:
        st = start(0.99, 0.99, 1000)
        while not st.done:
            st = update(st, chunk_successes, 50 if chunk_successes < 100 else 500)
        c = sequential_certificate(st)
        assert (c.missions, c.successes, c.confidence, c.threshold) == (
            st.missions, st.successes, 0.99, 0.99)
        assert c.estimate == st.successes / st.missions
        assert (c.lower_bound, c.upper_bound) == (st.lower, st.upper)
        assert c.decision == decision == st.decision
        assert c.certified == (decision == "certified")
        assert c.procedure == PROCEDURE and c.guarantee == st.as_dict()["guarantee"]
    with pytest.raises(BadInputError, match="saw no missions"):
        sequential_certificate(start(0.9, 0.99, 10))
    one = sequential_certificate(update(start(0.9, 0.99, 1), 1, 1))  # one mission is enough
    assert one.missions == 1 and one.decision == "undecided"
    from dataclasses import replace

    at_q = sequential_certificate(replace(start(0.9, 0.99, 10), missions=5, successes=5,
                                          lower=0.9, upper=1.0, decision="certified"))
    assert at_q.certified and at_q.decision == "certified"  # lower = threshold certifies


def test_prior_has_its_mean_at_the_threshold() -> None:
    """Beta(a, b) with a = q·b/(1 − q): mean a/(a + b) = q; b = 1 by default."""
    for q in (0.5, 0.9, 0.99, 0.999):
        a, b = prior_for(q)
        assert b == 1.0 and a == pytest.approx(q / (1 - q), rel=1e-12)
        assert a / (a + b) == pytest.approx(q, rel=1e-12)
        a3, b3 = prior_for(q, b=3.0)
        assert b3 == 3.0 and a3 / (a3 + b3) == pytest.approx(q, rel=1e-12)


@settings(max_examples=300, deadline=None, derandomize=True)
@given(hs.integers(1, 40), hs.floats(0.0, 1.0), hs.floats(0.05, 0.95),
       hs.floats(0.01, 0.9), hs.floats(0.2, 20.0), hs.floats(0.2, 20.0))
def test_rejects_agrees_with_bounds_for_any_prior(t: int, frac: float, q: float, alpha: float,
                                                 a: float, b: float) -> None:
    """From one mission on, any prior and level: certified ⟺ L ≥ q, refuted ⟺ U < q."""
    s = int(round(frac * t))
    lo, hi = cs_bounds(s, t, alpha, a, b)
    if min(abs(lo - q), abs(hi - q)) < 1e-9:
        return  # q on the interval's end: the two computations may round apart
    c, r = rejects(s, t - s, q, alpha, a, b)
    assert bool(c) == (lo >= q) and bool(r) == (hi < q)


def test_bounds_at_a_hundred_million_missions() -> None:
    """One failure in 10⁸ under the q = 0.99 prior: M_t(p) < 1/α all the way to 1 − ε_mach,
    so U = 1 (no root to find); symmetrically one success gives L = 0."""
    a, b = prior_for(0.99)
    lo, hi = cs_bounds(10**8 - 1, 10**8, 0.01, a, b)
    assert lo < 1 - 1e-8 and hi == 1.0
    lo, hi = cs_bounds(1, 10**8, 0.01, b, a)
    assert lo == 0.0 and hi > 1e-8


def test_one_mission_can_decide_at_a_low_level() -> None:
    """t = 1, one success, Beta(9, 1), α = 0.7: M(p) = B(10, 1)/(B(9, 1) p) = 0.9/p, so
    C_1 = {p > 0.9·0.7 = 0.63} and q = 0.6 is rejected on the low side (certified)."""
    lo, hi = cs_bounds(1, 1, 0.7, 9.0, 1.0)
    assert lo == pytest.approx(0.63, abs=1e-12) and hi == 1.0
    c, r = rejects(1, 0, 0.6, 0.7, 9.0, 1.0)
    assert bool(c) and not bool(r)
    c, r = rejects(0, 1, 0.4, 0.7, 1.0, 9.0)  # the mirror image: refuted
    assert not bool(c) and bool(r)
