"""Invariant sets: the maximal RPI set (Assumption 3.3), the maximal PI set, the ε-outer
approximation of the minimal RPI set (Raković et al. 2005), and an independent RPI
certificate.

Notation: ``x⁺ = A_K x + w``, ``w ∈ W``; ``X_0 = {x : H x ≤ h}`` the constraint set.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import (
    Ellipsoid,
    LinearImage,
    MinkowskiSum,
    NormBall,
    reachable_set,
)
from umpc_cli.core.sets.lp import PolytopeLP
from umpc_cli.core.sets.polytope import HPolytope, hull_to_hpolytope, remove_redundancy
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import AssumptionError, EmptySetError, NotConvergedError, SolverError

_ROOM = 1e-10
"""Margin (relative to max(1, |h|)) a plain max_rpi result needs to be kept as it is."""


@dataclass(frozen=True, slots=True)
class InvariantSetResult:
    """A finitely determined invariant set with how it was found."""

    set: HPolytope
    iterations: int
    certificate: RPICertificate | None = None
    tightened: float = 0.0


def max_rpi(
    A_K: np.ndarray,
    X0: HPolytope,
    W: ConvexSet | None,
    *,
    max_iter: int = 200,
    tol: Tolerances = DEFAULT_TOLERANCES,
    name: str = "X_f",
    progress: Callable[[str], None] | None = None,
    max_facets: int | None = None,
    max_rows: int | None = None,
) -> InvariantSetResult:
    """Maximal RPI set of ``x⁺ = A_K x + w`` in ``X_0`` (Assumption 3.3; Kolmanovsky–Gilbert).

    Iterates ``X_{j+1} = {x : A_K x ∈ X_j ⊖ W} ∩ X_0``, written out as
    ``H A_Kʲ x ≤ h − Σ_{l<j} h(W, (A_Kˡ)ᵀ Hᵀ)``. A new row implied by ``X_j`` (one LP) is
    dropped at once (it stays implied, since the iterates shrink); when every row of a
    step is implied, ``X_{j+1} = X_j`` and the set is finitely determined.

    Strictly certified (but a set over ``max_facets``, returned as found for the caller to
    refuse): the result carries the independent certificate
    (:func:`certify_rpi`, fresh LPs over the set). A row dropped as implied "up to
    ``τ = tol.containment·max(1, |rhs|)``" may leave a facet margin down to −τ, and a
    margin of exactly 0 is ±1e-16 after rounding (e.g. rescaling rows); unless every margin
    is ≥ 1e-10·max(1, |h|) (room for rounding and the certificate's LP error), the
    iteration is rerun with an extra tightening ``δ = 2 τ_max`` per step (``tightened``):
    row i's successor is its step-(j+1) row, kept (margin ≥ δ) or dropped as implied up to
    τ (margin ≥ δ − τ ≥ δ/2), so every margin is then ≥ 0 with room for the certificate's
    own LP error, at the price of right-hand sides smaller by at most ``j·δ``.

    Raises
    ------
    EmptySetError
        If a right-hand side becomes negative: then ``0 ∉ X_j`` and, as ``X_O ⊆`` any
        nonempty RPI set, the maximal RPI set is empty (``X_O ⊄ X_0``).
    NotConvergedError
        If not finitely determined within ``max_iter`` steps (never returned as a result).
    """
    scale = max(1.0, float(np.abs(X0.b).max(initial=0.0)))
    res = _iterate(A_K, X0, W, max_iter, tol, name, 0.0, progress, max_rows)
    if max_facets is not None and res.set.n_facets > max_facets:
        return res  # over the caller's budget: refused there, neither certified nor rerun
    cert = certify_rpi(A_K, res.set, W)
    if cert.worst >= _ROOM * scale:
        return replace(res, certificate=cert)
    delta = 2.0 * tol.containment * scale
    res = _iterate(A_K, X0, W, max_iter, tol, name, delta, progress)
    return replace(res, certificate=certify_rpi(A_K, res.set, W), tightened=delta)


def _iterate(A_K: np.ndarray, X0: HPolytope, W: ConvexSet | None, max_iter: int,
             tol: Tolerances, name: str, delta: float,
             progress: Callable[[str], None] | None = None,
             max_rows: int | None = None) -> InvariantSetResult:
    """The iteration of :func:`max_rpi` with ``δ`` subtracted per step; ``progress`` (from
    the caller's budget) hears of each iteration; more than ``max_rows`` rows kept is
    :class:`TooManyRows`."""
    H, h = X0.A, X0.b
    lp = PolytopeLP(H, h, tol=tol)
    box = _bounding_box(lp, A_K.shape[0])
    kept_A, kept_b = [H], [h]
    M = np.eye(A_K.shape[0])  # A_Kʲ
    shift = np.zeros(h.size)
    for j in range(1, max_iter + 1):
        if progress is not None:
            progress(f"{name}: iteration {j} of at most {max_iter}, "
                     f"{sum(len(b) for b in kept_b)} rows")
        if W is not None:
            shift = shift + W.support(H @ M)
        shift = shift + delta
        M = M @ A_K
        rows, rhs = H @ M, h - shift
        worst = int(np.argmin(rhs))
        if rhs[worst] < -tol.feasibility:
            raise EmptySetError(
                f"{name} is empty: after {j} step(s) row {worst} of X_0 has right-hand side "
                f"{rhs[worst]:.4g} < 0, so the minimal RPI set X_O is not inside X_0",
                check="X_O ⊆ X_0",
            )
        implied = np.zeros(rows.shape[0], dtype=bool)
        if box is not None:  # a row implied by X_0's bounding box needs no LP
            lo, up = box
            implied = np.maximum(rows * lo, rows * up).sum(axis=1) <= rhs
        todo = np.flatnonzero(~implied)
        values, statuses = lp.maximize_many(rows[todo]) if todo.size else (np.zeros(0), [])
        new = []
        for i, value, st in zip(todo, values, statuses, strict=True):
            if st is SolveStatus.OPTIMAL:
                if value <= rhs[i] + tol.containment * max(1.0, abs(rhs[i])):
                    continue
            elif st not in (SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
                raise SolverError(f"{name}: LP at iteration {j} returned {st.value}")
            new.append(i)
        if not new:
            P = remove_redundancy(HPolytope(np.vstack(kept_A), np.concatenate(kept_b)), tol)
            return InvariantSetResult(P, j)
        lp.add_rows(rows[new], rhs[new])
        kept_A.append(rows[new])
        kept_b.append(rhs[new])
        kept = sum(len(b) for b in kept_b)
        if max_rows is not None and kept > max_rows:
            raise TooManyRows(f"{name}: {kept} rows after {j} iterations, more than the "
                              f"{max_rows} asked for", iterations=j)
    raise NotConvergedError(
        f"{name}: the maximal invariant set was not finitely determined within "
        f"{max_iter} iterations",
        iterations=max_iter,
    )


def _bounding_box(lp: PolytopeLP, n: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``[lo, up]`` of X_0 by 2n LPs when that pays off (n > 2 and X_0 bounded), else None."""
    if n <= 2:
        return None
    E = np.vstack([np.eye(n), -np.eye(n)])
    values, statuses = lp.maximize_many(E)
    if any(st is not SolveStatus.OPTIMAL for st in statuses):
        return None
    return -values[n:], values[:n]


class TooManyRows(NotConvergedError):
    """The iteration kept more rows than its caller's ``max_rows`` (it stopped there)."""


def max_pi(
    A: np.ndarray, X0: HPolytope, *, max_iter: int = 200, tol: Tolerances = DEFAULT_TOLERANCES,
    name: str = "Z_f", progress: Callable[[str], None] | None = None,
    max_facets: int | None = None, max_rows: int | None = None,
) -> InvariantSetResult:
    """Maximal positively invariant set of ``z⁺ = A z`` in ``X_0`` (no disturbance); with
    ``max_facets``, a set of more facets is returned uncertified (for the caller to refuse)."""
    return max_rpi(A, X0, None, max_iter=max_iter, tol=tol, name=name, progress=progress,
                   max_facets=max_facets, max_rows=max_rows)


@dataclass(frozen=True, slots=True)
class MRPIResult:
    """ε-outer approximation ``F(α, s) = (1 − α)⁻¹ ⊕_{i<s} A_Kⁱ W`` of the minimal RPI set.

    ``F(α, s)`` is RPI and ``X_O ⊆ F(α, s) ⊆ X_O ⊕ B∞(ε)`` (Raković et al. 2005, Thm 3).
    """

    s: int
    alpha: float
    epsilon: float  # the ε achieved: α(1 − α)⁻¹ M(s) ≤ the ε asked for
    set: MinkowskiSum
    requested: float = float("nan")  # the ε asked for

    def excess(self, P: HPolytope, directions: int = 3600) -> float:
        """``max_d h(P, d) − h(F(α, s), d)`` over unit directions (n = 2): how much an
        explicit representation P exceeds the implicit set."""
        t = 2 * np.pi * np.arange(directions) / directions
        D = np.column_stack([np.cos(t), np.sin(t)])
        return float(np.max(P.support(D) - self.set.support(D)))

    def to_hpolytope(self) -> HPolytope:
        """Explicit H-representation: for n = 2 the edge normals of the sum, near-parallel
        ones (< 1e-3 rad) merged (see :func:`_unique_directions`); for n > 2 vertex sums
        and Qhull."""
        terms = self.set.terms
        n = self.set.dim
        if n == 2:
            normals = np.vstack([_edge_normals_2d(t) for t in terms])
            normals = _unique_directions(normals)
            return HPolytope(normals, self.set.support(normals))
        V = np.zeros((1, n))
        for t in terms:
            Vt = _term_vertices(t)
            V = (V[:, None, :] + Vt[None, :, :]).reshape(-1, n)
            V = V[_hull_vertex_indices(V)]
        return hull_to_hpolytope(V * self.set.scale)


def _polytopic_image(t: ConvexSet) -> bool:
    """``t = M W`` with W a polytope given by vertices (a 2-norm ball has a ``vertices``
    method too, which raises: ``is_polytopic`` tells them apart)."""
    return (isinstance(t, LinearImage) and t.inner.is_polytopic
            and hasattr(t.inner, "vertices"))


def _term_vertices(t: ConvexSet) -> np.ndarray:
    if _polytopic_image(t):
        return t.inner.vertices() @ t.M.T
    raise AssumptionError(
        "an explicit outer mRPI set needs a polytopic W", check="W polytopic"
    )


def _hull_vertex_indices(V: np.ndarray) -> np.ndarray:
    from scipy.spatial import ConvexHull

    return ConvexHull(V).vertices


def _edge_normals_2d(t: ConvexSet) -> np.ndarray:
    """Outward normals of the edges of the polygon ``M W``: ``rot90(M e)`` for W's edges e.

    In 2-D the edges of a Minkowski sum are the edges of its terms, so these normals give
    an exact (irredundant up to parallel duplicates) H-representation of the sum. No
    inverse of M is needed: nearly singular ``A_Kⁱ`` (fast modes) are fine; an edge that
    collapses to a point is dropped, and a term collapsed to a segment gives both normals.
    """
    if not _polytopic_image(t):
        raise AssumptionError("an explicit outer mRPI set needs a polytopic W",
                              check="W polytopic")
    V = t.inner.vertices()
    c = V.mean(axis=0)
    V = V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]  # counter-clockwise
    edges = (np.roll(V, -1, axis=0) - V) @ t.M.T
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])  # outward for det M > 0
    det = float(np.linalg.det(t.M))
    normals = normals[np.linalg.norm(normals, axis=1) > 1e-300]
    if abs(det) <= 1e-14 * max(1.0, np.linalg.norm(t.M) ** 2):
        return np.vstack([normals, -normals])
    return normals if det > 0 else -normals


