"""Online problem of ``tube-tvcs``: the QP (3.24) with cost (3.26) and law (3.34).

With ``s̄_k = A_Kᵏ(x − z₀)`` eliminated and ``v_k = K z_k + c_k``, the stage rows (3.24d)
read ``η_iᵀ(A_Kᵏx + Γ_k c) + d_iᵀc_k ≤ 1 − f_(k,i)`` (z₀ cancels: the predicted state
``z_k + s̄_k`` does not depend on the split), the terminal rows (3.24e)
``r_iᵀ(A_Kᴺx + Γ_N c) ≤ 1 − g_i``, and (3.24c) ``r_iᵀ(x − z₀) ≤ 1``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.parametric import ParametricQP, stack, stage_shift
from umpc_cli.core.controllers.tube import FreeInitialState, full_cost, prediction_of, stage_block
from umpc_cli.core.synthesis.registry import Design

if TYPE_CHECKING:
    from umpc_cli.core.controllers.tracking import TVCSTracking


def build_qp(design: Design) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP (3.24)/(3.26) in ``d = (z₀, c)``, parameter ``p = x``."""
    pred = prediction_of(design)
    n, N = pred.n, pred.N
    Hf = full_cost(design, pred)
    eta = design.data["eta"]
    r = design.sets["X_f"].A
    f, g = design.tightening["f"], design.tightening["g"]
    st = stage_block(design, pred)
    nd = Hf.shape[0]
    blocks = [(np.hstack([-r, np.zeros((r.shape[0], nd - n))]), np.ones(r.shape[0]), r)]  # (3.24c)
    for k in range(N):
        AKk = pred.Phi[k]
        Gk = st[k] - np.hstack([eta @ AKk, np.zeros((eta.shape[0], nd - n))])
        blocks.append((Gk, 1.0 - f[k], eta @ AKk))
    term = np.hstack([np.zeros((r.shape[0], n)), r @ pred.Gamma[N]])
    blocks.append((term, 1.0 - g, r @ pred.Phi[N]))
    G, h, G_p = stack(*blocks)
    return ParametricQP(2 * Hf, np.zeros((nd, n)), G, h, G_p, stage_shift(blocks, 1, N)), Hf


class TubeTVCS(FreeInitialState):
    """Tube MPC with time-varying cross-sections, κ_N(x) = v₀⁰ + K(x − z₀⁰) (3.34)."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)


def controller(design: Design) -> TubeTVCS | TVCSTracking:
    """The regulator, or MPC for tracking when the problem has a reference."""
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import TVCSTracking

        return TVCSTracking(design)
    return TubeTVCS(design)


register_controller("tube-tvcs")(controller)
