"""Online part of ``smpc-prs`` (thesis ch. 5, reconstructed; ``docs/smpc_prs.md``).

The measured state x enters the constraints (``x − z_0 ∈ X_f`` and ``s̄_k = A_Kᵏ(x − z_0)``),
so every run solves its own QP at every step. One :class:`DenseQP` object serves all of
them (built once; only the upper bounds ``u₀ − G x`` change). It is cold-started
(equality-constrained initial guess): consecutive solves belong to different runs, where
proxsuite's warm start from the previous result misreports infeasibility (papers.md §9).

Law: ``u = v₀⁰ + K(x − z₀⁰)``. Fallback when a QP is not solved: the status is recorded
and the run's previous plan is shifted (the recursive-feasibility candidate
``z' = (z_1, …, A_K z_N)``, ``v' = (v_1, …, K z_N)``); with no plan yet, ``u = Kx``.
"""

from __future__ import annotations

import time

import numpy as np

from umpc_cli.core.controllers.base import Controller, StepResult, register_controller
from umpc_cli.core.solvers.status import SolveStatus
from umpc_cli.core.synthesis.methods.smpc_prs import PRSOCP
from umpc_cli.core.synthesis.registry import Design


class SMPCPRSController(Controller):
    """One QP per run and step; per-run plans kept for the fallback."""

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        self.ocp: PRSOCP = design.data["ocp"]
        self.solver = self.ocp.qp(design.problem)
        self.K = design.K

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001 - Sequence of Generators
        R = len(X0)
        self.plans = np.full((R, self.ocp.H.shape[0]), np.nan)
        self.has_plan = np.zeros(R, dtype=bool)

    def step(self, k: int, X: np.ndarray) -> StepResult:
        """Solve the QP at each run's x; apply ``u = v₀⁰ + K(x − z₀⁰)``."""
        X = np.asarray(X, dtype=float)
        R, n = X.shape
        ocp = self.ocp
        U = np.empty((R, ocp.m))
        Z = np.empty((R, n))
        status = np.empty(R, dtype=np.int8)
        value = np.full(R, np.nan)
        times = np.empty(R)
        fallbacks = 0
        for i in range(R):
            t = time.perf_counter()
            res = ocp.solve(self.solver, X[i])
            fallbacks += res.fallbacks
            status[i] = res.status.code
            if res.status is SolveStatus.OPTIMAL:
                y = res.x
                value[i] = res.value
            elif self.has_plan[i]:
                y = ocp.shifted(self.plans[i])
            else:
                y = None
            if y is None:
                U[i] = self.K @ X[i]
                Z[i] = np.nan
            else:
                self.plans[i] = y
                self.has_plan[i] = True
                z0, v0 = y[:n], y[(ocp.N + 1) * n:(ocp.N + 1) * n + ocp.m]
                U[i] = v0 + self.K @ (X[i] - z0)
                Z[i] = z0
            times[i] = time.perf_counter() - t
        return StepResult(U, Z, status, value, times, fallbacks)


register_controller("smpc-prs")(SMPCPRSController)
