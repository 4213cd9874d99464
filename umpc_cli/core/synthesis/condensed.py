"""Condensed predictions around the stabilized dynamics ``A_K = A + BK``.

Inputs are written ``v_k = K z_k + c_k`` so that ``z_{k+1} = A_K z_k + B c_k`` and
``z_k = A_Kᵏ z₀ + Σ_{j<k} A_K^{k−1−j} B c_j``. Since ``A_K`` is Schur, the condensed
matrices stay bounded for any horizon: condensing on the open-loop A would overflow for
unstable A (AC9's Euler A has an eigenvalue −24; 24²⁰ ≈ 4·10²⁷).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Prediction:
    """``z_k = Φ_k z₀ + Γ_k c`` and ``v_k = K z_k + c_k`` for k = 0..N (c = (c_0..c_{N−1}))."""

    Phi: np.ndarray  # (N+1, n, n)
    Gamma: np.ndarray  # (N+1, n, N m)
    K: np.ndarray
    N: int

    @property
    def n(self) -> int:
        return self.Phi.shape[1]

    @property
    def m(self) -> int:
        return self.K.shape[0]

    def E(self, k: int) -> np.ndarray:
        """Selector of ``c_k`` from c: ``c_k = E_k c``."""
        m, N = self.m, self.N
        E = np.zeros((m, N * m))
        E[:, k * m:(k + 1) * m] = np.eye(m)
        return E

    def v_map(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """``v_k = V_z z₀ + V_c c``."""
        return self.K @ self.Phi[k], self.K @ self.Gamma[k] + self.E(k)


def predict(A_K: np.ndarray, B: np.ndarray, K: np.ndarray, N: int) -> Prediction:
    """Build Φ and Γ for the horizon N."""
    n, m = B.shape
    Phi = np.empty((N + 1, n, n))
    Gamma = np.zeros((N + 1, n, N * m))
    Phi[0] = np.eye(n)
    for k in range(N):
        Phi[k + 1] = A_K @ Phi[k]
        Gamma[k + 1] = A_K @ Gamma[k]
        Gamma[k + 1][:, k * m:(k + 1) * m] = B
    return Prediction(Phi, Gamma, K, N)


def nominal_cost(pred: Prediction, Q: np.ndarray, R: np.ndarray, P: np.ndarray) -> np.ndarray:
    """``H`` with ``V_N = [z₀; c]ᵀ H [z₀; c]`` for the cost (3.26)
    ``Σ_{k<N} z_kᵀQz_k + v_kᵀRv_k + z_NᵀPz_N``."""
    n, N = pred.n, pred.N
    H = np.zeros((n + N * pred.m,) * 2)
    for k in range(N + 1):
        Mz = np.hstack([pred.Phi[k], pred.Gamma[k]])
        if k < N:
            Vz, Vc = pred.v_map(k)
            Mv = np.hstack([Vz, Vc])
            H += Mz.T @ Q @ Mz + Mv.T @ R @ Mv
        else:
            H += Mz.T @ P @ Mz
    return 0.5 * (H + H.T)


def stage_rows(pred: Prediction, C: np.ndarray, D: np.ndarray) -> np.ndarray:
    """Rows of ``c_iᵀz_k + d_iᵀv_k`` in terms of ``(z₀, c)``, stacked for k = 0..N−1.

    Returns ``(N, n_Y, n + N m)``.
    """
    N = pred.N
    out = np.empty((N, C.shape[0], pred.n + N * pred.m))
    for k in range(N):
        Vz, Vc = pred.v_map(k)
        out[k] = np.hstack([C @ pred.Phi[k] + D @ Vz, C @ pred.Gamma[k] + D @ Vc])
    return out
