"""Sparse transition kernels of ``x⁺ = Ax + Bu + w`` on a cell grid (the ρ of (6.1)).

``T[(i, u), j] = P[x⁺ ∈ cell j | x = x_i, u]``, computed by integrating the law of w over
the cells: exactly, axis by axis, when w has independent coordinates (Gaussian with
diagonal covariance: ``scipy.special.ndtr``; uniform on a box: its piecewise-linear cdf);
for a 2-D Gaussian with correlated coordinates the first coordinate is integrated by
Gauss–Legendre quadrature (``_GL_NODES`` nodes per cell) and the second, conditionally
Gaussian, exactly. Rows are truncated to the window ``E[x⁺] ± 6σ`` (``n_sigma``) so they
stay sparse; the dropped mass is reported (``truncated``). The outer cells are unbounded
(Voronoi cells), so mass leaving the grid box is clamped into them and reported (``leave``).

Row order is state-major, ``r = i·n_u + u``: ``T @ v`` reshaped ``(n_x, n_u)`` is the table
of ``E[v(x⁺) | x_i, u]``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.special import ndtr

from umpc_cli.core.distributions import Distribution, Gaussian, UniformOnSet
from umpc_cli.core.sets.basic import Box
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.mwcc_dp.grid import InputGrid, StateGrid, box_bounds
from umpc_cli.errors import AssumptionError

_GL_NODES = 12
_CHUNK = 4096


@dataclass(frozen=True, eq=False)
class NoiseModel:
    """The law of w as the kernel needs it.

    ``kind`` is ``"gaussian"`` (``mu``, ``cov``) or ``"uniform"`` (box ``[lo, hi]``);
    ``support`` gives per-axis offsets ``[a_d, b_d]`` of w that the rows keep.
    """

    kind: str
    mu: np.ndarray
    cov: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    n_sigma: float = 6.0

    @property
    def diagonal(self) -> bool:
        return self.kind == "uniform" or bool(np.allclose(self.cov, np.diag(np.diag(self.cov))))

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    def support(self) -> tuple[np.ndarray, np.ndarray]:
        if self.kind == "uniform":
            return self.lo, self.hi
        s = self.n_sigma * self.std
        return self.mu - s, self.mu + s

    def cdf(self, d: int, t: np.ndarray) -> np.ndarray:
        """Marginal cdf of ``w_d`` at ``t``."""
        if self.kind == "uniform":
            return np.clip((t - self.lo[d]) / (self.hi[d] - self.lo[d]), 0.0, 1.0)
        return ndtr((t - self.mu[d]) / self.std[d])


def noise_model(dist: Distribution | None, W: object | None, n: int,
                n_sigma: float = 6.0) -> NoiseModel:
    """Read the disturbance law; Gaussian (any covariance, n ≤ 2) or uniform on a box."""
    if isinstance(dist, Gaussian):
        cov = np.atleast_2d(np.asarray(dist.cov, dtype=float))
        if np.linalg.eigvalsh(cov).min() <= 0:
            raise AssumptionError("mwcc-dp needs a positive definite disturbance covariance",
                                  check="disturbance law")
        z = np.zeros(n)
        return NoiseModel("gaussian", np.asarray(dist.mean, float).ravel(), cov, z, z, n_sigma)
    if isinstance(dist, UniformOnSet):
        S = dist.support
        box = (S.lower, S.upper) if isinstance(S, Box) else (
            box_bounds(S) if isinstance(S, HPolytope) else None)
        if box is not None:
            lo, hi = box
            return NoiseModel("uniform", 0.5 * (lo + hi), np.diag((hi - lo) ** 2 / 12), lo, hi)
    raise AssumptionError(
        "mwcc-dp integrates the disturbance law over grid cells: it needs a Gaussian or a "
        f"uniform-on-a-box distribution, got {type(dist).__name__}", check="disturbance law")


@dataclass(frozen=True, eq=False)
class Kernel:
    """``T`` ``(n_x·n_u, n_x)`` CSR from the grid points, ``T0`` ``(n_u, n_x)`` from x₀.

    ``leave``/``leave0``: mass landing beyond the grid box per row (clamped into the
    boundary cells); ``truncated``/``truncated0``: mass dropped outside the row windows.
    """

    T: sp.csr_matrix
    T0: sp.csr_matrix
    n_x: int
    n_u: int
    leave: np.ndarray
    leave0: np.ndarray
    truncated: np.ndarray
    truncated0: np.ndarray

    def per_input(self, u: int) -> sp.csr_matrix:
        """The ``(n_x, n_x)`` kernel of input u (one CSR per input)."""
        return self.T[u:: self.n_u]

    @property
    def nnz(self) -> int:
        return int(self.T.nnz + self.T0.nnz)

    @property
    def megabytes(self) -> float:
        M = self.T
        return (M.data.nbytes + M.indices.nbytes + M.indptr.nbytes) / 2**20


def _axis_window(grid: StateGrid, d: int, m: np.ndarray, a: float, b: float
                 ) -> tuple[np.ndarray, int]:
    """Start index and width of the cells that ``m + [a, b]`` can reach on axis d."""
    n, h = grid.shape[d], grid.h[d]
    W = min(n, int(np.ceil((b - a) / h)) + 2)
    s = np.floor((m + a - grid.lower[d]) / h).astype(np.int64)
    return np.clip(s, 0, n - W), W


def _clamped_edges(grid: StateGrid, d: int) -> np.ndarray:
    e = grid.axis_edges(d).copy()
    e[0], e[-1] = -np.inf, np.inf
    return e


def _axis_probs(grid: StateGrid, noise: NoiseModel, d: int, m: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis cell probabilities ``(R, W)`` and window starts for independent w_d."""
    a, b = noise.support()
    s, W = _axis_window(grid, d, m, a[d], b[d])
    e = _clamped_edges(grid, d)
    cols = s[:, None] + np.arange(W)
    F = noise.cdf(d, e[np.concatenate([cols, cols[:, -1:] + 1], axis=1)] - m[:, None])
    return np.diff(F, axis=1), s


