"""Shared constructions of the chapter-3 online problems in condensed form (``v = Kz + c``)."""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.parametric import (
    ParametricController,
    ParametricQP,
    stack,
    stage_shift,
)
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.condensed import Prediction, nominal_cost, predict, stage_rows
from umpc_cli.core.synthesis.registry import Design


def prediction_of(design: Design) -> Prediction:
    """The condensed prediction of a design's problem (``A_K`` from ``design.K``)."""
    p = design.problem
    return predict(p.A + p.B @ design.K, p.B, design.K, p.N)


def full_cost(design: Design, pred: Prediction) -> np.ndarray:
    """``V_N = [z₀; c]ᵀ H [z₀; c]``, cost (3.26)."""
    p = design.problem
    return nominal_cost(pred, p.Q, p.R, design.P)


def split_cost(Hf: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """For a fixed z₀ = p: ``½cᵀ(2H_cc)c + (2H_cz p)ᵀc`` → returns ``(2H_cc, 2H_cz)``."""
    return 2 * Hf[n:, n:], 2 * Hf[n:, :n]


def fixed_start_qp(design: Design, stage_rhs: np.ndarray, terminal: HPolytope
                   ) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP in ``d = c`` with ``p = z₀`` fixed: stage rows
    ``c_iᵀz_k + d_iᵀv_k ≤ stage_rhs_i`` (k < N), terminal ``z_N ∈ terminal``, cost (3.26)."""
    pred = prediction_of(design)
    n, N = pred.n, pred.N
    Hf = full_cost(design, pred)
    H, F = split_cost(Hf, n)
    st = stage_block(design, pred)
    blocks = [(st[k][:, n:], stage_rhs, st[k][:, :n]) for k in range(N)]
    blocks.append((terminal.A @ pred.Gamma[N], terminal.b, terminal.A @ pred.Phi[N]))
    G, h, G_p = stack(*blocks)
    return ParametricQP(H, F, G, h, G_p, stage_shift(blocks, 0, N)), Hf


def stage_block(design: Design, pred: Prediction) -> np.ndarray:
    """``(N, n_Y, n + Nm)`` rows of ``c_iᵀz_k + d_iᵀv_k``."""
    Y = design.data["Y"]
    return stage_rows(pred, Y.C, Y.D)


def prs_blocks(design: Design, pred: Prediction, nd: int
               ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """smpc-prs's rows (:mod:`~umpc_cli.core.controllers.methods.smpc_prs`) over ``d`` of
    width ``nd`` (``(z₀, c)``, and θ for tracking: its columns are 0): start, N stage
    blocks, terminal on X_f."""
    p = design.problem
    n, N, K = pred.n, pred.N, design.K
    X, U, X_f = p.X, p.U, design.sets["X_f"]
    t = design.tightening
    alpha, beta, gamma = t["alpha"], t["beta"], t["gamma"]
    zeros = np.zeros
    blocks = [(np.hstack([-X_f.A, zeros((X_f.n_facets, nd - n))]), X_f.b, X_f.A)]
    for k in range(N):  # stage block k: inputs at k, states at k + 1
        rows_G, rows_h, rows_p = [], [], []
        if U is not None and U.n_facets:
            Vc = K @ pred.Gamma[k] + pred.E(k)  # K(z_k + s̄_k) + c_k − K A_Kᵏx, in c
            rows_G.append(np.hstack([zeros((U.n_facets, n)), U.A @ Vc]))
            rows_h.append(U.b - beta[k])
            rows_p.append(U.A @ K @ pred.Phi[k])
        if X is not None and X.n_facets:
            rows_G.append(np.hstack([zeros((X.n_facets, n)), X.A @ pred.Gamma[k + 1]]))
            rows_h.append(X.b - alpha[k])
            rows_p.append(X.A @ pred.Phi[k + 1])
        blocks.append((np.vstack(rows_G), np.concatenate(rows_h), np.vstack(rows_p)))
    blocks = [(np.hstack([g, zeros((g.shape[0], nd - g.shape[1]))]), h, gp)
              for g, h, gp in blocks]
    term = np.hstack([zeros((X_f.n_facets, n)), X_f.A @ pred.Gamma[N]])
    blocks.append((np.hstack([term, zeros((X_f.n_facets, nd - term.shape[1]))]),
                   X_f.b - gamma, X_f.A @ pred.Phi[N]))
    return blocks


class PlanMixin:
    """The predicted plan behind one step, for plots of the tube (thesis Fig. 3.2)."""

    has_plan = True  # False where the plan depends on memory the plot cannot replay

    def plan(self, x: np.ndarray) -> dict[str, np.ndarray] | None:
        """Nominal ``z_0..z_N`` and tube centres ``z_k + s̄_k = z_k + A_Kᵏ(x − z₀)`` at x."""
        self.reset(x[None, :], [np.random.default_rng(0)])
        p = self.parameters(x[None, :])[0]
        res = self.solve_qp(p)
        if not res.ok:
            return None
        z0, c, _ = self.decode(self.exact(res, p)[None, :], p[None, :], x[None, :])
        pred = prediction_of(self.design)
        z = pred.Phi @ z0[0] + pred.Gamma @ c[0]
        centres = z + pred.Phi @ (x - z0[0])
        return {"nominal": z, "centre": centres}


class FreeInitialState(PlanMixin, ParametricController):
    """Methods with ``d = (z₀, c)`` and ``p = x`` (this chapter, [13])."""

    Hf: np.ndarray

    def parameters(self, X: np.ndarray) -> np.ndarray:
        return X

    def decode(self, D: np.ndarray, P: np.ndarray, X: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = X.shape[1]
        return D[:, :n], D[:, n:], np.einsum("ri,ij,rj->r", D, self.Hf, D)


class FixedInitialState(PlanMixin, ParametricController):
    """Methods with ``d = c`` and ``p = z₀`` given ([11] and nominal: z₀ = x; [12]: z₀ = z₁*)."""

    Hf: np.ndarray

    def parameters(self, X: np.ndarray) -> np.ndarray:
        return X

    def decode(self, D: np.ndarray, P: np.ndarray, X: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        full = np.hstack([P, D])
        return P.copy(), D, np.einsum("ri,ij,rj->r", full, self.Hf, full)
