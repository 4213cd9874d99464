"""The one LP entry point of umpc, on HiGHS (highspy), with every answer re-checked.

All linear programs of the tool go through :func:`solve_lp` (one-off LPs, dense or sparse)
or :class:`PolytopeLP` (many objectives over one fixed polyhedron, warm-started). HiGHS's
model status is mapped to the shared :class:`~umpc_cli.core.status.SolveStatus`;
an "optimal" answer is accepted only if its primal feasibility, dual feasibility and
duality gap pass :class:`~umpc_cli.core.tolerances.Tolerances` (scipy's `_check_result`
idea). HiGHS's dual convention, used by the checks: ``c = Aᵀy + z`` for both senses.
"""

from __future__ import annotations

import os
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import SolverError

if TYPE_CHECKING:  # scipy.sparse loads on first use: `umpc validate` starts faster
    import scipy.sparse as sp

_INF = float("inf")
_banner_lock = threading.Lock()
_banner_done = False


_threads: list[int] = [1]
"""Threads asked of new HiGHS instances: 1, or 0 ("whatever the process's HiGHS scheduler
has") once :func:`run_highs` found the scheduler started with another count."""


def new_highs(threads: int | None = None):  # noqa: ANN201 - highspy has no stubs
    """A silent HiGHS instance with a fixed thread count (default: one).

    HiGHS prints a banner to file descriptor 1 the first time an instance is built in a
    process; that would corrupt ``--json`` output, so the first construction runs with
    fd 1 pointed at /dev/null. One thread: on 2 cores HiGHS's worker threads were measured
    fighting OpenBLAS's (see README, "Threads").
    """
    import highspy

    if threads is None:
        threads = _threads[0]
    global _banner_done
    with _banner_lock:
        if _banner_done:
            h = highspy.Highs()
        else:
            saved = os.dup(1)
            devnull = os.open(os.devnull, os.O_WRONLY)
            try:
                os.dup2(devnull, 1)
                h = highspy.Highs()
            finally:
                os.dup2(saved, 1)
                os.close(saved)
                os.close(devnull)
            _banner_done = True
    h.setOptionValue("output_flag", False)
    h.setOptionValue("threads", threads)
    return h


def run_highs(h) -> None:  # noqa: ANN001 - highspy has no stubs
    """``h.run()``, robust to HiGHS's process-wide thread scheduler.

    HiGHS starts one scheduler per process, with the thread count of the first solve; an
    instance that then asks for a different count is refused (``run`` returns an error
    before solving, model status ``kNotset``). When the host process used HiGHS first (a
    notebook, cvxpy's HiGHS backend), every umpc LP would fail; instead the run is repeated
    with ``threads = 0`` (use the running scheduler), and so are later instances.
    """
    import highspy

    status = h.run()
    if (status == highspy.HighsStatus.kError
            and h.getModelStatus() == highspy.HighsModelStatus.kNotset
            and h.getOptionValue("threads") != 0):
        h.setOptionValue("threads", 0)
        _threads[0] = 0
        h.run()


_STATUS_NAMES = {
    "kOptimal": SolveStatus.OPTIMAL,
    "kInfeasible": SolveStatus.INFEASIBLE,
    "kUnbounded": SolveStatus.UNBOUNDED,
    "kUnboundedOrInfeasible": SolveStatus.INFEASIBLE_OR_UNBOUNDED,
    "kIterationLimit": SolveStatus.MAX_ITER,
    "kTimeLimit": SolveStatus.MAX_ITER,
}


def map_highs_status(name: str) -> SolveStatus:
    """Map a ``HighsModelStatus`` name to the shared vocabulary (unknown → ERROR)."""
    return _STATUS_NAMES.get(name, SolveStatus.ERROR)


@dataclass(frozen=True, slots=True)
class LPResult:
    """Outcome of one LP: status, primal point, objective value and row duals.

    ``x`` and ``value`` are ``None`` unless ``status`` is OPTIMAL *and* the checks
    passed; a rejected optimal answer has status INACCURATE and its residuals.
    """

    status: SolveStatus
    x: np.ndarray | None
    value: float | None
    row_dual: np.ndarray | None = None
    residuals: tuple[float, float, float] | None = None  # primal, dual, gap
    iterations: int = 0

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.OPTIMAL


