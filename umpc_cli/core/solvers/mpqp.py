"""Exact enumeration of the critical regions of a parametric QP (explicit MPC).

For ``min ½dᵀHd + (Fθ)ᵀd s.t. G d ≤ h − G_θ θ`` (H ≻ 0) the optimizer is piecewise affine
on a polyhedral partition of the feasible parameters: on the critical region of an active
set 𝒜 (linearly independent rows), ``d = Dθ + e`` with the region
``{θ : G d − h + G_θ θ ≤ 0 (inactive rows), λ_𝒜 = Lθ + l ≥ 0}`` (formulas in
:mod:`umpc_cli.core.solvers.explicit`, which builds each region).

The partition is explored region by region across facets (Bemporad et al. 2002; Tøndel,
Johansen & Bemporad 2003): for every irredundant facet of a region (one LP per row gives
both irredundancy and the facet's Chebyshev centre), a point just across it is either

* inside a region already found (a neighbour),
* in the region of the guessed neighbour active set (row added for a primal facet, removed
  for a dual one), checked, or else of the active set of a checked QP solution there, or
* infeasible (the facet lies on the boundary of the feasible parameter set).

Every facet of every region is accounted for; a facet whose neighbour could not be
resolved (degenerate active sets at all tried points) is counted, and the result says
whether the enumeration is complete. Regions thinner than the crossing step
(``1e-7 (1 + |θ|)``) can be missed by the crossing; after it, sampled feasible parameters
that no region holds (uniform on the feasible set's bounding box and by hit-and-run) seed
new regions, whose facets are crossed in turn (up to :data:`REPAIR_SWEEPS` rounds).

A region's rows are dropped only when implied (:func:`_facets`): a region is never
larger than its critical region, so its law is exact wherever it answers. The published
law is verified independently (:mod:`umpc_cli.core.verification.explicit_law`).
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.sets.lp import PolytopeLP, polygon_vertices, solve_lp
from umpc_cli.core.solvers.explicit import Region, RegionCache, active_set
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.status import SolveStatus


@dataclass(frozen=True, eq=False)
class CriticalRegion:
    """One region ``{θ : A θ ≤ b}`` (irredundant rows) with ``d = Dθ + e``; ``centre`` and
    ``radius`` of a ball inside it (its Chebyshev ball, or one found along the ray that
    entered it: :meth:`MPQP.region`)."""

    active: tuple[int, ...]
    A: np.ndarray
    b: np.ndarray
    D: np.ndarray
    e: np.ndarray
    centre: np.ndarray
    radius: float
    kind: np.ndarray | None = None
    """Each row's origin (:meth:`MPQP.halfspaces`), for the neighbour across it."""


@dataclass(frozen=True, eq=False)
class Enumeration:
    """The regions found and how the partition was certified.

    ``complete``: every facet led to a known region or to infeasibility, within the
    budget; ``stopped`` names the budget that ran out (``None`` if none did).
    """

    regions: list[CriticalRegion]
    facets_to_neighbours: int
    facets_on_boundary: int
    unresolved_facets: int
    qp_solves: int
    seconds: float
    stopped: str | None
    repaired: int = 0
    """Regions found at sampled parameters in no region after the facet crossing."""

    @property
    def complete(self) -> bool:
        return self.stopped is None and self.unresolved_facets == 0


