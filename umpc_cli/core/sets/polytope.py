"""H-polytopes ``{x : A x ≤ b}``: support by LP, redundancy removal, vertices (low n)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.lp import PolytopeLP, solve_lp
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import EmptySetError, SolverError


@dataclass(frozen=True, eq=False)
class HPolytope(ConvexSet):
    """``{x : A x ≤ b}``. The LP used for support queries is built once and cached."""

    A: np.ndarray
    b: np.ndarray

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        b = np.asarray(self.b, dtype=float).ravel()
        if A.shape[0] != b.size:
            raise ValueError(f"HPolytope: A has {A.shape[0]} rows but b has {b.size} entries")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "_lp", None)

    @property
    def dim(self) -> int:
        return self.A.shape[1]

    @property
    def n_facets(self) -> int:
        """Number of inequalities (after :func:`remove_redundancy`, the facets)."""
        return self.A.shape[0]

    @property
    def is_polytopic(self) -> bool:
        return True

    def to_hpolytope(self) -> HPolytope:
        return self

    def lp(self) -> PolytopeLP:
        """The cached support-function LP over this polytope."""
        if self._lp is None:  # type: ignore[has-type]
            object.__setattr__(self, "_lp", PolytopeLP(self.A, self.b))
        return self._lp  # type: ignore[return-value]

    def support(self, Y: np.ndarray) -> np.ndarray:
        Y = np.asarray(Y, dtype=float).reshape(-1, self.dim)
        return self.lp().support(Y)

    def contains(self, X: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Membership of each row of ``X`` (or one point), with slack ``tol``."""
        X = np.asarray(X, dtype=float)
        return np.all(X @ self.A.T <= self.b + tol, axis=-1)

    def margin(self, X: np.ndarray) -> np.ndarray:
        """``max_i (a_iᵀx − b_i)`` per point: ≤ 0 inside."""
        X = np.asarray(X, dtype=float)
        return np.max(X @ self.A.T - self.b, axis=-1)

    def normalized(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows scaled to ``a_iᵀx ≤ 1`` (needs ``b > 0``); returns ``(A/b, mask kept)``."""
        return self.A / self.b[:, None], self.b > 0

    def chebyshev_ball(self) -> tuple[np.ndarray, float]:
        """Center and radius of the largest inscribed 2-norm ball (one LP).

        Raises
        ------
        EmptySetError
            If the polytope is empty.
        """
        norms = np.linalg.norm(self.A, axis=1)
        n = self.dim
        A = np.hstack([self.A, norms[:, None]])
        c = np.zeros(n + 1)
        c[-1] = 1.0
        upper = np.full(n + 1, np.inf)
        upper[-1] = 1e9
        res = solve_lp(c, A, self.b, lower=np.r_[np.full(n, -np.inf), 0.0], upper=upper,
                       maximize=True)
        if res.status is SolveStatus.INFEASIBLE:
            raise EmptySetError("polytope is empty", check="nonempty")
        if not res.ok:
            raise SolverError(f"Chebyshev ball LP returned {res.status.value}")
        return res.x[:n], float(res.x[n])

    def is_empty(self) -> bool:
        """Whether ``{x : Ax ≤ b}`` has no point (one LP)."""
        res = solve_lp(np.zeros(self.dim), self.A, self.b)
        if res.status is SolveStatus.INFEASIBLE:
            return True
        if not res.ok:
            raise SolverError(f"emptiness LP returned {res.status.value}")
        return False

    def is_bounded(self) -> bool:
        """Bounded iff the support is finite on ±e_i (2n LPs)."""
        lp = self.lp()
        for y in np.vstack([np.eye(self.dim), -np.eye(self.dim)]):
            r = lp.maximize(y)
            if r.status in (SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
                return False
            if not r.ok:
                raise SolverError(f"boundedness LP returned {r.status.value}")
        return True

    def vertices(self) -> np.ndarray:
        """Vertices (rows), by half-space intersection around the Chebyshev center.

        Meant for low dimension (plots, 2-D areas); cost grows combinatorially with n.
        """
        from scipy.spatial import HalfspaceIntersection

        if self.dim == 1:
            a = self.A[:, 0]
            up = np.min(self.b[a > 0] / a[a > 0])
            lo = np.max(self.b[a < 0] / a[a < 0])
            return np.array([[lo], [up]])
        center, radius = self.chebyshev_ball()
        if radius <= 1e-12:
            raise EmptySetError("polytope has an empty interior", check="full-dimensional")
        hs = HalfspaceIntersection(np.hstack([self.A, -self.b[:, None]]), center)
        V = hs.intersections
        return _unique_rows(V)

    def volume(self) -> float:
        """Lebesgue measure (area for n = 2), from the vertices."""
        from scipy.spatial import ConvexHull

        return float(ConvexHull(self.vertices()).volume)


def _unique_rows(V: np.ndarray, decimals: int = 9) -> np.ndarray:
    _, idx = np.unique(np.round(V, decimals), axis=0, return_index=True)
    return V[np.sort(idx)]


def hull_to_hpolytope(V: np.ndarray) -> HPolytope:
    """H-representation of ``conv V`` (scipy Qhull); rows are the facets."""
    from scipy.spatial import ConvexHull

    V = np.atleast_2d(np.asarray(V, dtype=float))
    if V.shape[1] == 1:
        return HPolytope(np.array([[1.0], [-1.0]]), np.array([V.max(), -V.min()]))
    hull = ConvexHull(V)
    eq = hull.equations  # a·x + c ≤ 0
    A, b = eq[:, :-1], -eq[:, -1]
    return _dedupe(HPolytope(A, b))


def _dedupe(P: HPolytope, decimals: int = 9) -> HPolytope:
    norms = np.linalg.norm(P.A, axis=1)
    keep = norms > 0
    A = P.A[keep] / norms[keep, None]
    b = P.b[keep] / norms[keep]
    _, idx = np.unique(np.round(np.hstack([A, b[:, None]]), decimals), axis=0, return_index=True)
    idx = np.sort(idx)
    return HPolytope(A[idx], b[idx])


def _dedupe_exact(P: HPolytope, decimals: int = 14) -> HPolytope:
    """Rows scaled to unit norm; of rows equal up to the rounding of that scaling (unit
    normals equal to ``decimals`` digits) the smallest ``b`` is kept, in first-occurrence
    order: the copies' half-spaces differ by rounding only, and the kept one is the
    tightest (:func:`_dedupe`, for Qhull's facets, merges up to 1e-9 and keeps the first)."""
    return _dedupe_exact_rows(P, decimals)[0]


def _dedupe_exact_rows(P: HPolytope, decimals: int = 14) -> tuple[HPolytope, np.ndarray]:
    """:func:`_dedupe_exact` and, per kept row, the index of a row of P with its ``b``."""
    norms = np.linalg.norm(P.A, axis=1)
    A = P.A / norms[:, None]
    b = P.b / norms
    _, first, inv = np.unique(np.round(A, decimals), axis=0, return_index=True,
                              return_inverse=True)
    inv = np.asarray(inv).ravel()
    bmin = np.full(first.size, np.inf)
    np.minimum.at(bmin, inv, b)
    source = first.copy()
    for k in range(b.size):  # the row that gives each group's smallest b
        if b[k] < b[source[inv[k]]]:
            source[inv[k]] = k
    order = np.argsort(first)
    return HPolytope(A[first[order]], bmin[order]), source[order]


def remove_redundancy(P: HPolytope, tol: Tolerances = DEFAULT_TOLERANCES,
                      rays: np.ndarray | None = None, lp: PolytopeLP | None = None
                      ) -> HPolytope:
    """Irredundant H-representation: drop each row implied by the others (one LP per row).

    Zero rows with ``b ≥ 0`` and exact duplicates (the same unit-norm row; the smallest
    ``b`` is kept) are dropped first. A row ``a_iᵀx ≤ b_i`` is redundant when ``max aᵢᵀx``
    over the other rows is ``≤ b_i``, with no tolerance: dropping a row that cuts by τ > 0
    would enlarge the set by τ (a claimed X_f could leave X_0), so a row implied only "up
    to a tolerance" is kept (an extra inequality is safe, a lost one is not). Rows are
    tested in order and removed as they are found redundant, so near-duplicates keep one.
    ``rays``: more directions from 0 for :func:`_hit_first` (e.g. points an iteration's
    LPs found); a row such a ray leaves through alone is kept without an LP. ``lp``: a
    :class:`PolytopeLP` over exactly P's rows (an iteration's own, warm), used for the LPs
    in place of a new HiGHS model; its rows are relaxed as they are dropped.

    Raises
    ------
    EmptySetError
        If a zero row has ``b < 0`` or the polytope is empty.
    """
    norms = np.linalg.norm(P.A, axis=1)
    zero = norms <= 1e-14
    if np.any(zero & (P.b < 0)):
        raise EmptySetError("a zero row with negative right-hand side: the set is empty",
                            check="nonempty")
    nonzero = np.flatnonzero(~zero)
    Q, source = _dedupe_exact_rows(HPolytope(P.A[nonzero], P.b[nonzero]))
    m = Q.n_facets
    if m <= 1:
        return Q
    keep = np.ones(m, dtype=bool)
    box = axis_box(Q.A, Q.b)
    if box is not None:  # implied by the box of the rows ±c eᵢ (kept): no LP
        single = np.count_nonzero(Q.A, axis=1) == 1
        lo, up = box
        keep = single | (np.maximum(Q.A * lo, Q.A * up).sum(axis=1) > Q.b)
    sure = _hit_first(Q, rays) & keep
    if lp is None:
        rows = _RowLP(Q.A, np.where(keep, Q.b, np.inf), tol)
    else:  # P's own rows (Q's up to the scaling): the copies and rows implied already off
        rows = _RowLP.over(lp, Q.A, P.b[nonzero[source]], nonzero[source])
        for i in np.setdiff1d(np.arange(P.n_facets), nonzero[source[keep]]):
            lp.set_upper(int(i), np.inf)
    if rows.plp.maximize(np.zeros(Q.dim)).status is SolveStatus.INFEASIBLE:
        raise EmptySetError("polytope is empty", check="nonempty")
    for i in np.flatnonzero(keep & ~sure):
        value = rows.max_without(i)
        if value is not None and value <= Q.b[i]:
            keep[i] = False
            rows.drop(i)
    return HPolytope(Q.A[keep], Q.b[keep])


def _hit_first(P: HPolytope, extra: np.ndarray | None = None) -> np.ndarray:
    """Rows certainly irredundant (b > 0 only, else none): a ray from 0 leaves P through
    row i alone (the next row is crossed ≥ 1e-9 later), so a point just beyond row i
    satisfies every other row strictly. Rays along each normal ``a_i`` and along
    ``H⁻¹a_i`` (``H = Σ a_k a_kᵀ / b_k²``, the barrier's Hessian at 0: the normals seen in
    P's own metric, which reach the facets of a thin P that plain normals miss), and along
    the rows of ``extra``."""
    m = P.n_facets
    if m < 2 or not np.all(P.b > 0):
        return np.zeros(m, dtype=bool)
    D = [P.A] if extra is None or not len(extra) else [P.A, np.atleast_2d(extra)]
    G = P.A / P.b[:, None]
    try:
        D.append(np.linalg.solve(G.T @ G, P.A.T).T)
    except np.linalg.LinAlgError:
        pass
    hit = np.zeros(m, dtype=bool)
    for rays in D:
        S = rays @ P.A.T
        with np.errstate(divide="ignore"):
            T = np.where(S > 0, P.b[None, :] / np.where(S > 0, S, 1.0), np.inf)
        first = np.argmin(T, axis=1)
        k = np.arange(rays.shape[0])
        t1 = T[k, first].copy()
        T[k, first] = np.inf
        alone = np.isfinite(t1) & (T.min(axis=1) > t1 * (1.0 + 1e-9))
        hit[first[alone]] = True
    return hit


class _RowLP:
    """One LP over the rows of a polytope, with rows relaxed or dropped in place."""

    def __init__(self, A: np.ndarray, b: np.ndarray, tol: Tolerances) -> None:
        self.A, self.b = A, b.copy()
        self.plp = PolytopeLP(A, b, tol=tol)
        self.at = np.arange(A.shape[0])  # row i is the LP's row at[i]

    @classmethod
    def over(cls, plp: PolytopeLP, A: np.ndarray, b: np.ndarray, at: np.ndarray) -> _RowLP:
        """Row i (objective ``A[i]``) is ``plp``'s row ``at[i]``, of right-hand side ``b[i]``."""
        self = cls.__new__(cls)
        self.A, self.b, self.plp, self.at = A, b.copy(), plp, at
        return self

    def max_without(self, i: int) -> float | None:
        """``max a_iᵀx`` with row i relaxed; ``None`` if unbounded (row not redundant)."""
        self.plp.set_upper(int(self.at[i]), np.inf)
        r = self.plp.maximize(self.A[i])
        self.plp.set_upper(int(self.at[i]), self.b[i])
        if r.status in (SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
            return None
        if r.status is SolveStatus.INFEASIBLE:
            raise EmptySetError("polytope is empty", check="nonempty")
        if not r.ok:
            raise SolverError(f"redundancy LP for row {i} returned {r.status.value}")
        return r.value

    def drop(self, i: int) -> None:
        self.b[i] = np.inf
        self.plp.set_upper(int(self.at[i]), np.inf)


def axis_box(A: np.ndarray, b: np.ndarray, *, partial: bool = False
             ) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lo, up)`` ⊇ ``{x : A x ≤ b}`` from its rows with one nonzero entry, when they
    bound every coordinate on both sides (no LP, exact up to one rounding), else None
    (``partial``: the bounds they give, ∓inf where none)."""
    A = np.atleast_2d(A)
    single = np.count_nonzero(A, axis=1) == 1
    lo, up = np.full(A.shape[1], -np.inf), np.full(A.shape[1], np.inf)
    for a, v in zip(A[single], b[single], strict=True):
        i = int(np.flatnonzero(a)[0])
        if a[i] > 0:
            up[i] = min(up[i], v / a[i])
        else:
            lo[i] = max(lo[i], v / a[i])
    if not partial and not (np.all(np.isfinite(lo)) and np.all(np.isfinite(up))):
        return None
    return lo, up


def axis_bounds(P: HPolytope, rtol: float = 0.0) -> tuple[np.ndarray, np.ndarray] | None:
    """``(lower, upper)`` of P when every row is ±(a multiple of) a unit vector, entries below
    ``rtol·max|a|`` counting as zero (bounds a row does not give are ∓inf); else ``None``."""
    n = P.dim
    lo, hi = np.full(n, -np.inf), np.full(n, np.inf)
    for a, b in zip(P.A, P.b, strict=True):
        nz = np.flatnonzero(np.abs(a) > rtol * np.abs(a).max())
        if nz.size != 1:
            return None
        i = int(nz[0])
        if a[i] > 0:
            hi[i] = min(hi[i], b / a[i])
        else:
            lo[i] = max(lo[i], b / a[i])
    return lo, hi