def _rows_separable(grid: StateGrid, noise: NoiseModel, M: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """COO pieces for rows with means ``M`` (R, n), w with independent coordinates."""
    P0, s0 = _axis_probs(grid, noise, 0, M[:, 0])
    if grid.dim == 1:
        cols = s0[:, None] + np.arange(P0.shape[1])
        return cols, P0, P0.sum(axis=1)
    P1, s1 = _axis_probs(grid, noise, 1, M[:, 1])
    n1 = grid.shape[1]
    c0 = s0[:, None] + np.arange(P0.shape[1])
    c1 = s1[:, None] + np.arange(P1.shape[1])
    cols = (c0[:, :, None] * n1 + c1[:, None, :]).reshape(len(M), -1)
    vals = (P0[:, :, None] * P1[:, None, :]).reshape(len(M), -1)
    return cols, vals, P0.sum(axis=1) * P1.sum(axis=1)


def _rows_correlated(grid: StateGrid, noise: NoiseModel, M: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """2-D Gaussian with correlation: w₀ by Gauss–Legendre per cell, w₁ | w₀ exactly."""
    S = noise.cov
    s0 = np.sqrt(S[0, 0])
    c = S[0, 1] / S[0, 0]
    sc = np.sqrt(S[1, 1] - S[0, 1] ** 2 / S[0, 0])
    k = noise.n_sigma
    st0, W0 = _axis_window(grid, 0, M[:, 0] + noise.mu[0], -k * s0, k * s0)
    half1 = k * (abs(c) * s0 + sc)
    st1, W1 = _axis_window(grid, 1, M[:, 1] + noise.mu[1], -half1, half1)
    e0, e1 = _clamped_edges(grid, 0), _clamped_edges(grid, 1)
    xg, wg = np.polynomial.legendre.leggauss(_GL_NODES)
    c0 = st0[:, None] + np.arange(W0)
    m0 = M[:, 0] + noise.mu[0]
    lo = np.maximum(e0[c0] - m0[:, None], -k * s0)  # offsets of w₀ − μ₀, clipped
    hi = np.minimum(e0[c0 + 1] - m0[:, None], k * s0)
    hi = np.maximum(hi, lo)
    mid, rad = 0.5 * (lo + hi), 0.5 * (hi - lo)
    t = mid[:, :, None] + rad[:, :, None] * xg  # (R, W0, G) offsets of w₀
    dens = np.exp(-0.5 * (t / s0) ** 2) / (s0 * np.sqrt(2 * np.pi)) * rad[:, :, None] * wg
    c1 = st1[:, None] + np.arange(W1)
    m1 = M[:, 1] + noise.mu[1]
    mean1 = m1[:, None, None] + c * t  # (R, W0, G) conditional mean of x₁⁺
    E = e1[np.concatenate([c1, c1[:, -1:] + 1], axis=1)]  # (R, W1+1)
    F = ndtr((E[:, None, None, :] - mean1[..., None]) / sc)
    P1 = np.diff(F, axis=3)  # (R, W0, G, W1)
    vals = np.einsum("rag,ragb->rab", dens, P1).reshape(len(M), -1)
    cols = (c0[:, :, None] * grid.shape[1] + c1[:, None, :]).reshape(len(M), -1)
    return cols, vals, vals.sum(axis=1)


def transition_rows(grid: StateGrid, noise: NoiseModel, M: np.ndarray
                    ) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """Rows ``P[x⁺ ∈ cell j]`` for ``x⁺ = m + w``, one per row of ``M``; CSR, leave, truncated."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    R = M.shape[0]
    rows_fn = _rows_separable if noise.diagonal else _rows_correlated
    if grid.dim > 2:
        raise AssumptionError("mwcc-dp grids have n ≤ 2 states", check="n ≤ 2")
    mats, kept = [], np.empty(R)
    for a in range(0, R, _CHUNK):
        Mc = M[a:a + _CHUNK]
        cols, vals, tot = rows_fn(grid, noise, Mc)
        kept[a:a + _CHUNK] = tot
        W = cols.shape[1]  # fixed-width windows: build CSR directly (columns ascend per row)
        indptr = np.arange(len(Mc) + 1, dtype=np.int64) * W
        mats.append(sp.csr_matrix((vals.ravel(), cols.ravel(), indptr),
                                  shape=(len(Mc), grid.n_x)))
    T = sp.vstack(mats, format="csr") if len(mats) > 1 else mats[0]
    T.data[T.data < 1e-300] = 0.0
    T.eliminate_zeros()
    inside = np.ones(R)
    for d in range(grid.dim):
        inside *= (noise.cdf(d, grid.upper[d] - M[:, d]) - noise.cdf(d, grid.lower[d] - M[:, d]))
    return T, 1.0 - inside, np.maximum(1.0 - kept, 0.0)


def build_kernel(grid: StateGrid, inputs: InputGrid, A: np.ndarray, B: np.ndarray,
                 noise: NoiseModel, x0: np.ndarray) -> Kernel:
    """The kernels from all grid points and from x₀, for every grid input."""
    X, U = grid.points, inputs.points
    M = (X @ A.T)[:, None, :] + (U @ B.T)[None, :, :]
    T, leave, trunc = transition_rows(grid, noise, M.reshape(-1, grid.dim))
    M0 = np.asarray(x0, float).ravel() @ A.T + U @ B.T
    T0, leave0, trunc0 = transition_rows(grid, noise, M0)
    return Kernel(T, T0, grid.n_x, inputs.n_u, leave, leave0, trunc, trunc0)


def policy_kernel(grid: StateGrid, inputs: InputGrid, A: np.ndarray, B: np.ndarray,
                  noise: NoiseModel, x0: np.ndarray, need: np.ndarray) -> Kernel:
    """:func:`build_kernel` restricted to the rows ``(i, u)`` with ``need[i, u]``: the other
    rows are left empty (the rows a set of policies can reach: evaluating them needs no
    other). The rows built are those of the full kernel, bit for bit; x₀'s are all built.
    A finer grid's policy evaluation uses 2–4 of 21 inputs per cell: that much less work.
    """
    n_x, n_u = grid.n_x, inputs.n_u
    i, u = np.nonzero(need)  # row-major: the kernel's row order r = i·n_u + u
    X, U = grid.points, inputs.points
    M = ((X @ A.T)[:, None, :] + (U @ B.T)[None, :, :])[i, u]
    R, leave_r, trunc_r = transition_rows(grid, noise, M)
    counts = np.zeros(n_x * n_u, dtype=np.int64)
    counts[i * n_u + u] = np.diff(R.indptr)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    T = sp.csr_matrix((R.data, R.indices, indptr), shape=(n_x * n_u, n_x))
    leave, trunc = np.zeros(n_x * n_u), np.zeros(n_x * n_u)
    leave[i * n_u + u], trunc[i * n_u + u] = leave_r, trunc_r
    M0 = np.asarray(x0, float).ravel() @ A.T + U @ B.T
    T0, leave0, trunc0 = transition_rows(grid, noise, M0)
    return Kernel(T, T0, n_x, n_u, leave, leave0, trunc, trunc0)


def tv_step_bound(grid: StateGrid, A: np.ndarray, noise: NoiseModel) -> float:
    """Largest total-variation distance between the law of x⁺ from a point of a cell and
    from its centre, ``max_c TV(x⁺ | x_i + c, x⁺ | x_i)`` over the cell offsets c.

    Gaussian: ``2Φ(δ/2) − 1`` with δ the Mahalanobis length of ``A c``; uniform box:
    ``1 − Π(1 − |(Ac)_d| / width_d)``. Snapping the state to its cell centre changes the
    probability of any event of the next cell by at most this much, so the MWPS of a grid
    policy differs between the grid chain and the true closed loop by at most ``N·TV``
    (coupling, one step at a time) when 𝕊 is a union of cells.
    """
    import itertools

    corners = np.array(list(itertools.product((-0.5, 0.5), repeat=grid.dim))) * grid.h
    D = corners @ A.T
    if noise.kind == "gaussian":
        L = np.linalg.cholesky(noise.cov)
        delta = np.linalg.norm(np.linalg.solve(L, D.T), axis=0).max()
        return float(2 * ndtr(delta / 2) - 1)
    frac = np.abs(D) / (noise.hi - noise.lo)
    return float(1 - np.prod(np.maximum(1 - frac, 0.0), axis=1).min())
