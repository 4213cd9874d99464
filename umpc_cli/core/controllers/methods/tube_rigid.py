"""Online problem of ``tube-rigid`` ([13]): ``x − z₀ ∈ S``, stage rows
``c_iᵀz_k + d_iᵀv_k ≤ 1 − h(S, η_i)``, terminal ``z_N ∈ Z_f``, cost (3.26)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.parametric import ParametricQP, stack, stage_shift
from umpc_cli.core.controllers.tube import FreeInitialState, full_cost, prediction_of, stage_block
from umpc_cli.core.synthesis.registry import Design

if TYPE_CHECKING:
    from umpc_cli.core.controllers.tracking import TrackingController


def build_qp(design: Design) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP of [13] in ``d = (z₀, c)``, parameter ``p = x``."""
    pred = prediction_of(design)
    n, N = pred.n, pred.N
    Hf = full_cost(design, pred)
    nd = Hf.shape[0]
    S, Z_f = design.sets["S"], design.sets["Z_f"]
    hS = design.tightening["h_S"]
    st = stage_block(design, pred)
    blocks = [(np.hstack([-S.A, np.zeros((S.n_facets, nd - n))]), S.b, S.A)]  # S_A(x − z₀) ≤ S_b
    blocks += [(st[k], 1.0 - hS, np.zeros((hS.size, n))) for k in range(N)]
    blocks.append((Z_f.A @ np.hstack([pred.Phi[N], pred.Gamma[N]]), Z_f.b,
                   np.zeros((Z_f.n_facets, n))))
    G, h, G_p = stack(*blocks)
    return ParametricQP(2 * Hf, np.zeros((nd, n)), G, h, G_p, stage_shift(blocks, 1, N)), Hf


class TubeRigid(FreeInitialState):
    """Rigid tube MPC of Mayne, Seron and Raković (2005)."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)


def controller(design: Design) -> TubeRigid | TrackingController:
    """The regulator, or MPC for tracking when the problem has a reference."""
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import TrackingController

        return TrackingController(design)
    return TubeRigid(design)


register_controller("tube-rigid")(controller)
