"""Mission-wide probability of safety (MWPS, (7.4)): from mission counts to a certificate.

The missions themselves are simulated by :mod:`umpc_cli.core.simulation.missions` (a
Monte Carlo estimate is a simulation); here are the verification primitives on their
outcomes. A mission succeeds when x₁..x_N̄ all lie in the safe set
(:func:`mission_outcomes`); :class:`MissionCounts` of chunks add up (:func:`combine`).
``certificate`` turns (successes, missions) into the exact one-sided Clopper–Pearson
bounds (a number of missions fixed in advance), ``sequential_certificate`` reports the
anytime-valid procedure of :mod:`.sequential` (``--missions auto``); ``stagewise`` reports
the per-stage probabilities and the bound (7.8).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.distributions import contains
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.verification.sequential import SequentialState
from umpc_cli.core.verification.stats import (
    clopper_pearson_lower,
    clopper_pearson_upper,
    clopper_pearson_vec,
)
from umpc_cli.errors import AssumptionError, BadInputError


@dataclass(frozen=True, eq=False)
class MissionCounts:
    """Counts of a set of missions: successes, and per stage t = 1..N̄ the number of
    missions with x_t in the safe set (``stage_safe``); ``chunk_successes`` per chunk.
    ``independent`` is False when the controller couples the missions of a batch."""

    missions: int
    successes: int
    stage_safe: np.ndarray
    chunk_successes: tuple[int, ...] = ()
    chunk_size: int = 0
    independent: bool = True

    @property
    def estimate(self) -> float:
        return self.successes / self.missions

    @property
    def stage_probabilities(self) -> np.ndarray:
        """P[s_t ∈ 𝕊 | s₀, π] per stage, estimated."""
        return self.stage_safe / self.missions


CLOPPER_PEARSON = "clopper-pearson"


@dataclass(frozen=True, slots=True)
class Certificate:
    """``lower_bound`` ≤ MWPS ≤ ``upper_bound``, each with probability ≥ ``confidence``;
    ``decision`` is "certified" (lower ≥ threshold), "refuted" (upper < threshold) or
    "undecided"; ``procedure`` names how the bounds were computed and ``guarantee`` says
    what they mean."""

    missions: int
    successes: int
    estimate: float
    confidence: float
    lower_bound: float
    threshold: float
    certified: bool
    upper_bound: float = 1.0
    decision: str = "undecided"
    procedure: str = CLOPPER_PEARSON
    guarantee: str = ""

    def as_dict(self) -> dict:
        return {"missions": self.missions, "successes": self.successes,
                "estimate": self.estimate, "confidence": self.confidence,
                "lower_bound": self.lower_bound, "upper_bound": self.upper_bound,
                "threshold": self.threshold, "certified": self.certified,
                "decision": self.decision, "procedure": self.procedure,
                "guarantee": self.guarantee}


def mission_outcomes(x: np.ndarray, safe_set: ConvexSet) -> tuple[np.ndarray, np.ndarray]:
    """``(success (R,), in_set (R, N̄))`` of trajectories x (R, N̄+1, n); x₀ is not tested."""
    R, T1, n = x.shape
    inside = contains(safe_set, x[:, 1:].reshape(-1, n)).reshape(R, T1 - 1)
    return inside.all(axis=1), inside


def combine(parts: Sequence[MissionCounts]) -> MissionCounts:
    """Counts of several chunks together (in chunk order)."""
    if not parts:
        raise BadInputError("no mission chunks to combine")
    return MissionCounts(
        sum(p.missions for p in parts), sum(p.successes for p in parts),
        np.sum([p.stage_safe for p in parts], axis=0),
        tuple(s for p in parts for s in p.chunk_successes), parts[0].chunk_size,
        all(p.independent for p in parts))


def certificate(successes: int, missions: int, confidence: float, threshold: float
                ) -> Certificate:
    """Exact one-sided Clopper–Pearson certificate of MWPS ≥ threshold (independent missions,
    their number fixed before the data): lower and upper bound each at ``confidence``."""
    if not 0 <= successes <= missions or missions < 1:
        raise BadInputError(f"need 0 ≤ successes ≤ missions, missions ≥ 1 "
                            f"(got {successes}, {missions})")
    if not 0.0 < confidence < 1.0:
        raise BadInputError(f"confidence must lie in (0, 1), got {confidence}")
    lo = clopper_pearson_lower(successes, missions, confidence)
    hi = clopper_pearson_upper(successes, missions, confidence)
    a = 1.0 - confidence
    return Certificate(
        missions, successes, successes / missions, confidence, lo, threshold, lo >= threshold,
        hi, _decision(lo, hi, threshold), CLOPPER_PEARSON,
        f"exact one-sided Clopper–Pearson for a number of missions fixed before the data: "
        f"P(MWPS ≥ lower_bound) ≥ {confidence:g} and P(MWPS ≤ upper_bound) ≥ {confidence:g}, "
        f"so P(certified | MWPS < threshold) ≤ {a:.3g}; valid only if the number of missions "
        "and the seed were not chosen after seeing missions of the same seed")


def sequential_certificate(state: SequentialState) -> Certificate:
    """The :class:`Certificate` of a finished (or budget-spent) sequential procedure."""
    if state.missions < 1:
        raise BadInputError("the sequential certificate saw no missions")
    d = state.as_dict()
    return Certificate(state.missions, state.successes, state.successes / state.missions,
                       state.confidence, state.lower, state.threshold,
                       state.lower >= state.threshold, state.upper,
                       _decision(state.lower, state.upper, state.threshold), d["procedure"],
                       d["guarantee"])


def _decision(lower: float, upper: float, threshold: float) -> str:
    return ("certified" if lower >= threshold else "refuted" if upper < threshold
            else "undecided")


def certify(counts: MissionCounts, confidence: float, threshold: float) -> Certificate:
    """:func:`certificate` of ``counts``, refused when the missions are not independent
    (:func:`require_independent`).

    Raises
    ------
    AssumptionError
        If the controller couples missions (e.g. smpc-mwps with shared sample pools): the
        binomial model behind Clopper–Pearson does not hold.
    """
    require_independent(counts)
    return certificate(counts.successes, counts.missions, confidence, threshold)


def require_independent(counts: MissionCounts) -> None:
    """Refuse counts of coupled missions: no binomial model, no certificate (exit 1)."""
    if not counts.independent:
        raise AssumptionError("missions of a batch share random sample pools, so they are "
                              "not independent and Clopper–Pearson does not apply; use "
                              "controller.mission.pools: per-mission",
                              check="independent missions")


def stagewise_level(S: float, N: int) -> float:
    """(7.8): the stage-wise level ``s ≥ (N−1)/N + S/N`` that Boole needs for MWPS ≥ S."""
    return (N - 1) / N + S / N


def stagewise(counts: MissionCounts, threshold: float, confidence: float = 0.99) -> dict:
    """Per-stage P[s_t ∈ 𝕊] with intervals, Boole's MWPS bound 1 − Σ(1 − p_t), and (7.8)."""
    p = counts.stage_probabilities
    lo, hi = clopper_pearson_vec(counts.stage_safe, counts.missions, confidence)
    N = p.size
    return {"stage_probabilities": p.tolist(), "stage_lower": np.asarray(lo).tolist(),
            "stage_upper": np.asarray(hi).tolist(),
            "boole_mwps_bound": float(1.0 - np.sum(1.0 - p)),
            "stagewise_level_needed": stagewise_level(threshold, N),
            "min_stage_probability": float(p.min(initial=1.0))}


