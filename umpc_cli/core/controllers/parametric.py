"""Online problems of the form ``min ½dᵀHd + (F p)ᵀd s.t. G d ≤ h − G_p p``, built once.

``p`` is the parameter of the step (the measured state x, or a nominal state z₀). Per step
only the vectors ``F p`` and ``h − G_p p`` change. Steps are solved for all runs at once:

1. parameters inside a cached critical region (:mod:`umpc_cli.core.solvers.explicit`) get
   their exact, KKT-certified optimizer by matrix products, vectorized across runs;
2. the others go to one :class:`DenseQP` (proxsuite, answers KKT-checked, fallbacks
   counted), and the active set of each accepted answer becomes a cached region.
"""

from __future__ import annotations

import time
from abc import abstractmethod
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.controllers.base import Controller, StepResult
from umpc_cli.core.solvers.explicit import RegionCache, active_set
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design

_OPTIMAL = SolveStatus.OPTIMAL.code
_SIZE_KEYS = ("variables", "equalities", "inequalities")


@dataclass(frozen=True, eq=False)
class ParametricQP:
    """``min ½dᵀHd + (F p)ᵀd  s.t.  G d ≤ h − G_p p``."""

    H: np.ndarray
    F: np.ndarray
    G: np.ndarray
    h: np.ndarray
    G_p: np.ndarray
    shift: np.ndarray | None = None  # row i ↦ its row one step later (−1: none)

    @property
    def size(self) -> dict[str, int]:
        """Variables / equalities / inequalities actually solved online."""
        return {"variables": self.H.shape[0], "equalities": 0, "inequalities": self.G.shape[0]}


def stack(*blocks: tuple[np.ndarray, np.ndarray, np.ndarray]) -> tuple[np.ndarray, ...]:
    """Stack ``(G, h, G_p)`` blocks (each 2-D/1-D/2-D) into one inequality system."""
    G = np.vstack([b[0] for b in blocks])
    h = np.concatenate([b[1] for b in blocks])
    G_p = np.vstack([b[2] for b in blocks])
    return G, h, G_p


def stage_shift(blocks: list[tuple[np.ndarray, np.ndarray, np.ndarray]], first: int, N: int
                ) -> np.ndarray:
    """Row map of a one-step time shift: rows of stage block k ≥ 1 (blocks ``first ..
    first+N−1``) move to stage k − 1, stage 0 rows disappear (−1), other blocks stay.

    Applied to the active set of step t's optimizer it guesses step t+1's active set (the
    shifted plan of Theorem 3.2), which is tried as a critical region before any solver.
    """
    sizes = [b[0].shape[0] for b in blocks]
    starts = np.concatenate([[0], np.cumsum(sizes)])
    out = np.arange(starts[-1])
    for k in range(N):
        rows = np.arange(starts[first + k], starts[first + k + 1])
        out[rows] = -1 if k == 0 else rows - (starts[first + k] - starts[first + k - 1])
    return out