def _as_csc(A: np.ndarray | sp.spmatrix | None, n: int) -> sp.csc_matrix:
    import scipy.sparse as sp

    if A is None:
        return sp.csc_matrix((0, n))
    return sp.csc_matrix(A, dtype=float)


def _bounds(v: np.ndarray | None, size: int, fill: float) -> np.ndarray:
    if v is None:
        return np.full(size, fill)
    return np.asarray(v, dtype=float).reshape(size)


def _kkt_residuals(
    c: np.ndarray,
    A: sp.csc_matrix,
    rl: np.ndarray,
    ru: np.ndarray,
    cl: np.ndarray,
    cu: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    maximize: bool,
) -> tuple[float, float, float]:
    """Relative primal infeasibility, dual infeasibility and duality gap of (x, y, z)."""
    Ax = A @ x
    scale_b = 1.0 + max(
        np.max(np.abs(np.where(np.isfinite(ru), ru, 0.0)), initial=0.0),
        np.max(np.abs(np.where(np.isfinite(rl), rl, 0.0)), initial=0.0),
    )
    primal = max(
        np.max(Ax - ru, initial=0.0),
        np.max(rl - Ax, initial=0.0),
        np.max(x - cu, initial=0.0),
        np.max(cl - x, initial=0.0),
    ) / scale_b
    stat = np.max(np.abs(c - A.T @ y - z), initial=0.0) / (1.0 + np.max(np.abs(c), initial=0.0))
    sign = 1.0 if maximize else -1.0
    # with c = Aᵀy + z: a multiplier of sign `sign` pairs with the upper bound, else lower
    yb = np.where(sign * y > 0, ru, rl)
    zb = np.where(sign * z > 0, cu, cl)
    bad_y = ~np.isfinite(yb) & (np.abs(y) > 0)
    bad_z = ~np.isfinite(zb) & (np.abs(z) > 0)
    dual_inf = max(
        np.max(np.abs(y[bad_y]), initial=0.0), np.max(np.abs(z[bad_z]), initial=0.0)
    ) / (1.0 + np.max(np.abs(c), initial=0.0))
    dual_obj = float(np.dot(np.where(np.isfinite(yb), yb, 0.0), y)) + float(
        np.dot(np.where(np.isfinite(zb), zb, 0.0), z)
    )
    primal_obj = float(c @ x)
    gap = abs(primal_obj - dual_obj) / (1.0 + abs(primal_obj))
    return float(primal), float(max(stat, dual_inf)), float(gap)


