"""proxsuite (ProxQP) backends of :class:`~umpc_cli.core.solvers.qp.DenseQP`.

One proxsuite object is ``init``-ed once with ``H, A, C`` (the equilibration is computed
then and kept); each solve only calls ``update(g=, b=, l=, u=)`` and ``solve()``.

Dual convention of proxsuite (kept by every adapter): the Lagrangian is
``½xᵀHx + gᵀx + yᵀ(Ax − b) + zᵀ(Cx − ·)``, i.e. stationarity ``Hx + g + Aᵀy + Cᵀz = 0``,
with ``z_i > 0`` when ``C_i x = u_i`` is active and ``z_i < 0`` when ``C_i x = l_i`` is.
``±inf`` bounds are accepted natively. ``results.x/y/z`` are views into proxsuite's
workspace (overwritten by the next solve), so they are copied.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import proxsuite
import scipy.sparse as sp

from umpc_cli.core.status import SolveStatus

_px = proxsuite.proxqp
_Out = _px.QPSolverOutput

PROXSUITE_STATUS: dict[str, SolveStatus] = {
    "PROXQP_SOLVED": SolveStatus.OPTIMAL,
    "PROXQP_MAX_ITER_REACHED": SolveStatus.MAX_ITER,
    "PROXQP_PRIMAL_INFEASIBLE": SolveStatus.INFEASIBLE,
    # the "closest primal-feasible" point is only returned for an infeasible problem
    "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE": SolveStatus.INFEASIBLE,
    # a dual-infeasibility certificate proves "unbounded if feasible"
    "PROXQP_DUAL_INFEASIBLE": SolveStatus.INFEASIBLE_OR_UNBOUNDED,
    "PROXQP_NOT_RUN": SolveStatus.ERROR,
}

_FAST_STATUS = {getattr(_Out, k): v for k, v in PROXSUITE_STATUS.items() if hasattr(_Out, k)}

#: ``initial_guess`` per mode: "warm" restarts from the object's previous result,
#: "cold" recomputes the equality-constrained initial guess at every solve.
INITIAL_GUESS = {
    "warm": _px.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT,
    "cold": _px.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS,
    "none": _px.InitialGuess.NO_INITIAL_GUESS,
}


def map_proxsuite_status(status: object) -> SolveStatus:
    """Map a ``proxsuite.proxqp.QPSolverOutput`` (or its name) to SolveStatus; unknown → ERROR."""
    if status in _FAST_STATUS:
        return _FAST_STATUS[status]  # type: ignore[index]
    name = getattr(status, "name", status)
    return PROXSUITE_STATUS.get(str(name), SolveStatus.ERROR)


@dataclass(frozen=True, slots=True)
class ProxSettings:
    """proxsuite settings of one adapter object (measured in ``benchmarks/qp_adapter.py``).

    ``eps_abs`` is proxsuite's absolute stopping tolerance (``eps_rel = 0``); with 1e-7
    the re-check (``Tolerances.optimality`` = 1e-6, relative) refused 0.5–9 % of answers,
    with 1e-9 none. ``eps_primal_inf`` trades false "infeasible" verdicts against
    detecting true infeasibility: on feasible tube-MPC sequences warm-started solves
    reported PROXQP_PRIMAL_INFEASIBLE on 10 % / 8 % / 2.6 % / 0.4 % / 0 % of QPs for
    1e-4 / 1e-6 / 1e-8 / 1e-9 / 1e-12, while below 1e-6 truly infeasible QPs often ran
    to ``max_iter`` (30–85 ms) instead of being detected (≈ 0.3 ms at 1e-6). Hence
    :data:`WARM_SETTINGS` (no infeasibility verdicts, few iterations: a warm start that
    does not converge quickly is handed to the cold object) and :data:`COLD_SETTINGS`
    (detects infeasibility, 0 false verdicts measured). ``default_mu_in`` = 1e-2
    (proxsuite: 1e-1) cut cold iterations by ~40 %; ``dense_backend`` "PrimalDualLDLT"
    was 1.5–3× faster than "PrimalLDLT" (proxsuite's "Automatic" pick for condensed
    QPs). ``check_duality_gap`` adds a gap test to proxsuite's own stopping rule; the
    re-check tests the gap anyway, so it stays off.
    """

    eps_abs: float = 1e-9
    eps_rel: float = 0.0
    max_iter: int = 1000
    check_duality_gap: bool = False
    compute_timings: bool = False
    eps_primal_inf: float = 1e-6
    default_mu_in: float = 1e-2
    dense_backend: str = "PrimalDualLDLT"


COLD_SETTINGS = ProxSettings()
WARM_SETTINGS = ProxSettings(eps_primal_inf=1e-12, max_iter=50)


@dataclass(frozen=True, slots=True)
class RawAnswer:
    """One backend's answer before the KKT check (multipliers in proxsuite's convention)."""

    status: SolveStatus
    x: np.ndarray | None
    y: np.ndarray | None
    z: np.ndarray | None
    iterations: int
    native: str


def _configure(settings: object, mode: str, s: ProxSettings) -> None:
    settings.eps_abs = s.eps_abs  # type: ignore[attr-defined]
    settings.eps_rel = s.eps_rel  # type: ignore[attr-defined]
    settings.max_iter = s.max_iter  # type: ignore[attr-defined]
    settings.check_duality_gap = s.check_duality_gap  # type: ignore[attr-defined]
    settings.compute_timings = s.compute_timings  # type: ignore[attr-defined]
    settings.verbose = False  # type: ignore[attr-defined]
    settings.initial_guess = INITIAL_GUESS[mode]  # type: ignore[attr-defined]
    settings.eps_primal_inf = s.eps_primal_inf  # type: ignore[attr-defined]
    settings.default_mu_in = s.default_mu_in  # type: ignore[attr-defined]


class ProxsuiteQP:
    """A proxsuite QP with fixed ``H, A, C``; ``solve(g, b, l, u)`` updates vectors only.

    Parameters
    ----------
    H, A, C:
        Dense arrays (``A``/``C`` may have zero rows), or scipy.sparse matrices when
        ``backend="sparse"`` (``proxsuite.proxqp.sparse.QP``, sparse LDLᵀ).
    mode:
        ``"warm"``, ``"cold"`` or ``"none"`` (see :data:`INITIAL_GUESS`).
    """

    def __init__(
        self,
        H: np.ndarray | sp.spmatrix,
        A: np.ndarray | sp.spmatrix,
        C: np.ndarray | sp.spmatrix,
        *,
        mode: str = "warm",
        settings: ProxSettings = COLD_SETTINGS,
        backend: str = "dense",
    ) -> None:
        n = H.shape[0]
        n_eq, n_in = A.shape[0], C.shape[0]
        self.n, self.n_eq, self.n_in = n, n_eq, n_in
        self.mode = mode
        self.name = f"proxsuite-{backend}-{mode}"
        if backend == "dense":
            qp = _px.dense.QP(n, n_eq, n_in, False, _px.dense.HessianType.Dense,
                              getattr(_px.dense.DenseBackend, settings.dense_backend))
            mats = [np.ascontiguousarray(M, dtype=float) for M in (H, A, C)]
        elif backend == "sparse":
            qp = _px.sparse.QP(n, n_eq, n_in)
            mats = [sp.csc_matrix(M, dtype=float) for M in (H, A, C)]
        else:
            raise ValueError(f"unknown proxsuite backend {backend!r}")
        # WARM_START_WITH_PREVIOUS_RESULT before any solve segfaults proxsuite 0.8.0:
        # the first solve always uses the equality-constrained initial guess.
        _configure(qp.settings, "cold", settings)
        self._pending_mode = mode
        qp.init(
            mats[0], np.zeros(n),
            mats[1] if n_eq else None, np.zeros(n_eq) if n_eq else None,
            mats[2] if n_in else None,
            np.full(n_in, -np.inf) if n_in else None, np.full(n_in, np.inf) if n_in else None,
        )
        self._qp = qp
        self._res = qp.results
        self._info = qp.results.info

    def set_mode(self, mode: str) -> None:
        """Change the initial-guess strategy used by the next solves (after the first)."""
        self.mode = mode
        if self._pending_mode is None:
            self._qp.settings.initial_guess = INITIAL_GUESS[mode]
        else:
            self._pending_mode = mode

    def solve(
        self, g: np.ndarray, b: np.ndarray, l: np.ndarray, u: np.ndarray
    ) -> RawAnswer:
        """Update the vectors and solve; multipliers are copied out of proxsuite."""
        qp = self._qp
        if self.n_eq and self.n_in:
            qp.update(g=g, b=b, l=l, u=u)
        elif self.n_in:
            qp.update(g=g, l=l, u=u)
        elif self.n_eq:
            qp.update(g=g, b=b)
        else:
            qp.update(g=g)
        qp.solve()
        if self._pending_mode is not None:
            qp.settings.initial_guess = INITIAL_GUESS[self._pending_mode]
            self._pending_mode = None
        res, info = self._res, self._info
        native = info.status
        status = map_proxsuite_status(native)
        iters = int(info.iter)
        if status is not SolveStatus.OPTIMAL:
            return RawAnswer(status, None, None, None, iters, str(getattr(native, "name", native)))
        return RawAnswer(status, res.x.copy(), res.y.copy(), res.z.copy(), iters, "PROXQP_SOLVED")
