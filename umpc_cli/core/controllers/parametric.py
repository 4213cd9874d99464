"""Online problems of the form ``min ½dᵀHd + (F p)ᵀd s.t. G d ≤ h − G_p p``, built once.

``p`` is the parameter of the step (the measured state x, or a nominal state z₀); per step
only the vectors ``F p`` and ``h − G_p p`` change, so one :class:`DenseQP` object (proxsuite,
answers KKT-checked, fallbacks counted) serves every step of every run.
"""

from __future__ import annotations

import time
from abc import abstractmethod
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.controllers.base import Controller, StepResult
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.solvers.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design


@dataclass(frozen=True, eq=False)
class ParametricQP:
    """``min ½dᵀHd + (F p)ᵀd  s.t.  G d ≤ h − G_p p``."""

    H: np.ndarray
    F: np.ndarray
    G: np.ndarray
    h: np.ndarray
    G_p: np.ndarray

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


class ParametricController(Controller):
    """Solves one :class:`ParametricQP` per run and step; subclasses map states to ``p``.

    ``u = c₀ + K x`` for every method written with ``v_k = K z_k + c_k``: the law (3.34)
    ``κ_N(x) = v₀⁰ + K(x − z₀⁰)`` with ``v₀ = K z₀ + c₀``. If a step's QP is infeasible
    (or every solver fails), the status is recorded and the fallback ``u = Kx`` applied.
    """

    def __init__(self, design: Design, qp: ParametricQP) -> None:
        super().__init__(design)
        self.qp = qp
        nd = qp.H.shape[0]
        self.solver = DenseQP(qp.H, np.zeros((0, nd)), qp.G, tol=design.problem.tolerances)
        self._b = np.zeros(0)
        self._l = np.full(qp.G.shape[0], -np.inf)
        self.K = design.K
        self.m = design.problem.m

    @abstractmethod
    def parameter(self, i: int, x: np.ndarray) -> np.ndarray:
        """The QP parameter p of run i at state x."""

    @abstractmethod
    def decode(self, d: np.ndarray, p: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """``(z₀, c, V_N⁰)`` from the optimal d."""

    def remember(self, i: int, z0: np.ndarray, c: np.ndarray) -> None:
        """Hook for methods with memory (previous nominal plan)."""

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001 - Sequence of Generators
        self.runs = len(X0)

    def solve_one(self, x: np.ndarray, p: np.ndarray):  # noqa: ANN201 - QPResult
        """Solve the step's QP at parameter p."""
        qp = self.qp
        return self.solver.solve(qp.F @ p, self._b, self._l, qp.h - qp.G_p @ p)

    def step(self, k: int, X: np.ndarray) -> StepResult:
        R, n = X.shape
        U = np.empty((R, self.m))
        Z = np.full((R, n), np.nan)
        status = np.empty(R, dtype=np.int8)
        value = np.full(R, np.nan)
        times = np.empty(R)
        fallbacks = 0
        for i in range(R):
            t = time.perf_counter()
            x = X[i]
            p = self.parameter(i, x)
            res = self.solve_one(x, p)
            times[i] = time.perf_counter() - t
            status[i] = res.status.code
            fallbacks += res.fallbacks
            if res.status is SolveStatus.OPTIMAL:
                z0, c, V = self.decode(res.x, p, x)
                U[i] = c[: self.m] + self.K @ x
                Z[i] = z0
                value[i] = V
                self.remember(i, z0, c)
            else:
                U[i] = self.K @ x
        return StepResult(U, Z, status, value, times, fallbacks)
