"""Online problem of ``tube-mayne-langson`` ([12]): ``z₀ = z₁*`` (the previous optimal
nominal one step ahead; ``z₀ = x₀`` at the first step), stage rows tightened by
``h(S, η_i)``, terminal ``z_N ∈ Z_f``, cost (3.26) with z₀ fixed."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.parametric import ParametricQP, stack
from umpc_cli.core.controllers.tube import (
    FixedInitialState,
    full_cost,
    prediction_of,
    split_cost,
    stage_block,
)
from umpc_cli.core.synthesis.registry import Design


def build_qp(design: Design) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP of [12] in ``d = c``, parameter ``p = z₀``."""
    pred = prediction_of(design)
    n, N = pred.n, pred.N
    Hf = full_cost(design, pred)
    H, F = split_cost(Hf, n)
    Z_f, hS = design.sets["Z_f"], design.tightening["h_S"]
    st = stage_block(design, pred)
    blocks = [(st[k][:, n:], 1.0 - hS, st[k][:, :n]) for k in range(N)]
    blocks.append((Z_f.A @ pred.Gamma[N], Z_f.b, Z_f.A @ pred.Phi[N]))
    G, h, G_p = stack(*blocks)
    return ParametricQP(H, F, G, h, G_p), Hf


class TubeMayneLangson(FixedInitialState):
    """Mayne–Langson tube MPC: the nominal system runs on its own predictions."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)
        self.A_K = design.problem.A + design.problem.B @ design.K
        self.B = design.problem.B

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001
        super().reset(X0, rngs)
        self.z0 = np.array(X0, dtype=float, copy=True)

    def parameters(self, X: np.ndarray) -> np.ndarray:
        return self.z0

    def remember(self, idx: np.ndarray, Z0: np.ndarray, C: np.ndarray) -> None:
        self.z0[idx] = Z0 @ self.A_K.T + C[:, : self.m] @ self.B.T


register_controller("tube-mayne-langson")(TubeMayneLangson)
