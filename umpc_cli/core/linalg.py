"""Small linear-algebra predicates: symmetry, definiteness, spectral radius, PBH tests."""

from __future__ import annotations

import numpy as np


def spectral_radius(M: np.ndarray) -> float:
    """``ρ(M) = max |λ_i(M)|``."""
    return float(np.max(np.abs(np.linalg.eigvals(M)))) if M.size else 0.0


def asymmetry(M: np.ndarray) -> float:
    """``‖M − Mᵀ‖_F / max(1, ‖M‖_F)``."""
    return float(np.linalg.norm(M - M.T) / max(1.0, np.linalg.norm(M)))


def min_eig_sym(M: np.ndarray) -> float:
    """Smallest eigenvalue of the symmetric part of M."""
    return float(np.linalg.eigvalsh(0.5 * (M + M.T)).min())


def uncontrollable_modes(A: np.ndarray, B: np.ndarray, *, threshold: float = 1.0,
                         rtol: float = 1e-9) -> list[complex]:
    """Eigenvalues λ of A with ``|λ| ≥ threshold`` that fail the PBH rank test
    ``rank [A − λI, B] = n`` (so (A, B) is not stabilizable if the list is nonempty)."""
    n = A.shape[0]
    bad = []
    for lam in np.linalg.eigvals(A):
        if abs(lam) < threshold - 1e-12:
            continue
        M = np.hstack([A - lam * np.eye(n), B])
        s = np.linalg.svd(M, compute_uv=False)
        rank = int(np.sum(s > rtol * max(1.0, s[0])))
        if rank < n:
            bad.append(complex(lam))
    return bad


def undetectable_modes(A: np.ndarray, Q: np.ndarray, *, rtol: float = 1e-9) -> list[complex]:
    """Eigenvalues λ of A with ``|λ| ≥ 1`` unobservable through ``Q^{1/2}`` (PBH)."""
    w, V = np.linalg.eigh(0.5 * (Q + Q.T))
    C = (V * np.sqrt(np.maximum(w, 0.0))).T
    return uncontrollable_modes(A.T, C.T, rtol=rtol)