class _HighsLP:
    """A HiGHS model of ``opt cᵀx s.t. rl ≤ A x ≤ ru, cl ≤ x ≤ cu`` that can be re-solved."""

    def __init__(
        self,
        c: np.ndarray,
        A: sp.csc_matrix,
        rl: np.ndarray,
        ru: np.ndarray,
        cl: np.ndarray,
        cu: np.ndarray,
        maximize: bool,
        tol: Tolerances,
    ) -> None:
        import highspy

        self._hs = highspy
        self.h = new_highs()
        self.A, self.rl, self.ru, self.cl, self.cu = A, rl, ru, cl, cu
        self.c = np.asarray(c, dtype=float)
        self.maximize = maximize
        self.tol = tol
        n, m = A.shape[1], A.shape[0]
        lp = highspy.HighsLp()
        lp.num_col_, lp.num_row_ = n, m
        inf = highspy.kHighsInf
        lp.col_cost_ = self.c
        lp.col_lower_ = np.where(np.isfinite(cl), cl, -inf)
        lp.col_upper_ = np.where(np.isfinite(cu), cu, inf)
        lp.row_lower_ = np.where(np.isfinite(rl), rl, -inf)
        lp.row_upper_ = np.where(np.isfinite(ru), ru, inf)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        if isinstance(A, np.ndarray):  # dense: the same CSC arrays without scipy.sparse
            col, row = np.nonzero(A.T)
            lp.a_matrix_.start_ = np.searchsorted(col, np.arange(n + 1)).astype(np.int32)
            lp.a_matrix_.index_ = row.astype(np.int32)
            lp.a_matrix_.value_ = A.T[col, row]
        else:
            lp.a_matrix_.start_ = A.indptr
            lp.a_matrix_.index_ = A.indices
            lp.a_matrix_.value_ = A.data
        lp.sense_ = highspy.ObjSense.kMaximize if maximize else highspy.ObjSense.kMinimize
        self.h.passModel(lp)
        self._idx = np.arange(n, dtype=np.int32)

    def add_rows(self, A_new: np.ndarray, ru_new: np.ndarray) -> None:
        """Append rows ``A_new x ≤ ru_new`` (HiGHS keeps its basis for a warm restart); the
        dense rows go to HiGHS as CSR arrays without scipy.sparse (a conversion cost more
        than the LP on the invariant-set iterations' few-row additions)."""
        A_new = np.atleast_2d(np.asarray(A_new, dtype=float))
        row, col = np.nonzero(A_new)  # row-major: CSR order
        m = A_new.shape[0]
        inf = self._hs.kHighsInf
        self.h.addRows(
            m,
            np.full(m, -inf),
            np.where(np.isfinite(ru_new), ru_new, inf),
            row.size,
            np.searchsorted(row, np.arange(m)).astype(np.int32),
            col.astype(np.int32),
            A_new[row, col],
        )
        if isinstance(self.A, np.ndarray):
            self.A = np.vstack([self.A, A_new])
        else:
            import scipy.sparse as _sp

            self.A = _sp.vstack([self.A, _sp.csc_matrix(A_new)], format="csc")
        self.rl = np.concatenate([self.rl, np.full(m, -_INF)])
        self.ru = np.concatenate([self.ru, ru_new])

    def set_cost(self, c: np.ndarray) -> None:
        self.c = np.asarray(c, dtype=float)
        self.h.changeColsCost(self.c.size, self._idx, self.c)

    def solve(self) -> LPResult:
        h = self.h
        run_highs(h)
        status = map_highs_status(h.getModelStatus().name)
        iters = int(h.getInfo().simplex_iteration_count)
        if status is not SolveStatus.OPTIMAL:
            return LPResult(status, None, None, iterations=iters)
        sol = h.getSolution()
        x = np.asarray(sol.col_value)
        y = np.asarray(sol.row_dual)
        z = np.asarray(sol.col_dual)
        res = _kkt_residuals(
            self.c, self.A, self.rl, self.ru, self.cl, self.cu, x, y, z, self.maximize
        )
        if max(res) > self.tol.optimality:
            return LPResult(SolveStatus.INACCURATE, None, None, residuals=res, iterations=iters)
        return LPResult(SolveStatus.OPTIMAL, x, float(self.c @ x), y, res, iters)


class ChordLP:
    """``max t`` and ``min t`` s.t. ``A x + a t ≤ b``, ``|t| ≤ cap``, re-solved for new ``b``
    (two warm-started HiGHS models): the chord of a polyhedron ``{(x, θ) : A x + A_θ θ ≤ b₀}``
    through θ along v is ``[min t, max t]`` with ``a = A_θ v`` and ``b = b₀ − A_θ θ``; with
    ``a = 0`` it is a feasibility test. The values are HiGHS's, not re-checked: they move a
    sampler (a chord end off by HiGHS's tolerance only moves a point by as much); nothing
    certified rests on them."""

    def __init__(self, A: np.ndarray, a: np.ndarray, *, cap: float = 1e6) -> None:
        import highspy

        A = np.asarray(A, dtype=float)
        m, n = A.shape
        inf = highspy.kHighsInf
        self._inf = inf
        self._hs = []
        for sense in (highspy.ObjSense.kMaximize, highspy.ObjSense.kMinimize):
            M = np.hstack([A, np.asarray(a, dtype=float).reshape(m, 1)])
            import scipy.sparse as sp

            C = sp.csc_matrix(M)
            lp = highspy.HighsLp()
            lp.num_col_, lp.num_row_ = n + 1, m
            lp.col_cost_ = np.r_[np.zeros(n), 1.0]
            lp.col_lower_ = np.r_[np.full(n, -inf), -cap]
            lp.col_upper_ = np.r_[np.full(n, inf), cap]
            lp.row_lower_ = np.full(m, -inf)
            lp.row_upper_ = np.zeros(m)
            lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
            lp.a_matrix_.start_ = C.indptr
            lp.a_matrix_.index_ = C.indices
            lp.a_matrix_.value_ = C.data
            lp.sense_ = sense
            h = new_highs()
            h.setOptionValue("presolve", "off")
            h.passModel(lp)
            self._hs.append(h)
        self._rows = np.arange(m, dtype=np.int32)
        self._lower = np.full(m, -inf)

    def chord(self, b: np.ndarray) -> tuple[float, float] | None:
        """``(min t, max t)`` for right-hand side ``b``; ``None`` if infeasible or not solved."""
        b = np.asarray(b, dtype=float)
        up = np.where(np.isfinite(b), b, self._inf)
        out = []
        for h in self._hs:
            h.changeRowsBounds(b.size, self._rows, self._lower, up)
            run_highs(h)
            if map_highs_status(h.getModelStatus().name) is not SolveStatus.OPTIMAL:
                return None
            out.append(float(h.getInfo().objective_function_value))
        hi, lo = out
        return lo, hi