def missions_needed(estimate: float, threshold: float, confidence: float,
                    max_missions: int = 10**12) -> int | None:
    """Smallest M whose one-sided Clopper–Pearson lower bound at the expected number of
    successes clears the threshold, ``Beta⁻¹(1 − confidence; e·M, (1 − e)·M + 1) ≥ threshold``
    with e = ``estimate`` (the bound of :func:`clopper_pearson_lower`, continuous in the
    count); None if ``estimate ≤ threshold`` or no M ≤ ``max_missions`` qualifies.

    At a fixed ratio e the bound increases with M, so doubling then bisection finds the
    smallest M. (A count rounded to an integer, ``round(e·M)``, makes the predicate jump up
    and down in M: a bisection then returns one of several crossings, in a check up to 1.7× the
    smallest, and the smallest is then a lucky rounding rather than a sample size.)

    The fixed-n Clopper–Pearson count an oracle knowing the MWPS would pick (the yardstick of
    ``benchmarks/certify.py``). Not a hint for a rerun: choosing M from missions of the same
    seed is data-dependent stopping and voids the fixed-n guarantee.
    """
    if estimate <= threshold:
        return None
    from scipy import stats

    def ok(M: int) -> bool:
        k = estimate * M
        return float(stats.beta.ppf(1.0 - confidence, k, M - k + 1.0)) >= threshold

    lo, hi = 1, 1  # not ok(M) for every M < lo; ok(hi) once the doubling stops
    while not ok(hi):
        if hi >= max_missions:
            return None
        lo, hi = hi + 1, min(2 * hi, max_missions)
    while lo < hi:
        mid = (lo + hi) // 2
        if ok(mid):
            hi = mid
        else:
            lo = mid + 1
    return hi
