"""Online problem of ``nominal`` MPC (2.3): ``z₀ = x``, untightened constraints, terminal
set ``X_f`` (maximal PI set of ``A_K``), cost (3.26)."""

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
    """The condensed certainty-equivalent QP in ``d = c``, parameter ``p = x``."""
    pred = prediction_of(design)
    n, N = pred.n, pred.N
    Hf = full_cost(design, pred)
    H, F = split_cost(Hf, n)
    X_f = design.sets["X_f"]
    st = stage_block(design, pred)
    ones = np.ones(st.shape[1])
    blocks = [(st[k][:, n:], ones, st[k][:, :n]) for k in range(N)]
    blocks.append((X_f.A @ pred.Gamma[N], X_f.b, X_f.A @ pred.Phi[N]))
    G, h, G_p = stack(*blocks)
    return ParametricQP(H, F, G, h, G_p), Hf


class NominalMPC(FixedInitialState):
    """Certainty-equivalent MPC."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)


register_controller("nominal")(NominalMPC)
