"""Exact binomial confidence bounds (Clopper–Pearson) for Monte Carlo rates.

The quantile ``Beta⁻¹(q; a, b)`` is ``scipy.special.betaincinv(a, b, q)`` — the function
``scipy.stats.beta.ppf`` evaluates (bitwise equal on 4942 (q, k, n) cases up to n = 10⁶),
without importing ``scipy.stats`` (1-4 s of every ``simulate`` under load); it loads
inside the functions that use it, so commands that never compute a bound start fast.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Interval:
    """A rate estimate ``k/n`` with an exact confidence interval ``[lower, upper]``."""

    k: int
    n: int
    estimate: float
    lower: float
    upper: float
    confidence: float


def clopper_pearson(k: int, n: int, confidence: float = 0.99) -> Interval:
    """Exact two-sided Clopper–Pearson interval for a binomial proportion.

    ``lower = Beta⁻¹(α/2; k, n−k+1)`` and ``upper = Beta⁻¹(1−α/2; k+1, n−k)`` with
    ``α = 1 − confidence`` (0 and 1 at the ends ``k = 0`` and ``k = n``).
    """
    from scipy.special import betaincinv

    if n <= 0:
        raise ValueError("clopper_pearson needs n ≥ 1")
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, a / 2))
    hi = 1.0 if k == n else float(betaincinv(k + 1, n - k, 1 - a / 2))
    return Interval(int(k), int(n), k / n, lo, hi, confidence)


def clopper_pearson_lower(k: int, n: int, confidence: float = 0.99) -> float:
    """Exact one-sided lower confidence bound: ``P(p ≥ bound) ≥ confidence``.

    ``Beta⁻¹(1 − confidence; k, n − k + 1)``, and 0 for ``k = 0``.
    """
    from scipy.special import betaincinv

    if n <= 0:
        raise ValueError("clopper_pearson_lower needs n ≥ 1")
    if k == 0:
        return 0.0
    return float(betaincinv(k, n - k + 1, 1.0 - confidence))


def clopper_pearson_upper(k: int, n: int, confidence: float = 0.99) -> float:
    """Exact one-sided upper confidence bound: ``P(p ≤ bound) ≥ confidence``.

    ``Beta⁻¹(confidence; k + 1, n − k)``, and 1 for ``k = n``.
    """
    if n <= 0:
        raise ValueError("clopper_pearson_upper needs n ≥ 1")
    from scipy.special import betaincinv

    if k == n:
        return 1.0
    return float(betaincinv(k + 1, n - k, confidence))


def clopper_pearson_vec(k: np.ndarray, n: int, confidence: float = 0.99
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Two-sided intervals for many counts at once (per-step violation rates)."""
    from scipy.special import betaincinv

    k = np.asarray(k, dtype=float)
    a = 1.0 - confidence
    with np.errstate(invalid="ignore"):
        lo = np.where(k > 0, betaincinv(np.maximum(k, 1), n - k + 1, a / 2), 0.0)
        hi = np.where(k < n, betaincinv(k + 1, np.maximum(n - k, 1), 1 - a / 2), 1.0)
    return lo, hi
