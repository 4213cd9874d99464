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
from umpc_cli.core.sets.polytope import (
    HPolytope,
    axis_box,
    hull_to_hpolytope,
    remove_redundancy,
)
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
    hints: Hints | None = None  # the iteration's multipliers, for certify_rpi (then dropped)
    box: tuple[np.ndarray, np.ndarray] | None = None  # [lo, up] ⊇ X_0 (HiGHS's values)
    row_bounds: np.ndarray | None = None  # certified h(set, y) of max_rpi's bound_rows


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
    fixed: np.ndarray | None = None,
    bound_rows: np.ndarray | None = None,
) -> InvariantSetResult:
    """Maximal RPI set of ``x⁺ = A_K x + w`` in ``X_0`` (Assumption 3.3; Kolmanovsky–Gilbert).

    Iterates ``X_{j+1} = {x : A_K x ∈ X_j ⊖ W} ∩ X_0``, written out as
    ``H A_Kʲ x ≤ h − Σ_{l<j} h(W, (A_Kˡ)ᵀ Hᵀ)``. A new row implied by ``X_j`` (one LP) is
    dropped at once, and its successors are never formed: if ``X_j`` implies ``a x ≤ c``,
    ``X_{j+1}`` implies ``a A_K x ≤ c − h(W, a)``. When no row of a step is kept,
    ``X_{j+1} = X_j`` and the set is finitely determined.

    Strictly certified (but a set over ``max_facets``, returned as found for the caller to
    refuse): the result carries :func:`certify_rpi`'s certificate, a weak-duality bound per
    facet from the set's own rows, the iteration's multipliers serving as hints. A row
    dropped as implied "up to ``τ = tol.containment·max(1, |rhs|)``" may leave a facet
    margin down to −τ, and a facet whose successor is a facet has a margin of exactly 0
    (±1e-16 after rounding). So unless step 1 ends the iteration (X_0 is RPI) with every
    margin ≥ 1e-10·max(1, |h|), an extra tightening ``δ = 2 τ_max`` is subtracted per step
    from step 1 on (``tightened``; decided on step 1's LPs, which serve both cases — no
    second pass): row i's successor is its step-(j+1) row, kept (margin ≥ δ) or dropped as
    implied up to τ (margin ≥ δ − τ ≥ δ/2), so every margin is ≥ 0 with room for rounding
    and the LP error, at the price of right-hand sides smaller by at most ``j·δ``. Only an
    X_0 found RPI at step 1 with a margin in (−τ, 1e-10·max(1, |h|)) is iterated again,
    with δ.

    ``fixed`` (a mask over X_0's rows): rows that are their own successors exactly
    (``a A_K = a`` in floating point and ``h(W, a) = 0``, as the steady-state rows of the
    invariant set for tracking), never iterated (δ would tighten them at every step and
    the iteration would never stop); their margin is 0 by that identity (:func:`certify_rpi`).
    ``bound_rows``: rows ``y`` whose support over the set is wanted, certified
    (``row_bounds``: :func:`support_bounds`, on the iteration's own LP).

    Raises
    ------
    EmptySetError
        If a right-hand side becomes negative: then ``0 ∉ X_j`` and, as ``X_O ⊆`` any
        nonempty RPI set, the maximal RPI set is empty (``X_O ⊄ X_0``).
    NotConvergedError
        If not finitely determined within ``max_iter`` steps (never returned as a result).
    """
    scale = max(1.0, float(np.abs(X0.b).max(initial=0.0)))
    delta = 2.0 * tol.containment * scale
    run = _iterate(A_K, X0, W, max_iter, tol, name, delta, progress, max_rows, fixed=fixed)
    if max_facets is not None and run.set.n_facets > max_facets:
        return run  # over the caller's budget: refused there, not certified
    cert = certify_rpi(A_K, run.set, W, hints=run.hints)
    if run.tightened == 0.0 and cert.worst_moving < _ROOM * scale:  # X_0 RPI, without room
        run = _iterate(A_K, X0, W, max_iter, tol, name, delta, progress, max_rows,
                       tighten=True, fixed=fixed)
        cert = certify_rpi(A_K, run.set, W, hints=run.hints)
    bounds = None
    if bound_rows is not None:
        h = run.hints
        bounds = support_bounds(run.set, np.atleast_2d(bound_rows), box=_padded(h.box),
                                lp=h.lp)
    return replace(run, certificate=cert, hints=None, row_bounds=bounds)


