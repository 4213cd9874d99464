"""Online part of ``smpc-ppi`` (thesis ch. 4, Algorithm 1).

The OCP (4.24) depends on the nominal state ``z_k`` only, and ``z`` evolves without
disturbance (4.29): runs that start from the same ``x₀`` share one nominal trajectory, so
one QP per step serves all of them. Runs are grouped by their initial state; within a
group the real inputs are ``u = v + K(x − z)`` (4.6)–(4.7), vectorized.

Initialization (Algorithm 1): ``z₀ = x₀`` (so ``x₀ − z₀ = 0 ∈ R_x``), as in §4.5.

Fallback if the QP of a step is not solved (infeasible, or every solver rejected): the
status is recorded and the previous plan is shifted, ``v = v_{1|k−1}`` with the tail
``K_f z_{N|k−1}`` appended (the candidate of the recursive-feasibility proof). With no
previous plan (a step-0 failure: ``z₀ ∉ 𝕏_N``) the terminal law ``v = K_f z`` is applied.
"""

from __future__ import annotations

import time

import numpy as np

from umpc_cli.core.controllers.base import Controller, StepResult, register_controller
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.methods.smpc_ppi import NominalOCP
from umpc_cli.core.synthesis.registry import Design


class SMPCPPIController(Controller):
    """Algorithm 1 for R runs: one nominal QP per group of runs and step."""

    def __init__(self, design: Design) -> None:
        super().__init__(design)
        p = design.problem
        self.ocp: NominalOCP = design.data["ocp"]
        self.solver = self.ocp.qp(p)
        self.A, self.B = p.A, p.B
        self.K, self.K_f = design.K, design.K_f
        self.A_Kf = p.A + p.B @ design.K_f

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001 - Sequence of Generators
        """Group runs by x₀; each group's nominal starts at ``z₀ = x₀``."""
        X0 = np.atleast_2d(np.asarray(X0, dtype=float))
        self.z, self.group = np.unique(X0, axis=0, return_inverse=True)
        self.group = self.group.ravel()
        self.plans: list[tuple[np.ndarray, np.ndarray] | None] = [None] * len(self.z)

    def _shifted(self, g: int) -> np.ndarray | None:
        """Shift group g's plan by one step; returns the new ``v_0`` (or None)."""
        plan = self.plans[g]
        if plan is None:
            return None
        zs, vs = plan
        tail_v = (self.K_f @ zs[-1])[None]
        tail_z = (self.A_Kf @ zs[-1])[None]
        self.plans[g] = (np.vstack([zs[1:], tail_z]), np.vstack([vs[1:], tail_v]))
        return self.plans[g][1][0]

    def step(self, k: int, X: np.ndarray) -> StepResult:
        """Solve (4.24) at each group's ``z_k``; apply ``u = v₀⁰ + K(x − z_k)``."""
        G = len(self.z)
        v = np.empty((G, self.B.shape[1]))
        g_status = np.empty(G, dtype=np.int8)
        g_value = np.full(G, np.nan)
        g_time = np.empty(G)
        fallbacks = 0
        for g in range(G):
            t = time.perf_counter()
            res = self.ocp.solve(self.solver, self.z[g])
            fallbacks += res.fallbacks
            g_status[g] = res.status.code
            if res.status is SolveStatus.OPTIMAL:
                zs, vs = self.ocp.split(res.x)
                self.plans[g] = (zs, vs)
                v[g] = vs[0]
                g_value[g] = res.value
            else:
                v0 = self._shifted(g)
                v[g] = v0 if v0 is not None else self.K_f @ self.z[g]
            g_time[g] = time.perf_counter() - t
        z_now = self.z[self.group]
        U = v[self.group] + (np.asarray(X, dtype=float) - z_now) @ self.K.T
        self.z = self.z @ self.A.T + v @ self.B.T  # (4.29), no disturbance
        return StepResult(U, z_now, g_status[self.group], g_value[self.group],
                          g_time[self.group], fallbacks)


def controller(design: Design):  # noqa: ANN201 - SMPCPPIController | PPITracking
    """Algorithm 1, or MPC for tracking on the nominal system with a reference."""
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import PPITracking

        return PPITracking(design)
    return SMPCPPIController(design)


register_controller("smpc-ppi")(controller)
