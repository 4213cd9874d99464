"""The online problem of MPC for tracking (Limon et al. 2008, (10); robust: 2010, (13)).

Decision ``ξ = (z₀, c, θ)`` with ``v_k = K z_k + c_k`` (condensed, :mod:`condensed`) and the
artificial steady state ``(x_s, u_s) = (M_x θ, M_u θ)``; parameter ``p = (x, θ_r)``, θ_r the
target of the setpoint in force (:meth:`TrackingDesign.target`)::

    min  Σ_{k<N} ‖z_k − M_x θ‖²_Q + ‖v_k − M_u θ‖²_R + ‖z_N − M_x θ‖²_P + ‖θ − θ_r‖²_T
    s.t. x − z₀ ∈ S   (rigid tube; nominal: z₀ = x),
         c_iᵀz_k + d_iᵀv_k ≤ 1 − t_i   (k < N),   (z_N, θ) ∈ Ω_λ.

θ_r enters the cost only: the feasible set does not depend on the setpoint, so a change of
r keeps the shifted plan feasible (recursive feasibility, Limon et al. 2008, Lemma 1), and
the closed loop converges to the admissible target of r (Theorem 1), inside ``x_s ⊕ S``.

Time-varying cross-sections (tube-tvcs, tube-chisci): the rows are those of (3.24) on the
predicted state ``x̂_k = A_Kᵏx + Γ_k c``: ``η_iᵀx̂_k + d_iᵀc_k ≤ 1 − f_(k,i)`` and
``(x̂_N, θ) ∈ Ω_λ ⊖ (F_N × 0)`` (rows ``a_iᵀ(x̂_N, θ) ≤ b_i − g_i``); tube-tvcs keeps
(3.24c) ``x − z₀ ∈ X_f``, tube-chisci has ``z₀ = x``. The shifted plan with the same θ
and ``c_N = (M_u − K M_x)θ`` is feasible at the next step for every w ∈ W, since
``f_(k+1) = f_k + h(W, (A_Kᵏ)ᵀη)`` and Ω_λ is robust PI (so recursive feasibility and
robust constraint satisfaction hold whatever r does).
"""

from __future__ import annotations

import numpy as np

from umpc_cli.core.controllers.base import StepResult
from umpc_cli.core.controllers.parametric import (
    ParametricController,
    ParametricQP,
    stack,
    stage_shift,
)
from umpc_cli.core.controllers.tube import PlanMixin, prediction_of, prs_blocks, stage_block
from umpc_cli.core.synthesis.condensed import Prediction
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.synthesis.tracking import Target, TrackingDesign


def tracking_cost(design: Design) -> tuple[np.ndarray, np.ndarray]:
    """``(H, S_θ)`` with cost ``ξᵀHξ − 2θ_rᵀT S_θ ξ + θ_rᵀTθ_r`` over ``ξ = (z₀, c, θ)``."""
    p, tr = design.problem, design.data["tracking"]
    pred = prediction_of(design)
    n, N, m, nt = pred.n, pred.N, pred.m, tr.ss.dim
    nd = n + N * m + nt
    H = np.zeros((nd, nd))
    for k in range(N + 1):
        E = np.hstack([pred.Phi[k], pred.Gamma[k], -tr.ss.M_x])  # z_k − x_s
        if k < N:
            Vz, Vc = pred.v_map(k)
            F = np.hstack([Vz, Vc, -tr.ss.M_u])  # v_k − u_s
            H += E.T @ p.Q @ E + F.T @ p.R @ F
        else:
            H += E.T @ design.P @ E
    S_t = np.hstack([np.zeros((nt, n + N * m)), np.eye(nt)])
    H += S_t.T @ tr.T @ S_t
    return 0.5 * (H + H.T), S_t


def tracking_qp(design: Design, free_start: bool) -> tuple[ParametricQP, np.ndarray, np.ndarray]:
    """The QP in ``d = ξ`` (free start: rigid tube, tube-tvcs) or ``d = (c, θ)`` with
    ``z₀ = x`` (nominal, tube-chisci), parameter ``p = (x, θ_r)``; returns ``(qp, H, S_θ)``
    of :func:`tracking_cost`."""
    tr: TrackingDesign = design.data["tracking"]
    pred = prediction_of(design)
    n, N, nt = pred.n, pred.N, tr.ss.dim
    H, S_t = tracking_cost(design)
    build = (_prs_blocks if "alpha" in design.tightening else
             _time_varying_blocks if "f" in design.tightening else _stationary_blocks)
    blocks = build(design, pred, free_start)
    first = 1 if free_start else 0
    shift = stage_shift(blocks, first, N)
    G, h, G_x = stack(*blocks)
    lin_t = -2.0 * S_t.T @ tr.T  # linear term in θ_r
    if free_start:
        F = np.hstack([np.zeros((H.shape[0], n)), lin_t])
        G_p = np.hstack([G_x, np.zeros((G.shape[0], nt))])
        return ParametricQP(2 * H, F, G, h, G_p, shift), H, S_t
    # z₀ = x: eliminate the first n columns
    Hd, Hdz = H[n:, n:], H[n:, :n]
    F = np.hstack([2 * Hdz, lin_t[n:]])
    G_p = np.hstack([G_x + G[:, :n], np.zeros((G.shape[0], nt))])
    return ParametricQP(2 * Hd, F, G[:, n:], h, G_p, shift), H, S_t


