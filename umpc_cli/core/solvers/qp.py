"""The one QP entry point of umpc: proxsuite first, every answer KKT-checked, fallbacks.

``min ½xᵀHx + gᵀx  s.t.  A x = b,  l ≤ C x ≤ u`` with ``H, A, C`` fixed at construction
and ``g, b, l, u`` given per solve (``±inf`` bounds allowed, ``A``/``C`` may have zero
rows). The chain of :meth:`DenseQP.solve`:

1. proxsuite on the main object (equality-constrained initial guess by default, or
   warm-started from its previous result with ``warm_start=True``);
2. if rejected (status not SOLVED, or the KKT check of :mod:`.kkt` fails, even with
   multipliers recomputed from the active set) and the main object was warm-started:
   proxsuite on a second object that recomputes the equality-constrained initial
   guess ("proxsuite-cold");
3. if rejected again: HiGHS's QP solver (:mod:`.highs_qp`), checked the same way.

An answer is returned with ``x`` only when it passed the check (status OPTIMAL). When
all fail the status is HiGHS's verdict if it proved infeasibility/unboundedness,
INACCURATE if some solver claimed optimality that the check refused, else ERROR.
Multipliers follow proxsuite's convention: ``Hx + g + Aᵀy + Cᵀz = 0``, ``z_i > 0`` on
rows whose upper bound is active, ``z_i < 0`` on lower-active rows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from umpc_cli.core.solvers.highs_qp import HighsQP
from umpc_cli.core.solvers.kkt import KKTChecker
from umpc_cli.core.solvers.proxsuite_qp import (
    COLD_SETTINGS,
    WARM_SETTINGS,
    ProxSettings,
    ProxsuiteQP,
    RawAnswer,
)
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import BadInputError

_PASS_THROUGH = (
    SolveStatus.INFEASIBLE, SolveStatus.UNBOUNDED, SolveStatus.INFEASIBLE_OR_UNBOUNDED,
)


@dataclass(frozen=True, slots=True)
class QPResult:
    """Outcome of one QP solve; ``x``, ``y``, ``z``, ``value`` only when OPTIMAL (checked)."""

    status: SolveStatus
    x: np.ndarray | None
    y: np.ndarray | None
    z: np.ndarray | None
    value: float | None
    iterations: int
    residuals: tuple[float, float, float] | None  # primal, dual, gap (relative)
    solver: str
    fallbacks: int

    @property
    def ok(self) -> bool:
        return self.status is SolveStatus.OPTIMAL


def _shapes(H: np.ndarray, A: np.ndarray, C: np.ndarray) -> int:
    n = H.shape[0]
    if H.ndim != 2 or H.shape != (n, n):
        raise BadInputError(f"QP Hessian must be square, got shape {H.shape}")
    for name, M in (("A", A), ("C", C)):
        if M.ndim != 2 or M.shape[1] != n:
            raise BadInputError(f"QP matrix {name} must have {n} columns, got shape {M.shape}")
    return n


class DenseQP:
    """A QP with fixed matrices, re-solved for new vectors (module docstring for the chain).

    Parameters
    ----------
    H, A, C:
        Hessian (symmetric positive semidefinite), equality and inequality matrices.
    tol:
        ``tol.optimality`` is the acceptance threshold of the KKT re-check.
    warm_start:
        Start proxsuite from its previous result (``WARM_START_WITH_PREVIOUS_RESULT``),
        with the cold object as first fallback; otherwise (default) recompute the
        equality-constrained initial guess at every solve. Measured on closed-loop
        tube-MPC sequences (``benchmarks/qp_adapter.py --modes``): warm was 2× faster
        for the 32-variable sparse form, but slower for the condensed one and 30× slower
        (≈ 106 iterations) for the AC9-size QP; cold had 0 rejected answers everywhere.
    warm_settings, cold_settings:
        proxsuite settings of the warm-started object and of the cold one (also the main
        object when ``warm_start`` is False); see :class:`~.proxsuite_qp.ProxSettings`.
    """

    backend = "dense"

    def __init__(
        self,
        H: np.ndarray,
        A: np.ndarray,
        C: np.ndarray,
        *,
        tol: Tolerances = DEFAULT_TOLERANCES,
        warm_start: bool = False,
        warm_settings: ProxSettings = WARM_SETTINGS,
        cold_settings: ProxSettings = COLD_SETTINGS,
    ) -> None:
        Hd, Ad, Cd = (M.toarray() if sp.issparse(M) else np.asarray(M, dtype=float)
                      for M in (H, A, C))
        n = _shapes(Hd, Ad.reshape(-1, Hd.shape[0]), Cd.reshape(-1, Hd.shape[0]))
        Ad, Cd = Ad.reshape(-1, n), Cd.reshape(-1, n)
        self.n, self.n_eq, self.n_in = n, Ad.shape[0], Cd.shape[0]
        self.tol = tol
        self.warm_start = warm_start
        self._cold_settings = cold_settings
        self._mats = (H, A, C) if self.backend == "sparse" else (Hd, Ad, Cd)
        self._chk = KKTChecker(Hd, Ad, Cd)
        self._main = ProxsuiteQP(*self._mats, mode="warm" if warm_start else "cold",
                                 settings=warm_settings if warm_start else cold_settings,
                                 backend=self.backend)
        self._cold: ProxsuiteQP | None = None
        self._highs: HighsQP | None = None
        self._solves = 0
        self._fallbacks = 0
        self._status_counts: dict[str, int] = {s.value: 0 for s in SolveStatus}
        self._fallback_by = {"proxsuite-cold": 0, "highs": 0}

    @property
    def stats(self) -> dict:
        """Counters: solves, final statuses, fallbacks (total and by backend)."""
        return {
            "solves": self._solves,
            "status_counts": {k: v for k, v in self._status_counts.items() if v},
            "fallbacks": self._fallbacks,
            "fallback_by": dict(self._fallback_by),
        }

    def _backend(self, k: int) -> tuple[str, ProxsuiteQP | HighsQP]:
        if k == 0:
            return self._main.name, self._main
        if k == 1 and self.warm_start:
            if self._cold is None:
                self._cold = ProxsuiteQP(*self._mats, mode="cold",
                                         settings=self._cold_settings, backend=self.backend)
            return "proxsuite-cold", self._cold
        if self._highs is None:
            self._highs = HighsQP(*self._mats)
        return "highs", self._highs

    def _check(
        self, raw: RawAnswer, g: np.ndarray, b: np.ndarray, l: np.ndarray, u: np.ndarray
    ) -> tuple[bool, tuple[float, float, float], np.ndarray, np.ndarray]:
        """KKT re-check; when the solver's multipliers fail, retry with recomputed ones."""
        x, y, z = raw.x, raw.y, raw.z
        opt = self.tol.optimality
        res = None
        if y is not None and z is not None:
            res = self._chk.residuals(g, b, l, u, x, y, z)
            if res[0] <= opt and res[1] <= opt and res[2] <= opt:
                return True, res, y, z
            if res[0] > opt:
                return False, res, y, z
        y2, z2 = self._chk.recover_duals(g, l, u, x, active_tol=max(opt, 1e-9))
        res2 = self._chk.residuals(g, b, l, u, x, y2, z2)
        if max(res2) <= opt:
            return True, res2, y2, z2
        return False, res if res is not None else res2, y2, z2

    def _polish(
        self, x: np.ndarray, g: np.ndarray, b: np.ndarray, l: np.ndarray, u: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, float, float]] | None:
        """Active-set polish of a rejected near-optimal point.

        Takes the rows active at ``x`` (within 1e-7, relative), solves the equality-
        constrained KKT system ``[H Aᵀ C_𝒜ᵀ; A 0 0; C_𝒜 0 0]`` exactly and returns the
        result only if it passes the full KKT check (so it is certified like any answer).
        Used when a solver's answer is close but not within tolerance: measured on
        Example 3.1 states far from the origin, where proxsuite's ALM stalls and declares
        false infeasibility while HiGHS returns dual residuals of ~5e-6.
        """
        H, A, C = (M.toarray() if sp.issparse(M) else M for M in self._mats)
        Cx = C @ x
        up = (u < np.inf) & (Cx >= u - 1e-7 * (1.0 + np.abs(np.where(u < np.inf, u, 0.0))))
        lo = (l > -np.inf) & (Cx <= l + 1e-7 * (1.0 + np.abs(np.where(l > -np.inf, l, 0.0))))
        lo &= ~up
        rows = np.flatnonzero(up | lo)
        CA = C[rows]
        k_eq, k_in = A.shape[0], rows.size
        n = self.n
        KKT = np.zeros((n + k_eq + k_in,) * 2)
        KKT[:n, :n] = H
        KKT[:n, n:n + k_eq] = A.T
        KKT[n:n + k_eq, :n] = A
        KKT[:n, n + k_eq:] = CA.T
        KKT[n + k_eq:, :n] = CA
        rhs = np.concatenate([-g, b, np.where(up, u, l)[rows]])
        try:
            sol = np.linalg.solve(KKT, rhs)
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(sol)):
            return None
        x2, y2 = sol[:n], sol[n:n + k_eq]
        z2 = np.zeros(self.n_in)
        z2[rows] = sol[n + k_eq:]
        res = self._chk.residuals(g, b, l, u, x2, y2, z2)
        if max(res) <= self.tol.optimality:
            return x2, y2, z2, res
        return None

    def solve(self, g: np.ndarray, b: np.ndarray, l: np.ndarray, u: np.ndarray) -> QPResult:
        """Solve for the vectors ``g, b, l, u``, checked, with fallbacks (module docstring)."""
        g = np.asarray(g, dtype=float).reshape(self.n)
        b = np.asarray(b, dtype=float).reshape(self.n_eq)
        l = np.asarray(l, dtype=float).reshape(self.n_in)
        u = np.asarray(u, dtype=float).reshape(self.n_in)
        self._solves += 1
        if self.n_in and np.any(l > u):
            return self._finish(SolveStatus.INFEASIBLE, None, 0, None, "bounds", 0, g)
        n_backends = 3 if self.warm_start else 2
        claimed_optimal = False
        iters = 0
        res = None
        name = ""
        for k in range(n_backends):
            if k:
                self._fallbacks += 1
            name, backend = self._backend(k)
            if k:
                self._fallback_by["highs" if name == "highs" else "proxsuite-cold"] += 1
            raw = backend.solve(g, b, l, u)
            iters += raw.iterations
            if raw.status is SolveStatus.OPTIMAL:
                claimed_optimal = True
                ok, res, y, z = self._check(raw, g, b, l, u)
                if ok:
                    return self._finish(SolveStatus.OPTIMAL, (raw.x, y, z), iters, res, name, k, g)
                polished = self._polish(raw.x, g, b, l, u) if res[0] <= 1e-6 else None
                if polished is not None:
                    x2, y2, z2, res = polished
                    return self._finish(SolveStatus.OPTIMAL, (x2, y2, z2), iters, res,
                                        f"{name}+polish", k, g)
        if raw.status in _PASS_THROUGH:
            status = raw.status
        elif claimed_optimal:
            status = SolveStatus.INACCURATE
        else:
            status = SolveStatus.ERROR
        return self._finish(status, None, iters, res, name, n_backends - 1, g)

    def _finish(
        self,
        status: SolveStatus,
        xyz: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
        iters: int,
        res: tuple[float, float, float] | None,
        solver: str,
        fallbacks: int,
        g: np.ndarray,
    ) -> QPResult:
        self._status_counts[status.value] += 1
        if xyz is None:
            return QPResult(status, None, None, None, None, iters, res, solver, fallbacks)
        x, y, z = xyz
        value = self._chk.objective(g, x)
        return QPResult(status, x, y, z, value, iters, res, solver, fallbacks)


class SparseQP(DenseQP):
    """:class:`DenseQP` on proxsuite's sparse backend (``proxqp.sparse.QP``, sparse LDLᵀ).

    Same interface and chain; pass scipy.sparse (or dense) ``H, A, C``. Faster than the
    dense backend for large sparse (uncondensed) MPC QPs; see ``benchmarks/qp_adapter.py``.
    """

    backend = "sparse"
