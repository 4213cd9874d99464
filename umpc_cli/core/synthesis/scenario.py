"""Scenario-approach sample sizes and the scenario tightening of thesis §7.5.2.

Sample sizes (ε = 1 − S_k, d_k decision variables, confidence 1 − β):

* (7.25), the thesis's explicit bound: ``N_k ≥ (2/ε)(ln(1/β) + d_k)``;
* the exact Campi–Garatti (2008) bound: the smallest N with
  ``B(N, ε, d) = Σ_{i=0}^{d−1} C(N, i) εⁱ (1−ε)^{N−i} ≤ β`` (a binomial CDF, computed in
  log space with ``scipy.stats.binom.logcdf``);
* the sum as printed before (7.25), ``Σ_{n=1}^{d} …`` (wrong index range, papers.md §5),
  kept only to document the slip.

Tightening: for N samples of the zero-start error process ẽ_{τ+1} = A_K ẽ_τ + w_τ,
``𝓘_(τ,j) = max_i [C ẽ_τ⁽ⁱ⁾]_j + c_j`` (the row-wise maxima of H⁽ⁱ⁾ in (7.24)), so that
(7.24) for all samples is equivalent to ``𝓘 + 𝒞 s̄ ≤ 0``.
"""

from __future__ import annotations

import math

import numpy as np

D_K_READINGS = ("inputs", "states-and-inputs")
SAMPLE_BOUNDS = ("thesis", "campi-garatti")


def d_k(length: int, k: int, n: int, m: int, reading: str = "inputs") -> int:
    """Number of decision variables d_k of the QP (7.26) at time k (papers.md §9).

    ``inputs``: the free inputs ā_k..ā_{N̄−1}, ``(N̄ − k)·m`` (default);
    ``states-and-inputs``: also the nominal states s̄_{k+1..N̄}, ``(N̄ − k)(n + m)``.
    """
    if reading == "inputs":
        return (length - k) * m
    if reading == "states-and-inputs":
        return (length - k) * (n + m)
    raise ValueError(f"unknown d_k reading {reading!r}; known: {', '.join(D_K_READINGS)}")


def sample_size_thesis(eps: float, beta: float, d: int) -> int:
    """Explicit sample size (7.25): ``⌈(2/ε)(ln(1/β) + d)⌉``."""
    _check(eps, beta, d)
    return math.ceil((2.0 / eps) * (math.log(1.0 / beta) + d))


def campi_garatti_tail(N: int, eps: float, d: int) -> float:
    """``B(N, ε, d) = Σ_{i=0}^{d−1} C(N, i) εⁱ (1−ε)^{N−i}`` (Campi & Garatti 2008)."""
    if d <= 0:
        return 0.0
    from scipy import stats  # ~0.7 s to import: only the methods that draw scenarios pay it

    return float(np.exp(stats.binom.logcdf(d - 1, N, eps)))


def thesis_printed_sum(N: int, eps: float, d: int) -> float:
    """The sum printed before (7.25), ``Σ_{n=1}^{d} C(N, n) εⁿ (1−ε)^{N−n}`` (a slip)."""
    from scipy import stats

    return float(stats.binom.cdf(d, N, eps) - stats.binom.pmf(0, N, eps))


def _smallest_n(pred, lo: int, hi: int) -> int:
    """Smallest N in [lo, hi] with pred(N) true, for pred monotone (false … true)."""
    while not pred(hi):
        lo, hi = hi, 2 * hi
    while lo < hi:
        mid = (lo + hi) // 2
        if pred(mid):
            hi = mid
        else:
            lo = mid + 1
    return lo


def sample_size_campi_garatti(eps: float, beta: float, d: int) -> int:
    """Exact sample size: the smallest N with ``B(N, ε, d) ≤ β`` (B decreases in N)."""
    _check(eps, beta, d)
    return _smallest_n(lambda N: campi_garatti_tail(N, eps, d) <= beta, d,
                       sample_size_thesis(eps, beta, d))


def sample_size_printed_sum(eps: float, beta: float, d: int) -> int:
    """Smallest N ≥ d with the printed (wrong-index) sum ≤ β, for comparison only."""
    _check(eps, beta, d)
    return _smallest_n(lambda N: thesis_printed_sum(N, eps, d) <= beta, d,
                       sample_size_thesis(eps, beta, d))


def sample_size(eps: float, beta: float, d: int, bound: str = "thesis") -> int:
    """N_k under the chosen bound: ``thesis`` = (7.25), ``campi-garatti`` = exact."""
    if bound == "thesis":
        return sample_size_thesis(eps, beta, d)
    if bound == "campi-garatti":
        return sample_size_campi_garatti(eps, beta, d)
    raise ValueError(f"unknown sample bound {bound!r}; known: {', '.join(SAMPLE_BOUNDS)}")


def sample_size_table(eps: np.ndarray, beta: float, d: int, bound: str, cap: int) -> np.ndarray:
    """N_k for many ε at once (ε ≤ 0 maps to ``cap``); cached per distinct ε."""
    eps = np.asarray(eps, dtype=float)
    out = np.empty(eps.shape, dtype=np.int64)
    for e in np.unique(eps):
        out[eps == e] = cap if e <= 0 else min(cap, sample_size(float(e), beta, d, bound))
    return out


