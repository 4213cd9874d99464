"""Batched QPs with fixed matrices and many right-hand sides, every answer KKT-verified.

Used where one step of many Monte Carlo missions poses the same QP with different vectors
(the shrinking-horizon scenario QP (7.26) of ``smpc-mwps``): most instances are solved by
the unconstrained minimizer or by a guessed active set (one linear solve per active-set
pattern, vectorized over the instances sharing it); each candidate is accepted only if it
is primal feasible and its multipliers are nonnegative (stationarity and complementarity
hold by construction). The rest go to :class:`~umpc_cli.core.solvers.qp.DenseQP`.
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import Tolerances

_OPT = SolveStatus.OPTIMAL.code


class BatchQP:
    """``min ½xᵀHx + gᵀx s.t. G x ≤ u`` (H ≻ 0) for R pairs ``(g, u)`` at once.

    Candidates, each verified by the KKT conditions (primal feasibility within
    ``tol.feasibility``, multipliers ≥ 0; stationarity and complementarity hold by
    construction): the unconstrained minimizer, then the equality-constrained solution of a
    guessed active set (the previous step's, shifted; then the rows the unconstrained
    minimizer violates), grouped by pattern. Unverified instances go to :class:`DenseQP`
    (proxsuite, KKT-checked, fallbacks), whose status is final.
    """

    def __init__(self, H: np.ndarray, G: np.ndarray, tol: Tolerances) -> None:
        self.H2 = H
        self.Hinv = np.linalg.inv(self.H2)
        self.G = G
        self.tol = tol
        self.dense = DenseQP(self.H2, np.zeros((0, self.H2.shape[0])), self.G, tol=tol)
        self.counts = {"unconstrained": 0, "active_set_guess": 0, "dense": 0}

    def _verify(self, X: np.ndarray, Z: np.ndarray, U: np.ndarray, g: np.ndarray) -> np.ndarray:
        slack = X @ self.G.T - U
        primal = np.all(slack <= self.tol.feasibility * (1.0 + np.abs(U)), axis=1)
        dual = np.all(Z >= -self.tol.optimality * (1.0 + np.abs(g).max(axis=1, keepdims=True)),
                      axis=1)
        return primal & dual

    def _try(self, idx: np.ndarray, act: np.ndarray, g: np.ndarray, U: np.ndarray,
             X: np.ndarray, A: np.ndarray, done: np.ndarray) -> None:
        keys = np.packbits(act, axis=1)
        _, inv = np.unique(keys, axis=0, return_inverse=True)
        for grp in range(int(inv.max(initial=-1)) + 1):
            mem = idx[inv.ravel() == grp]
            a = act[np.flatnonzero(inv.ravel() == grp)[0]]
            if not a.any() or a.sum() > self.H2.shape[0]:
                continue
            Ga = self.G[a]
            S = Ga @ self.Hinv @ Ga.T
            if np.linalg.cond(S) > 1e12:
                continue
            rhs = U[mem][:, a] + g[mem] @ (Ga @ self.Hinv).T
            Za = -np.linalg.solve(S, rhs.T).T
            Xa = -(g[mem] + Za @ Ga) @ self.Hinv
            Z = np.zeros((mem.size, self.G.shape[0]))
            Z[:, a] = Za
            ok = self._verify(Xa, Z, U[mem], g[mem])
            good = mem[ok]
            X[good], A[good], done[good] = Xa[ok], a, True

    def solve(self, g: np.ndarray, U: np.ndarray, guess: np.ndarray | None
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """``(X, status codes, active rows, fallbacks)``; X rows NaN where not optimal."""
        R, nr = U.shape
        X = -g @ self.Hinv
        A = np.zeros((R, nr), dtype=bool)
        status = np.full(R, _OPT, dtype=np.int8)
        viol = X @ self.G.T - U > self.tol.feasibility * (1.0 + np.abs(U))
        done = ~viol.any(axis=1)
        self.counts["unconstrained"] += int(done.sum())
        for source in (guess, viol):
            idx = np.flatnonzero(~done)
            if idx.size and source is not None:
                before = int(done.sum())
                self._try(idx, source[idx], g, U, X, A, done)
                self.counts["active_set_guess"] += int(done.sum()) - before
        fallbacks = 0
        empty, lo = np.zeros(0), np.full(nr, -np.inf)
        todo = np.flatnonzero(~done)
        while todo.size:  # solve one, then try its active set on the others
            i, todo = todo[0], todo[1:]
            self.counts["dense"] += 1
            res = self.dense.solve(g[i], empty, lo, U[i])
            fallbacks += res.fallbacks
            status[i] = res.status.code
            if not res.ok:
                X[i] = np.nan
                continue
            X[i], A[i], done[i] = res.x, res.z > 0, True
            # the active set's closed form replaces the iterative answer where it verifies:
            # proxsuite's last bits vary with memory alignment, this formula's do not
            self._try(np.array([i]), A[i][None, :], g, U, X, A, done)
            if todo.size:
                before = int(done.sum())
                self._try(todo, np.broadcast_to(A[i], (todo.size, nr)), g, U, X, A, done)
                self.counts["active_set_guess"] += int(done.sum()) - before
                todo = todo[~done[todo]]
        return X, status, A, fallbacks