Block = tuple[np.ndarray, np.ndarray, np.ndarray]


def _stationary_blocks(design: Design, pred: Prediction, free_start: bool) -> list[Block]:
    """Rows on ``ξ = (z₀, c, θ)`` and their x-dependence: ``x − z₀ ∈ S`` (free start), the
    stage rows ``≤ 1 − t_i`` on ``(z_k, v_k)`` and ``(z_N, θ) ∈ Ω_λ``."""
    tr: TrackingDesign = design.data["tracking"]
    n, N, nt = pred.n, pred.N, tr.ss.dim
    st = stage_block(design, pred)  # (N, n_Y, n + Nm) on (z₀, c)
    zero_t = np.zeros((st.shape[1], nt))
    Om = tr.Omega
    OA_z, OA_t = Om.A[:, :n], Om.A[:, n:]
    blocks = []
    if free_start:
        S = design.sets["S"]
        blocks.append((np.hstack([-S.A, np.zeros((S.n_facets, N * pred.m + nt))]), S.b, S.A))
    blocks += [(np.hstack([st[k], zero_t]), 1.0 - tr.tight, np.zeros((st.shape[1], n)))
               for k in range(N)]
    blocks.append((np.hstack([OA_z @ pred.Phi[N], OA_z @ pred.Gamma[N], OA_t]), Om.b,
                   np.zeros((Om.n_facets, n))))
    return blocks


def _time_varying_blocks(design: Design, pred: Prediction, free_start: bool) -> list[Block]:
    """The rows of (3.24) with θ (module docstring): (3.24c) ``r_iᵀ(x − z₀) ≤ 1`` (free
    start), ``η_iᵀx̂_k + d_iᵀc_k ≤ 1 − f_(k,i)`` and ``a_iᵀ(x̂_N, θ) ≤ b_i − g_i``; the
    z₀ columns of the stage and terminal rows are 0 (x̂ does not depend on the split)."""
    tr: TrackingDesign = design.data["tracking"]
    n, N, nt = pred.n, pred.N, tr.ss.dim
    nd = n + N * pred.m + nt
    eta, f = design.data["eta"], design.tightening["f"]
    st = stage_block(design, pred)
    zero_t = np.zeros((st.shape[1], nt))
    blocks = []
    if free_start:
        r = design.sets["X_f"].A
        blocks.append((np.hstack([-r, np.zeros((r.shape[0], nd - n))]), np.ones(r.shape[0]),
                       r))
    for k in range(N):
        AKk = pred.Phi[k]
        Gk = st[k] - np.hstack([eta @ AKk, np.zeros((eta.shape[0], N * pred.m))])
        blocks.append((np.hstack([Gk, zero_t]), 1.0 - f[k], eta @ AKk))
    Om = tr.Omega
    OA_z, OA_t = Om.A[:, :n], Om.A[:, n:]
    blocks.append((np.hstack([np.zeros((Om.n_facets, n)), OA_z @ pred.Gamma[N], OA_t]),
                   Om.b - tr.g, OA_z @ pred.Phi[N]))
    return blocks


def _prs_blocks(design: Design, pred: Prediction, free_start: bool) -> list[Block]:
    """smpc-prs's rows (``x − z₀ ∈ X_f``, the α/β stage rows) with θ columns 0, and the
    terminal rows ``a_iᵀ(x̂_N, θ) ≤ b_i − g_i`` of Ω_λ in place of X_f's γ rows."""
    tr: TrackingDesign = design.data["tracking"]
    n, N, nt = pred.n, pred.N, tr.ss.dim
    blocks = prs_blocks(design, pred, n + N * pred.m + nt)[:-1]
    Om = tr.Omega
    OA_z, OA_t = Om.A[:, :n], Om.A[:, n:]
    blocks.append((np.hstack([np.zeros((Om.n_facets, n)), OA_z @ pred.Gamma[N], OA_t]),
                   Om.b - tr.g, OA_z @ pred.Phi[N]))
    return blocks