def _chebyshev(A: np.ndarray, b: np.ndarray, A_eq: np.ndarray | None = None,
               b_eq: np.ndarray | None = None, cap: float = 1e6,
               norms: np.ndarray | None = None) -> tuple[np.ndarray, float] | None:
    """Centre and radius of the largest ball in ``{Aθ ≤ b}`` (within ``A_eq θ = b_eq``;
    ``norms`` the rows' norms within that subspace, default their full norms); ``None``
    if empty.

    The radius returned is the centre's least slack (``min (b − Aθ) / norms``), never the
    LP's value: HiGHS's centre may violate rows by its tolerance (1e-7), which is more
    than a thin region's radius (the vehicle's law had 9 regions of radius 4e-9 whose
    centres lay 1e-8 outside them, so the verification found those centres in no region).
    Where the two differ the LP is solved again with tolerances of :data:`FINE_LP`."""
    n = A.shape[1]
    if norms is None:
        norms = np.linalg.norm(A, axis=1)
    c = np.zeros(n + 1)
    c[-1] = 1.0
    Aeq = None if A_eq is None else np.hstack([A_eq, np.zeros((A_eq.shape[0], 1))])
    out = None
    for feasibility in (None, FINE_LP):
        res = solve_lp(c, np.hstack([A, norms[:, None]]), b, Aeq, b_eq,
                       lower=np.r_[np.full(n, -np.inf), -1.0],
                       upper=np.r_[np.full(n, np.inf), cap], maximize=True, presolve=False,
                       feasibility=feasibility)
        if res.status is not SolveStatus.OPTIMAL:
            return out
        x, r = res.x[:n], float(res.x[n])
        far = norms > 1e-12  # a row parallel to the subspace does not bound the ball
        true = float(np.min((b[far] - A[far] @ x) / norms[far], initial=r))
        out = (x, min(r, true))
        if true >= r - 1e-12 * (1.0 + np.abs(x).max()):
            break
    return out


FINE_LP = 1e-10
"""HiGHS's feasibility tolerances for a Chebyshev LP whose centre missed its rows."""


RAY_BALL = 1e-6
"""Least radius of a ray's ball (relative): Qhull, started from a point nearer a row than
that, loses digits in the region's vertices (a thin region gets its Chebyshev centre)."""


def _ray_ball(A: np.ndarray, b: np.ndarray, theta: np.ndarray, ray: np.ndarray
              ) -> tuple[np.ndarray, float] | None:
    """A ball in ``{Aθ ≤ b}`` (unit rows) without an LP: at the midpoint of the chord from
    θ along ``ray``, with radius its least slack; ``None`` if that is below
    :data:`RAY_BALL` (1 + |θ|) (then the caller solves the Chebyshev LP)."""
    rate = A @ ray
    gap = b - A @ theta
    ahead = rate > 1e-12
    if not ahead.any():
        return None
    t = 0.5 * float(np.min(np.maximum(gap[ahead], 0.0) / rate[ahead]))
    p = theta + t * ray
    r = float(np.min(b - A @ p))
    return (p, r) if r > RAY_BALL * (1.0 + np.abs(theta).max()) else None


REPAIR_SWEEPS = 3
"""Rounds of sampling for parameters in no region (each followed by facet crossing)."""
ZERO_ROW_TOL = 1e-12
"""A region row independent of θ (``0 ≤ b``) with ``b`` below ``−ZERO_ROW_TOL (1 + |b|)``
makes the region empty."""


