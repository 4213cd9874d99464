"""The exact MWCC-OCP on the grid: an LP over safe occupation measures (papers.md §6).

Variables ``μ_k(x, u) ≥ 0`` on the b = 1 layer: ``μ_0(u)`` at x₀ and ``μ_k(i, u)`` for the
safe cells i, k = 1..N−1 (b = 1 lives on 𝕊 for k ≥ 1). Flow rows::

    Σ_u μ_0(u) = 1,
    Σ_u μ_k(j, u) = Σ_{i,u} T(j | i, u) μ_{k−1}(i, u)          (j safe, k = 1..N−1),

one MWPS row ``Σ_{i,u} μ_{N−1}(i, u) T(𝕊 | i, u) ≥ α`` (the terminal measure ν is the flow
of μ_{N−1} into 𝕊, substituted), and the expected cost::

    Σ_k Σ_{i,u} μ_k(i, u) [ℓ(i, u) + Σ_{j ∉ 𝕊} T(j | i, u) C_failed_{k+1}(j)]  (k < N−1)
    + Σ_{i,u} μ_{N−1}(i, u) [ℓ(i, u) + Σ_j T(j | i, u) ℓ_N(j)].

Mass that leaves 𝕊 passes to the b = 0 layer, where the unconstrained cost-to-go
``C_failed`` is optimal (b = 0 never affects the MWPS), so it is folded into the cost and
the b = 0 layer needs no variables. This is the dual of the value-function LP of [41];
its optimum is the grid optimum over all (randomized) Markov policies on (x, b), and
``π_k(u | x) = μ_k(x, u) / Σ_u μ_k(x, u)`` attains it. The row dual of the MWPS row is λ*.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from umpc_cli.core.sets.lp import solve_lp
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.mwcc_dp.evaluate import GridPolicy, StageCost, evaluate_policy
from umpc_cli.core.synthesis.mwcc_dp.transitions import Kernel
from umpc_cli.errors import SolverError


@dataclass(frozen=True, eq=False)
class OccupationLPResult:
    """LP optimum ``cost``, its MWPS row value, λ* (row dual), the extracted policy, size."""

    status: SolveStatus
    cost: float
    mwps: float
    lam: float
    policy: GridPolicy
    size: dict[str, int]
    solve_time_s: float
    policy_mwps: float = float("nan")  # the extracted policy's MWPS, evaluated exactly (6.5)
    solved_at: float = float("nan")  # the level the returned LP was solved at (≥ α)


def _blocks(kernel: Kernel, safe: np.ndarray, cost: StageCost, N: int, C_failed: np.ndarray):
    """Per stage: the kernel block from the b = 1 states of that stage, and its costs."""
    n_u = kernel.n_u
    idx = np.flatnonzero(safe)
    rows = (idx[:, None] * n_u + np.arange(n_u)).ravel()
    T_s = kernel.T[rows]
    ell_s = cost.ell[idx].ravel()
    out = []
    for k in range(N):
        T, ell = (kernel.T0, cost.ell0) if k == 0 else (T_s, ell_s)
        nxt = cost.ell_N if k == N - 1 else np.where(safe, 0.0, C_failed[k + 1])
        out.append((T[:, idx].tocsc(), ell + T @ nxt, np.asarray(T[:, idx].sum(axis=1)).ravel()))
    return idx, out


def solve_occupation_lp(kernel: Kernel, safe: np.ndarray, cost: StageCost, N: int,
                        alpha: float, C_failed: np.ndarray, failed: np.ndarray,
                        fallback: GridPolicy, *, mass_tol: float = 1e-10
                        ) -> OccupationLPResult:
    """Solve the occupation-measure LP with :func:`solve_lp` and extract its policy.

    The claim is about the extracted policy, not the LP's point: HiGHS meets the MWPS row
    within its feasibility tolerance and the extraction drops measure below ``mass_tol``, so
    the policy's exact MWPS (:func:`evaluate_policy`, (6.5)) may miss α by ~1e-9. It is
    therefore evaluated, and while it misses α the LP is solved again at α raised by twice
    the shortfall (at most 3 times, never above 1): the returned policy has MWPS ≥ α on a
    margin, or, where no raised level is feasible, the shortfall shows in ``policy_mwps``
    (the caller's checks compare that value, never the LP's row).

    ``fallback`` gives the action where the optimal measure is zero (states the optimal
    policy never visits) and on the grid cells at k = 0 (the LP knows only x₀).

    Raises
    ------
    SolverError
        The LP is infeasible (no policy reaches MWPS ≥ α) or HiGHS's answer failed the checks.
    """
    n_u = kernel.n_u
    idx, blk = _blocks(kernel, safe, cost, N, C_failed)
    n_s = idx.size
    sizes = [n_u] + [n_s * n_u] * (N - 1)
    off = np.concatenate([[0], np.cumsum(sizes)])
    nv = int(off[-1])
    S_sum = sp.kron(sp.eye(n_s), np.ones((1, n_u)), format="csr")
    rows = [[sp.csr_matrix(np.ones((1, n_u)))] + [None] * (N - 1)]
    for k in range(1, N):
        row = [None] * N
        row[k - 1] = -blk[k - 1][0].T
        row[k] = S_sum
        rows.append(row)
    for k in range(N):  # give bmat the column widths of empty block columns
        if all(r[k] is None for r in rows):
            rows[0][k] = sp.csr_matrix((1, sizes[k]))
    A_eq = sp.bmat(rows, format="csc")
    b_eq = np.zeros(A_eq.shape[0])
    b_eq[0] = 1.0
    a_ub = np.zeros(nv)
    a_ub[off[N - 1]:] = -blk[N - 1][2]
    c = np.concatenate([b[1] for b in blk])
    size = {"variables": nv, "equalities": int(A_eq.shape[0]), "inequalities": 1,
            "nnz": int(A_eq.nnz + n_u)}
    t0 = time.perf_counter()
    level, best = alpha, None
    for _ in range(4):
        res = solve_lp(c, sp.csr_matrix(a_ub), np.array([-level]), A_eq, b_eq,
                       lower=np.zeros(nv))
        if not res.ok:
            if best is not None:  # a raised level is infeasible: keep the last policy
                break
            raise SolverError(f"occupation-measure LP: HiGHS returned {res.status.value}"
                              + ("" if res.status is not SolveStatus.INFEASIBLE else
                                 " (no policy reaches MWPS ≥ 1 − ε on the grid)"),
                              status=res.status.value)
        out = _extract(res, a_ub, idx, off, n_u, n_s, N, fallback, failed, mass_tol)
        v = evaluate_policy(kernel, safe, cost, out[3]).mwps
        best = (res, level, v, *out)
        if v >= alpha or level >= 1.0:
            break
        level = min(1.0, level + 2.0 * (alpha - v) + 1e-12)
    dt = time.perf_counter() - t0
    res, level, v, lam, value, row, pol = best
    return OccupationLPResult(res.status, value, row, lam, pol, size, dt, v, level)


def _extract(res, a_ub: np.ndarray, idx: np.ndarray, off: np.ndarray, n_u: int, n_s: int,  # noqa: ANN001
             N: int, fallback: GridPolicy, failed: np.ndarray, mass_tol: float
             ) -> tuple[float, float, float, GridPolicy]:
    """λ*, the LP value, its MWPS row and the policy ``π_k(u | x) = μ_k(x, u) / Σ_u μ``."""
    mu = np.maximum(res.x, 0.0)
    safe_pi = fallback.safe.copy()
    for k in range(1, N):
        M = mu[off[k]:off[k + 1]].reshape(n_s, n_u)
        _assign(safe_pi[k], idx, M, mass_tol)
    m0 = mu[: n_u]
    pi0 = _normalize(m0[None, :])[0]
    pol = GridPolicy(safe_pi, pi0, failed, "lp")
    lam = float(-res.row_dual[0]) if res.row_dual is not None else float("nan")
    return lam, float(res.value), float(-(a_ub @ mu)), pol


def _normalize(M: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    P = M / M.sum(axis=1, keepdims=True)
    P = np.where(P > tol, P, 0.0)
    return P / P.sum(axis=1, keepdims=True)


def _assign(table: np.ndarray, idx: np.ndarray, M: np.ndarray, mass_tol: float) -> None:
    """Write ``μ/Σμ`` into the rows of ``table`` where the measure is not negligible."""
    mass = M.sum(axis=1)
    keep = mass > mass_tol
    table[idx[keep]] = _normalize(M[keep])
