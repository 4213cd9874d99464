"""Online problem of ``tube-chisci`` ([11]): ``z₀ = x``, cost ``Σ c_kᵀΨc_k`` with
``Ψ = R + BᵀPB`` (c_k = μ_k, the control offset), stage rows tightened by ``f_(k,i)``,
terminal ``r_iᵀz_N ≤ 1 − g_i``."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.parametric import ParametricQP, stack, stage_shift
from umpc_cli.core.controllers.tube import FixedInitialState, prediction_of, stage_block
from umpc_cli.core.synthesis.registry import Design

if TYPE_CHECKING:
    from umpc_cli.core.controllers.tracking import ChisciTracking


def build_qp(design: Design) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP of [11] in ``d = c``, parameter ``p = x = z₀``."""
    p = design.problem
    pred = prediction_of(design)
    n, N, m = pred.n, pred.N, pred.m
    Psi = p.R + p.B.T @ design.P @ p.B
    Hc = np.kron(np.eye(N), Psi)
    r = design.sets["X_f"].A
    f, g = design.tightening["f"], design.tightening["g"]
    st = stage_block(design, pred)
    blocks = [(st[k][:, n:], 1.0 - f[k], st[k][:, :n]) for k in range(N)]
    blocks.append((r @ pred.Gamma[N], 1.0 - g, r @ pred.Phi[N]))
    G, h, G_p = stack(*blocks)
    shift = stage_shift(blocks, 0, N)
    Hf = np.zeros((n + N * m,) * 2)
    Hf[n:, n:] = Hc  # the value J_N(μ) = Σ μᵀΨμ (thesis §3.5.1)
    return ParametricQP(2 * Hc, np.zeros((N * m, n)), G, h, G_p, shift), Hf


class TubeChisci(FixedInitialState):
    """Chisci–Rossiter–Zappa tube MPC, u = Kx + μ₀."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)


def controller(design: Design) -> TubeChisci | ChisciTracking:
    """The regulator, or MPC for tracking when the problem has a reference."""
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import ChisciTracking

        return ChisciTracking(design)
    return TubeChisci(design)


register_controller("tube-chisci")(controller)