def solve_lp(
    c: np.ndarray,
    A_ub: np.ndarray | sp.spmatrix | None = None,
    b_ub: np.ndarray | None = None,
    A_eq: np.ndarray | sp.spmatrix | None = None,
    b_eq: np.ndarray | None = None,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    *,
    maximize: bool = False,
    tol: Tolerances = DEFAULT_TOLERANCES,
    presolve: bool = True,
    feasibility: float | None = None,
) -> LPResult:
    """Solve ``min/max cᵀx s.t. A_ub x ≤ b_ub, A_eq x = b_eq, lower ≤ x ≤ upper``.

    Variables are free unless bounded. Dense or sparse matrices (dense ones stay dense:
    scipy.sparse's conversions cost more than HiGHS on the small LPs of the explicit
    enumeration). The returned result is checked (see module docstring); callers decide
    what a non-optimal status means. ``presolve=False``: HiGHS without presolve (40 % less
    time on LPs of a few variables and ~100 rows). ``feasibility``: HiGHS's primal and dual
    feasibility tolerances (default 1e-7), for LPs whose answer matters below that.
    """
    c = np.asarray(c, dtype=float).ravel()
    n = c.size
    if all(M is None or isinstance(M, np.ndarray) for M in (A_ub, A_eq)):
        Aub = np.zeros((0, n)) if A_ub is None else np.asarray(A_ub, dtype=float).reshape(-1, n)
        Aeq = np.zeros((0, n)) if A_eq is None else np.asarray(A_eq, dtype=float).reshape(-1, n)
        beq = _bounds(b_eq, Aeq.shape[0], 0.0)
        rl = np.concatenate([np.full(Aub.shape[0], -_INF), beq])
        ru = np.concatenate([_bounds(b_ub, Aub.shape[0], _INF), beq])
        lp = _HighsLP(c, np.vstack([Aub, Aeq]), rl, ru, _bounds(lower, n, -_INF),
                      _bounds(upper, n, _INF), maximize, tol)
        if not presolve:
            lp.h.setOptionValue("presolve", "off")
        if feasibility is not None:
            lp.h.setOptionValue("primal_feasibility_tolerance", feasibility)
            lp.h.setOptionValue("dual_feasibility_tolerance", feasibility)
        return lp.solve()
    Aub, Aeq = _as_csc(A_ub, n), _as_csc(A_eq, n)
    bub = _bounds(b_ub, Aub.shape[0], _INF)
    beq = _bounds(b_eq, Aeq.shape[0], 0.0)
    import scipy.sparse as sp

    A = sp.vstack([Aub, Aeq], format="csc")
    rl = np.concatenate([np.full(Aub.shape[0], -_INF), beq])
    ru = np.concatenate([bub, beq])
    cl = _bounds(lower, n, -_INF)
    cu = _bounds(upper, n, _INF)
    lp = _HighsLP(c, A, rl, ru, cl, cu, maximize, tol)
    if not presolve:
        lp.h.setOptionValue("presolve", "off")
    if feasibility is not None:
        lp.h.setOptionValue("primal_feasibility_tolerance", feasibility)
        lp.h.setOptionValue("dual_feasibility_tolerance", feasibility)
    return lp.solve()


