"""Online part of ``smpc-prs`` (thesis ch. 5, reconstructed; ``docs/smpc_prs.md``).

The QP of papers.md §1.3 in the condensed form of the tube controllers (``v_k = K z_k +
c_k``, ``s̄_k = A_Kᵏ(x − z₀)`` eliminated, so the predicted state is ``A_Kᵏx + Γ_k c``):

* ``x − z₀ ∈ S = X_f``;
* state rows ``f_iᵀ(A_Kᵏx + Γ_k c) ≤ b_i − α_(k,i)`` for k = 1..N (k − 1 steps worst case,
  the last one through the probabilistic reachable set R_p);
* hard input rows ``g_jᵀ(K(A_Kᵏx + Γ_k c) + c_k) ≤ b_j − β_(k,j)`` for k = 0..N−1;
* terminal rows ``r_lᵀ(A_Kᴺx + Γ_N c) ≤ b_l − γ_l``; cost (3.26) on (z, v).

Only vectors change per step; Monte Carlo runs share the exact critical-region cache of
:class:`~umpc_cli.core.controllers.parametric.ParametricController`. Law:
``u = v₀⁰ + K(x − z₀⁰) = c₀ + Kx``; a QP that is not solved is recorded and ``u = Kx``.
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.parametric import ParametricQP, stack, stage_shift
from umpc_cli.core.controllers.tube import (
    FreeInitialState,
    full_cost,
    prediction_of,
    prs_blocks,
)
from umpc_cli.core.synthesis.registry import Design


def build_qp(design: Design) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP in ``d = (z₀, c)``, parameter ``p = x``."""
    pred = prediction_of(design)
    Hf = full_cost(design, pred)
    blocks = prs_blocks(design, pred, Hf.shape[0])
    G, h, G_p = stack(*blocks)
    n = pred.n
    return (ParametricQP(2 * Hf, np.zeros((Hf.shape[0], n)), G, h, G_p,
                         stage_shift(blocks, 1, pred.N)), Hf)


class SMPCPRS(FreeInitialState):
    """Stochastic MPC with a probabilistic reachable set and z₀ free (reconstruction)."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)


def controller(design: Design):  # noqa: ANN201 - SMPCPRS | PRSTracking
    """The regulator, or MPC for tracking with a reference (the terminal rows on Ω_λ)."""
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import PRSTracking

        return PRSTracking(design)
    return SMPCPRS(design)


register_controller("smpc-prs")(controller)