def _unique_directions(N: np.ndarray, angle_tol: float = 1e-3) -> np.ndarray:
    """Unit directions with near-parallel ones (angle < ``angle_tol``) merged.

    Late terms ``A_Kⁱ W`` are nearly rank one, so the exact 2-D sum has chains of almost
    collinear edges; keeping them makes the online QPs degenerate (proxsuite then reports
    false infeasibility). Merging keeps the exact support in the kept direction, so the
    result is the template outer approximation of the sum on the kept directions; its
    invariance is certified separately (``certify_rpi``).
    """
    norms = np.linalg.norm(N, axis=1)
    N = N[norms > 0] / norms[norms > 0, None]
    ang = np.sort(np.arctan2(N[:, 1], N[:, 0]))
    keep = [ang[0]]
    for a in ang[1:]:
        if a - keep[-1] >= angle_tol:
            keep.append(a)
    if len(keep) > 1 and keep[0] + 2 * np.pi - keep[-1] < angle_tol:
        keep.pop()
    keep = np.asarray(keep)
    return np.column_stack([np.cos(keep), np.sin(keep)])


def _contraction_factor(A_s: np.ndarray, W: ConvexSet) -> float:
    """Smallest α with ``A_s W ⊆ α W`` (W a C-set containing 0 in its interior)."""
    if isinstance(W, NormBall) and W.p == 2 and not np.any(W.center):
        return float(np.linalg.norm(A_s, 2))
    if isinstance(W, Ellipsoid) and not np.any(W.center):
        L = np.linalg.cholesky(W.shape)
        return float(np.linalg.norm(np.linalg.solve(L, A_s @ L), 2))
    if W.is_polytopic:
        P = W.to_hpolytope()
        return float(np.max(W.support(P.A @ A_s) / P.b))
    raise AssumptionError("the mRPI approximation needs W polytopic, a 2-norm ball or an "
                          "ellipsoid centred at 0", check="W supported by mRPI")


