"""Online problem of ``nominal`` MPC (2.3): ``z₀ = x``, untightened constraints, terminal
set ``X_f`` (maximal PI set of ``A_K``), cost (3.26)."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.tube import FixedInitialState, fixed_start_qp
from umpc_cli.core.synthesis.registry import Design


class NominalMPC(FixedInitialState):
    """Certainty-equivalent MPC."""

    def __init__(self, design: Design) -> None:
        rows = design.data["Y"].n_rows
        qp, self.Hf = fixed_start_qp(design, np.ones(rows), design.sets["X_f"])
        super().__init__(design, qp)


register_controller("nominal")(NominalMPC)
