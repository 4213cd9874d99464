"""The one status vocabulary of every LP and QP adapter (unknown native status → ERROR)."""

from __future__ import annotations

from enum import StrEnum


class SolveStatus(StrEnum):
    """Outcome of a solve, after our own checks of the returned point."""

    OPTIMAL = "optimal"  # solver said optimal and our KKT checks agree
    INACCURATE = "inaccurate"  # solver said optimal, our checks rejected the point
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    INFEASIBLE_OR_UNBOUNDED = "infeasible_or_unbounded"
    MAX_ITER = "max_iter"
    ERROR = "error"

    @property
    def code(self) -> int:
        """Small integer used in ``trajectories.npz`` (legend in ``simulation.json``)."""
        return list(SolveStatus).index(self)


STATUS_LEGEND = {s.code: s.value for s in SolveStatus}
