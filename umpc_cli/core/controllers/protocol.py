"""The controller interface (Controller, StepResult) and the applied input u ∈ U, below the
registry of :mod:`umpc_cli.core.controllers.base` (which re-exports them), so that wrappers
such as the rate lift need not import the registry that builds them."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.sets.polytope import axis_bounds

if TYPE_CHECKING:
    from umpc_cli.core.synthesis.registry import Design


@dataclass(frozen=True, slots=True)
class StepResult:
    """Outcome of one closed-loop step for ``R`` runs at once.

    ``u``: applied inputs ``(R, m)``; ``z``: the nominal state ``z_0`` chosen at this step
    ``(R, n)`` (``None`` where the method has none); ``status``: ``SolveStatus.code`` per
    run; ``value``: the optimal value ``V_N⁰(x)`` per run (NaN if none); ``solve_time_s``:
    wall time of the online problem and its checks, per run (or per shared solve);
    ``fallbacks``: how many re-solves the rejected answers needed.
    """

    u: np.ndarray
    z: np.ndarray | None
    status: np.ndarray
    value: np.ndarray
    solve_time_s: np.ndarray
    fallbacks: int = 0


class Controller(ABC):
    """A closed-loop policy built once from a :class:`Design`.

    ``reset`` starts ``R`` runs from states ``X0`` with one ``numpy.random.Generator`` per
    run (for methods that sample online, e.g. MWPS estimates or randomized DP policies;
    per-run streams keep results independent of how runs are chunked); ``step(k, X)``
    returns the inputs at time k. Controllers with memory (previous nominal plans,
    shrinking horizons) keep it per run. An infeasible online problem is a status in the
    result, never an exception; the applied input then follows the method's fallback.
    """

    def __init__(self, design: Design) -> None:
        self.design = design

    @abstractmethod
    def reset(self, X0: np.ndarray, rngs: list[np.random.Generator]) -> None:
        """Start ``len(X0)`` runs; ``rngs[i]`` is run i's own stream."""

    @abstractmethod
    def step(self, k: int, X: np.ndarray) -> StepResult:
        """Inputs for the states ``X`` (shape ``(R, n)``) at time ``k``."""

    #: True when reusing this controller for another chunk gives that chunk bitwise the same
    #: results as a fresh controller (no cache whose contents change the numbers).
    chunk_independent = False

    def forget_stats(self) -> None:
        """Drop the per-run records kept for ``stats`` (a controller reused for chunks whose
        statistics are not wanted keeps no memory of them); default: nothing kept."""
        return None

    def chunk_stats(self) -> dict[str, np.ndarray]:
        """What :meth:`merge_stats` needs of the runs this controller made, as flat named
        arrays (stored with a Monte Carlo chunk, so chunks computed by different controllers
        or processes report the same statistics as one controller would); default none."""
        return {}

    @classmethod
    def merge_stats(cls, parts: list[dict[str, np.ndarray]]) -> dict:
        """The controller statistics of several chunks' :meth:`chunk_stats`, in chunk order."""
        return {}


INPUT_ROUNDING = 1e-9
"""Largest excess of an input over a bound of a box U, relative to ``1 + |bound|``, that is
rounding: the online law puts u on the bound when that constraint is active, and the tube
algebra returns it up to rounding (measured ≤ 4.3e-13 on AC9, 2.2e-14 on Ex. 3.1 under
vertex disturbances). :func:`applied_input` puts such an input on the bound."""


def input_box(U) -> tuple[np.ndarray, np.ndarray] | None:  # noqa: ANN001 - HPolytope | None
    """``(lower, upper)`` of U when every row of U is ``±c·e_i`` (c > 0), else ``None``."""
    if U is None or U.A.size == 0:
        return None
    return axis_bounds(U)


def applied_input(u: np.ndarray, box: tuple[np.ndarray, np.ndarray] | None) -> np.ndarray:
    """The input applied to the plant: ``u`` with each component outside the box U by at
    most :data:`INPUT_ROUNDING` put on the bound, so that ``u ∈ U`` holds exactly (the
    simulations count a violation on any excess, with no tolerance); a larger excess is
    left as it is, and counted."""
    if box is None:
        return u
    lo, hi = box
    with np.errstate(invalid="ignore"):
        up = (u > hi) & (u <= hi + INPUT_ROUNDING * (1.0 + np.abs(hi)))
        down = (u < lo) & (u >= lo - INPUT_ROUNDING * (1.0 + np.abs(lo)))
    if not (up.any() or down.any()):
        return u
    hi_, lo_ = np.broadcast_to(hi, u.shape), np.broadcast_to(lo, u.shape)
    return np.where(up, hi_, np.where(down, lo_, u))