def mrpi_outer(
    A_K: np.ndarray, W: ConvexSet, epsilon: float, *, max_s: int = 10_000
) -> MRPIResult:
    """ε-outer approximation of the minimal RPI set (Raković et al. 2005, Algorithm 1).

    Finds the smallest s with ``α°(s) ≤ ε / (ε + M(s))`` where ``A_Kˢ W ⊆ α°(s) W`` and
    ``M(s) = max_j h(F_s, ±e_j)``; then ``F(α, s) ⊆ X_O ⊕ B∞(ε)``.

    Raises
    ------
    AssumptionError
        If 0 is not in the interior of W.
    NotConvergedError
        If no s ≤ ``max_s`` satisfies the condition (``A_K`` not stable enough).
    """
    n = A_K.shape[0]
    if not W.contains_origin_in_interior():
        raise AssumptionError("W must contain the origin in its interior", check="0 ∈ int W")
    E = np.vstack([np.eye(n), -np.eye(n)])
    acc = np.zeros(2 * n)  # Σ_{i<s} h(W, ±(A_Kⁱ)ᵀ e_j)
    Ai = np.eye(n)
    for s in range(1, max_s + 1):
        acc = acc + W.support(E @ Ai)
        Ai = Ai @ A_K
        alpha = _contraction_factor(Ai, W)
        Ms = float(acc.max())
        if alpha <= epsilon / (epsilon + Ms):
            F = MinkowskiSum(reachable_set(A_K, W, s).terms, scale=1.0 / (1.0 - alpha))
            achieved = alpha / (1.0 - alpha) * Ms
            return MRPIResult(s, alpha, achieved, F, float(epsilon))
    raise NotConvergedError(f"mRPI approximation: no s ≤ {max_s} reaches ε = {epsilon:g}")


@dataclass(frozen=True, slots=True)
class RPICertificate:
    """Per-facet margins ``b_i − max_{x∈Ω, w∈W} a_iᵀ(A_K x + w)``: RPI iff all ≥ 0."""

    margins: np.ndarray

    @property
    def worst(self) -> float:
        return float(self.margins.min()) if self.margins.size else 0.0


def certify_rpi(A_K: np.ndarray, Omega: HPolytope, W: ConvexSet | None) -> RPICertificate:
    """Independent RPI check of ``Ω``: one LP per facet over ``x ∈ Ω`` plus ``h(W, a_i)``.

    Built from scratch (a fresh LP over Ω), not from the iteration that produced Ω. The
    reach ``max_{x∈Ω} a_iᵀA_K x`` is the LP's certified upper bound
    (:meth:`~umpc_cli.core.sets.lp.PolytopeLP.support_upper`: weak duality with the
    solver's own multipliers), so a margin ≥ 0 holds whatever the solver's accuracy.
    """
    lp = PolytopeLP(Omega.A, Omega.b)
    reach = lp.support_upper(Omega.A @ A_K, what="RPI certificate")
    dist = W.support(Omega.A) if W is not None else 0.0
    return RPICertificate(Omega.b - reach - dist)