class TrackingController(PlanMixin, ParametricController):
    """MPC for tracking on a designed tube (or none): ``u = c₀ + K x`` (the law (3.34)),
    ``θ_r`` the target of ``problem.reference.at(k)``, computed once per setpoint."""

    free_start = True

    def __init__(self, design: Design) -> None:
        qp, self.H, self.S_t = tracking_qp(design, self.free_start)
        super().__init__(design, qp)
        self.tracking: TrackingDesign = design.data["tracking"]
        self.reference = design.problem.reference
        self._targets: dict[tuple[float, ...], Target] = {}
        self.theta_r = self.target_at(0).theta

    def target_for(self, r: np.ndarray) -> Target:
        """The admissible target of r (cached per setpoint)."""
        key = tuple(float(v) for v in np.ravel(r))
        if key not in self._targets:
            self._targets[key] = self.tracking.target(np.asarray(r, dtype=float))
        return self._targets[key]

    def target_at(self, k: int) -> Target:
        return self.target_for(self.reference.at(k))

    def parameters(self, X: np.ndarray) -> np.ndarray:
        return np.hstack([X, np.broadcast_to(self.theta_r, (X.shape[0], self.theta_r.size))])

    def step(self, k: int, X: np.ndarray) -> StepResult:
        self.theta_r = self.target_at(k).theta
        return super().step(k, X)

    def decode(self, D: np.ndarray, P: np.ndarray, X: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n, N, m = X.shape[1], self.design.problem.N, self.m
        full = D if self.free_start else np.hstack([P[:, :n], D])
        th_r = P[:, n:]
        Tt = self.tracking.T
        value = (np.einsum("ri,ij,rj->r", full, self.H, full)
                 - 2 * np.einsum("ri,ij,rj->r", th_r, Tt, full[:, -th_r.shape[1]:])
                 + np.einsum("ri,ij,rj->r", th_r, Tt, th_r))
        return full[:, :n].copy(), full[:, n:n + N * m], value

    def steady_parameter(self, D: np.ndarray) -> np.ndarray:
        """The artificial steady state θ of each optimal decision (rows of D)."""
        return D[:, -self.tracking.ss.dim:]


class NominalTracking(TrackingController):
    """Certainty-equivalent MPC for tracking (Limon et al. 2008): ``z₀ = x``."""

    free_start = False


class MayneLangsonTracking(TrackingController):
    """Mayne–Langson tube MPC for tracking: ``z₀ = z₁*`` of the previous plan (``x₀`` at
    the first step), rows tightened by ``h(S, η_i)``. The shifted plan with the same θ is
    feasible at the next step whatever r, and ``x − z ∈ S`` is kept by
    ``e⁺ = A_K e + w`` (S RPI), so the guarantees of the rigid tube carry over."""

    free_start = False
    has_plan = False  # z₀ is memory, not a function of x alone

    def reset(self, X0: np.ndarray, rngs) -> None:  # noqa: ANN001
        super().reset(X0, rngs)
        self.z0 = np.array(X0, dtype=float, copy=True)
        p = self.design.problem
        self.A_K, self.B = p.A + p.B @ self.design.K, p.B

    def parameters(self, X: np.ndarray) -> np.ndarray:
        return super().parameters(self.z0)

    def remember(self, idx: np.ndarray, Z0: np.ndarray, C: np.ndarray) -> None:
        self.z0[idx] = Z0 @ self.A_K.T + C[:, : self.m] @ self.B.T


class TVCSTracking(TrackingController):
    """tube-tvcs for tracking: ``d = (z₀, c, θ)``, the rows of (3.24) with Ω_λ ⊖ F_N for
    the terminal set, the law (3.34) ``u = c₀ + K x``."""


class ChisciTracking(TrackingController):
    """tube-chisci ([11]) for tracking: ``z₀ = x``, rows tightened by ``f_(k,i)``, Ω_λ ⊖ F_N
    terminal; the cost is Limon et al.'s (deviation from the artificial steady state plus
    the offset cost) in place of ``Σ μᵀΨμ``, which measures the deviation from the origin."""

    free_start = False


class PPITracking(MayneLangsonTracking):
    """smpc-ppi for tracking: the nominal MPC (4.24) becomes MPC for tracking on z, whose
    rows are Z and V (4.26) and terminal set Ω_λ; z evolves without disturbance (4.29),
    ``z⁺ = A z + B v₀`` (as Mayne–Langson's ``z₀ = z₁*``), and ``u = v₀ + K(x − z)``
    (4.6)–(4.7). Every plan keeps ``z_k ∈ Z``, so ``x_k = z_k + s_k`` meets the state
    constraint whenever ``s_k ∈ R_x``: probability ≥ 1 − ε_x per stage, whatever r does."""


class PRSTracking(TrackingController):
    """smpc-prs for tracking: its rows of papers.md §1.3 (x − z₀ ∈ X_f, α and β stage rows)
    with Ω_λ ⊖ F_N as terminal set; Ω_λ is robust PI in the first-step chance set X_1 of
    (x, θ), so the reconstruction's recursive feasibility argument holds with θ fixed and
    each stage's state chance constraint ``Pr(x_{k+1} ∈ X | x_k) ≥ 1 − ε_x`` is kept."""
