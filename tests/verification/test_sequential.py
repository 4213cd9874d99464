"""The anytime-valid sequential certificate (beta-binomial mixture confidence sequence)."""

from __future__ import annotations

import math

import numpy as np
import pytest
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
