"""Exact active-set regions of a parametric QP, cached as they are met (online explicit MPC).

For ``min ½dᵀHd + (Fp)ᵀd s.t. G d ≤ h − G_p p`` (H ≻ 0) and an active set 𝒜 with linearly
independent rows, the KKT conditions give an affine solution on the critical region

    λ_𝒜 = L p + l,   d = D p + e,   with  M_𝒜 = G_𝒜 H⁻¹ G_𝒜ᵀ,
    L = M_𝒜⁻¹ (G_p𝒜 − G_𝒜 H⁻¹ F),  l = −M_𝒜⁻¹ h_𝒜,  D = −H⁻¹(F + G_𝒜ᵀL),  e = −H⁻¹G_𝒜ᵀ l,

and the region is ``{p : G d − h + G_p p ≤ 0, λ_𝒜 ≥ 0}``. The formulas are evaluated
without forming M_𝒜 (whose condition number is that of ``B = G_𝒜 R⁻¹`` squared): with
``H = RᵀR``, ``Φ = R⁻ᵀF`` and ``Bᵀ = QT`` (thin QR), ``R d = −(I − QQᵀ)Φ p + QT⁻ᵀ(h_𝒜 −
G_p𝒜 p)`` and ``λ_𝒜 = −T⁻¹(QᵀΦ p + T⁻ᵀ(h_𝒜 − G_p𝒜 p))``, so the law is accurate to
``cond(B)·ε`` (nearly dependent active rows gave errors of 4.5e-6 through M_𝒜⁻¹).
A parameter inside a cached region gets its exact optimizer with a few matrix–vector
products: stationarity holds by construction, and primal feasibility and dual signs are
exactly the region test, so every answer is KKT-certified. Regions come from checked
solver answers (their active sets), and are only cached if the affine law reproduces that
answer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve_triangular


@dataclass(frozen=True, eq=False)
class Region:
    """One critical region: ``d = D p + e``; inside iff ``S p + s ≤ tol`` and ``L p + l ≥ −tol``."""

    active: tuple[int, ...]
    D: np.ndarray
    e: np.ndarray
    S: np.ndarray
    s: np.ndarray
    L: np.ndarray
    l: np.ndarray

    def inside(self, P: np.ndarray, feas_tol: np.ndarray, dual_tol: float) -> np.ndarray:
        """Membership of each row of ``P`` (vectorized over runs)."""
        ok = np.all(P @ self.S.T + self.s <= feas_tol, axis=1)
        if self.active:
            ok &= np.all(P @ self.L.T + self.l >= -dual_tol, axis=1)
        return ok

    def solution(self, P: np.ndarray) -> np.ndarray:
        """Optimizers ``d = D p + e`` for each row of P."""
        return P @ self.D.T + self.e


class RegionCache:
    """Critical regions of one parametric QP, most recently used first.

    Parameters
    ----------
    H, F, G, h, G_p:
        The parametric QP (H symmetric positive definite).
    feas_tol:
        Accepted constraint slack, relative to ``1 + |h_i|`` (default 1e-9).
    max_regions:
        Cache size; the least recently used region is evicted beyond it.
    """

    def __init__(self, H: np.ndarray, F: np.ndarray, G: np.ndarray, h: np.ndarray,
                 G_p: np.ndarray, *, feas_tol: float = 1e-9, dual_tol: float = 1e-9,
                 max_regions: int = 4096) -> None:
        self.Hi = np.linalg.inv(H)
        self.R = np.linalg.cholesky(H).T  # H = RᵀR, R upper triangular
        self.Phi = solve_triangular(self.R, F, trans="T")  # R⁻ᵀF
        self.B = solve_triangular(self.R, G.T, trans="T").T  # G R⁻¹, row by row
        self.F, self.G, self.h, self.G_p = F, G, h, G_p
        self.feas_tol = feas_tol * (1.0 + np.abs(h))
        self.dual_tol = dual_tol
        self.max_regions = max_regions
        self.regions: dict[tuple[int, ...], Region] = {}
        self._mru: list[tuple[int, ...]] = []
        self.hits = 0
        self.misses = 0

    def build(self, active: tuple[int, ...]) -> Region | None:
        """The region of an active set, or ``None`` if its rows are (nearly) dependent
        (``cond(B) > 1e5``, i.e. ``cond(M_𝒜) > 1e10``)."""
        F, G, h, G_p = self.F, self.G, self.h, self.G_p
        if active:
            a = list(active)
            if len(a) > F.shape[0]:  # more active rows than variables: dependent
                return None
            Q, T = np.linalg.qr(self.B[a].T)  # B = G_𝒜 R⁻¹
            diag = np.abs(np.diag(T))
            if diag.min() <= 1e-5 * diag.max() or np.linalg.cond(T) > 1e5:
                return None
            TinvT = solve_triangular(T, np.hstack([G_p[a], h[a][:, None]]), trans="T",
                                     check_finite=False)
            QtPhi = Q.T @ self.Phi
            y = -(self.Phi - Q @ QtPhi) - Q @ TinvT[:, :-1]  # R D
            De = solve_triangular(self.R, np.hstack([y, Q @ TinvT[:, -1:]]), check_finite=False)
            D, e = De[:, :-1], De[:, -1]
            Ll = -solve_triangular(T, np.hstack([QtPhi - TinvT[:, :-1], TinvT[:, -1:]]),
                                   check_finite=False)
            L, l = Ll[:, :-1], Ll[:, -1]
        else:
            L = np.zeros((0, F.shape[1]))
            l = np.zeros(0)
            D = -self.Hi @ F
            e = np.zeros(F.shape[0])
        S = G @ D + G_p
        s = G @ e - h
        return Region(tuple(active), D, e, S, s, L, l)

    def add(self, active: tuple[int, ...], p: np.ndarray, d: np.ndarray) -> Region | None:
        """Cache the region of ``active`` if it contains p and reproduces the optimizer d."""
        if active in self.regions:
            return self.regions[active]
        reg = self.build(active)
        if reg is None:
            return None
        P = p[None, :]
        if not reg.inside(P, self.feas_tol, self.dual_tol)[0]:
            return None
        if np.max(np.abs(reg.solution(P)[0] - d)) > 1e-6 * (1.0 + np.abs(d).max()):
            return None
        return self._store(active, reg)

    def candidate(self, active: tuple[int, ...], p: np.ndarray) -> Region | None:
        """The region of a guessed active set if it contains p (then it is cached)."""
        reg = self.regions.get(active) or self.build(active)
        if reg is None or not reg.inside(p[None, :], self.feas_tol, self.dual_tol)[0]:
            return None
        return reg if active in self.regions else self._store(active, reg)

    def _store(self, active: tuple[int, ...], reg: Region) -> Region:
        """Cache a region as the most recently used; evict the least recently used."""
        self.regions[active] = reg
        self._mru.insert(0, active)
        if len(self._mru) > self.max_regions:
            self.regions.pop(self._mru.pop())
        return reg

    def touch(self, active: tuple[int, ...]) -> None:
        """Move a region to the front of the most-recently-used list."""
        if self._mru and self._mru[0] == active:
            return
        self._mru.remove(active)
        self._mru.insert(0, active)

    def lookup(self, P: np.ndarray, hint: list[tuple[int, ...] | None], tries: int = 8
               ) -> tuple[np.ndarray, list[tuple[int, ...] | None]]:
        """Optimizers for the rows of P found in cached regions.

        Tries each row's hint (its previous region) first, then the ``tries`` most
        recently used regions. Returns ``(D, regions)`` with NaN rows and ``None`` where
        no cached region contains the parameter.
        """
        R = P.shape[0]
        out = np.full((R, self.F.shape[0]), np.nan)
        found: list[tuple[int, ...] | None] = [None] * R
        todo = np.ones(R, dtype=bool)
        groups: dict[tuple[int, ...], list[int]] = {}
        for i, key in enumerate(hint):
            if key is not None and key in self.regions:
                groups.setdefault(key, []).append(i)
        for key, idx in groups.items():
            self._try(key, np.asarray(idx), P, out, found, todo)
        for key in list(self._mru[:tries]):
            if not todo.any():
                break
            self._try(key, np.flatnonzero(todo), P, out, found, todo)
        n_found = R - int(todo.sum())
        self.hits += n_found
        self.misses += R - n_found
        return out, found

    def _try(self, key: tuple[int, ...], idx: np.ndarray, P: np.ndarray, out: np.ndarray,
             found: list, todo: np.ndarray) -> None:
        reg = self.regions[key]
        inside = reg.inside(P[idx], self.feas_tol, self.dual_tol)
        if inside.any():
            sel = idx[inside]
            out[sel] = reg.solution(P[sel])
            for i in sel:
                found[i] = key
            todo[sel] = False
            self.touch(key)


def active_set(z: np.ndarray, slack: np.ndarray, tol: float = 1e-9) -> tuple[int, ...]:
    """Rows with a positive multiplier (upper bound active) in a checked QP answer."""
    scale = max(1.0, float(np.abs(z).max(initial=0.0)))
    return tuple(int(i) for i in np.flatnonzero(z > tol * scale))
