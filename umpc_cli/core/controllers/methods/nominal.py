"""Online problem of ``nominal`` MPC (2.3): ``z₀ = x``, untightened constraints, terminal
set ``X_f`` (maximal PI set of ``A_K``), cost (3.26)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.tube import FixedInitialState, fixed_start_qp
from umpc_cli.core.synthesis.registry import Design

if TYPE_CHECKING:
    from umpc_cli.core.controllers.tracking import NominalTracking


class NominalMPC(FixedInitialState):
    """Certainty-equivalent MPC."""

    def __init__(self, design: Design) -> None:
        rows = design.data["Y"].n_rows
        qp, self.Hf = fixed_start_qp(design, np.ones(rows), design.sets["X_f"])
        super().__init__(design, qp)


def controller(design: Design) -> NominalMPC | NominalTracking:
    """The regulator, or MPC for tracking when the problem has a reference."""
    if "offset_free" in design.data:
        from umpc_cli.core.controllers.offset_free import OffsetFreeTracking

        return OffsetFreeTracking(design)
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import NominalTracking

        return NominalTracking(design)
    return NominalMPC(design)


register_controller("nominal")(controller)
