"""Online part of ``smpc-prs`` (thesis ch. 5, reconstructed; ``docs/smpc_prs.md``).

The QP of papers.md §1.3 in the condensed form of the tube controllers (``v_k = K z_k +
c_k``, ``s̄_k = A_Kᵏ(x − z₀)`` eliminated, so the predicted state is ``A_Kᵏx + Γ_k c``):

* ``x − z₀ ∈ S = X_f``;
* state rows ``f_iᵀ(A_Kᵏx + Γ_k c) ≤ b_i − α_(k,i)`` for k = 1..N (k − 1 steps worst case,
  the last one through the probabilistic reachable set R_p);
* hard input rows ``g_jᵀ(K(A_Kᵏx + Γ_k c) + c_k) ≤ b_j − β_(k,j)`` for k = 0..N−1;
* terminal rows ``r_lᵀ(A_Kᴺx + Γ_N c) ≤ b_l − γ_l``; cost (3.26) on (z, v).

Only vectors change per step; Monte Carlo runs share the exact critical-region cache of
:class:`~umpc_cli.core.controllers.parametric.ParametricController`. Law:
``u = v₀⁰ + K(x − z₀⁰) = c₀ + Kx``; a QP that is not solved is recorded and ``u = Kx``.
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.base import register_controller
from umpc_cli.core.controllers.parametric import ParametricQP, stack, stage_shift
from umpc_cli.core.controllers.tube import FreeInitialState, full_cost, prediction_of
from umpc_cli.core.synthesis.registry import Design


def build_qp(design: Design) -> tuple[ParametricQP, np.ndarray]:
    """The condensed QP in ``d = (z₀, c)``, parameter ``p = x``."""
    p = design.problem
    pred = prediction_of(design)
    n, N, K = pred.n, pred.N, design.K
    Hf = full_cost(design, pred)
    nd = Hf.shape[0]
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
    blocks.append((np.hstack([zeros((X_f.n_facets, n)), X_f.A @ pred.Gamma[N]]), X_f.b - gamma,
                   X_f.A @ pred.Phi[N]))
    G, h, G_p = stack(*blocks)
    return ParametricQP(2 * Hf, zeros((nd, n)), G, h, G_p, stage_shift(blocks, 1, N)), Hf


class SMPCPRS(FreeInitialState):
    """Stochastic MPC with a probabilistic reachable set and z₀ free (reconstruction)."""

    def __init__(self, design: Design) -> None:
        qp, self.Hf = build_qp(design)
        super().__init__(design, qp)


register_controller("smpc-prs")(SMPCPRS)
