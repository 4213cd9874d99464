"""A parametric QP as DAQP's least-distance problem, formed offline (implicit law).

DAQP (Arnström, Bemporad & Axehill 2022) solves ``min ½dᵀHd + qᵀd s.t. G d ≤ b`` as the
LDP ``min ½‖w‖² s.t. M w ≤ c`` with ``H = RᵀR`` (R upper triangular), ``w = R d + v``,
``v = R⁻ᵀ q``, ``M = diag(σ) G R⁻¹`` (rows scaled to unit norm by σ) and
``c = σ ∘ b + M v``; then ``d = R⁻¹(w − v)``. For the exported QP of
:mod:`umpc_cli.core.controllers.export` (``q = F p + f``, ``b = g + E p``) every piece
that depends on p is affine in p, so the exported C step only forms

    v(p) = v₀ + V_p p,        c(p) = c₀ + C_p p,

and hands DAQP's dual active-set loop a workspace whose R⁻¹, M and σ are constants. Rows
of G that are zero (constraints on p alone) are not in the LDP: they are tested on p
(``g_i + E_i p ≥ −tol``) and make the step infeasible when they fail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.errors import NumericalError

ZERO_ROW = 1e-11
"""DAQP's ``zero_tol``: a row of ``G R⁻¹`` with squared norm below it is a zero row."""


@dataclass(frozen=True, eq=False)
class DenseLDP:
    """The constants of the C step's LDP (module docstring)."""

    Rinv: np.ndarray  # (n_d, n_d), upper triangular
    M: np.ndarray  # (m_c, n_d), unit rows
    scaling: np.ndarray  # σ (m_c,)
    rows: np.ndarray  # rows of G that are in the LDP
    c0: np.ndarray
    C_p: np.ndarray  # (m_c, n_p)
    v0: np.ndarray
    V_p: np.ndarray  # (n_d, n_p)
    zero_rows: np.ndarray  # rows of G that are zero: g_i + E_i p ≥ 0 is a test on p
    zero_g: np.ndarray
    zero_E: np.ndarray

    @property
    def n_d(self) -> int:
        return self.Rinv.shape[0]

    @property
    def n_c(self) -> int:
        return self.M.shape[0]

    def rhs(self, p: np.ndarray) -> np.ndarray:
        """``c(p)`` for rows of p."""
        return p @ self.C_p.T + self.c0

    def shift(self, p: np.ndarray) -> np.ndarray:
        """``v(p)`` for rows of p."""
        return p @ self.V_p.T + self.v0

    def parameter_ok(self, p: np.ndarray, tol: float = 1e-6) -> bool:
        """The zero rows hold at p (``g_i + E_i p ≥ −tol``), as the C step tests."""
        return bool(np.all(self.zero_g + self.zero_E @ p >= -tol))

    def packed_Rinv(self) -> np.ndarray:
        """R⁻¹ as DAQP stores it: the upper triangle row by row."""
        return np.concatenate([self.Rinv[i, i:] for i in range(self.n_d)])


def dense_ldp(qp) -> DenseLDP:  # noqa: ANN001 - any object with H, F, f, G, g, E
    """The LDP of the parametric QP ``qp`` (module docstring; an ExportedQP).

    Raises
    ------
    NumericalError
        H is not positive definite (no Cholesky factor).
    """
    H = 0.5 * (qp.H + qp.H.T)
    try:
        R = np.linalg.cholesky(H).T
    except np.linalg.LinAlgError:
        raise NumericalError("export: the QP's Hessian is not positive definite, so DAQP's "
                             "LDP cannot be formed") from None
    Rinv = np.linalg.solve(R, np.eye(R.shape[0]))
    Rinv = np.triu(Rinv)
    M = qp.G @ Rinv
    sq = np.einsum("ij,ij->i", M, M)
    rows, zero = np.flatnonzero(sq >= ZERO_ROW), np.flatnonzero(sq < ZERO_ROW)
    sigma = 1.0 / np.sqrt(sq[rows])
    M = M[rows] * sigma[:, None]
    V_p, v0 = Rinv.T @ qp.F, Rinv.T @ qp.f
    C_p = sigma[:, None] * qp.E[rows] + M @ V_p
    c0 = sigma * qp.g[rows] + M @ v0
    return DenseLDP(Rinv, M, sigma, rows, c0, C_p, v0, V_p, zero, qp.g[zero], qp.E[zero])
