"""Controller of ``mwcc-dp``: look up the gridded policy π_k(u | x, b) (thesis ch. 6).

Each run carries the flag ``b`` of the binary augmentation (papers.md §6): 1 at the start,
``b ← b·1_𝕊(x_k)`` for k ≥ 1 (exact membership in X, not cell-based). The input is the
policy at the nearest grid point (the Voronoi cell holding x) for stage k and flag b; at
k = 0 a run starting exactly at the design's x₀ uses the policy row computed from x₀
itself. Randomized rows (the LP policy randomizes at few (k, x) pairs) are sampled with the
run's own generator ``rngs[i]``; the ``mixture`` policy draws, once per mission with
``rngs[i]``, the feasible Lagrangian policy with probability ``p_up`` and the other bracket
otherwise ([40]). After the mission (k ≥ N) the stage N−1 policy is held and the value is
NaN. Nothing is solved online: every status is OPTIMAL; ``value`` is the policy's
cost-to-go at (k, cell, b).
"""

from __future__ import annotations

import time

import numpy as np

from umpc_cli.core.controllers.base import Controller, StepResult, register_controller
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.errors import BadInputError

POLICIES = ("lp", "lagrangian", "unconstrained", "mixture")


class MWCCDPController(Controller):
    """Table look-up of a grid policy; ``policy`` ∈ :data:`POLICIES` (default design's)."""

    def __init__(self, design: Design, policy: str | None = None) -> None:
        super().__init__(design)
        d = design.data
        name = policy or d.get("policy", "lp")
        if name not in POLICIES:
            raise BadInputError(f"--policy: unknown mwcc-dp policy {name!r}; "
                                f"known: {', '.join(POLICIES)}")
        self.name = name
        self.grid, self.inputs, self.x0, self.N, self.S = (
            d["grid"], d["inputs"], d["x0"], d["N"], d["S"])
        if name == "mixture":
            low = "mixture_low" if "mixture_low" in d["policies"] else "lagrangian"
            keys = ["lagrangian", low]
            self.p_up = float(d["p_up"])
        else:
            keys, self.p_up = [name], 1.0
        self.pols = [d["policies"][k] for k in keys]
        self.vals = [d["values"][k] for k in keys]

    def reset(self, X0: np.ndarray, rngs: list[np.random.Generator]) -> None:
        X0 = np.atleast_2d(np.asarray(X0, float))
        self.rngs = rngs
        self.b = np.ones(len(X0), dtype=bool)
        self.at_x0 = np.all(np.abs(X0 - self.x0) <= 1e-12 * (1 + np.abs(self.x0)), axis=1)
        if len(self.pols) > 1:
            self.which = np.array([0 if r.random() < self.p_up else 1 for r in rngs])
        else:
            self.which = np.zeros(len(X0), dtype=np.int64)

    def _sample(self, P: np.ndarray, runs: np.ndarray) -> np.ndarray:
        """Input indices from the rows of P; randomized rows drawn with each run's stream."""
        idx = np.argmax(P, axis=1)
        for j in np.flatnonzero(P.max(axis=1) < 1.0 - 1e-12):
            idx[j] = int(np.searchsorted(np.cumsum(P[j]), self.rngs[runs[j]].random() * P[j].sum(),
                                         side="right"))
        return np.minimum(idx, P.shape[1] - 1)

    def step(self, k: int, X: np.ndarray) -> StepResult:
        t0 = time.perf_counter()
        X = np.atleast_2d(np.asarray(X, float))
        R = len(X)
        if k >= 1:
            self.b &= self.S.contains(X, 1e-12)
        kk = min(k, self.N - 1)
        cell = self.grid.locate(X)
        u_idx = np.empty(R, dtype=np.int64)
        value = np.full(R, np.nan)
        for w, (pol, val) in enumerate(zip(self.pols, self.vals, strict=True)):
            sel = self.which == w
            f = np.flatnonzero(sel & ~self.b)
            u_idx[f] = pol.failed[kk, cell[f]]
            value[f] = val.C_failed[kk, cell[f]]
            s = np.flatnonzero(sel & self.b)
            P = pol.safe[kk, cell[s]]
            value[s] = val.C_safe[kk, cell[s]]
            if k == 0:
                at = self.at_x0[s]
                P[at] = pol.x0
                value[s[at]] = val.cost
            u_idx[s] = self._sample(P, s)
        if k >= self.N:
            value[:] = np.nan
        dt = time.perf_counter() - t0
        return StepResult(self.inputs.points[u_idx], None,
                          np.full(R, SolveStatus.OPTIMAL.code), value, np.full(R, dt / R))


@register_controller("mwcc-dp")
def build_mwcc_dp(design: Design) -> Controller:
    """The ``mwcc-dp`` controller with the policy named in ``design.data['policy']``."""
    return MWCCDPController(design)