_POLYGON_MAX_ROWS = 200  # pairwise vertices above this: ~20 000 pairs x 200 rows, 32 MB


def polygon_vertices(A: np.ndarray, b: np.ndarray, tol: float = 1e-9) -> np.ndarray | None:
    """Vertices of a bounded 2-D polygon ``{x : A x ≤ b}`` by pairwise row intersections.

    Returns ``None`` when the polygon is unbounded (the row normals leave an angular gap
    ≥ π) or has more than ``_POLYGON_MAX_ROWS`` rows (the pairs cost O(m³) time and O(m³)
    memory: 465 GiB for 5000 rows) — callers then use HiGHS — and an empty array when it
    is empty. The support
    function of a bounded polygon is the maximum over its vertices, so this is an exact
    2-D LP solver (every candidate vertex is checked against all rows).
    """
    fin = np.isfinite(b)
    A, b = A[fin], b[fin]
    norms = np.linalg.norm(A, axis=1)
    keep = norms > 1e-14
    if np.any(~keep & (b < -tol)):
        return np.zeros((0, 2))
    A, b = A[keep], b[keep]
    if A.shape[0] < 3 or A.shape[0] > _POLYGON_MAX_ROWS:
        return None
    ang = np.sort(np.arctan2(A[:, 1], A[:, 0]))
    gaps = np.diff(np.concatenate([ang, [ang[0] + 2 * np.pi]]))
    if gaps.max() >= np.pi - 1e-12:
        return None
    i, j = np.triu_indices(A.shape[0], 1)
    det = A[i, 0] * A[j, 1] - A[i, 1] * A[j, 0]
    ok = np.abs(det) > 1e-12 * norms[keep][i] * norms[keep][j]
    i, j, det = i[ok], j[ok], det[ok]
    x = (b[i] * A[j, 1] - b[j] * A[i, 1]) / det
    y = (A[i, 0] * b[j] - A[j, 0] * b[i]) / det
    V = np.column_stack([x, y])
    scale = 1.0 + np.abs(b)
    feasible = np.all(V @ A.T - b <= tol * scale, axis=1)
    return V[feasible]


_RETRY = (SolveStatus.INACCURATE, SolveStatus.ERROR, SolveStatus.MAX_ITER)
"""Statuses of a warm-started :class:`PolytopeLP` answer that a fresh LP is asked again."""


