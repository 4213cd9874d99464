"""Anytime-valid sequential certificate of MWPS ≥ q (``--missions auto``).

Robbins' beta-binomial mixture confidence sequence for a Bernoulli proportion p
(Robbins 1970; Howard, Ramdas, McAuliffe & Sekhon 2021, "Time-uniform, nonparametric,
nonasymptotic confidence sequences", Ann. Statist. 49(2), §3 and Prop. 6). After t missions
with S successes and F = t − S failures, for every candidate p

    M_t(p) = B(a + S, b + F) / (B(a, b) · p^S (1 − p)^F)

is the likelihood ratio of the Beta(a, b) mixture against p: a nonnegative martingale with
mean 1 under p, so by Ville's inequality P_p(∃t : M_t(p) ≥ 1/α) ≤ α. Hence

    C_t = {p : M_t(p) < 1/α}

covers the true p at *every* t simultaneously with probability ≥ 1 − α, whatever the
(data-dependent) time at which one stops. ``log M_t`` is convex in p with its minimum
at the estimate S/t, where it is ≤ 0 < log(1/α), so C_t is an interval [L_t, U_t]; running
intersections ``max L``, ``min U`` keep the guarantee.

Decision after each check: **certified** when L ≥ q (P(certified | p < q) ≤ α),
**refuted** when U < q (P(refuted | p ≥ q) ≤ α), **undecided** when the mission budget is
spent first. The prior Beta(q/(1−q)·b, b), b = 1, has its mean at the threshold: it puts the
mixture's mass where the decision is made, measured (``benchmarks/certify.py``) to need on
average 1.88–1.91× the missions of a fixed-n Clopper–Pearson run of the oracle's size
(:func:`~umpc_cli.core.verification.mwps.missions_needed`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

PROCEDURE = "beta-binomial-mixture-cs"
_TINY, _EPS, _XTOL = 1e-300, float(np.finfo(float).eps), 1e-14
DECISIONS = ("certified", "refuted", "undecided")


def log_mixture_martingale(successes, failures, p, a: float, b: float):  # noqa: ANN001, ANN201
    """``log M_t(p)`` of the Beta(a, b) mixture (vectorized over its arguments)."""
    from scipy import special  # loaded on use: keeps `umpc design` start-up light

    s = np.asarray(successes, dtype=float)
    f = np.asarray(failures, dtype=float)
    p = np.asarray(p, dtype=float)
    return (special.betaln(a + s, b + f) - special.betaln(a, b)
            - special.xlogy(s, p) - special.xlog1py(f, -p))


def prior_for(threshold: float, b: float = 1.0) -> tuple[float, float]:
    """The mixing prior Beta(a, b) with mean ``threshold`` (a = q·b/(1 − q))."""
    if not 0.0 < threshold < 1.0:
        raise ValueError("the sequential certificate needs a threshold in (0, 1)")
    return threshold * b / (1.0 - threshold), b


def cs_bounds(successes: int, missions: int, alpha: float, a: float, b: float
              ) -> tuple[float, float]:
    """``[L_t, U_t]`` = the confidence-sequence interval {p : M_t(p) < 1/α} at one time.

    Roots of the convex ``log M_t(p) − log(1/α)`` on each side of the estimate S/t, where
    it is negative; the ends are 0 (no success) and 1 (no failure). Each root is moved
    outward by the root finder's tolerance, so the interval errs on the wide (safe) side.
    """
    if missions == 0:
        return 0.0, 1.0
    from scipy import optimize

    s, f = int(successes), int(missions - successes)
    level = math.log(1.0 / alpha)

    def g(p: float) -> float:
        return float(log_mixture_martingale(s, f, p, a, b)) - level

    phat = s / missions
    lo, hi = 0.0, 1.0
    if s > 0 and g(_TINY) > 0.0:
        lo = max(0.0, optimize.brentq(g, _TINY, phat, xtol=_XTOL) - 2 * _XTOL)
    if f > 0 and g(1.0 - _EPS) > 0.0:
        hi = min(1.0, optimize.brentq(g, phat, 1.0 - _EPS, xtol=_XTOL) + 2 * _XTOL)
    return lo, hi


def rejects(successes, failures, threshold: float, alpha: float, a: float,  # noqa: ANN001
            b: float):  # noqa: ANN201
    """``(certified, refuted)`` at one time, vectorized: q outside C_t on the low / high
    side. Equivalent to ``L_t ≥ q`` / ``U_t < q`` (convexity), without root finding."""
    s = np.asarray(successes, dtype=float)
    f = np.asarray(failures, dtype=float)
    out = log_mixture_martingale(s, f, threshold, a, b) >= math.log(1.0 / alpha)
    phat = s / np.maximum(s + f, 1.0)
    return out & (phat > threshold), out & (phat < threshold)


@dataclass(frozen=True, slots=True)
class SequentialState:
    """The sequential certificate after the missions seen so far (pure, immutable).

    ``lower``/``upper`` are the running intersection of the confidence sequence, and
    ``decision`` is None while undecided and the budget ``max_missions`` is not spent.
    """

    threshold: float
    confidence: float
    max_missions: int
    a: float
    b: float
    missions: int = 0
    successes: int = 0
    lower: float = 0.0
    upper: float = 1.0
    checks: int = 0
    decision: str | None = None

    @property
    def alpha(self) -> float:
        return 1.0 - self.confidence

    @property
    def done(self) -> bool:
        return self.decision is not None

    def as_dict(self) -> dict:
        """The procedure and its error guarantee, for certificate.json."""
        return {
            "procedure": PROCEDURE,
            "decision": self.decision or "undecided",
            "lower_bound": self.lower, "upper_bound": self.upper,
            "prior": {"a": self.a, "b": self.b},
            "checks": self.checks, "max_missions": self.max_missions,
            "guarantee": (
                f"time-uniform: with probability ≥ {self.confidence:g} the MWPS lies in "
                f"[lower_bound, upper_bound] at every check simultaneously (Ville's "
                f"inequality), so P(certified | MWPS < threshold) ≤ {self.alpha:.3g} and "
                f"P(refuted | MWPS ≥ threshold) ≤ {self.alpha:.3g} whenever it stops"),
        }


def start(threshold: float, confidence: float, max_missions: int) -> SequentialState:
    """A fresh sequential certificate of MWPS ≥ threshold at level ``confidence``."""
    if not 0.0 < confidence < 1.0:
        raise ValueError("confidence must lie in (0, 1)")
    if max_missions < 1:
        raise ValueError("max_missions must be ≥ 1")
    a, b = prior_for(threshold)
    return SequentialState(float(threshold), float(confidence), int(max_missions), a, b)


def update(state: SequentialState, successes: int, missions: int) -> SequentialState:
    """The state after one more chunk of ``missions`` missions with ``successes`` successes
    (chunks in mission order); decides once L ≥ q, U < q, or the budget is spent."""
    if state.done:
        return state
    if not 0 <= successes <= missions:
        raise ValueError(f"need 0 ≤ successes ≤ missions, got {successes}, {missions}")
    n, s = state.missions + int(missions), state.successes + int(successes)
    lo, hi = cs_bounds(s, n, state.alpha, state.a, state.b)
    lower, upper = max(state.lower, lo), min(state.upper, hi)
    decision = ("certified" if lower >= state.threshold else
                "refuted" if upper < state.threshold else
                "undecided" if n >= state.max_missions else None)
    return replace(state, missions=n, successes=s, lower=lower, upper=upper,
                   checks=state.checks + 1, decision=decision)


def check_size(threshold: float, *, largest: int = 2000, smallest: int = 10) -> int:
    """Missions per check: ⌈1/(2(1 − q))⌉ (≈ 1/20 of the missions the certificate needs
    when the MWPS lies halfway between q and 1), clipped to [smallest, largest]."""
    return int(min(largest, max(smallest, math.ceil(0.5 / (1.0 - threshold) - 1e-9))))