def _check(eps: float, beta: float, d: int) -> None:
    if not 0.0 < eps <= 1.0:
        raise ValueError(f"ε = 1 − S_k must lie in (0, 1], got {eps}")
    if not 0.0 < beta < 1.0:
        raise ValueError(f"β must lie in (0, 1), got {beta}")
    if d < 0:
        raise ValueError(f"d must be ≥ 0, got {d}")


# --- the error process and the tightening ---------------------------------------------


def error_map(A_K: np.ndarray, L: int) -> np.ndarray:
    """𝒜 of (7.23): ``(ẽ_1, …, ẽ_L) = 𝒜 (w_0, …, w_{L−1})`` for ẽ_0 = 0, shape (Ln, Ln)."""
    n = A_K.shape[0]
    powers = [np.eye(n)]
    for _ in range(L - 1):
        powers.append(A_K @ powers[-1])
    G = np.zeros((L * n, L * n))
    for tau in range(L):  # ẽ_{tau+1} = Σ_{l ≤ tau} A_K^{tau−l} w_l
        for l in range(tau + 1):
            G[tau * n:(tau + 1) * n, l * n:(l + 1) * n] = powers[tau - l]
    return G


def error_samples(W: np.ndarray, G: np.ndarray) -> np.ndarray:
    """Error trajectories ẽ_{1..L} (N, L, n) from disturbance samples W (N, L, n)."""
    N, L, n = W.shape
    return (W.reshape(N, L * n) @ G.T).reshape(N, L, n)


def project(E: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``C ẽ`` for every sample and offset: (N, L, n) → (N, L, n_c), one 2-D product."""
    N, L, n = E.shape
    return (E.reshape(N * L, n) @ C.T).reshape(N, L, C.shape[0])


def scenario_tightening(E: np.ndarray, C: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``𝓘_(τ,j) = max_i C_j ẽ_τ⁽ⁱ⁾ + c_j``, shape (L, n_c): the maxima of H⁽ⁱ⁾ in (7.24)."""
    return project(E, C).max(axis=0) + c


def prefix_tightening(E: np.ndarray, C: np.ndarray, c: np.ndarray) -> np.ndarray:
    """𝓘 for every prefix of the sample list: ``out[N−1]`` uses samples 1..N, (N, L, n_c)."""
    return np.maximum.accumulate(project(E, C), axis=0) + c


# --- Monte Carlo estimate of the remaining MWPS (7.22) ----------------------------------


def remaining_safe(Hs: np.ndarray, slack: np.ndarray) -> np.ndarray:
    """Which rollouts stay safe: ``Hs[j, τ, r] ≤ slack[τ, r]`` for all (τ, r), shape (M,).

    ``Hs = C ẽ`` of M zero-start error rollouts (M, L, n_c); ``slack`` the room the
    previous plan leaves, ``−c − C(s̄_{k+τ}^{k−1} + A_K^τ e_k)`` (feedback reading).
    """
    return np.all(Hs <= slack, axis=(1, 2))


class SortedPool:
    """One pool of rollouts ``Hs`` (M, L, n_c) tested against many missions' slacks.

    Each column (τ, r) is sorted once; a mission's violators in a column are a tail of
    that order (one ``searchsorted``), and the failures are the distinct samples in the
    union of those tails. Exact (same counts as :func:`remaining_safe`) and cheap when
    violations are rare; missions with many violators are tested directly.
    """

    def __init__(self, Hs: np.ndarray, direct_above: float = 0.25) -> None:
        self.M = Hs.shape[0]
        self.Hs = Hs
        cols = np.ascontiguousarray(Hs.reshape(self.M, -1).T)  # (Q, M): rows sort fast
        self.order = np.argsort(cols, axis=1, kind="stable")
        self.sorted = np.take_along_axis(cols, self.order, axis=1)
        self.direct_above = direct_above

    def failures(self, slack: np.ndarray) -> np.ndarray:
        """Number of rollouts violating some row, per mission; ``slack`` (R, L, n_c)."""
        R = slack.shape[0]
        S = slack.reshape(R, -1)
        Q = S.shape[1]
        pos = np.empty((R, Q), dtype=np.int64)
        for q in range(Q):
            pos[:, q] = np.searchsorted(self.sorted[q], S[:, q], side="right")
        cnt = self.M - pos
        heavy = cnt.sum(axis=1) > self.direct_above * self.M
        out = np.zeros(R, dtype=np.int64)
        for i in np.flatnonzero(heavy):
            out[i] = self.M - int(remaining_safe(self.Hs, slack[i]).sum())
        light = ~heavy
        c = np.where(light[:, None], cnt, 0).ravel()
        total = int(c.sum())
        if total:
            rows = np.repeat(np.arange(R * Q), c)
            start = np.repeat(np.cumsum(c) - c, c)
            offs = np.arange(total) - start + pos.ravel()[rows]
            sample = self.order[rows % Q, offs]
            keys = np.unique((rows // Q) * self.M + sample)
            out += np.bincount(keys // self.M, minlength=R)
        return out