class PolytopeLP:
    """Support-function LPs ``max yᵀx s.t. A x ≤ b`` over one polyhedron, warm-started.

    Built once; :meth:`maximize` changes only the objective, so HiGHS restarts from the
    previous basis (primal simplex, no presolve: measured fastest for these small LPs).
    Each answer is checked densely: ``A x ≤ b``, ``y ≥ 0``, ``Aᵀy = c``, ``bᵀy = cᵀx``.
    In 2-D a bounded polygon is solved exactly by its vertices (:func:`polygon_vertices`,
    ~20× faster than a HiGHS call); HiGHS is built lazily for everything else.
    Used for support functions, redundancy removal, invariance iterations, certificates.
    ``vertices=False`` always uses HiGHS (with its duals, for certified bounds: the vertex
    path accepts vertices 1e-7 outside, and a sliver's intersections lose digits).
    """

    def __init__(self, A: np.ndarray, b: np.ndarray, *, tol: Tolerances = DEFAULT_TOLERANCES,
                 vertices: bool = True):
        A = np.atleast_2d(np.array(A, dtype=float))
        self._use_vertices = vertices
        b = np.array(b, dtype=float).ravel()
        self.dim = A.shape[1]
        self.tol = tol
        self._lp_obj: _HighsLP | None = None
        self._A = A
        self._b = b
        self._b_gap = np.where(np.isfinite(b), b, 0.0)
        self._V: np.ndarray | None = None
        self._V_stale = True
        self._box_cache: tuple[np.ndarray, np.ndarray] | None = None

    def __getstate__(self) -> dict:
        """Picklable (a design sent to other processes): the HiGHS object is rebuilt lazily."""
        state = dict(self.__dict__)
        state["_lp_obj"] = None
        return state

    @property
    def _lp(self) -> _HighsLP:
        if self._lp_obj is None:  # dense A: HiGHS's CSC arrays without scipy.sparse
            n, b = self.dim, self._b
            lp = _HighsLP(np.zeros(n), self._A.copy(), np.full(b.size, -_INF),
                          b.copy(), np.full(n, -_INF), np.full(n, _INF), True, self.tol)
            lp.h.setOptionValue("presolve", "off")
            lp.h.setOptionValue("simplex_strategy", 4)
            self._lp_obj = lp
        return self._lp_obj

    def _vertices(self) -> np.ndarray | None:
        if self.dim != 2 or not self._use_vertices:
            return None
        if self._V_stale:
            self._V = polygon_vertices(self._A, self._b, self.tol.feasibility)
            self._V_stale = False
        return self._V

    def _vertex_residual(self, V: np.ndarray) -> float:
        """Relative violation of ``A v ≤ b`` by vertices V (the check of the 2-D path)."""
        return max(float((V @ self._A.T - self._b).max()), 0.0) / (
            1.0 + float(np.abs(self._b_gap).max()))

    @property
    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of the polyhedron (``b = inf``: a relaxed row)."""
        return self._A, self._b

    def add_rows(self, A: np.ndarray, b: np.ndarray) -> None:
        """Intersect the polyhedron with ``{x : A x ≤ b}`` in place."""
        A = np.atleast_2d(A)
        b = np.asarray(b, dtype=float).ravel()
        if self._lp_obj is not None:
            self._lp_obj.add_rows(A, b)
        self._A = np.vstack([self._A, A])
        self._b = np.concatenate([self._b, b])
        self._b_gap = np.where(np.isfinite(self._b), self._b, 0.0)
        self._V_stale = True
        self._box_cache = None

    def set_upper(self, i: int, value: float) -> None:
        """Change the right-hand side of row i (``inf`` relaxes the row)."""
        if self._lp_obj is not None:
            import highspy

            up = highspy.kHighsInf if np.isinf(value) else value
            self._lp_obj.h.changeRowBounds(i, -highspy.kHighsInf, up)
        self._b[i] = value
        self._b_gap[i] = value if np.isfinite(value) else 0.0
        self._V_stale = True
        self._box_cache = None

    def maximize_many(self, Y: np.ndarray) -> tuple[np.ndarray, list[SolveStatus]]:
        """``max yᵀx`` for each row of Y: values (NaN where not optimal) and statuses."""
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        V = self._vertices()
        if V is not None and len(V) and self._vertex_residual(V) <= self.tol.optimality:
            return (Y @ V.T).max(axis=1), [SolveStatus.OPTIMAL] * len(Y)
        vals, stats = np.full(len(Y), np.nan), []
        for k, y in enumerate(Y):
            r = self.maximize(y)
            stats.append(r.status)
            if r.ok:
                vals[k] = r.value
        return vals, stats

    def maximize(self, y: np.ndarray) -> LPResult:
        """``max yᵀx`` over the polyhedron, checked."""
        c = np.asarray(y, dtype=float)
        V = self._vertices()
        if V is not None:
            if not len(V):
                return LPResult(SolveStatus.INFEASIBLE, None, None)
            k = int(np.argmax(V @ c))
            primal = self._vertex_residual(V[k : k + 1])
            if primal > self.tol.optimality:
                return LPResult(SolveStatus.INACCURATE, None, None,
                                residuals=(primal, 0.0, 0.0))
            return LPResult(SolveStatus.OPTIMAL, V[k], float(V[k] @ c), None, (primal, 0.0, 0.0))
        h = self._lp.h
        h.changeColsCost(self.dim, self._lp._idx, c)
        run_highs(h)
        r = self._checked(c)
        if r.status in _RETRY:
            # the warm-started model can end where the re-check fails, or in a HiGHS error
            # (both met on thin regions of a 5-D explicit law's verification, dual residual
            # 7e-6): once more as a fresh LP with presolve, which solves those to 1e-13
            r = solve_lp(c, self._A, self._b, maximize=True, tol=self.tol)
        return r

    def _checked(self, c: np.ndarray) -> LPResult:
        """HiGHS's answer for the cost ``c``, its residuals re-checked."""
        h = self._lp.h
        status = map_highs_status(h.getModelStatus().name)
        if status is not SolveStatus.OPTIMAL:
            return LPResult(status, None, None)
        sol = h.getSolution()
        x = np.asarray(sol.col_value)
        dual = np.asarray(sol.row_dual)
        A = self._A
        value = float(c @ x)
        cn = 1.0 + float(np.abs(c).max())
        primal = max(float((A @ x - self._b).max()), 0.0) / (1.0 + float(np.abs(self._b_gap).max()))
        dual_res = max(float(np.abs(dual @ A - c).max()), -float(dual.min())) / cn
        gap = abs(float(self._b_gap @ dual) - value) / (1.0 + abs(value))
        res = (primal, dual_res, gap)
        if max(res) > self.tol.optimality:
            return LPResult(SolveStatus.INACCURATE, None, None, residuals=res)
        return LPResult(SolveStatus.OPTIMAL, x, value, dual, res)

    def support_upper(self, Y: np.ndarray, *, what: str = "support function",
                      box: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
        """Certified upper bounds of ``h(P, y)`` for each row ``y`` of ``Y`` (P bounded).

        HiGHS path: by weak duality, for any x ∈ P and row duals ``λ ≥ 0`` (negative ones
        clipped), ``yᵀx = λᵀAx + rᵀx ≤ λᵀb + max_{x ∈ box} rᵀx`` with ``r = y − Aᵀλ`` and
        the box P's bounding box (inflated by 1e-9 relative), so the bound holds whatever
        the solver's accuracy; the larger of it and the primal value is returned (for a P
        unbounded along some ±eᵢ the residual term is left out: λᵀb covers the gap only). 2-D
        bounded polygons: the vertex maximum (:meth:`support`), exact up to rounding. A
        ``box`` ⊇ P given by the caller (inflated already) replaces the 2n LPs of P's own.

        Raises
        ------
        SolverError
            As :meth:`support`.
        """
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        V = self._vertices()
        if V is not None and len(V) and self._vertex_residual(V) <= self.tol.optimality:
            return (Y @ V.T).max(axis=1)
        try:
            lo, up = box if box is not None else self._box(what)
        except SolverError:  # P unbounded along some ±e_i: no box for the residual term
            lo = up = None
        out = np.empty(len(Y))
        for k, y in enumerate(Y):
            r = self.maximize(y)
            if not r.ok or r.row_dual is None:
                raise SolverError(f"{what}: LP in direction {np.array2string(y, precision=4)} "
                                  f"returned {r.status.value} (HiGHS)", status=r.status.value)
            lam = np.maximum(r.row_dual, 0.0)
            res = y - lam @ self._A
            dual = float(lam @ self._b_gap)
            if lo is not None:
                dual += float(np.maximum(res * lo, res * up).sum())
            out[k] = max(float(r.value), dual)
        return out

    def _box(self, what: str) -> tuple[np.ndarray, np.ndarray]:
        """P's bounding box by 2n LPs, inflated by 1e-9·(1 + |value|) (cached)."""
        if getattr(self, "_box_cache", None) is None:
            E = np.vstack([np.eye(self.dim), -np.eye(self.dim)])
            v = self.support(E, what=f"{what} (bounding box)")
            v = v + 1e-9 * (1.0 + np.abs(v))
            self._box_cache = (-v[self.dim:], v[: self.dim])
        return self._box_cache

    def support(self, Y: np.ndarray, *, what: str = "support function") -> np.ndarray:
        """Support values ``h(P, y)`` for each row ``y`` of ``Y``; raises unless all optimal.

        Raises
        ------
        SolverError
            If an LP is unbounded (the polyhedron is unbounded in that direction),
            infeasible (the polyhedron is empty), or not solved to checked optimality.
        """
        Y = np.atleast_2d(np.asarray(Y, dtype=float))
        values, statuses = self.maximize_many(Y)
        for y, st in zip(Y, statuses, strict=True):
            if st is not SolveStatus.OPTIMAL:
                raise SolverError(
                    f"{what}: LP in direction {np.array2string(y, precision=4)} "
                    f"returned {st.value} (HiGHS)",
                    status=st.value,
                )
        return values


def certified_max(plp: PolytopeLP, A: np.ndarray, b: np.ndarray, y: np.ndarray,
                  lo: np.ndarray, hi: np.ndarray, *, what: str) -> float:
    """An upper bound of ``max yᵀθ`` over ``{Aθ ≤ b}`` that holds whatever the LP's accuracy
    (``inf`` where the LP is unbounded).

    Weak duality: for any ``λ ≥ 0``, ``yᵀθ ≤ λᵀb + max_{θ ∈ box} (y − Aᵀλ)ᵀθ`` on the region
    (``box`` ⊇ region). Two multipliers are tried and the smaller bound kept: HiGHS's own
    duals, and ``λ ≥ 0`` fitted by nonnegative least squares on the rows tight at HiGHS's
    optimum (the residual is then at rounding level, so the bound is tight even where
    HiGHS's duals are only accurate to its tolerance). Each is tried again with every row
    replaced by its tightest copy (:func:`_tightest_copies`): of two rows with one normal
    and right-hand sides 1e-7 apart, HiGHS (feasibility tolerance 1e-7) may end on either,
    and its multiplier on the looser one overstates the bound by that gap (the vehicle's
    law, region 256: two multiplier rows with one normal, 8.7e-8 apart, read a multiplier
    deficit of 1.5e-7 where the region keeps it ≥ 0). HiGHS's primal value is returned
    instead only where it is larger and its point lies in the set exactly (then it is a
    lower bound, so the dual bound was below it by rounding alone).
    """
    from scipy.optimize import nnls

    r = plp.maximize(y)  # a warm start that ends inaccurate is re-solved fresh there
    if r.status in (SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED):
        return _INF
    if not r.ok or r.x is None or r.row_dual is None:
        raise SolverError(f"{what}: LP returned {r.status.value}",
                          status=r.status.value)

    finite = np.isfinite(b)

    def bound(lam: np.ndarray, rows: np.ndarray) -> float:
        lam = np.where(finite[rows], lam, 0.0)
        res = y - lam @ A[rows]
        with np.errstate(invalid="ignore"):
            box = np.maximum(res * lo, res * hi)
        box = np.where(res == 0.0, 0.0, box)
        return float(lam @ np.where(finite[rows], b[rows], 0.0) + box.sum())

    copy, ratio = _tightest_copies(A, b)

    def best_of(lam: np.ndarray, rows: np.ndarray) -> float:
        return min(bound(lam, rows), bound(lam * ratio[rows], copy[rows]))

    best = best_of(np.maximum(r.row_dual, 0.0), np.arange(A.shape[0]))
    tight = np.flatnonzero(finite & (A @ r.x >= b - 1e-7 * (1.0 + np.abs(b))))
    if tight.size:
        lam, _ = nnls(A[tight].T, y)
        best = min(best, best_of(lam, tight))
    inside = bool(np.all(A[finite] @ r.x <= b[finite]))
    return max(float(r.value), best) if inside else best


COPY_TOL = 1e-9
"""Two rows are copies when their unit normals agree to this (max-norm)."""


def _tightest_copies(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each row i of ``{Aθ ≤ b}``: the row j of its copies (unit normals equal to
    :data:`COPY_TOL`, finite b) with the least ``b_j / |a_j|``, and ``|a_i| / |a_j|``, so
    that ``λ a_iᵀ ≈ λ (|a_i| / |a_j|) a_jᵀ`` (weak duality holds for any such swap: the
    normals' difference is charged on the box by :func:`certified_max`)."""
    norms = np.linalg.norm(A, axis=1)
    m = A.shape[0]
    copy = np.arange(m)
    ok = np.isfinite(b) & (norms > 0.0)
    if m < 2 or not ok.any():
        return copy, np.ones(m)
    idx = np.flatnonzero(ok)
    U = A[idx] / norms[idx, None]
    c = b[idx] / norms[idx]
    same = np.abs(U[:, None, :] - U[None, :, :]).max(axis=2) <= COPY_TOL
    cand = np.where(same, c[None, :], np.inf)
    copy[idx] = idx[np.argmin(cand, axis=1)]
    return copy, norms / np.where(norms[copy] > 0.0, norms[copy], 1.0)
