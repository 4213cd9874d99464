"""LQR by the discrete algebraic Riccati equation, checked before and after.

Convention ``u = K x``: ``K = −(R + BᵀPB)⁻¹ BᵀPA`` with
``P = AᵀPA − AᵀPB (R + BᵀPB)⁻¹ BᵀPA + Q``.
SciPy's ``solve_discrete_are`` can return a non-stabilizing solution silently when a
unit-circle mode is unobservable through Q, so detectability is checked before the solve
and ``ρ(A + BK) < 1`` after it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from umpc_cli.core.linalg import (
    asymmetry,
    min_eig_sym,
    spectral_radius,
    uncontrollable_modes,
    undetectable_modes,
)
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances
from umpc_cli.errors import AssumptionError, NumericalError


@dataclass(frozen=True, slots=True)
class LQRResult:
    """``K`` (u = Kx), ``P``, the closed-loop spectral radius and the DARE residual."""

    K: np.ndarray
    P: np.ndarray
    rho: float
    residual: float


def _fmt_modes(modes: list[complex]) -> str:
    return ", ".join(f"{m.real:.4g}" if abs(m.imag) < 1e-12 else f"{m:.4g}" for m in modes)


def check_weights(Q: np.ndarray, R: np.ndarray, tol: Tolerances = DEFAULT_TOLERANCES) -> None:
    """Q = Qᵀ ⪰ 0 and R = Rᵀ ≻ 0 (raises :class:`AssumptionError` naming the matrix)."""
    for name, M, strict in (("Q", Q, False), ("R", R, True)):
        if asymmetry(M) > tol.symmetry:
            raise AssumptionError(f"{name} is not symmetric (‖M−Mᵀ‖ = {asymmetry(M):.3g})",
                                  check=f"{name} symmetric")
        lo = min_eig_sym(M)
        if (strict and lo <= 0) or (not strict and lo < -1e-12 * max(1.0, np.abs(M).max())):
            kind = "positive definite" if strict else "positive semidefinite"
            raise AssumptionError(f"{name} is not {kind} (min eigenvalue {lo:.3g})",
                                  check=f"{name} {'≻' if strict else '⪰'} 0")


def dlqr(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray,
         tol: Tolerances = DEFAULT_TOLERANCES) -> LQRResult:
    """Infinite-horizon discrete LQR gain and cost matrix, with every assumption checked.

    Raises
    ------
    AssumptionError
        Q/R not symmetric or definite, (A, B) not stabilizable, (Q^{1/2}, A) not detectable,
        or the returned solution not stabilizing.
    NumericalError
        The Riccati solver failed, or its residual is too large.
    """
    check_weights(Q, R, tol)
    bad = uncontrollable_modes(A, B)
    if bad:
        raise AssumptionError(f"(A, B) is not stabilizable: mode(s) λ = {_fmt_modes(bad)} "
                              "are unstable and uncontrollable (PBH test)",
                              check="(A, B) stabilizable")
    bad = undetectable_modes(A, Q)
    if bad:
        raise AssumptionError(f"(Q^1/2, A) is not detectable: mode(s) λ = {_fmt_modes(bad)} "
                              "are not penalized by Q, so LQR cannot stabilize them",
                              check="(Q^1/2, A) detectable")
    try:
        P = sla.solve_discrete_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise NumericalError(f"DARE solver failed: {exc}") from exc
    P = 0.5 * (P + P.T)
    G = R + B.T @ P @ B
    K = -np.linalg.solve(G, B.T @ P @ A)
    res = A.T @ P @ A - A.T @ P @ B @ np.linalg.solve(G, B.T @ P @ A) + Q - P
    residual = float(np.linalg.norm(res) / max(1.0, np.linalg.norm(P)))
    if residual > tol.riccati:
        raise NumericalError(f"DARE residual {residual:.3g} exceeds {tol.riccati:g}")
    rho = spectral_radius(A + B @ K)
    if rho >= 1.0 - tol.stability_margin:
        raise AssumptionError(f"the DARE solution is not stabilizing: ρ(A+BK) = {rho:.6g}",
                              check="A_K Schur")
    return LQRResult(K, P, rho, residual)