class ParametricController(Controller):
    """Solves one :class:`ParametricQP` per run and step; subclasses map states to ``p``.

    ``u = c₀ + K x`` for every method written with ``v_k = K z_k + c_k``: the law (3.34)
    ``κ_N(x) = v₀⁰ + K(x − z₀⁰)`` with ``v₀ = K z₀ + c₀``. If a step's QP is infeasible
    (or every solver fails), the status is recorded and the fallback ``u = Kx`` applied.
    """

    use_regions = True

    def __init__(self, design: Design, qp: ParametricQP) -> None:
        super().__init__(design)
        self.qp = qp
        nd = qp.H.shape[0]
        self.solver = DenseQP(qp.H, np.zeros((0, nd)), qp.G, tol=design.problem.tolerances)
        self.cache = RegionCache(qp.H, qp.F, qp.G, qp.h, qp.G_p)
        self._b = np.zeros(0)
        self._l = np.full(qp.G.shape[0], -np.inf)
        self.K = design.K
        self.m = design.problem.m
        self.hint: list = []

    @abstractmethod
    def parameters(self, X: np.ndarray) -> np.ndarray:
        """QP parameters ``p`` of all runs (rows) at states ``X``."""

    @abstractmethod
    def decode(self, D: np.ndarray, P: np.ndarray, X: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(Z₀, C, V_N⁰)`` per run from the optimal decision vectors (rows of D)."""

    def remember(self, idx: np.ndarray, Z0: np.ndarray, C: np.ndarray) -> None:
        """Hook for methods with memory (the previous nominal plan) of runs ``idx``."""

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001 - Sequence of Generators
        self.runs = len(X0)
        self.hint = [None] * len(X0)

    def solve_qp(self, p: np.ndarray):  # noqa: ANN201 - QPResult
        """Solve the step's QP at parameter p with the checked solver chain."""
        qp = self.qp
        return self.solver.solve(qp.F @ p, self._b, self._l, qp.h - qp.G_p @ p)

    def step(self, k: int, X: np.ndarray) -> StepResult:
        R = X.shape[0]
        t0 = time.perf_counter()
        P = self.parameters(X)
        if R == 1 and self.use_regions:
            fast = self._single_hit(P, X, t0)
            if fast is not None:
                return fast
        times = np.zeros(R)
        previous = list(self.hint)
        if self.use_regions:
            D, found = self.cache.lookup(P, self.hint)
            self.hint = found
        else:
            D, found = np.full((R, self.qp.H.shape[0]), np.nan), [None] * R
        hit = np.array([f is not None for f in found], dtype=bool)
        times[hit] = (time.perf_counter() - t0) / max(1, int(hit.sum()))
        status = np.full(R, _OPTIMAL, dtype=np.int8)
        fallbacks = 0
        todo = list(np.flatnonzero(~hit))
        while todo:
            i = todo.pop(0)
            t = time.perf_counter()
            if self.use_regions and self._shifted_guess(i, previous[i], P, D):
                todo = self._serve(self.hint[i], P, D, todo)
                times[i] = time.perf_counter() - t
                continue
            res = self.solve_qp(P[i])
            status[i] = res.status.code
            fallbacks += res.fallbacks
            if res.status is SolveStatus.OPTIMAL:
                D[i] = res.x
                if self.use_regions:
                    todo = self._spread(i, res, P, D, todo)
            times[i] = time.perf_counter() - t
        ok = status == _OPTIMAL
        U = X @ self.K.T  # fallback u = Kx where the QP failed
        Z = np.full(X.shape, np.nan)
        value = np.full(R, np.nan)
        if ok.any():
            Z0, C, V = self.decode(D[ok], P[ok], X[ok])
            U[ok] += C[:, : self.m]
            Z[ok] = Z0
            value[ok] = V
            self.remember(np.flatnonzero(ok), Z0, C)
        return StepResult(U, Z, status, value, times, fallbacks)

    def _single_hit(self, P: np.ndarray, X: np.ndarray, t0: float) -> StepResult | None:
        """One run whose previous region still holds: the common case of a lone closed loop
        (the same answer as :meth:`RegionCache.lookup`, without its batch bookkeeping)."""
        key = self.hint[0] if self.hint else None
        reg = self.cache.regions.get(key) if key is not None else None
        if reg is None or not reg.inside(P, self.cache.feas_tol, self.cache.dual_tol)[0]:
            return None
        self.cache.hits += 1
        D = reg.solution(P)
        Z0, C, V = self.decode(D, P, X)
        self.remember(np.zeros(1, dtype=int), Z0, C)
        U = X @ self.K.T + C[:, : self.m]
        return StepResult(U, Z0, np.full(1, _OPTIMAL, dtype=np.int8), V,
                          np.full(1, time.perf_counter() - t0), 0)

    def exact(self, res, p: np.ndarray) -> np.ndarray:  # noqa: ANN001 - QPResult
        """An optimal answer at p as its critical region's formula (free of the iterative
        solver's last-digit noise, which can differ between processes), else as solved."""
        if not self.use_regions:
            return res.x
        slack = self.qp.G @ res.x - (self.qp.h - self.qp.G_p @ p)
        reg = self.cache.add(active_set(res.z, slack), p, res.x)
        return res.x if reg is None else reg.solution(p[None, :])[0]

    def _spread(self, i: int, res, P: np.ndarray, D: np.ndarray, todo: list) -> list:  # noqa: ANN001
        """Cache the region of run i's answer and serve the waiting runs that lie in it."""
        slack = self.qp.G @ res.x - (self.qp.h - self.qp.G_p @ P[i])
        key = active_set(res.z, slack)
        reg = self.cache.add(key, P[i], res.x)
        if reg is None:
            return todo
        self.hint[i] = key
        D[i] = reg.solution(P[i][None, :])[0]  # the region's formula: history-independent
        return self._serve(key, P, D, todo)

    def _shifted_guess(self, i: int, key, P: np.ndarray, D: np.ndarray) -> bool:  # noqa: ANN001
        """Try run i's previous active set, shifted one step, as a critical region."""
        if key is None or self.qp.shift is None:
            return False
        guess = tuple(sorted(int(j) for j in self.qp.shift[list(key)] if j >= 0))
        reg = self.cache.candidate(guess, P[i])
        if reg is None:
            return False
        D[i] = reg.solution(P[i][None, :])[0]
        self.hint[i] = guess
        self.cache.hits += 1
        self.cache.misses -= 1
        return True

    def _serve(self, key, P: np.ndarray, D: np.ndarray, todo: list) -> list:  # noqa: ANN001
        """Serve the waiting runs whose parameters lie in region ``key``."""
        if not todo:
            return todo
        reg = self.cache.regions[key]
        idx = np.asarray(todo)
        inside = reg.inside(P[idx], self.cache.feas_tol, self.cache.dual_tol)
        for j in idx[inside]:
            self.hint[j] = key
        D[idx[inside]] = reg.solution(P[idx[inside]])
        self.cache.hits += int(inside.sum())
        self.cache.misses -= int(inside.sum())
        return [int(j) for j in idx[~inside]]

    @property
    def stats(self) -> dict:
        """Solver counters plus region-cache hits."""
        s = dict(self.solver.stats)
        s["region_cache"] = {"hits": self.cache.hits, "misses": self.cache.misses,
                             "regions": len(self.cache.regions)}
        s["qp_size_solved"] = self.qp.size
        return s

    def chunk_stats(self) -> dict[str, np.ndarray]:
        """The counters of :attr:`stats` (``qp_size_solved`` apart), flattened."""
        s = self.stats
        s.pop("qp_size_solved")
        out = {"qp_size_solved": np.array([self.qp.size[k] for k in _SIZE_KEYS])}
        for key, value in s.items():
            if isinstance(value, dict):
                out.update({f"{key}.{k}": np.array(v) for k, v in value.items()})
            else:
                out[key] = np.array(value)
        return out

    @classmethod
    def merge_stats(cls, parts: list[dict[str, np.ndarray]]) -> dict:
        """Counters summed over chunks (regions: as many as the chunks' caches built)."""
        if not parts:
            return {}
        keys = sorted({k for p in parts for k in p} - {"qp_size_solved"})
        out: dict = {}
        for key in keys:
            total = int(sum(int(p[key]) for p in parts if key in p))
            head, _, tail = key.partition(".")
            if tail:
                out.setdefault(head, {})[tail] = total
            else:
                out[key] = total
        out["qp_size_solved"] = dict(zip(_SIZE_KEYS, (int(v) for v in parts[0]["qp_size_solved"]),
                                         strict=True))
        return out
