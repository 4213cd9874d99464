"""MWPS and expected cost of a gridded policy by backward recursion (Lemma 6.1, eq. (6.5)).

The chain runs on the binary-augmented state ``x̃ = (x, b)`` (papers.md §6): ``b₀ = 1``,
``b_{k+1} = b_k·1_𝕊(x_{k+1})``; x₀ itself is not constrained, as in (6.3). Then

* MWPS: ``V_N = 1_𝕊``, ``V_k(x) = E[V_{k+1}(x⁺)·1_𝕊(x⁺) | x, π_k]`` on the b = 1 layer,
  and 0 once b = 0 (Lemma 6.1);
* cost, **convention**: the cost of a mission is its whole cost
  ``Σ_{k<N} ℓ(x_k, u_k) + ℓ_N(x_N)`` whether or not it stayed safe. Trajectories that left 𝕊
  continue (b = 0 layer) under the policy's ``failed`` actions — for every policy built here
  the unconstrained optimum, which is also the optimal choice there since b = 0 no longer
  affects the MWPS. (Recursion (6.8) taken literally integrates over 𝕊 only and drops the
  cost of failed trajectories; papers.md §9.) The computed cost is what a Monte Carlo mean
  of the closed loop estimates.

Costs are taken at the cell centres (``StageCost``); the first step from x₀ is exact.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from umpc_cli.core.synthesis.mwcc_dp.grid import InputGrid, StateGrid
from umpc_cli.core.synthesis.mwcc_dp.transitions import Kernel, NoiseModel, transition_rows

CostFn = Callable[[np.ndarray, np.ndarray | None], np.ndarray]


class Policy(Protocol):
    """What :func:`evaluate_controller` asks of a controller: ``reset(X0, rngs)`` and
    ``step(k, X).u`` (every :class:`~umpc_cli.core.controllers.base.Controller` is one;
    synthesis sits below the controllers and does not import them)."""

    def reset(self, X0: np.ndarray, rngs: list[np.random.Generator]) -> None: ...

    def step(self, k: int, X: np.ndarray) -> Any: ...  # noqa: ANN401 - has ``.u``


@dataclass(frozen=True, eq=False)
class StageCost:
    """``ell[i, u] = ℓ(x_i, u)``, ``ell0[u] = ℓ(x₀, u)``, ``ell_N[i] = ℓ_N(x_i)``."""

    ell: np.ndarray
    ell0: np.ndarray
    ell_N: np.ndarray


def quadratic_cost(grid: StateGrid, inputs: InputGrid, x0: np.ndarray, Q: np.ndarray,
                   R: np.ndarray, P: np.ndarray, x_ref: np.ndarray | None,
                   u_ref: np.ndarray | None = None) -> StageCost:
    """``ℓ = (x − x_ref)ᵀQ(x − x_ref) + (u − u_ref)ᵀR(u − u_ref)``,
    ``ℓ_N = (x − x_ref)ᵀP(x − x_ref)`` (``u_ref``: the steady input of a tracking target,
    default 0)."""
    ref = np.zeros(grid.dim) if x_ref is None else np.asarray(x_ref, float).ravel()
    D = grid.points - ref
    d0 = np.asarray(x0, float).ravel() - ref
    Du = inputs.points - (0.0 if u_ref is None else np.asarray(u_ref, float).ravel())
    lu = np.einsum("ui,ij,uj->u", Du, R, Du)
    lx = np.einsum("ki,ij,kj->k", D, Q, D)
    return StageCost(lx[:, None] + lu[None, :], float(d0 @ Q @ d0) + lu,
                     np.einsum("ki,ij,kj->k", D, P, D))


@dataclass(frozen=True, eq=False)
class GridPolicy:
    """A randomized Markov policy on the augmented state, for stages k = 0..N−1.

    ``safe[k, i, u] = π_k(u | x_i, b = 1)`` (rows sum to 1); ``x0[u] = π_0(u | x₀, b = 1)``;
    ``failed[k, i]``: the input index on the b = 0 layer (deterministic).
    """

    safe: np.ndarray
    x0: np.ndarray
    failed: np.ndarray
    name: str = ""

    @property
    def N(self) -> int:
        return self.safe.shape[0]

    @staticmethod
    def deterministic(actions: np.ndarray, action0: int, failed: np.ndarray, n_u: int,
                      name: str = "") -> GridPolicy:
        """One-hot policy from input indices ``actions[k, i]`` (b = 1) and ``action0``."""
        safe = np.zeros((*actions.shape, n_u))
        np.put_along_axis(safe, actions[..., None], 1.0, axis=2)
        x0 = np.zeros(n_u)
        x0[action0] = 1.0
        return GridPolicy(safe, x0, failed, name)

    def randomized_pairs(self, tol: float = 1e-9) -> int:
        """Number of (k, x) pairs of the b = 1 layer where the policy randomizes."""
        return int((self.safe.max(axis=2) < 1 - tol).sum() + (self.x0.max() < 1 - tol))


@dataclass(frozen=True, eq=False)
class PolicyValue:
    """Cost and MWPS from x₀, and the tables ``C_safe``, ``V``, ``C_failed`` ``(N+1, n_x)``."""

    cost: float
    mwps: float
    C_safe: np.ndarray
    V: np.ndarray
    C_failed: np.ndarray


def continuation(safe: np.ndarray, C_safe: np.ndarray, V: np.ndarray, C_failed: np.ndarray
                 ) -> np.ndarray:
    """``[Ĉ, V̂]`` of x⁺ seen from the b = 1 layer: safe cells keep b = 1, others fail."""
    return np.column_stack([np.where(safe, C_safe, C_failed), np.where(safe, V, 0.0)])


def failed_layer_cost(kernel: Kernel, cost: StageCost, failed: np.ndarray) -> np.ndarray:
    """Cost-to-go ``C_failed`` ``(N+1, n_x)`` of the deterministic b = 0 layer."""
    N, n_x, n_u = failed.shape[0], kernel.n_x, kernel.n_u
    C = np.empty((N + 1, n_x))
    C[N] = cost.ell_N
    for k in range(N - 1, -1, -1):
        Y = (kernel.T @ C[k + 1]).reshape(n_x, n_u)
        C[k] = np.take_along_axis(cost.ell + Y, failed[k][:, None], axis=1)[:, 0]
    return C


def evaluate_policy(kernel: Kernel, safe: np.ndarray, cost: StageCost, policy: GridPolicy
                    ) -> PolicyValue:
    """Lemma 6.1 (6.5) for the MWPS, and the expected cost under the convention above."""
    N, n_x, n_u = policy.N, kernel.n_x, kernel.n_u
    C_failed = failed_layer_cost(kernel, cost, policy.failed)
    C_safe, V = np.empty((N + 1, n_x)), np.empty((N + 1, n_x))
    C_safe[N], V[N] = cost.ell_N, safe.astype(float)
    for k in range(N - 1, -1, -1):
        Y = kernel.T @ continuation(safe, C_safe[k + 1], V[k + 1], C_failed[k + 1])
        pi = policy.safe[k]
        C_safe[k] = np.sum(pi * (cost.ell + Y[:, 0].reshape(n_x, n_u)), axis=1)
        V[k] = np.sum(pi * Y[:, 1].reshape(n_x, n_u), axis=1)
    Y0 = kernel.T0 @ continuation(safe, C_safe[1], V[1], C_failed[1])
    cost0 = float(policy.x0 @ (cost.ell0 + Y0[:, 0]))
    mwps0 = float(policy.x0 @ Y0[:, 1])
    return PolicyValue(cost0, mwps0, C_safe, V, C_failed)


def unconstrained_dp(kernel: Kernel, cost: StageCost, N: int
                     ) -> tuple[np.ndarray, int, np.ndarray, float]:
    """The cheapest policy, ``J_k = min_u ℓ + E J_{k+1}``: actions ``(N, n_x)``, x₀ action,
    cost-to-go ``(N+1, n_x)`` and the optimal cost from x₀."""
    n_x, n_u = kernel.n_x, kernel.n_u
    J = np.empty((N + 1, n_x))
    J[N] = cost.ell_N
    act = np.empty((N, n_x), dtype=np.int64)
    for k in range(N - 1, -1, -1):
        Qk = cost.ell + (kernel.T @ J[k + 1]).reshape(n_x, n_u)
        act[k] = np.argmin(Qk, axis=1)
        J[k] = np.take_along_axis(Qk, act[k][:, None], axis=1)[:, 0]
    Q0 = cost.ell0 + kernel.T0 @ J[1]
    a0 = int(np.argmin(Q0))
    return act, a0, J, float(Q0[a0])


def refine_policy(policy: GridPolicy, coarse: StateGrid, fine: StateGrid) -> GridPolicy:
    """The same piecewise-constant controller on a finer grid (each fine cell takes the
    policy of the coarse cell holding its centre), for refinement studies."""
    idx = coarse.locate(fine.points)
    return GridPolicy(policy.safe[:, idx, :], policy.x0, policy.failed[:, idx],
                      policy.name + "@refined")


def evaluate_controller(controller: Policy, grid: StateGrid, A: np.ndarray, B: np.ndarray,
                        noise: NoiseModel, x0: np.ndarray, N: int, cost_fn: CostFn,
                        safe: np.ndarray | None = None,
                        rngs: list[np.random.Generator] | None = None) -> tuple[float, float]:
    """MWPS and cost from x₀ of any umpc controller, as a Markov policy ``u_k(x)`` on the grid.

    At each stage k the controller is reset on the grid points (plus x₀) and ``step(k, X)``
    gives ``u_k(x_i)``. The kernel rows are then built for exactly these inputs (no snapping
    to an input grid): ``T_k[i, j] = P[Ax_i + Bu_k(x_i) + w ∈ cell j]``. Assumptions:
    the controller is Markov in (k, x) (a controller with memory is evaluated as if it had
    just been reset; the same law applies after leaving 𝕊), deterministic (a randomized one
    is evaluated on one draw per grid point). ``cost_fn(X, U)`` → stage costs,
    ``cost_fn(X, None)`` → terminal cost.
    """
    X = np.vstack([grid.points, np.asarray(x0, float).reshape(1, -1)])
    safe = grid.safe if safe is None else safe
    n_x = grid.n_x
    C, V = cost_fn(grid.points, None), safe.astype(float)
    for k in range(N - 1, -1, -1):
        r = rngs if rngs is not None else [np.random.default_rng(k + i) for i in range(len(X))]
        controller.reset(X, r)
        U = np.asarray(controller.step(k, X).u, float).reshape(len(X), -1)
        Tk, _, _ = transition_rows(grid, noise, X @ A.T + U @ B.T)
        ell = cost_fn(X, U)
        Y = Tk @ np.column_stack([C, np.where(safe, V, 0.0)])
        C_new, V_new = ell + Y[:, 0], Y[:, 1]
        if k == 0:
            return float(V_new[n_x]), float(C_new[n_x])
        C, V = C_new[:n_x], V_new[:n_x]
    raise ValueError("evaluate_controller needs N ≥ 1")