@dataclass(frozen=True, slots=True)
class Hints:
    """Multipliers the iteration of :func:`max_rpi` found, for :func:`certify_rpi`.

    ``rows``: the kept rows in order (X_0's first; the LP of each step had a prefix of them
    as its rows); ``box``: ``[lo, up]`` ⊇ X_0 ⊇ the set (HiGHS's values), or None;
    ``duals[r]``: for kept row r whose successor an LP found implied, that LP's row duals
    ``(indices into rows, values > 0)``. Only hints: a certificate built from them is a
    weak-duality bound over the certified set's own rows, valid whatever they are."""

    rows: np.ndarray
    box: tuple[np.ndarray, np.ndarray] | None
    duals: dict[int, tuple[np.ndarray, np.ndarray]]
    lp: PolytopeLP | None = None  # the iteration's LP, its finite rows the set's (scaled)


def _iterate(A_K: np.ndarray, X0: HPolytope, W: ConvexSet | None, max_iter: int,
             tol: Tolerances, name: str, delta: float,
             progress: Callable[[str], None] | None = None,
             max_rows: int | None = None, *, tighten: bool | None = None,
             fixed: np.ndarray | None = None) -> InvariantSetResult:
    """The iteration of :func:`max_rpi`, ``δ`` subtracted per step when ``tighten`` (None:
    when step 1 keeps a row); ``progress`` (from the caller's budget) hears of each
    iteration; more than ``max_rows`` rows kept is :class:`TooManyRows`; the rows of
    ``fixed`` are kept as they are and get no successors."""
    H, h = X0.A, X0.b
    lp = PolytopeLP(H, h, tol=tol)
    box = _bounding_box(lp, H, h)
    kept_A, kept_b = [H], [h]
    n_kept = h.size
    duals: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    # rows of X_0 whose latest successor was kept ..., as kept row owner[i]
    active = np.arange(h.size) if fixed is None else np.flatnonzero(~np.asarray(fixed))
    owner = active.copy()
    M = np.eye(A_K.shape[0])  # A_Kʲ
    shift = np.zeros(active.size)
    found: list[np.ndarray] = []  # points of the iterates (LP optimizers): rays for the end
    for j in range(1, max_iter + 1):
        if progress is not None:
            progress(f"{name}: iteration {j} of at most {max_iter}, {n_kept} rows")
        if W is not None:
            shift = shift + W.support(H[active] @ M)
        M = M @ A_K
        rows = H[active] @ M
        rhs = h[active] - shift
        _check_nonempty(rhs, j, active, name, tol)
        step = 0.0 if tighten is False else delta  # step 1 undecided: LPs serve both
        implied, values, lams = _implied(lp, rows, rhs - step, box, tol, name, j,
                                         poly=(np.vstack(kept_A), np.concatenate(kept_b)),
                                         keep_above=_up_to_tau(rhs, tol), found=found)
        if tighten is None:
            with np.errstate(invalid="ignore"):
                plain = implied | (values <= _up_to_tau(rhs, tol))
            tighten = not plain.all()
            if not tighten:
                implied, step = plain, 0.0
        if step:
            _check_nonempty(rhs - step, j, active, name, tol)
        shift = shift + step
        rhs = rhs - step
        for i in np.flatnonzero(implied):
            if lams[i] is not None:
                duals[int(owner[i])] = lams[i]
        new = np.flatnonzero(~implied)
        if not new.size:
            P = remove_redundancy(HPolytope(np.vstack(kept_A), np.concatenate(kept_b)), tol,
                                  rays=np.vstack(found) if found else None, lp=lp)
            hints = Hints(np.vstack(kept_A), box, duals, lp)
            return InvariantSetResult(P, j, tightened=delta if tighten else 0.0, hints=hints,
                                      box=box)
        lp.add_rows(rows[new], rhs[new])
        kept_A.append(rows[new])
        kept_b.append(rhs[new])
        active, owner = active[new], n_kept + np.arange(new.size)
        shift = shift[new]
        n_kept += new.size
        if max_rows is not None and n_kept > max_rows:
            raise TooManyRows(f"{name}: {n_kept} rows after {j} iterations, more than the "
                              f"{max_rows} asked for", iterations=j)
    raise NotConvergedError(
        f"{name}: the maximal invariant set was not finitely determined within "
        f"{max_iter} iterations",
        iterations=max_iter,
    )


