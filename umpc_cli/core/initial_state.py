"""Laws of the initial state x₀ (``simulation.x0``): a point, uniform on a polytope, samples.

A mission-wide certificate (thesis (7.4)) is a statement about ``P[x₁..x_N̄ ∈ 𝕊]`` for the
probability space of one mission. When ``x₀`` is drawn from a law D, the certified MWPS is
``E_{x₀~D} P[x₁..x_N̄ ∈ 𝕊 | x₀]``, and the Clopper–Pearson bound stays exact only if the
missions are i.i.d.: every sampler here gives **exact** i.i.d. draws — a box coordinate by
coordinate, any other polytope by rejection from its bounding box (never MCMC or
hit-and-run, whose draws are correlated and only asymptotically uniform), samples by
drawing rows with replacement.

Run j draws its x₀ from its own stream (:func:`initial_states`, stream
:data:`~umpc_cli.core.seeding.INITIAL_STATE_STREAM`), so the draws do not depend
on chunking, worker count or chunk order. A point law consumes no random numbers.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from umpc_cli.core.seeding import INITIAL_STATE_STREAM, run_generator
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import BadInputError

MIN_ACCEPTANCE = 1e-3
"""Rejection sampling from the bounding box is refused below this acceptance rate."""
MAX_VERTICES = 4096
HULL_MAX_DIM = 5  # qhull above: 2000 rows in 8-D took 58 s (~10⁶ facets); then every row
"""Most vertices enumerated for the design checks (a box up to n = 12)."""

MWCC_DP_NEEDS_POINT = (
    "mwcc-dp designs its policy for one initial state (problem (6.4) constrains "
    "P[x_1..x_N ∈ 𝕊 | x₀, π] ≥ 1 − ε at the spec's x₀, and the occupation-measure LP starts "
    "from that one point), so its design does not hold for a distribution of initial "
    "states; give a point x₀, or use another method (e.g. smpc-mwps)")
"""Why mwcc-dp refuses ``simulation.x0`` as a law (exit 2)."""


@runtime_checkable
class InitialState(Protocol):
    """A law of x₀: ``sample(rng, k) -> (k, n)`` exact i.i.d. draws, ``extreme_points()``
    (rows whose convex hull is the support's hull: where the design checks look),
    ``describe()`` for messages."""

    @property
    def n(self) -> int:
        """State dimension."""

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """``k`` i.i.d. draws (rows)."""

    def extreme_points(self) -> np.ndarray:
        """Points whose convex hull contains the support (vertices, or sample rows)."""

    def describe(self) -> str:
        """The law in words."""

    def support(self, Y: np.ndarray) -> np.ndarray:
        """``h(supp, y) = max_{x ∈ supp} yᵀx`` per row of Y (exact or by LP)."""

    def point_label(self, i: int) -> str:
        """What row i of :meth:`extreme_points` is, for messages."""

    def as_data(self) -> list[float] | dict:
        """The law in data, for the artifacts (a point: its list)."""


def _fmt(x: np.ndarray) -> str:
    return "[" + ", ".join(f"{float(v):.6g}" for v in np.ravel(x)) + "]"


def interval_product(lower: object, upper: object) -> str:
    """``[-8.5, -7.5] × [-0.5, 0.5]``: a box as the product of its coordinate intervals."""
    return " × ".join(f"[{float(lo):.6g}, {float(up):.6g}]"
                      for lo, up in zip(np.ravel(lower), np.ravel(upper), strict=True))


def _row_support(rows: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """``h(conv rows, y) = max_j yᵀ rows_j`` per row of Y."""
    return np.max(np.atleast_2d(Y) @ rows.T, axis=1)


@dataclass(frozen=True, eq=False)
class PointState:
    """``x₀ = x`` surely (the spec's vector): draws nothing."""

    x: np.ndarray

    @property
    def n(self) -> int:
        return int(np.size(self.x))

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:  # noqa: ARG002
        return np.tile(np.asarray(self.x, dtype=float).ravel(), (k, 1))

    def extreme_points(self) -> np.ndarray:
        return np.asarray(self.x, dtype=float).reshape(1, -1)

    def describe(self) -> str:
        return f"x₀ = {_fmt(self.x)}"

    def support(self, Y: np.ndarray) -> np.ndarray:
        return np.atleast_2d(Y) @ np.asarray(self.x, dtype=float).ravel()

    def point_label(self, i: int) -> str:  # noqa: ARG002
        return "x₀"

    def as_data(self) -> list[float]:
        return [float(v) for v in np.ravel(self.x)]


@dataclass(frozen=True, eq=False)
class UniformBox:
    """Uniform on ``{x : lower ≤ x ≤ upper}``: coordinate i is ``lowerᵢ + (upperᵢ −
    lowerᵢ)·U(0, 1)``, exact (a degenerate side ``lowerᵢ = upperᵢ`` fixes xᵢ)."""

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self) -> None:
        lo = np.asarray(self.lower, dtype=float).ravel()
        up = np.asarray(self.upper, dtype=float).ravel()
        if lo.shape != up.shape or not (np.all(np.isfinite(lo)) and np.all(np.isfinite(up))):
            raise BadInputError("a uniform box of initial states needs finite lower and upper "
                                "bounds of the same size")
        if np.any(lo > up):
            raise BadInputError("a uniform box of initial states needs lower ≤ upper")
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", up)

    @property
    def n(self) -> int:
        return self.lower.size

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        return self.lower + (self.upper - self.lower) * rng.random((k, self.n))

    def extreme_points(self) -> np.ndarray:
        if self.n > math.log2(MAX_VERTICES):
            raise BadInputError(
                f"simulation.x0: a box in {self.n} dimensions has 2^{self.n} vertices, more "
                f"than the {MAX_VERTICES} the design checks enumerate")
        corners = itertools.product(*zip(self.lower, self.upper, strict=True))
        return np.unique(np.array(list(corners), dtype=float), axis=0)

    def describe(self) -> str:
        return f"x₀ ~ uniform on the box {interval_product(self.lower, self.upper)}"

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = np.atleast_2d(Y)
        return np.maximum(Y * self.lower, Y * self.upper).sum(axis=1)

    def point_label(self, i: int) -> str:
        return f"vertex {i} of the box"

    def as_data(self) -> dict:
        return {"uniform": {"box": {"lower": self.lower.tolist(), "upper": self.upper.tolist()}}}


@dataclass(frozen=True, eq=False)
class UniformPolytope:
    """Uniform on ``P = {x : A x ≤ b}`` (bounded, full-dimensional), by rejection from its
    bounding box ``[lower, upper]``: candidates are drawn uniformly on the box and the first
    k inside P are kept — exact i.i.d. uniform draws on P, whatever the batch size.
    ``acceptance`` = vol(P) / vol(box) (from the vertices); ``vertices`` are P's."""

    A: np.ndarray
    b: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    vertices: np.ndarray
    acceptance: float

    @property
    def n(self) -> int:
        return self.A.shape[1]

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        out: list[np.ndarray] = []
        have = 0
        batch = max(16, math.ceil(2.0 / self.acceptance))
        while have < k:
            draw = self.lower + (self.upper - self.lower) * rng.random((batch, self.n))
            keep = draw[np.all(draw @ self.A.T <= self.b, axis=1)]
            out.append(keep[: k - have])
            have += len(out[-1])
        return np.concatenate(out) if out else np.empty((0, self.n))

    def extreme_points(self) -> np.ndarray:
        return self.vertices

    def describe(self) -> str:
        return (f"x₀ ~ uniform on a polytope with {len(self.vertices)} vertices in "
                f"{interval_product(self.lower, self.upper)}")

    def support(self, Y: np.ndarray) -> np.ndarray:
        """By LP on ``{x : A x ≤ b}`` (not from the enumerated vertices)."""
        return HPolytope(self.A, self.b).support(np.atleast_2d(Y))

    def point_label(self, i: int) -> str:
        return f"vertex {i} of the polytope"

    def as_data(self) -> dict:
        return {"uniform": {"polytope": {"A": self.A.tolist(), "b": self.b.tolist()}}}


def uniform_on_polytope(P: HPolytope) -> UniformPolytope:
    """The uniform law on P, with its vertices, bounding box and acceptance rate.

    Raises
    ------
    BadInputError
        P is empty, unbounded or flat, has too many vertices, or fills less than
        :data:`MIN_ACCEPTANCE` of its bounding box (rejection would be hopeless).
    """
    from scipy.spatial import ConvexHull, QhullError

    from umpc_cli.errors import EmptySetError

    if P.is_empty():
        raise BadInputError("the polytope of initial states is empty")
    if not P.is_bounded():
        raise BadInputError("the polytope of initial states must be bounded")
    try:
        V = P.vertices()
    except (EmptySetError, QhullError, ValueError):
        raise BadInputError("the polytope of initial states has an empty interior (it is "
                            "flat): a uniform law on it cannot be drawn by rejection; give a "
                            "full-dimensional set or samples") from None
    if len(V) > MAX_VERTICES:
        raise BadInputError(f"the polytope of initial states has {len(V)} vertices, more "
                            f"than the {MAX_VERTICES} the design checks enumerate")
    lo, up = V.min(axis=0), V.max(axis=0)
    side = up - lo
    if P.dim == 1:
        vol = float(side[0])
    else:
        try:
            vol = float(ConvexHull(V).volume)
        except (QhullError, ValueError):
            vol = 0.0
    box = float(np.prod(side))
    acc = vol / box if box > 0 else 0.0
    if not acc >= MIN_ACCEPTANCE:
        raise BadInputError(
            f"the polytope of initial states fills {acc:.3g} of its bounding box, below "
            f"{MIN_ACCEPTANCE:g}: exact rejection sampling would be hopeless (MCMC would "
            "give correlated draws and void the certificate); give samples or a box")
    return UniformPolytope(P.A, P.b, lo, up, V, acc)


@dataclass(frozen=True, eq=False)
class EmpiricalStates:
    """The rows of ``data`` (k × n), drawn i.i.d. with replacement (each with probability
    1/k)."""

    data: np.ndarray

    @property
    def n(self) -> int:
        return self.data.shape[1]

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        return self.data[rng.integers(0, len(self.data), size=k)]

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hull", None)

    def _hull_rows(self) -> np.ndarray:
        """Indices of the rows that are vertices of their convex hull (all rows where the
        hull cannot be computed): a linear function is largest, and a convex feasible set
        is left, at one of them if at all."""
        if self._hull is None:  # type: ignore[has-type]
            k, n = self.data.shape
            rows = np.arange(k)
            if n == 1:
                rows = np.unique([int(np.argmin(self.data[:, 0])),
                                  int(np.argmax(self.data[:, 0]))])
            elif n + 1 < k and n <= HULL_MAX_DIM:
                from scipy.spatial import ConvexHull, QhullError

                try:
                    rows = np.sort(ConvexHull(self.data).vertices)
                except (QhullError, ValueError):
                    rows = np.arange(k)
            object.__setattr__(self, "_hull", rows)
        return self._hull  # type: ignore[return-value]

    def extreme_points(self) -> np.ndarray:
        return self.data[self._hull_rows()]

    @property
    def reduced_to_hull(self) -> bool:
        """Whether :meth:`extreme_points` are fewer rows than the data: the hull's vertices
        (else every row, a superset: for n > ``HULL_MAX_DIM`` or where qhull failed)."""
        return len(self._hull_rows()) < len(self.data)

    def describe(self) -> str:
        return f"x₀ drawn with replacement from {len(self.data)} samples"

    def support(self, Y: np.ndarray) -> np.ndarray:
        return _row_support(self.data, Y)

    def point_label(self, i: int) -> str:
        return f"sample row {int(self._hull_rows()[i])}"

    def as_data(self) -> dict:
        return {"samples": {"rows": len(self.data)}}


@dataclass(frozen=True, eq=False)
class GivenStates:
    """Run j starts at ``rows[j]`` (an explicit (runs, n) array, e.g. from the Python API):
    not a law, nothing is drawn."""

    rows: np.ndarray

    @property
    def n(self) -> int:
        return self.rows.shape[1]

    def sample(self, rng: np.random.Generator, k: int) -> np.ndarray:  # noqa: ARG002
        raise BadInputError("given initial states are not drawn")

    def extreme_points(self) -> np.ndarray:
        return self.rows

    def describe(self) -> str:
        return f"x₀ given per run ({len(self.rows)} rows)"

    def support(self, Y: np.ndarray) -> np.ndarray:
        return _row_support(self.rows, Y)

    def point_label(self, i: int) -> str:
        return f"run {i}'s x₀"

    def as_data(self) -> dict:
        return {"given": {"rows": len(self.rows)}}


def initial_states(x0: np.ndarray | InitialState, seed: int, first_run: int, runs: int
                   ) -> np.ndarray:
    """The initial states of runs ``first_run … first_run + runs − 1``.

    A point (an array, or :class:`PointState`) is returned as the (n,) array it is (no
    random number drawn, so point runs are bitwise as before); :class:`GivenStates` gives
    its rows; any other law draws run j's x₀ from ``SeedSequence(seed, spawn_key=(j, 2))``:
    a function of (seed, j) alone.
    """
    if isinstance(x0, PointState):
        return np.asarray(x0.x, dtype=float)
    if isinstance(x0, GivenStates):
        if first_run + runs > len(x0.rows):
            raise BadInputError(f"x0: {len(x0.rows)} initial states given for "
                                f"{first_run + runs} runs")
        return x0.rows[first_run:first_run + runs]
    if not isinstance(x0, InitialState):
        return np.asarray(x0, dtype=float)
    return np.stack([x0.sample(run_generator(seed, first_run + i, INITIAL_STATE_STREAM), 1)[0]
                     for i in range(runs)]).reshape(runs, x0.n)


def is_point(x0: np.ndarray | InitialState | None) -> bool:
    """Whether ``x0`` is one state (an array or :class:`PointState`)."""
    return x0 is None or isinstance(x0, PointState) or not isinstance(x0, InitialState)


def initial_state_data(x0: np.ndarray | InitialState) -> list[float] | dict:
    """``x0`` for an artifact: a point as its list, a law as :meth:`InitialState.as_data`."""
    if is_point(x0) and not isinstance(x0, PointState):
        return [float(v) for v in np.ravel(x0)]
    return x0.as_data()
