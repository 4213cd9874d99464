"""State and input grids for the mission-wide chance-constrained DP of chapter 6 (n ≤ 2).

The state grid is cell-centred: the grid box ``[lower, upper]`` (the safe set 𝕊 = X plus a
margin) is cut into ``shape[d]`` equal cells per axis and the grid points are the cell
centres, so the cells are the Voronoi cells of the points. The outermost cells are taken
unbounded (their Voronoi cells are), so mass leaving the grid box is *clamped* into the
boundary cells; that mass is reported as discretization error (see ``transitions``).

When 𝕊 is a box, the margin is rounded to a whole number of cells so that the faces of 𝕊
are cell faces: the safe event ``x ∈ 𝕊`` is then exactly a union of cells and the grid
introduces no error in it. For a general polytope the cells that straddle its boundary
are reported (``straddle``) and counted safe iff their centre is in 𝕊.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.sets.polytope import HPolytope, axis_bounds
from umpc_cli.errors import AssumptionError, BadInputError

_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class StateGrid:
    """Cell-centred tensor grid: flat index = ``np.ravel_multi_index`` (C order).

    Attributes
    ----------
    lower, upper:
        The grid box (𝕊's bounding box plus ``margin``).
    shape:
        Cells per axis.
    safe:
        ``(n_x,)`` cell counted in 𝕊 (centre in 𝕊).
    straddle:
        ``(n_x,)`` cell cut by the boundary of 𝕊 (never for a box 𝕊 aligned with the grid).
    margin:
        The effective margin per axis (rounded to whole cells when 𝕊 is a box).
    """

    lower: np.ndarray
    upper: np.ndarray
    shape: tuple[int, ...]
    safe: np.ndarray
    straddle: np.ndarray
    margin: np.ndarray
    S: HPolytope

    @property
    def dim(self) -> int:
        return len(self.shape)

    @property
    def n_x(self) -> int:
        return int(np.prod(self.shape))

    @property
    def h(self) -> np.ndarray:
        """Cell widths per axis."""
        return (self.upper - self.lower) / np.asarray(self.shape)

    def axis_points(self, d: int) -> np.ndarray:
        return self.lower[d] + (np.arange(self.shape[d]) + 0.5) * self.h[d]

    def axis_edges(self, d: int) -> np.ndarray:
        """The ``shape[d] + 1`` cell faces of axis d (the outer two bound the grid box)."""
        return self.lower[d] + np.arange(self.shape[d] + 1) * self.h[d]

    @property
    def points(self) -> np.ndarray:
        """All grid points, ``(n_x, n)``, in flat-index order."""
        axes = np.meshgrid(*(self.axis_points(d) for d in range(self.dim)), indexing="ij")
        return np.column_stack([a.ravel() for a in axes])

    def locate(self, X: np.ndarray) -> np.ndarray:
        """Flat index of the nearest grid point (the Voronoi cell) of each row of ``X``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        idx = np.floor((X - self.lower) / self.h).astype(np.int64)
        idx = np.clip(idx, 0, np.asarray(self.shape) - 1)
        return np.ravel_multi_index(tuple(idx.T), self.shape)

    def refine(self, r: int) -> StateGrid:
        """The same box with every cell cut into ``r`` per axis (cells nest in the coarse ones)."""
        shape = tuple(int(r * s) for s in self.shape)
        return _finish(self.S, self.lower, self.upper, shape, self.margin)


@dataclass(frozen=True, eq=False)
class InputGrid:
    """Tensor grid of inputs over a box U, endpoints included; ``points`` is ``(n_u, m)``."""

    points: np.ndarray
    shape: tuple[int, ...]

    @property
    def n_u(self) -> int:
        return self.points.shape[0]

    def nearest(self, U: np.ndarray) -> np.ndarray:
        """Index of the nearest input grid point of each row of ``U``."""
        U = np.atleast_2d(U)
        d = ((U[:, None, :] - self.points[None, :, :]) ** 2).sum(axis=2)
        return np.argmin(d, axis=1)


def box_bounds(P: HPolytope) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` if every row of P is ±(a multiple of) a unit vector and P is
    bounded, else None."""
    box = axis_bounds(P, _TOL)
    if box is None or not (np.all(np.isfinite(box[0])) and np.all(np.isfinite(box[1]))):
        return None
    return box


def bounding_box(P: HPolytope) -> tuple[np.ndarray, np.ndarray]:
    """Tight axis-aligned bounding box of a bounded polytope (support in ±eᵢ)."""
    n = P.dim
    h = P.support(np.vstack([np.eye(n), -np.eye(n)]))
    return -h[n:], h[:n]


def _per_axis(value: int | float | list, n: int, name: str) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    if arr.size == 1:
        arr = np.full(n, float(arr[0]))
    if arr.size != n:
        raise BadInputError(f"controller.grid.{name}: expected 1 or {n} values, got {arr.size}")
    return arr


def make_state_grid(S: HPolytope, states: int | list[int], margin: float | list[float]
                    ) -> StateGrid:
    """Grid over 𝕊's bounding box plus ``margin`` with ``states`` cells per axis.

    For a box 𝕊 the margin becomes ``j_d`` whole cells, ``j_d = round(margin·n/(w + 2·margin))``
    (w = width of 𝕊), so 𝕊's faces are cell faces and the total count is exactly ``states``.
    The margin is at least one cell, so the outer (unbounded) cells are outside 𝕊 and the
    mass they collect from beyond the grid box is counted unsafe (the absorbing "outside").
    """
    n = S.dim
    shape = tuple(int(s) for s in _per_axis(states, n, "states"))
    if min(shape) < 2:
        raise BadInputError("controller.grid.states: need at least 2 points per axis")
    m = _per_axis(margin, n, "margin")
    if np.any(m < 0):
        raise BadInputError("controller.grid.margin: must be ≥ 0")
    box = box_bounds(S)
    lo, hi = box if box is not None else bounding_box(S)
    if np.any(hi - lo <= 0):
        raise AssumptionError("the safe set 𝕊 = X has empty interior", check="grid covers 𝕊")
    if box is not None:
        w = hi - lo
        j = np.round(m * np.asarray(shape) / (w + 2 * m)).astype(int)
        j = np.clip(j, 1, (np.asarray(shape) - 1) // 2)
        h = w / (np.asarray(shape) - 2 * j)
        m = j * h
    else:
        m = np.maximum(m, (hi - lo) / np.maximum(np.asarray(shape) - 2, 1))
    return _finish(S, lo - m, hi + m, shape, m)


def _finish(S: HPolytope, lower: np.ndarray, upper: np.ndarray, shape: tuple[int, ...],
            margin: np.ndarray) -> StateGrid:
    n = len(shape)
    h = (upper - lower) / np.asarray(shape)
    axes = np.meshgrid(*(lower[d] + (np.arange(shape[d]) + 0.5) * h[d] for d in range(n)),
                       indexing="ij")
    pts = np.column_stack([a.ravel() for a in axes])
    scale = _TOL * (1.0 + np.abs(S.b).max())
    safe = S.contains(pts)  # a centre counts as safe only inside 𝕊, never within a tolerance
    # straddle: a corner on a face (margin 0 ± rounding, the grid is built to align) is on
    # ∂𝕊, not across it; this only labels cells for the report and the boundary-mass bound
    corners = np.array(list(itertools.product((-0.5, 0.5), repeat=n))) * h
    marg = np.stack([S.margin(pts + c) for c in corners], axis=1)
    straddle = (marg.max(axis=1) > scale) & (marg.min(axis=1) < -scale)
    return StateGrid(lower, upper, shape, safe, straddle, margin, S)


def make_input_grid(U: HPolytope | None, inputs: int | list[int], m: int) -> InputGrid:
    """``inputs`` points per input axis over the box U (endpoints included)."""
    if U is None:
        raise AssumptionError("mwcc-dp needs a bounded input set U (a box)", check="U is a box")
    box = box_bounds(U)
    if box is None:
        raise AssumptionError("mwcc-dp needs the input set U to be a box", check="U is a box")
    counts = tuple(int(c) for c in _per_axis(inputs, m, "inputs"))
    if min(counts) < 1:
        raise BadInputError("controller.grid.inputs: need at least 1 point per axis")
    axes = [np.linspace(lo, hi, c) if c > 1 else np.array([0.5 * (lo + hi)])
            for lo, hi, c in zip(*box, counts, strict=True)]
    mesh = np.meshgrid(*axes, indexing="ij")
    return InputGrid(np.column_stack([a.ravel() for a in mesh]), counts)