def _check_nonempty(rhs: np.ndarray, j: int, active: np.ndarray, name: str,
                    tol: Tolerances) -> None:
    worst = int(np.argmin(rhs))
    if rhs[worst] < -tol.feasibility:
        raise EmptySetError(
            f"{name} is empty: after {j} step(s) row {int(active[worst])} of X_0 has "
            f"right-hand side {rhs[worst]:.4g} < 0, so the minimal RPI set X_O is not "
            "inside X_0",
            check="X_O ⊆ X_0",
        )


_Lams = list[tuple[np.ndarray, np.ndarray] | None]


def _implied(lp: PolytopeLP, rows: np.ndarray, rhs: np.ndarray,
             box: tuple[np.ndarray, np.ndarray] | None, tol: Tolerances, name: str, j: int,
             poly: tuple[np.ndarray, np.ndarray] | None = None,
             keep_above: np.ndarray | None = None, found: list | None = None
             ) -> tuple[np.ndarray, np.ndarray, _Lams]:
    """Which rows ``rows x ≤ rhs`` the LP's polyhedron implies up to τ: X_0's bounding box
    first, then one LP each. Also each LP's value (NaN: no LP; inf: unbounded) and its
    positive row duals ``(indices, values)`` (None: no LP, or the 2-D vertex path).

    A row that a known point of the polyhedron ``poly`` (= the LP's rows) takes above
    ``keep_above`` is not implied and gets no LP; its value is that point's, a lower bound
    of the maximum. The points: where rays from 0 along each row and along ``G⁻¹`` row
    leave the polyhedron (as :func:`~umpc_cli.core.sets.polytope.remove_redundancy`'s
    rays), and the optimizers of the step's earlier LPs. Keeping a row is always safe (an
    implied row kept is dropped by the redundancy removal at the end); only rows found
    implied need, and have, an LP.

    A polyhedron symmetric in floating point (``poly``'s rows come in pairs ``(a, c)``,
    ``(−a, c)``, exactly) has ``max −yᵀx = max yᵀx``: a row whose mirror ``(−y, same rhs)``
    came earlier in ``rows`` takes the mirror's answer, its duals on the mirrored rows
    (hints only: every certificate built from them is a weak-duality bound checked
    anew). The LP optimizers are appended to ``found``."""
    implied = np.zeros(rows.shape[0], dtype=bool)
    if box is not None:  # a row implied by X_0's bounding box needs no LP
        lo, up = box
        implied = np.maximum(rows * lo, rows * up).sum(axis=1) <= rhs
    values = np.full(rows.shape[0], np.nan)
    lams: _Lams = [None] * rows.shape[0]
    todo = np.flatnonzero(~implied)
    pool = _ray_points(poly, rows[todo]) if poly is not None and keep_above is not None \
        else None
    mirror = _mirror(*poly) if poly is not None else None
    partner = _partners(rows, rhs) if mirror is not None else None
    if mirror is not None and pool is not None:
        pool = np.vstack([pool, -pool])
    for i in todo:
        k = -1 if partner is None else partner[i]
        if k >= 0 and not np.isnan(values[k]):
            values[i] = values[k]
            if lams[k] is not None:
                lams[i] = (mirror[lams[k][0]], lams[k][1])
            continue
        if pool is not None and pool.shape[0]:
            w = float((pool @ rows[i]).max())
            if w > keep_above[i]:
                values[i] = w
                continue
        r = lp.maximize(rows[i])
        if r.status is SolveStatus.OPTIMAL:
            values[i] = r.value
            if found is not None and r.x is not None:
                found.append(r.x if mirror is None else np.vstack([r.x, -r.x]))
            if pool is not None and r.x is not None and _inside(poly, r.x):
                pool = np.vstack([pool, r.x] if mirror is None else [pool, r.x, -r.x])
            if r.row_dual is not None:
                nz = np.flatnonzero(r.row_dual > 0)
                lams[i] = (nz, r.row_dual[nz])
        elif r.status in (SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
            values[i] = np.inf
        else:
            raise SolverError(f"{name}: LP at iteration {j} returned {r.status.value}")
    with np.errstate(invalid="ignore"):
        implied |= values <= _up_to_tau(rhs, tol)
    return implied, values, lams


def _key(row: np.ndarray, c: float) -> bytes:
    return (row + 0.0).tobytes() + np.float64(c).tobytes()  # + 0.0: −0.0 → 0.0


def _mirror(A: np.ndarray, b: np.ndarray) -> np.ndarray | None:
    """The permutation π with ``A[π] = −A`` and ``b[π] = b`` exactly, or None."""
    index = {_key(a, c): i for i, (a, c) in enumerate(zip(A, b, strict=True))}
    pi = np.array([index.get(_key(-a, c), -1) for a, c in zip(A, b, strict=True)])
    return None if (pi < 0).any() else pi


def _partners(rows: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """For each row, an earlier row ``(−row, same rhs)`` exactly, else −1."""
    seen: dict[bytes, int] = {}
    out = np.full(rows.shape[0], -1)
    for i, (a, c) in enumerate(zip(rows, rhs, strict=True)):
        out[i] = seen.get(_key(-a, c), -1)
        seen.setdefault(_key(a, c), i)
    return out


def _ray_points(poly: tuple[np.ndarray, np.ndarray], D: np.ndarray) -> np.ndarray:
    """Points of ``{x : A x ≤ b}`` (``b > 0``; else none) where rays from 0 along the rows
    of D and along ``G⁻¹ d`` (``G = Σ a_k a_kᵀ / b_k²``: the directions in the polyhedron's
    own metric) leave it, pulled in by 1e-12 relative (unbounded rays give no point)."""
    A, b = poly
    if not D.shape[0] or not np.all(b > 0):
        return np.zeros((0, A.shape[1]))
    G = A / b[:, None]
    dirs = [D]
    try:
        dirs.append(np.linalg.solve(G.T @ G, D.T).T)
    except np.linalg.LinAlgError:
        pass
    R = np.vstack(dirs)
    S = R @ A.T
    with np.errstate(divide="ignore", over="ignore"):  # a subnormal S: t = inf, no point
        t = np.where(S > 0, b[None, :] / np.where(S > 0, S, 1.0), np.inf).min(axis=1)
    ok = np.isfinite(t)
    return R[ok] * (t[ok] * (1.0 - 1e-12))[:, None]


def _inside(poly: tuple[np.ndarray, np.ndarray], x: np.ndarray) -> bool:
    A, b = poly
    return bool(np.all(A @ x <= b + 1e-12 * (1.0 + np.abs(b))))


def _up_to_tau(rhs: np.ndarray, tol: Tolerances) -> np.ndarray:
    return rhs + tol.containment * np.maximum(1.0, np.abs(rhs))


def _bounding_box(lp: PolytopeLP, H: np.ndarray, h: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """``[lo, up]`` ⊇ X_0 when that pays off (n > 2 and X_0 bounded), else None: a
    coordinate's bounds from X_0's own rows ``±c eᵢ`` when it has both (exact, no LP), else
    two LPs (one for an X_0 symmetric in floating point: max −xᵢ = max xᵢ)."""
    n = H.shape[1]
    if n <= 2:
        return None
    lo, up = axis_box(H, h, partial=True)
    todo = np.flatnonzero(~(np.isfinite(lo) & np.isfinite(up)))
    if not todo.size:
        return lo, up
    E = np.eye(n)[todo]
    if _mirror(H, h) is not None:
        values, statuses = lp.maximize_many(E)
        values = np.concatenate([values, values])
    else:
        values, statuses = lp.maximize_many(np.vstack([E, -E]))
    if any(st is not SolveStatus.OPTIMAL for st in statuses):
        return None
    lo[todo], up[todo] = -values[todo.size:], values[:todo.size]
    return lo, up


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
    """Per-facet margins ``b_i − max_{x∈Ω, w∈W} a_iᵀ(A_K x + w)``: RPI iff all ≥ 0
    (each a lower bound of the true margin); ``fresh_lps``: how many facets needed an LP;
    ``own_successor``: the facets with ``a_iᵀA_K = a_iᵀ`` exactly and ``h(W, a_i) = 0``
    (margin exactly 0, no LP)."""

    margins: np.ndarray
    fresh_lps: int | None = None
    own_successor: np.ndarray | None = None

    @property
    def worst(self) -> float:
        return float(self.margins.min()) if self.margins.size else 0.0

    @property
    def worst_moving(self) -> float:
        """The least margin over the facets that are not their own successors (0 if none)."""
        m = self.margins if self.own_successor is None else self.margins[~self.own_successor]
        return float(m.min()) if m.size else 0.0


def certify_rpi(A_K: np.ndarray, Omega: HPolytope, W: ConvexSet | None, *,
                hints: Hints | None = None) -> RPICertificate:
    """RPI check of ``Ω``: per facet, ``b_i − h(W, a_i)`` minus a certified upper bound of
    ``max_{x∈Ω} a_iᵀA_K x``.

    Every bound is weak duality over Ω's own rows: for any ``μ ≥ 0``,
    ``yᵀx ≤ μᵀb + max_{x ∈ box} (y − Aᵀμ)ᵀx`` on Ω, so a margin ≥ 0 holds whatever the
    solver's accuracy and wherever μ came from. With ``hints`` (from :func:`max_rpi`) the
    multipliers are tried first: ``a_f``'s own row when ``a_iᵀA_K`` is a facet's direction
    (a successor that was kept) and the LP duals that found the successor implied,
    mapped onto Ω's facets; the box is X_0's. A facet whose margin so found is below
    ``1e-10·max(1, |b|)`` gets a fresh LP over Ω
    (:meth:`~umpc_cli.core.sets.lp.PolytopeLP.support_upper`: the same bound with the
    solver's own multipliers), as every facet does without hints or a box. A facet that is
    its own successor (``a_iᵀA_K = a_iᵀ`` in floating point, ``h(W, a_i) = 0``) has margin
    ``b_i − max_Ω a_iᵀx = 0`` exactly, without an LP.
    """
    Y = Omega.A @ A_K
    dist = W.support(Omega.A) if W is not None else np.zeros(Omega.n_facets)
    m = Omega.n_facets
    own = np.all(Y == Omega.A, axis=1) & (dist == 0.0)
    reach = np.where(own, Omega.b, np.inf)
    box = None
    if hints is not None and hints.box is not None and m:
        box = _padded(hints.box)
        reach = np.where(own, reach, _hinted_reach(Y, Omega, hints, box))
    scale = max(1.0, float(np.abs(Omega.b).max(initial=0.0)))
    weak = np.flatnonzero((Omega.b - reach - dist < _ROOM * scale) & ~own)
    if weak.size:
        reach[weak] = _lp_bounds(Omega, Y[weak], box, None if hints is None else hints.lp,
                                 "RPI certificate")
    return RPICertificate(Omega.b - reach - dist, int(weak.size), own)


def _padded(box: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray] | None:
    """HiGHS's box values, widened by 1e-9 (1 + |value|)."""
    if box is None:
        return None
    lo, up = box
    pad = 1e-9 * (1.0 + np.maximum(np.abs(lo), np.abs(up)))
    return lo - pad, up + pad


def support_bounds(Omega: HPolytope, Y: np.ndarray, *,
                   box: tuple[np.ndarray, np.ndarray] | None = None,
                   lp: PolytopeLP | None = None) -> np.ndarray:
    """Certified upper bounds of ``h(Ω, y)`` for the rows y of Y, by weak duality over Ω's
    own rows (``box`` ⊇ Ω bounds the residual): a y along a facet ``a_f`` (unit directions
    equal to 1e-12) takes ``μ = yᵀa_f / |a_f|²`` on it, with no LP; the others
    :func:`_lp_bounds` (on ``lp``, an LP over Ω's half-spaces, when given)."""
    A, b = Omega.A, Omega.b
    reach = np.full(Y.shape[0], np.inf)
    if box is not None and A.shape[0]:
        unit = A / np.linalg.norm(A, axis=1)[:, None]
        cos = (Y / np.linalg.norm(Y, axis=1)[:, None]) @ unit.T
        f = np.argmax(cos, axis=1)
        mu = np.einsum("ij,ij->i", Y, A[f]) / np.einsum("ij,ij->i", A[f], A[f])
        r = Y - mu[:, None] * A[f]
        bound = mu * b[f] + np.maximum(r * box[0], r * box[1]).sum(axis=1)
        reach = np.where((cos[np.arange(Y.shape[0]), f] >= 1.0 - 1e-12) & (mu > 0), bound,
                         np.inf)
    rest = np.flatnonzero(~np.isfinite(reach))
    if rest.size:
        reach[rest] = _lp_bounds(Omega, Y[rest], box, lp, "support bound")
    return reach


def _lp_bounds(Omega: HPolytope, Y: np.ndarray, box: tuple[np.ndarray, np.ndarray] | None,
               lp: PolytopeLP | None, what: str) -> np.ndarray:
    """``max yᵀx`` over Ω bounded by weak duality over Ω's own rows. With ``lp`` (an LP
    whose finite rows are Ω's half-spaces, scaled: an iteration's own, no new HiGHS model)
    and a ``box``, its duals are mapped onto Ω's facets (unit rows equal to 1e-12) and the
    bound ``μᵀb + max_box (y − Aᵀμ)ᵀx`` is computed with Ω's rows; a row whose duals do not
    map, and every row without them, gets a fresh LP over Ω
    (:meth:`~umpc_cli.core.sets.lp.PolytopeLP.support_upper`, the same bound)."""
    A, b = Omega.A, Omega.b
    out = np.full(Y.shape[0], np.inf)
    if lp is not None and box is not None and A.shape[0]:
        L, c = lp.rows
        finite = np.isfinite(c)
        norm_L = np.linalg.norm(L, axis=1)
        norm_A = np.linalg.norm(A, axis=1)
        match = (L / np.maximum(norm_L, 1e-300)[:, None]) @ (A / norm_A[:, None]).T
        facet = np.where(finite & (match.max(axis=1) >= 1.0 - 1e-12),
                         np.argmax(match, axis=1), -1)
        for k, y in enumerate(Y):
            r = lp.maximize(y)
            if not r.ok or r.row_dual is None:
                continue
            lam = np.where(finite, np.maximum(r.row_dual, 0.0), 0.0)
            if (lam[facet < 0] > 0).any():
                continue
            mu = np.zeros(A.shape[0])
            on = lam > 0
            np.add.at(mu, facet[on], lam[on] * norm_L[on] / norm_A[facet[on]])
            res = y - mu @ A
            out[k] = mu @ b + float(np.maximum(res * box[0], res * box[1]).sum())
    fresh = np.flatnonzero(~np.isfinite(out))
    if fresh.size:
        out[fresh] = PolytopeLP(A, b).support_upper(Y[fresh], what=what, box=box)
    return out


def _hinted_reach(Y: np.ndarray, Omega: HPolytope, hints: Hints,
                  box: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The smallest weak-duality bound of ``max_{x∈Ω} y_iᵀx`` over the hinted multipliers."""
    A, b = Omega.A, Omega.b
    lo, up = box

    def bound(mu: np.ndarray, y: np.ndarray) -> np.ndarray:  # rows of mu ≥ 0 over Ω's rows
        r = y - mu @ A
        return mu @ b + np.maximum(r * lo, r * up).sum(axis=-1)

    norm_A = np.linalg.norm(A, axis=1)
    unit = A / norm_A[:, None]
    # a successor kept as a facet: μ = (y_i·a_f / |a_f|²) e_f on the facet most parallel
    cos = (Y / np.maximum(np.linalg.norm(Y, axis=1), 1e-300)[:, None]) @ unit.T
    f = np.argmax(cos, axis=1)
    mu = np.zeros((Y.shape[0], A.shape[0]))
    mu[np.arange(Y.shape[0]), f] = np.maximum(np.einsum("ij,ij->i", Y, A[f]), 0.0) / norm_A[f]**2
    reach = bound(mu, Y)
    # the duals that found a successor implied, over the kept rows → Ω's facets
    K = hints.rows
    norm_K = np.linalg.norm(K, axis=1)
    match = (K / norm_K[:, None]) @ unit.T
    facet_of = np.where(match.max(axis=1) >= 1.0 - 1e-12, np.argmax(match, axis=1), -1)
    for r, (idx, lam) in hints.duals.items():
        i = facet_of[r]
        if i < 0:
            continue
        to = facet_of[idx]
        ok = to >= 0
        mu_i = np.zeros(A.shape[0])
        # y_i = (|a_i| / |k_r|) k_r A_K and k_s = (|k_s| / |a_f|) a_f
        np.add.at(mu_i, to[ok], lam[ok] * norm_K[idx[ok]] / norm_A[to[ok]])
        mu_i *= norm_A[i] / norm_K[r]
        reach[i] = min(reach[i], float(bound(mu_i, Y[i])))
    return reach
