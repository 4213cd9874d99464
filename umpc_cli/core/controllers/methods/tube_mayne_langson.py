"""Online problem of ``tube-mayne-langson`` ([12]): ``z₀ = z₁*`` (the previous optimal
nominal one step ahead; ``z₀ = x₀`` at the first step), stage rows tightened by
``h(S, η_i)``, terminal ``z_N ∈ Z_f``, cost (3.26) with z₀ fixed."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.tube import FixedInitialState, fixed_start_qp
from umpc_cli.core.synthesis.registry import Design

if TYPE_CHECKING:
    from umpc_cli.core.controllers.tracking import MayneLangsonTracking


class TubeMayneLangson(FixedInitialState):
    """Mayne–Langson tube MPC: the nominal system runs on its own predictions."""

    has_plan = False  # z₀ = z₁* of the previous step, not a function of x alone

    def __init__(self, design: Design) -> None:
        qp, self.Hf = fixed_start_qp(design, 1.0 - design.tightening["h_S"], design.sets["Z_f"])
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


def controller(design: Design) -> TubeMayneLangson | MayneLangsonTracking:
    """The regulator, or MPC for tracking when the problem has a reference."""
    if "tracking" in design.data:
        from umpc_cli.core.controllers.tracking import MayneLangsonTracking

        return MayneLangsonTracking(design)
    return TubeMayneLangson(design)


register_controller("tube-mayne-langson")(controller)