class MPQP:
    """The parametric QP and its region builder (see module docstring)."""

    def __init__(self, H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray,
                 G_p: np.ndarray) -> None:
        self.H, self.F, self.G, self.h, self.G_p = H, F, G, h, G_p
        self.cache = RegionCache(H, F, G, h, G_p)
        self.solver = DenseQP(H, np.zeros((0, H.shape[0])), G)
        self._l = np.full(G.shape[0], -np.inf)
        self.solves = 0

    def solve(self, theta: np.ndarray) -> tuple[str, np.ndarray | None, np.ndarray | None]:
        """The QP at θ: ``("optimal", d, multipliers)``, ``("infeasible", None, None)`` or
        ``("failed", None, None)``. DAQP first (its dual active set answers these small
        dense QPs in tens of µs; what it finds is only a guess of the active set, which
        :meth:`region` then proves), the checked :class:`DenseQP` where it fails."""
        import daqp

        self.solves += 1
        f, u = self.F @ theta, self.h - self.G_p @ theta
        x, _, flag, info = daqp.solve(self.H, f, self.G, u, primal_tol=1e-12)
        if flag == 1:
            return "optimal", np.asarray(x), np.asarray(info["lam"])
        if flag == -1:
            return "infeasible", None, None
        res = self.solver.solve(f, np.zeros(0), self._l, u)
        if res.status in (SolveStatus.INFEASIBLE, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
            return "infeasible", None, None
        return ("optimal", res.x, res.z) if res.ok else ("failed", None, None)

    def halfspaces(self, reg: Region) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Region rows ``A θ ≤ b`` and their kind: row index i ≥ 0 of G for a primal row,
        ``−1 − j`` for the multiplier of the j-th active row."""
        inactive = np.setdiff1d(np.arange(self.G.shape[0]), reg.active)
        A = np.vstack([reg.S[inactive], -reg.L])
        b = np.concatenate([-reg.s[inactive], reg.l])
        kind = np.concatenate([inactive, -1 - np.arange(len(reg.active))])
        norms = np.linalg.norm(A, axis=1)
        keep = norms > 1e-12 * (1.0 + np.abs(b))
        if np.any(~keep & (b < -ZERO_ROW_TOL * (1.0 + np.abs(b)))):
            # a row independent of θ that fails everywhere (e.g. a copy of an active row
            # with a smaller right-hand side): the region is empty, not all of θ-space
            empty = np.zeros((1, A.shape[1])), np.array([-1.0]), np.array([-1], dtype=int)
            return empty
        return A[keep] / norms[keep, None], b[keep] / norms[keep], kind[keep]

    def region(self, active: tuple[int, ...], theta: np.ndarray,
               ray: np.ndarray | None = None) -> CriticalRegion | None:
        """The full-dimensional critical region of ``active`` if it contains θ.

        With ``ray`` (the facet normal θ was stepped along): the ball at the midpoint of the
        chord of the region from θ along it, when its radius is above :data:`RAY_BALL`, else
        (and without a ray) the Chebyshev ball (one LP)."""
        reg = self.cache.build(active)
        if reg is None or not reg.inside(theta[None, :], self.cache.feas_tol,
                                         self.cache.dual_tol)[0]:
            return None
        A, b, kind = self.halfspaces(reg)
        ball = None if ray is None else _ray_ball(A, b, theta, ray)
        if ball is None:
            ball = _chebyshev(A, b)
        if ball is None or ball[1] <= 1e-9 * (1.0 + np.abs(theta).max()):
            return None
        return CriticalRegion(tuple(active), A, b, reg.D, reg.e, ball[0], ball[1], kind)

    def region_at(self, theta: np.ndarray, rng: np.random.Generator, scale: float,
                  guess: tuple[int, ...] | None = None, ray: np.ndarray | None = None
                  ) -> CriticalRegion | str:
        """The region at θ (tried: ``guess``, the QP's active set, nearby points);
        ``"infeasible"`` or ``"unresolved"`` otherwise."""
        if guess is not None:
            r = self.region(guess, theta, ray)
            if r is not None:
                return r
        for attempt in range(6):
            pt = theta if attempt == 0 else theta + rng.uniform(-1, 1, theta.size) * scale * (
                4.0 ** attempt)
            status, x, z = self.solve(pt)
            if status == "infeasible":
                if attempt == 0:
                    return "infeasible"
                continue
            if status != "optimal":
                continue
            slack = self.G @ x - (self.h - self.G_p @ pt)
            active = active_set(z, slack)
            r = self.region(active, pt, ray)
            if r is None and len(active) > 1:  # e.g. copies of a row sharing a multiplier
                r = self.region(_independent(active, self.G), pt)
            if r is not None:
                return r
        return "unresolved"


def _independent(active: tuple[int, ...], G: np.ndarray) -> tuple[int, ...]:
    """The rows of an active set that raise the rank of ``G_𝒜``, in order (a dependent set,
    such as two copies of one constraint both active, has no unique multipliers and no
    region; its independent part is tried instead)."""
    kept: list[int] = []
    for i in active:
        M = G[[*kept, i]]
        if np.linalg.matrix_rank(M, tol=1e-10 * max(1.0, np.abs(M).max())) > len(kept):
            kept.append(i)
    return tuple(kept)


def _facets(reg: CriticalRegion, box: tuple[np.ndarray, np.ndarray] | None = None,
            bounds: list | None = None) -> tuple[list[int], list[tuple[int, np.ndarray]]]:
    """The rows that define a region and the facets to cross from it.

    Returns ``(rows, facets)``: ``rows`` are every row not proven redundant (the region
    is exactly ``{θ : A[rows] θ ≤ b[rows]}``: a row is dropped only when the others imply
    it, so refining a region never enlarges it), ``facets`` the rows with a facet of
    positive size, each with a point in its relative interior.

    In 3 or more dimensions, with ``box`` (a box holding the feasible parameter set), the
    region's vertices (:func:`_hull_facets`) decide most rows and LPs only the rest; then a
    box holding the region (its vertices' bounding box) is appended to ``bounds``.
    """
    A, b = reg.A, reg.b
    if A.shape[1] == 1:  # an interval: the binding lower and upper rows imply the rest
        out = []
        for sign in (1.0, -1.0):
            idx = np.flatnonzero(np.sign(A[:, 0]) == sign)
            if idx.size:
                i = idx[np.argmin(b[idx] / np.abs(A[idx, 0]))]
                out.append((int(i), np.array([b[i] / A[i, 0]])))
        return [i for i, _ in out], out
    if A.shape[1] == 2:
        edges = _polygon_facets(A, b)
        if edges is not None:
            return edges
    elif box is not None and reg.radius > HULL_MIN_RADIUS * (1.0 + np.abs(reg.centre).max()):
        hull = _hull_facets(reg, box, bounds)
        if hull is not None:
            return hull
    return _lp_facets(A, b, _candidates(A, b))


def _lp_facets(A: np.ndarray, b: np.ndarray, rows: list[int], test: list[int] | None = None
               ) -> tuple[list[int], list[tuple[int, np.ndarray]]]:
    """One LP per row of ``test`` (default ``rows``): the Chebyshev ball of its facet within
    the other ``rows`` (:func:`_facets`'s rule); returns the rows kept and the facets."""
    out, keep = [], []
    for i in rows if test is None else test:
        others = [j for j in rows if j != i]
        # the ball lies in the hyperplane a_iᵀθ = b_i: each other row's distance is
        # measured along its normal projected onto that hyperplane (the full norm would
        # call a facet beside a nearly parallel row "of radius 0")
        proj = A[others] - np.outer(A[others] @ A[i], A[i])
        ball = _chebyshev(A[others], b[others], A[i:i + 1], b[i:i + 1],
                          norms=np.linalg.norm(proj, axis=1))
        if ball is None and _implied(A[i], b[i], A[others], b[others]):
            continue  # the hyperplane misses the others' set: the row is implied
        keep.append(i)
        if ball is None:
            continue
        if ball[1] > 1e-10 * (1.0 + np.abs(ball[0]).max()):
            out.append((i, ball[0]))
    return keep, out


HULL_MIN_RADIUS = 1e-6
"""Regions whose inner ball is thinner than this (relative) get the LPs: Qhull, started
that near a row, loses digits in the vertices."""
HULL_FAR = 1e-6
"""A row whose slack is above ``HULL_FAR (1 + |b|)`` at every vertex of a region is implied
by the others; rows nearer than that without a facet of their own are decided by LP."""


def _hull_facets(reg: CriticalRegion, box: tuple[np.ndarray, np.ndarray],
                 bounds: list | None = None
                 ) -> tuple[list[int], list[tuple[int, np.ndarray]]] | None:
    """:func:`_facets` from the region's vertices (Qhull's halfspace intersection from the
    Chebyshev centre, one call instead of one LP per row).

    A bounded polytope is the hull of its vertices, so a row slack by more than
    :data:`HULL_FAR` at every vertex is implied and dropped; a row whose tight vertices
    span ``n − 1`` dimensions is a facet, crossed at their mean (a point of the facet's
    relative interior). The rows in between (near a vertex, or tight on a lower-dimensional
    face: nearly parallel rows, thin facets) are all kept, and :func:`_lp_facets` says which
    of them to cross (its LPs' tolerance, 1e-7, is too coarse to drop a row that cuts 1e-8
    deep: found on the vehicle, whose law then failed its verification by 1e-8). ``None``
    (the caller uses LPs) where Qhull fails, a vertex violates a row by more than 1e-7, or
    the region reaches ``box`` (widened by its size): the vertices are not trusted then.
    """
    from scipy.spatial import HalfspaceIntersection, QhullError

    A, b = reg.A, reg.b
    n = A.shape[1]
    lo, hi = box
    w = hi - lo + 1.0
    Ab = np.vstack([A, np.eye(n), -np.eye(n)])
    bb = np.concatenate([b, hi + w, w - lo])
    try:
        V = HalfspaceIntersection(np.hstack([Ab, -bb[:, None]]), reg.centre).intersections
    except (QhullError, ValueError):
        return None
    scale = 1.0 + np.abs(b)
    slack = b - V @ A.T
    if (not np.all(np.isfinite(V)) or np.any(slack < -1e-7 * scale)
            or np.any(bb[-2 * n:] - V @ Ab[-2 * n:].T <= 1e-6 * (1.0 + np.abs(bb[-2 * n:])))):
        return None
    on = slack <= 1e-9 * scale
    # every vertex is where n independent rows meet, or Qhull erred
    if np.any(on.sum(axis=1) < n) or np.any(_least_sv(
            [A[row] for row in on], n - 1) <= 1e-9):
        return None
    facets, sure = [], set()
    seen = set()
    keys = np.round(np.hstack([A, b[:, None]]), 9)
    cand = np.flatnonzero(on.sum(axis=0) >= n)
    tight = [V[on[:, i]] for i in cand]
    width = _least_sv([P[1:] - P[0] for P in tight], n - 2)
    for i, P, w in zip(cand, tight, width, strict=True):
        if w <= 1e-9 * (1.0 + np.abs(P).max()):
            continue
        sure.add(int(i))
        key = tuple(keys[i])
        if key not in seen:  # the same facet written by two rows: cross it once
            seen.add(key)
            facets.append((int(i), P.mean(axis=0)))
    near = np.flatnonzero(slack.min(axis=0) <= HULL_FAR * scale)
    doubt = [int(i) for i in near if int(i) not in sure]
    if doubt:  # kept whatever the LP says (an LP's tolerance is coarser than these rows')
        _, more = _lp_facets(A, b, [int(i) for i in near], doubt)
        sure.update(doubt)
        facets += [f for f in more if tuple(keys[f[0]]) not in seen]
    if bounds is not None:  # the vertices' box, widened past their rounding
        pad = 1e-9 * (1.0 + np.abs(V).max())
        bounds.append((V.min(axis=0) - pad, V.max(axis=0) + pad))
    return sorted(sure), facets


def _least_sv(Ms: list[np.ndarray], k: int) -> np.ndarray:
    """The (k+1)-th largest singular value of each matrix (0 where it has fewer), by one
    batched SVD per shape (one call per region instead of one per vertex or row)."""
    out = np.zeros(len(Ms))
    groups: dict[tuple[int, ...], list[int]] = {}
    for j, M in enumerate(Ms):
        if min(M.shape) > k:
            groups.setdefault(M.shape, []).append(j)
    for idx in groups.values():
        out[idx] = np.linalg.svd(np.stack([Ms[j] for j in idx]), compute_uv=False)[:, k]
    return out


IMPLIED_MARGIN = 1e-7
"""A row is dropped by LP only when the others keep it ``IMPLIED_MARGIN (1 + |b|)`` slack:
HiGHS's feasibility tolerance (1e-7) cannot tell a row that misses the others' set from one
that cuts it 1e-8 deep (the vehicle's law failed its verification by 1e-8 that way)."""


def _implied(a: np.ndarray, b: float, A: np.ndarray, B: np.ndarray) -> bool:
    """Whether ``aᵀθ ≤ b`` holds with :data:`IMPLIED_MARGIN` on ``{Aθ ≤ B}`` (one LP)."""
    res = solve_lp(a, A, B, maximize=True, presolve=False)
    return res.ok and res.value <= b - IMPLIED_MARGIN * (1.0 + abs(b))


def _candidates(A: np.ndarray, b: np.ndarray) -> list[int]:
    """Rows of ``{θ : Aθ ≤ b}`` (unit-norm rows) that may define it: of copies of a row
    (normals equal to 12 digits) the smallest ``b``, and only rows that cut the set's
    bounding box (2 n LPs, widened by 1e-6 relative): a row that holds on the whole box
    is implied. If a box LP fails, every row is a candidate."""
    _, inv = np.unique(np.round(A, 12), axis=0, return_inverse=True)
    inv = np.asarray(inv).ravel()
    best: dict[int, int] = {}
    for k, g in enumerate(inv):
        if g not in best or b[k] < b[best[g]]:
            best[int(g)] = k
    cand = np.array(sorted(best.values()))
    lp = PolytopeLP(A[cand], b[cand])
    n = A.shape[1]
    vals, stats = lp.maximize_many(np.vstack([np.eye(n), -np.eye(n)]))
    if any(st is not SolveStatus.OPTIMAL for st in stats):
        return [int(i) for i in cand]
    width = 1e-6 * (1.0 + np.abs(vals))
    hi, lo = vals[:n] + width[:n], -(vals[n:] + width[n:])
    reach = np.maximum(A[cand] * lo, A[cand] * hi).sum(axis=1)
    return [int(i) for i in cand[reach > b[cand]]]


def _polygon_facets(A: np.ndarray, b: np.ndarray
                    ) -> tuple[list[int], list[tuple[int, np.ndarray]]] | None:
    """2-D: from the vertices of a bounded polygon (exact pairwise intersections), the rows
    touching a vertex (every other row holds strictly at all vertices, so is implied) and
    the edges to cross, each with its midpoint; ``None`` if unbounded (then LPs are used)."""
    V = polygon_vertices(A, b)
    if V is None or len(V) < 3:
        return None
    on = np.abs(V @ A.T - b) <= 1e-9 * (1.0 + np.abs(b))  # (vertices, rows)
    rows = [int(i) for i in np.flatnonzero(on.any(axis=0))]
    out, seen = [], set()
    for i in np.flatnonzero(on.sum(axis=0) >= 2):
        P = V[on[:, i]]
        t = P @ np.array([-A[i, 1], A[i, 0]])
        lo, hi = P[np.argmin(t)], P[np.argmax(t)]
        if np.linalg.norm(hi - lo) <= 1e-10 * (1.0 + np.abs(P).max()):
            continue
        key = tuple(np.round(np.r_[A[i], b[i]], 9))
        if key in seen:  # the same facet written by two rows: cross it once
            continue
        seen.add(key)
        out.append((int(i), 0.5 * (lo + hi)))
    return rows, out


def enumerate_regions(H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray,
                      G_p: np.ndarray, *, max_regions: int = 5000, max_seconds: float = 60.0,
                      seed: int = 0, repair_samples: int = 3000) -> Enumeration:
    """All critical regions of the parametric QP (module docstring), explored from the
    Chebyshev centre of its feasible set in (d, θ); stops at ``max_regions`` regions or
    ``max_seconds`` (then ``complete`` is False and ``stopped`` says which)."""
    t0 = time.perf_counter()
    mp = MPQP(H, F, G, h, G_p)
    rng = np.random.default_rng(seed)
    nd, nt = F.shape
    start = _chebyshev(np.hstack([G, G_p]), h)
    if start is None:
        return Enumeration([], 0, 0, 0, mp.solves, time.perf_counter() - t0, None)
    theta0 = start[0][nd:]
    first = mp.region_at(theta0, rng, 1e-6 * (1.0 + np.abs(theta0).max()))
    if isinstance(first, str):
        return Enumeration([], 0, 0, 1, mp.solves, time.perf_counter() - t0, None)
    from umpc_cli.core.sets.sampling import parameter_box

    box = parameter_box(G, h, G_p)
    regions = [first]
    known = {first.active: 0}
    queue = deque([0])
    index = _Index(nt)
    index.add(first)
    counts = [0, 0, 0]
    stopped = None
    repaired = 0
    for sweep in range(1 + REPAIR_SWEEPS):
        if sweep:  # seed from sampled feasible points that no region holds (thin regions)
            added = _repair(mp, regions, known, index, queue, rng, repair_samples, box)
            repaired += added
            if not added:
                break
        stopped = _explore(mp, regions, known, index, queue, rng, t0, max_seconds,
                           max_regions, counts, box)
        if stopped:
            break
    neighbours, boundary, unresolved = counts
    return Enumeration(regions, neighbours, boundary, unresolved, mp.solves,
                       time.perf_counter() - t0, stopped, repaired)


def _explore(mp: MPQP, regions: list[CriticalRegion], known: dict, index: _Index,
             queue: deque, rng: np.random.Generator, t0: float, max_seconds: float,
             max_regions: int, counts: list[int],
             box: tuple[np.ndarray, np.ndarray] | None = None) -> str | None:
    """Cross every facet of every queued region (module docstring); ``counts`` =
    [facets to neighbours, on the boundary, unresolved] is updated; returns the budget
    that stopped it, if one did."""
    neighbours, boundary, unresolved = counts
    stopped = None
    while queue:
        if time.perf_counter() - t0 > max_seconds:
            stopped = f"time budget of {max_seconds:g} s"
            break
        idx = queue.popleft()
        reg = regions[idx]
        bounds: list = []
        rows, facets = _facets(reg, box, bounds)
        for i, c in facets:
            a = reg.A[i]
            step = 1e-7 * (1.0 + np.abs(c).max())
            theta = c + step * a
            guess = _neighbour_guess(reg, i, mp)
            if (guess in known and index.holds(known[guess], theta)) or index.find(theta):
                neighbours += 1
                continue
            found = mp.region_at(theta, rng, step, None if guess in known else guess, a)
            for far in (1e2, 1e4):  # a degenerate point across: step further out
                if found != "unresolved":
                    break
                theta = c + far * step * a
                if index.find(theta):
                    found = "known"
                    break
                found = mp.region_at(theta, rng, step, guess, a)
            if found == "known":
                neighbours += 1
                continue
            if found == "infeasible":
                boundary += 1
            elif found == "unresolved":
                unresolved += 1
            else:
                neighbours += 1
                if found.active not in known:
                    known[found.active] = len(regions)
                    regions.append(found)
                    index.add(found)
                    queue.append(len(regions) - 1)
                    if len(regions) >= max_regions:
                        stopped = f"region budget of {max_regions}"
                        break
        kind = None if reg.kind is None else reg.kind[rows]
        regions[idx] = CriticalRegion(reg.active, reg.A[rows], reg.b[rows], reg.D, reg.e,
                                      reg.centre, reg.radius, kind)
        index.reduced(idx, regions[idx], bounds[0] if bounds else None)
        if stopped:
            break
    counts[:] = [neighbours, boundary, unresolved]
    return stopped


def _repair(mp: MPQP, regions: list[CriticalRegion], known: dict, index: _Index,
            queue: deque, rng: np.random.Generator, samples: int,
            box: tuple[np.ndarray, np.ndarray] | None) -> int:
    """Regions at sampled feasible parameters in no region so far (uniform on the feasible
    set's bounding box, and as many hit-and-run points): a region thinner than the facet
    step is missed by the crossing and found here. Returns how many were added."""
    from umpc_cli.core.sets.sampling import hit_and_run

    G, h, G_p = mp.G, mp.h, mp.G_p
    P = [hit_and_run(G, h, G_p, samples, rng)]
    if box is not None:
        P.append(rng.uniform(box[0], box[1], size=(samples, G_p.shape[1])))
    P = np.vstack(P)
    added = 0
    for theta in P[~index.find_many(P)]:
        if index.find(theta):
            continue
        found = mp.region_at(theta, rng, 1e-7 * (1.0 + np.abs(theta).max()))
        if isinstance(found, CriticalRegion) and found.active not in known:
            known[found.active] = len(regions)
            regions.append(found)
            index.add(found)
            queue.append(len(regions) - 1)
            added += 1
    return added


def _neighbour_guess(reg: CriticalRegion, i: int, mp: MPQP) -> tuple[int, ...] | None:
    """Across a primal facet (row j of G becomes active): 𝒜 ∪ {j}; across a dual facet
    (λ_j reaches 0): 𝒜 \\ {j}."""
    kind = reg.kind
    if kind is None:
        full = mp.cache.build(reg.active)
        if full is None:
            return None
        _, _, kind = mp.halfspaces(full)
    k = int(kind[i])
    if k >= 0:
        return tuple(sorted((*reg.active, k)))
    j = reg.active[-1 - k]
    return tuple(a for a in reg.active if a != j)


class _Index:
    """Point location over the regions found so far: every region's rows stacked in one
    array, appended as regions are found (amortized O(1)), rebuilt from the regions'
    reduced rows when they are less than half of it (a region's reduced rows describe the
    same set, so the stacked rows are never stale). A region whose bounding box is known
    (:func:`_hull_facets`) is tested by :meth:`find` only where θ lies in that box."""

    def __init__(self, n: int) -> None:
        self._A = np.empty((256, n))
        self._b = np.empty(256)
        self._rows = 0
        self._starts = np.zeros(256, dtype=np.intp)
        self._n = 0
        self._blocks: list[tuple[np.ndarray, np.ndarray]] = []
        self._reduced_rows = 0
        self._lo = np.full((256, n), -np.inf)
        self._hi = np.full((256, n), np.inf)

    def add(self, reg: CriticalRegion) -> None:
        """Index a new region."""
        k = len(self._blocks)
        if k == self._lo.shape[0]:
            self._lo = np.vstack([self._lo, np.full_like(self._lo, -np.inf)])
            self._hi = np.vstack([self._hi, np.full_like(self._hi, np.inf)])
        self._blocks.append((reg.A, reg.b))
        self._reduced_rows += reg.A.shape[0]
        self._append(reg.A, reg.b)

    def reduced(self, k: int, reg: CriticalRegion,
                bounds: tuple[np.ndarray, np.ndarray] | None = None) -> None:
        """Region k's rows were reduced (the same set; ``bounds`` a box holding it, if
        known); compact when worthwhile."""
        if bounds is not None:
            self._lo[k], self._hi[k] = bounds
        self._reduced_rows += reg.A.shape[0] - self._blocks[k][0].shape[0]
        self._blocks[k] = (reg.A, reg.b)
        if self._reduced_rows < self._rows // 2:
            self._rows = self._n = 0
            for A, b in self._blocks:
                self._append(A, b)

    def _append(self, A: np.ndarray, b: np.ndarray) -> None:
        need = self._rows + A.shape[0]
        if need > self._A.shape[0]:
            cap = max(2 * self._A.shape[0], need)
            self._A = np.concatenate([self._A[:self._rows], np.empty((cap - self._rows,
                                                                       A.shape[1]))])
            self._b = np.concatenate([self._b[:self._rows], np.empty(cap - self._rows)])
        self._A[self._rows:need] = A
        self._b[self._rows:need] = b
        if self._n == self._starts.size:
            self._starts = np.concatenate([self._starts, np.zeros_like(self._starts)])
        self._starts[self._n] = self._rows
        self._n += 1
        self._rows = need

    def holds(self, k: int, theta: np.ndarray) -> bool:
        """Whether region k contains θ."""
        A, b = self._blocks[k]
        return bool(np.all(A @ theta <= b))

    def find_many(self, P: np.ndarray) -> np.ndarray:
        """Whether some region contains each row of P (blocks of points)."""
        out = np.zeros(len(P), dtype=bool)
        if not self._rows:
            return out
        A, b = self._A[:self._rows], self._b[:self._rows]
        step = max(1, 2_000_000 // self._rows)
        for i in range(0, len(P), step):
            V = P[i:i + step] @ A.T - b
            out[i:i + step] = np.any(np.maximum.reduceat(V, self._starts[:self._n], axis=1) <= 0.0,
                                     axis=1)
        return out

    def find(self, theta: np.ndarray) -> bool:
        """Whether some region contains θ (first the regions whose box holds θ, each by its
        own rows, when they are few; else every region's rows at once)."""
        if not self._rows:
            return False
        m = len(self._blocks)
        near = np.flatnonzero(np.all((self._lo[:m] <= theta) & (theta <= self._hi[:m]),
                                     axis=1))
        if near.size < m // 2:  # the stacked rows of those regions only
            if not near.size:
                return False
            ends = np.r_[self._starts[1:self._n], self._rows][near]
            lengths = ends - self._starts[near]
            first = np.r_[0, np.cumsum(lengths)[:-1]]
            rows = np.arange(int(lengths.sum())) + np.repeat(self._starts[near] - first,
                                                              lengths)
            v = self._A[rows] @ theta - self._b[rows]
            return bool(np.any(np.maximum.reduceat(v, first) <= 0.0))
        v = self._A[:self._rows] @ theta - self._b[:self._rows]
        return bool(np.any(np.maximum.reduceat(v, self._starts[:self._n]) <= 0.0))
