"""Points of a projected polyhedron ``{θ : ∃x, G x + G_θ θ ≤ h}`` — the feasible parameters
of a parametric program — without computing the projection: its bounding box (LPs in
(x, θ)) and coordinate hit-and-run on it (chords by warm-started LPs)."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.sets.lp import ChordLP, solve_lp
from umpc_cli.core.status import SolveStatus


def parameter_box(G: np.ndarray, h: np.ndarray, G_p: np.ndarray
                  ) -> tuple[np.ndarray, np.ndarray] | None:
    """Bounding box of ``{θ : ∃d, G d ≤ h − G_θ θ}`` (2 n_θ LPs in (d, θ)); ``None`` if
    unbounded or empty."""
    nd, nt = G.shape[1], G_p.shape[1]
    M = np.hstack([G, G_p])
    lo, hi = np.empty(nt), np.empty(nt)
    for i in range(nt):
        for sign, out in ((1.0, hi), (-1.0, lo)):
            c = np.zeros(nd + nt)
            c[nd + i] = sign
            r = solve_lp(c, M, h, maximize=True)
            if r.status is not SolveStatus.OPTIMAL:
                return None
            out[i] = sign * r.value
    return lo, hi


def hit_and_run(G: np.ndarray, h: np.ndarray, G_p: np.ndarray, count: int,
                rng: np.random.Generator, thin: int = 3) -> np.ndarray:
    """``count`` points of the feasible parameter set ``{θ : ∃d, G d ≤ h − G_θ θ}`` by
    coordinate hit-and-run (uniform stationary law): from the Chebyshev centre of the
    lifted set, each step a random coordinate i, the chord ``{t : θ + t eᵢ feasible}`` by
    two warm-started LPs in (d, t), a uniform point on it; every ``thin``-th point kept.
    Empty if the set is empty or has no interior."""
    nd, nt = G.shape[1], G_p.shape[1]
    if count <= 0:
        return np.zeros((0, nt))
    M = np.hstack([G, G_p])
    norms = np.linalg.norm(M, axis=1)
    c = np.zeros(nd + nt + 1)
    c[-1] = 1.0
    r = solve_lp(c, np.hstack([M, norms[:, None]]), h, maximize=True,
                 lower=np.r_[np.full(nd + nt, -np.inf), 0.0],
                 upper=np.r_[np.full(nd + nt, np.inf), 1e6])
    if r.status is not SolveStatus.OPTIMAL or r.x[-1] <= 0.0:
        return np.zeros((0, nt))
    theta = r.x[nd:nd + nt].copy()
    chords = [ChordLP(G, G_p[:, i]) for i in range(nt)]
    out = np.empty((count, nt))
    for k in range(count):
        for _ in range(thin):
            i = int(rng.integers(nt))
            ends = chords[i].chord(h - G_p @ theta)
            if ends is not None and ends[1] > ends[0]:
                theta[i] += rng.uniform(*ends)
        out[k] = theta
    return out
