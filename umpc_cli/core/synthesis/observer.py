"""The Luenberger observer of output feedback: ``x̂⁺ = A x̂ + B u + L (y − C x̂)``.

With ``y = C x + v`` the estimation error ``e = x − x̂`` obeys (Mayne et al. 2006, (5))

    e⁺ = (A − LC) e + w − L v,

so ``A − LC`` must be Schur; such an L exists iff (A, C) is detectable (PBH test on the
modes ``|λ| ≥ 1``). The default L is the steady-state Kalman gain of the predictor form,

    L = A P Cᵀ (C P Cᵀ + R_v)⁻¹,   P = A P Aᵀ + Q_w − A P Cᵀ (C P Cᵀ + R_v)⁻¹ C P Aᵀ,

the dual of LQR: ``L = −K_dᵀ`` with ``K_d`` the LQR gain of ``(Aᵀ, Cᵀ, Q_w, R_v)``
(:func:`umpc_cli.core.synthesis.lqr.dlqr`). ``Q_w`` and ``R_v`` are the covariances of w
and v (:func:`covariance`). A flat W (``w = E d``, q < n) or an exact measurement gives a
singular Q_w or R_v; both are regularized by ``REGULARIZATION · max(1, tr Q_w / n)·I``
(documented in docs/options.md: the gain then keeps every mode of A − LC strictly inside
the unit disc).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.distributions import Distribution, TruncatedGaussian, UniformOnSet
from umpc_cli.core.linalg import spectral_radius, uncontrollable_modes
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.errors import AssumptionError

REGULARIZATION = 1e-6
"""Relative weight added to a singular Q_w or R_v before the Kalman Riccati equation."""


@dataclass(frozen=True, eq=False)
class Observer:
    """The gain L, how it was obtained (``kalman``, ``poles`` or ``given``), the spectral
    radius of ``A − LC``, and the covariances the Kalman gain used (``None`` otherwise)."""

    L: np.ndarray
    form: str
    rho: float
    Q_w: np.ndarray | None = None
    R_v: np.ndarray | None = None


def _fmt(modes: list[complex]) -> str:
    return ", ".join(f"{m.real:.4g}" if abs(m.imag) < 1e-12 else f"{m:.4g}" for m in modes)


def undetectable(A: np.ndarray, C: np.ndarray) -> list[complex]:
    """Modes ``|λ| ≥ 1`` of A unobservable through C (PBH: ``rank [A − λI; C] < n``)."""
    return uncontrollable_modes(A.T, C.T)


def check_detectable(A: np.ndarray, C: np.ndarray) -> None:
    """Raise :class:`AssumptionError` naming ``measurement.C`` if (A, C) is not detectable."""
    bad = undetectable(A, C)
    if bad:
        raise AssumptionError(
            f"(A, C) is not detectable: mode(s) λ = {_fmt(bad)} are unstable and not seen "
            "in y = Cx + v (PBH test), so no observer gain L makes A − LC Schur; measure "
            "those modes", check="measurement.C")


def error_matrix(A: np.ndarray, C: np.ndarray, L: np.ndarray) -> np.ndarray:
    """``A − LC``, the estimation-error dynamics."""
    return A - L @ C


def check_schur(A: np.ndarray, C: np.ndarray, L: np.ndarray, field: str = "feedback.L"
                ) -> float:
    """``ρ(A − LC)``; raise :class:`AssumptionError` naming ``field`` if it is ≥ 1."""
    rho = spectral_radius(error_matrix(A, C, L))
    if not rho < 1.0:
        raise AssumptionError(
            f"A − LC is not Schur: ρ(A − LC) = {rho:.6g} ≥ 1, so the estimation error "
            "e⁺ = (A − LC) e + w − L v grows; give an L with ρ(A − LC) < 1 or omit "
            "feedback.L (the Kalman gain)", check=field)
    return rho


def place(A: np.ndarray, C: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """L with ``eig(A − LC) = poles`` (pole placement on the dual pair ``(Aᵀ, Cᵀ)``).

    Raises
    ------
    AssumptionError
        The poles cannot be placed (an unobservable mode, or a pole repeated more often
        than C has rows), naming ``feedback.L.poles``.
    """
    from scipy.signal import place_poles

    try:
        res = place_poles(A.T, C.T, np.asarray(poles, dtype=float))
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise AssumptionError(f"the poles cannot be placed: {exc}",
                              check="feedback.L.poles") from None
    return np.asarray(res.gain_matrix, dtype=float).T


def covariance(law: Distribution | None, S: ConvexSet | None, dim: int) -> np.ndarray:
    """The covariance a Kalman gain uses: the law's when it has one (a truncated Gaussian:
    its untruncated covariance, an upper bound); else that of the uniform law on the set S;
    for a set without a closed form, the uniform law on its bounding box
    ``[−h_S(−e_i), h_S(e_i)]``; no law and no set (v = 0): zero."""
    if law is not None:
        if law.cov is not None:
            return np.atleast_2d(np.asarray(law.cov, dtype=float))
        if isinstance(law, TruncatedGaussian):
            return np.atleast_2d(law.base.sigma)
        inner = getattr(law, "inner", None)  # LinearMap(E, TruncatedGaussian)
        if isinstance(inner, TruncatedGaussian):
            E = law.E  # type: ignore[attr-defined]
            return E @ np.atleast_2d(inner.base.sigma) @ E.T
    if S is not None:
        cov = UniformOnSet(S).cov
        if cov is not None:
            return np.atleast_2d(cov)
        eye = np.eye(S.dim)
        width = S.support(eye) + S.support(-eye)
        return np.diag(width**2 / 12.0)
    return np.zeros((dim, dim))


def kalman_gain(A: np.ndarray, C: np.ndarray, Q_w: np.ndarray, R_v: np.ndarray) -> np.ndarray:
    """The steady-state predictor Kalman gain (module docstring), Q_w and R_v regularized
    where singular."""
    from umpc_cli.core.synthesis.lqr import dlqr

    n, p = A.shape[0], C.shape[0]
    eps = REGULARIZATION * max(1.0, float(np.trace(Q_w)) / n)
    Qr = 0.5 * (Q_w + Q_w.T) + eps * np.eye(n)
    Rr = 0.5 * (R_v + R_v.T) + eps * np.eye(p)
    return -dlqr(A.T, C.T, Qr, Rr).K.T


def observer(A: np.ndarray, C: np.ndarray, *, L: np.ndarray | None = None,
             poles: np.ndarray | None = None, Q_w: np.ndarray | None = None,
             R_v: np.ndarray | None = None) -> Observer:
    """The observer gain: given (``feedback.L``), placed (``poles``) or Kalman from
    ``Q_w``/``R_v``; (A, C) detectable and ``A − LC`` Schur checked.

    Raises
    ------
    AssumptionError
        (A, C) not detectable (``measurement.C``), or ``A − LC`` not Schur (``feedback.L``).
    """
    check_detectable(A, C)
    n, p = A.shape[0], C.shape[0]
    if L is not None:
        L = np.asarray(L, dtype=float).reshape(n, p)
        return Observer(L, "given", check_schur(A, C, L))
    if poles is not None:
        L = place(A, C, poles)
        return Observer(L, "poles", check_schur(A, C, L, "feedback.L.poles"))
    Q_w = np.zeros((n, n)) if Q_w is None else Q_w
    R_v = np.zeros((p, p)) if R_v is None else R_v
    L = kalman_gain(A, C, Q_w, R_v)
    return Observer(L, "kalman", check_schur(A, C, L), Q_w, R_v)
