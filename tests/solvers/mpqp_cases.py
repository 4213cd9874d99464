"""Parametric QPs of condensed MPC problems in any parameter dimension, for the explicit-law
tests: ``min ½dᵀHd + (Fθ)ᵀd  s.t.  G d ≤ h − G_θ θ`` with d the inputs over N steps and
θ = x₀, under state and input boxes; optionally degenerate (duplicated, parallel and nearly
parallel rows, rows that are weakly active)."""

from __future__ import annotations

import numpy as np


def mpc_qp(n: int, m: int, N: int, seed: int, *, degenerate: bool = False
           ) -> tuple[np.ndarray, ...]:
    """``(H, F, G, h, G_p, lo, hi)``: the QP and the state box that bounds θ."""
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))
    A *= 1.1 / max(abs(np.linalg.eigvals(A)))          # slightly unstable: constraints bind
    B = rng.normal(size=(n, m))
    Q, R = np.eye(n), 0.1 * np.eye(m)
    # x_t = Φ_t x₀ + Γ_t d
    Phi = [np.linalg.matrix_power(A, t) for t in range(N + 1)]
    Gam = [np.zeros((n, N * m)) for _ in range(N + 1)]
    for t in range(1, N + 1):
        Gam[t] = A @ Gam[t - 1]
        Gam[t][:, (t - 1) * m:t * m] += B
    H = np.kron(np.eye(N), R)
    F = np.zeros((N * m, n))
    for t in range(1, N + 1):
        H += Gam[t].T @ Q @ Gam[t]
        F += Gam[t].T @ Q @ Phi[t]
    H = 0.5 * (H + H.T)
    xmax, umax = 1.0, 0.5
    rows, rhs, par = [], [], []
    for t in range(1, N + 1):  # |x_t| ≤ xmax: ±(Γ_t d + Φ_t x₀) ≤ xmax
        for s in (1.0, -1.0):
            rows.append(s * Gam[t])
            par.append(s * Phi[t])
            rhs.append(np.full(n, xmax))
    for s in (1.0, -1.0):  # |u| ≤ umax
        rows.append(s * np.eye(N * m))
        par.append(np.zeros((N * m, n)))
        rhs.append(np.full(N * m, umax))
    G, G_p, h = np.vstack(rows), np.vstack(par), np.concatenate(rhs)
    if degenerate:
        k = rng.choice(G.shape[0], size=4, replace=False)
        G = np.vstack([G, G[k[:1]], 2.0 * G[k[1:2]], G[k[2:3]], G[k[3:4]]])
        G_p = np.vstack([G_p, G_p[k[:1]], 2.0 * G_p[k[1:2]], G_p[k[2:3]], G_p[k[3:4]]])
        h = np.concatenate([h, h[k[:1]], 2.0 * h[k[1:2]], h[k[2:3]] + 1e-9,
                            h[k[3:4]] * (1 + 1e-6)])
        # a nearly parallel row: the input bound turned by 1e-5
        tilt = np.zeros(G.shape[1])
        tilt[0], tilt[-1] = 1.0, 1e-5
        G = np.vstack([G, tilt])
        G_p = np.vstack([G_p, np.zeros((1, n))])
        h = np.concatenate([h, [umax]])
    lo, hi = np.full(n, -xmax), np.full(n, xmax)
    return H, F, G, h, G_p, lo, hi


def daqp_solve(H: np.ndarray, f: np.ndarray, G: np.ndarray, u: np.ndarray
               ) -> np.ndarray | None:
    """The QP's solution by DAQP (an independent dual active-set solver), None if
    infeasible."""
    import daqp

    x, _, flag, _ = daqp.solve(H, f, G, u, primal_tol=1e-12)  # default 1e-6 picks wrong rows
    return np.asarray(x) if flag == 1 else None
