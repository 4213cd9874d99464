"""Independent KKT check of a QP answer, cheap enough to run at every MPC step.

The QP is ``min ½xᵀHx + gᵀx  s.t.  A x = b,  l ≤ C x ≤ u`` and the multipliers follow
proxsuite's convention (also used by every adapter after conversion):

* stationarity ``H x + g + Aᵀy + Cᵀz = 0``;
* ``z_i > 0`` only where the upper bound ``u_i`` is active, ``z_i < 0`` only where the
  lower bound ``l_i`` is active (``z_i`` of either sign on a row with ``l_i = u_i``);
* a multiplier pushing against an infinite bound must be zero.

Residuals (all relative, accepted when ``≤ Tolerances.optimality``):

``primal = max(‖Ax − b‖∞, max(Cx − u), max(l − Cx), 0) / (1 + ‖(b, l, u)_finite‖∞)``,
``dual   = (‖Hx + g + Aᵀy + Cᵀz‖∞ + sign violation) / (1 + ‖g‖∞)``,
``gap    = Σ_i |z_i (Cx − bound_i)| / (1 + |½xᵀHx + gᵀx|)`` with ``bound_i = u_i`` for
``z_i > 0`` and ``l_i`` for ``z_i < 0`` (the sum of absolute terms cannot hide a
violation behind a cancellation).
"""

from __future__ import annotations

import numpy as np

_INF = float("inf")
_ZERO = np.zeros(1)


class KKTChecker:
    """KKT residuals for fixed ``(H, A, C)`` and varying ``(g, b, l, u)`` and points.

    The matrices are stacked once (``[H; A; C]`` for one product with ``x``,
    ``[A; C]ᵀ`` for one product with the multipliers), so a check is about a dozen
    small numpy operations (measured in ``benchmarks/qp_adapter.py``).
    """

    def __init__(self, H: np.ndarray, A: np.ndarray, C: np.ndarray) -> None:
        H = np.ascontiguousarray(H, dtype=float)
        A = np.ascontiguousarray(A, dtype=float).reshape(-1, H.shape[0])
        C = np.ascontiguousarray(C, dtype=float).reshape(-1, H.shape[0])
        self.n, self.n_eq, self.n_in = H.shape[0], A.shape[0], C.shape[0]
        self._K = np.vstack([H, A, C])
        self._MT = np.ascontiguousarray(np.vstack([A, C]).T)

    def residuals(
        self,
        g: np.ndarray,
        b: np.ndarray,
        l: np.ndarray,
        u: np.ndarray,
        x: np.ndarray,
        y: np.ndarray,
        z: np.ndarray,
    ) -> tuple[float, float, float]:
        """Relative ``(primal, dual, gap)`` residuals of ``(x, y, z)`` (module docstring)."""
        # written for speed: numpy reductions cost ~1-2 µs each, so few are used
        n, m = self.n, self.n_eq
        Kx = self._K @ x
        Hx, Ax, Cx = Kx[:n], Kx[n : n + m], Kx[n + m :]
        fin_u = u < _INF
        fin_l = l > -_INF
        u_f = np.where(fin_u, u, 0.0)
        l_f = np.where(fin_l, l, 0.0)
        scale_p = 1.0 + np.abs(np.concatenate((b, u_f, l_f, _ZERO))).max()
        primal = np.concatenate((np.abs(Ax - b), Cx - u, l - Cx, _ZERO)).max() / scale_p
        stat = np.abs(Hx + g + self._MT @ np.concatenate((y, z)))
        sign_bad = np.concatenate((z[~fin_u], -z[~fin_l], _ZERO)).max()
        scale_d = 1.0 + np.abs(g).max() if n else 1.0
        dual = (np.concatenate((stat, _ZERO)).max() + sign_bad) / scale_d
        # bound matching z's sign; a z pushing an infinite bound is already counted above
        comp = np.abs(z * (Cx - np.where(z > 0.0, u_f, l_f))).sum()
        obj = x @ (0.5 * Hx + g)
        return float(primal), float(dual), float(comp) / (1.0 + abs(float(obj)))

    def objective(self, g: np.ndarray, x: np.ndarray) -> float:
        """``½xᵀHx + gᵀx``."""
        return float(x @ (0.5 * (self._K[: self.n] @ x) + g))

    def recover_duals(
        self,
        g: np.ndarray,
        l: np.ndarray,
        u: np.ndarray,
        x: np.ndarray,
        active_tol: float,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Multipliers for a primal point whose solver gave no usable duals.

        Rows with ``|Cx − u| ≤ active_tol·(1 + |u|)`` (or the same for ``l``) are taken as
        active; ``(y, z_active)`` is the least-squares solution of the stationarity
        equation ``Aᵀy + C_actᵀ z_act = −(Hx + g)``. The result still has to pass
        :meth:`residuals` (signs and stationarity are not imposed, only checked).
        """
        n, m = self.n, self.n_eq
        Kx = self._K @ x
        Cx = Kx[n + m :]
        with np.errstate(invalid="ignore"):
            up = np.abs(Cx - u) <= active_tol * (1.0 + np.abs(u))
            lo = np.abs(Cx - l) <= active_tol * (1.0 + np.abs(l))
        act = up | lo
        cols = np.concatenate((np.ones(m, dtype=bool), act))
        M = self._MT[:, cols]
        w = np.zeros(m + self.n_in)
        if M.shape[1]:
            w[cols] = np.linalg.lstsq(M, -(Kx[:n] + g), rcond=None)[0]
        return w[:m], w[m:]


def kkt_residuals(
    H: np.ndarray,
    g: np.ndarray,
    A: np.ndarray,
    b: np.ndarray,
    C: np.ndarray,
    l: np.ndarray,
    u: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
) -> tuple[float, float, float]:
    """Relative ``(primal, dual, gap)`` KKT residuals of a QP answer (module docstring).

    One-off convenience around :class:`KKTChecker`; hot loops keep a checker instead.
    """
    H = np.asarray(H, dtype=float)
    n = H.shape[0]
    chk = KKTChecker(H, np.reshape(A, (-1, n)), np.reshape(C, (-1, n)))
    f = [np.asarray(v, dtype=float).ravel() for v in (g, b, l, u, x, y, z)]
    return chk.residuals(*f)
