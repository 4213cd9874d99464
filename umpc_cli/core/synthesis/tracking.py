"""Setpoint tracking with guarantees: Limon, Alvarado, Alamo & Camacho (Automatica 44, 2008;
robust tube version J. Process Control 20, 2010), on the constraints a method tightens.

* Steady states ``(x_s, u_s) = (M_x θ, M_u θ)``: the columns of ``[M_x; M_u]`` span the null
  space of ``[A − I, B]``; their outputs ``y_s = N_θ θ`` with ``N_θ = C M_x + D M_u``.
* Admissible steady states: ``(c_i M_x + d_i M_u) θ ≤ λ (1 − t_i)``, the stage rows (3.3)
  with the method's tightening ``t_i`` (``h(S, η_i)`` for the rigid tube, 0 for nominal),
  contracted by ``λ < 1``.
* The target calculation (:func:`target`): the admissible steady state whose tracked
  outputs are closest to ``r`` (a QP, re-checked), and whether ``r`` itself is admissible.
* The invariant set for tracking (:func:`tracking_set`) ``Ω_λ``: the maximal PI set of
  ``(z, θ)⁺ = [[A_K, B(M_u − K M_x)], [0, I]] (z, θ)`` (the terminal law
  ``v = K(z − M_x θ) + M_u θ``) in the tightened stage set and the λ-admissible θ;
  finitely determined because λ < 1 (Gilbert & Tan 1991), certified by LP.
* Time-varying cross-sections (tube-tvcs, tube-chisci: stage tightenings ``f_(k,i)`` of
  (3.18)): the steady states are tightened by the limiting cross-section,
  ``t_i = h(F, η_i) ≥ lim_k f_(k,i)`` (F ⊇ F_∞ the ε-outer minimal RPI set), and ``Ω_λ`` is
  the maximal *robust* PI set of ``(x, θ)⁺ = A_aug (x, θ) + (w, 0)`` in the untightened
  stage set (the role X_f of Assumption 3.3 plays for regulation), its terminal tightening
  ``g_i = Σ_{j<N} h(W, (A_Kʲ)ᵀ a_i^x)`` the analogue of (3.20).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import null_space

from umpc_cli.core.problem import Problem, StageConstraints
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.tolerances import CERTIFICATE_ROOM as ROOM
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError, SolverError

LAMBDA = 0.99
"""Contraction λ of the steady-state constraints (Limon et al. 2008, Remark 2): the
admissible targets keep 1 % of each tightened constraint free, which makes ``Ω_λ`` finitely
determined; λ → 1 recovers the whole tightened set, at the price of more facets."""

ADMISSIBLE_TOL = 1e-6
"""``r`` is admissible when its target's tracked outputs are within ``1e-6 (1 + ‖r‖∞)``."""

TIE_BREAK = 1e-9
"""Weight of ``‖θ‖²`` in the target QP: among steady states with equally close outputs the
smallest is chosen (``θ`` is then unique); it moves an admissible target by ≈ 1e-9·‖θ‖."""


def tracked_outputs(problem: Problem) -> tuple[np.ndarray, np.ndarray]:
    """``(C_t, D_t)``: the rows of ``y = C x + D u`` that ``reference.outputs`` tracks."""
    out = problem.output_map  # y = x without outputs
    C, D = out.C, out.D
    idx = list(problem.reference.outputs) if problem.reference is not None else list(
        range(C.shape[0]))
    return C[idx], D[idx]


@dataclass(frozen=True, eq=False)
class SteadyStates:
    """``x_s = M_x θ``, ``u_s = M_u θ``; ``N`` maps θ to the tracked outputs ``y_s``."""

    M_x: np.ndarray
    M_u: np.ndarray
    N: np.ndarray

    @property
    def dim(self) -> int:
        return self.M_x.shape[1]


def steady_states(problem: Problem) -> SteadyStates:
    """An orthonormal basis of ``ker [A − I, B]`` (SVD), split into ``M_x``, ``M_u``.

    Raises
    ------
    AssumptionError
        If the plant has no steady state but the origin (``[A − I, B]`` of full column rank).
    """
    n = problem.n
    M = null_space(np.hstack([problem.A - np.eye(n), problem.B]))
    if M.shape[1] == 0:
        raise AssumptionError("reference: the plant's only steady state is the origin "
                              "([A − I, B] has full column rank): no setpoint can be held",
                              check="steady states")
    C_t, D_t = tracked_outputs(problem)
    return SteadyStates(M[:n], M[n:], C_t @ M[:n] + D_t @ M[n:])


def admissible_rows(Y: StageConstraints, tight: np.ndarray, ss: SteadyStates,
                    lam: float = LAMBDA) -> HPolytope:
    """``{θ : (c_i M_x + d_i M_u) θ ≤ λ (1 − t_i)}``: the λ-admissible steady states."""
    return HPolytope(Y.C @ ss.M_x + Y.D @ ss.M_u, lam * (1.0 - tight))


@dataclass(frozen=True, eq=False)
class Target:
    """The target calculation's answer for one setpoint r."""

    r: np.ndarray
    theta: np.ndarray
    x_s: np.ndarray
    u_s: np.ndarray
    y_s: np.ndarray
    admissible: bool  # r itself is an admissible steady output
    distance: float  # ‖y_s − r‖∞
    margin: float  # min_i of the λ-admissible rows' slack (≥ 0: admissible target)

    def as_dict(self) -> dict:
        return {"r": self.r.tolist(), "x_s": self.x_s.tolist(), "u_s": self.u_s.tolist(),
                "y_s": self.y_s.tolist(), "admissible": self.admissible,
                "distance": self.distance, "margin": self.margin}


POLISH_TOL = 1e-7
"""Rows of Θ within ``1e-7 (1 + |b|)`` of equality at the solver's answer are its active set."""


def polished(H: np.ndarray, g: np.ndarray, Theta: HPolytope, x: np.ndarray) -> np.ndarray:
    """The exact optimum of ``min ½θᵀHθ + gᵀθ s.t. θ ∈ Θ`` on the active set of the
    solver's answer x: the KKT system of the rows active at x solved directly, so that the
    target is a function of r to rounding, not of the solver's last digits (the exported C
    step computes the same optimum with DAQP, whose answer is exact on its final working
    set). x itself where that system is singular or its solution is not optimal (a
    multiplier below −1e-9, a row exceeded by more than 1e-9 (1 + |b|))."""
    A, b = Theta.A, Theta.b
    W = np.flatnonzero(b - A @ x <= POLISH_TOL * (1.0 + np.abs(b)))
    n, k = x.size, W.size
    K = np.block([[H, A[W].T], [A[W], np.zeros((k, k))]])
    try:
        sol = np.linalg.solve(K, np.concatenate([-g, b[W]]))
    except np.linalg.LinAlgError:
        return x
    theta, lam = sol[:n], sol[n:]
    if not np.all(np.isfinite(sol)) or (k and lam.min() < -1e-9) or np.max(
            A @ theta - b - 1e-9 * (1.0 + np.abs(b)), initial=-np.inf) > 0:
        return x
    return theta


def target(ss: SteadyStates, Theta: HPolytope, r: np.ndarray, tol=None) -> Target:  # noqa: ANN001
    """The admissible steady state closest to r: ``min ‖N θ − r‖² + τ‖θ‖²`` over ``θ ∈ Θ``.

    A QP through :class:`DenseQP` (proxsuite, answer KKT-checked); re-checked here: θ must
    satisfy every row of Θ (a rounding-level excess is removed by scaling θ toward 0,
    which lies in the interior of Θ), and the steady-state equations hold by construction.

    Raises
    ------
    SolverError
        If the QP is not solved to a checked optimum (Θ ∋ 0 is never empty).
    """
    r = np.asarray(r, dtype=float).ravel()
    N = ss.N
    H = 2.0 * (N.T @ N + TIE_BREAK * np.eye(ss.dim))
    g = -2.0 * N.T @ r
    kw = {} if tol is None else {"tol": tol}
    qp = DenseQP(H, np.zeros((0, ss.dim)), Theta.A, **kw)
    res = qp.solve(g, np.zeros(0), np.full(Theta.n_facets, -np.inf), Theta.b)
    if not res.ok:
        raise SolverError(f"target calculation: the QP returned {res.status.value}")
    theta = polished(H, g, Theta, np.asarray(res.x, dtype=float))
    excess = Theta.A @ theta - Theta.b
    if excess.max() > 0:  # b > 0: θ·min_i b_i/(a_iᵀθ) satisfies every row
        lhs = Theta.A @ theta
        pos = lhs > 0
        theta = theta * float(np.min(Theta.b[pos] / lhs[pos]))
    y_s = N @ theta
    dist = float(np.max(np.abs(y_s - r), initial=0.0))
    return Target(r, theta, ss.M_x @ theta, ss.M_u @ theta, y_s,
                  dist <= ADMISSIBLE_TOL * (1.0 + float(np.max(np.abs(r), initial=0.0))),
                  dist, float(np.min(Theta.b - Theta.A @ theta)))


@dataclass(frozen=True, eq=False)
class TrackingSet:
    """``Ω_λ ⊆ R^{n + n_θ}`` with its certificate margins."""

    Omega: HPolytope
    iterations: int
    pi_margin: float
    containment: float
    A_aug: np.ndarray


def tracking_set(problem: Problem, Y: StageConstraints, tight: np.ndarray, K_f: np.ndarray,
                 ss: SteadyStates, Theta: HPolytope, name: str = "Omega_t",
                 W: ConvexSet | None = None) -> TrackingSet:
    """The invariant set for tracking ``Ω_λ`` (Limon et al. 2008, §3; 2010, §4).

    Rows on ``ξ = (z, θ)`` under ``v = K_f z + (M_u − K_f M_x) θ``: the tightened stage rows
    ``s_iᵀξ = (c_i + K_fᵀd_i)ᵀz + d_iᵀ(M_u − K_f M_x)θ ≤ (1 − t_i)(1 − room)`` at every
    future step, ``s_iᵀ A_augʲ ξ``, and ``θ ∈ Θ_λ``: the iteration of
    :func:`~umpc_cli.core.sets.invariant.max_rpi`, its certificate from the iteration's own
    multipliers (fresh LPs only where they leave no room). The Θ rows ``(0, a)`` are their
    own successors exactly (``(0, a) A_aug = (0, a)`` in floating point too) and are not
    iterated (``fixed``: the δ of each step would tighten them for ever); their PI margin
    is 0 by that identity. The margin of every tightened stage row over Ω is bounded by
    weak duality over Ω's rows (``bound_rows``: on a facet of the same direction, else on
    the iteration's own LP's multipliers), both ≥ 0.

    With ``W`` (time-varying tubes) Ω is robust PI for ``ξ⁺ = A_aug ξ + (w, 0)``: the row
    ``s_iᵀA_augʲ`` is tightened by ``Σ_{l<j} h(W, (s_iᵀA_augˡ)_x)`` (Kolmanovsky & Gilbert
    1998) and the PI margin includes ``h(W, a_x)`` for every facet ``a``.

    Raises
    ------
    NotConvergedError
        If not finitely determined within ``controller.max_iterations``.
    EmptySetError
        If a row's right-hand side becomes negative (``W`` too large for the stage set).
    """
    from umpc_cli.core.sets.basic import LinearImage
    from umpc_cli.core.sets.invariant import max_rpi

    n, nt = problem.n, ss.dim
    A_Kf = problem.A + problem.B @ K_f
    L = ss.M_u - K_f @ ss.M_x
    A_aug = np.block([[A_Kf, problem.B @ L], [np.zeros((nt, n)), np.eye(nt)]])
    stage = np.hstack([Y.C + Y.D @ K_f, Y.D @ L])
    cap = 1.0 - tight
    vacuous = ~Theta.A.any(axis=1)  # a row no steady state moves (b > 0): no constraint
    theta_rows = np.hstack([np.zeros((Theta.n_facets, n)), Theta.A])[~vacuous]
    X0 = HPolytope(np.vstack([theta_rows, stage]),
                   np.concatenate([Theta.b[~vacuous], cap * (1.0 - ROOM)]))
    fixed = np.arange(X0.n_facets) < theta_rows.shape[0]
    W_aug = None if W is None else LinearImage(np.vstack([np.eye(n), np.zeros((nt, n))]), W)
    budget = int(problem.options.get("max_iterations", 200))
    res = max_rpi(A_aug, X0, W_aug, max_iter=budget, tol=problem.tolerances, name=name,
                  progress=problem.budget.tick, fixed=fixed, bound_rows=stage)
    inside = float(np.min(cap - res.row_bounds))
    return TrackingSet(res.set, res.iterations, res.certificate.worst_moving, inside, A_aug)


def tracking_checks(ts: TrackingSet, Theta: HPolytope, ss: SteadyStates) -> list[Check]:
    """The certificates of Ω_λ and of the admissible steady states, as design checks."""
    origin = float(np.min(Theta.b))
    return [
        Check("Omega_t PI for the augmented system (certificate)", ts.pi_margin >= 0.0,
              ts.pi_margin, f"worst facet margin {ts.pi_margin:.3g} over "
              f"{ts.Omega.n_facets} facets, {ts.iterations} iterations (a weak-duality bound "
              "per facet over Ω_λ's own rows, the iteration's multipliers as hints; the "
              "steady-state rows are their own successors: margin 0 exactly)",
              "tracking"),
        Check("Omega_t inside the tightened constraints", ts.containment >= 0.0,
              ts.containment, f"min_i (1 − t_i) − h(Ω_λ, row i) = {ts.containment:.3g}",
              "tracking"),
        Check("steady states: 0 ∈ int Θ_λ", origin > 0.0, origin,
              f"n_θ = {ss.dim} steady-state directions, λ = {LAMBDA}, "
              f"min right-hand side {origin:.3g}", "tracking"),
    ]


OFFSET_WEIGHT = 100.0
"""``T = 100 (M_xᵀ P M_x + M_uᵀ R M_u)``: the offset cost ``‖θ − θ_r‖²_T`` (Limon et al. 2008,
§4) weighs a unit of steady-state offset 100× the terminal cost of the same displacement,
so the artificial steady state moves to the target as fast as the constraints allow."""


@dataclass(frozen=True, eq=False)
class TrackingDesign:
    """What the tracking controller needs: steady states, Θ_λ, Ω_λ, the offset weight T,
    the tightening ``t_i`` of the stage rows, the terminal gain and the tightening ``g`` of
    Ω_λ's rows in the online problem (0 but for the time-varying tubes)."""

    ss: SteadyStates
    Theta: HPolytope
    Omega: HPolytope
    T: np.ndarray
    tight: np.ndarray
    K_f: np.ndarray
    checks: list[Check]
    info: dict
    g: np.ndarray

    def target(self, r: np.ndarray) -> Target:
        """The admissible target of setpoint r (:func:`target`)."""
        return target(self.ss, self.Theta, r)


def design_tracking(problem: Problem, Y: StageConstraints, tight: np.ndarray, K_f: np.ndarray,
                    P: np.ndarray) -> TrackingDesign:
    """Steady states, Θ_λ, Ω_λ (certified) and T for ``problem.reference``; ``tight``: the
    stationary tightening of the stage rows (``h(S, η_i)``, or 0)."""
    ss = steady_states(problem)
    Theta = admissible_rows(Y, tight, ss)
    ts = tracking_set(problem, Y, tight, K_f, ss, Theta)
    return _finish(problem, ss, Theta, ts, tight, K_f, P, np.zeros(ts.Omega.n_facets), [])


def design_tracking_time_varying(problem: Problem, Y: StageConstraints, limit: np.ndarray,
                                 K: np.ndarray, P: np.ndarray, W: ConvexSet
                                 ) -> TrackingDesign:
    """The same for the time-varying tubes (tube-tvcs, tube-chisci), module docstring:
    Θ_λ tightened by ``limit`` = ``h(F, η_i)`` (the limiting cross-section), Ω_λ robust PI
    under w ∈ W in the untightened stage set, and its terminal tightening
    ``g_i = Σ_{j<N} h(W, (A_Kʲ)ᵀ a_i^x)`` (the analogue of (3.20); must leave ``b_i − g_i > 0``).
    """
    from umpc_cli.core.synthesis.common import support_sums, tightening_checks

    ss = steady_states(problem)
    Theta = admissible_rows(Y, limit, ss)
    ts = tracking_set(problem, Y, np.zeros(Y.n_rows), K, ss, Theta, W=W)
    n = problem.n
    A_K = problem.A + problem.B @ K
    g = support_sums(A_K, W, ts.Omega.A[:, :n], problem.N)[problem.N]
    room = tightening_checks("Omega_t terminal tightening nonempty: g_i < b_i", ts.Omega.b - g,
                             lambda i: f"Omega_t facet {i}")
    return _finish(problem, ss, Theta, ts, np.zeros(Y.n_rows), K, P, g, [room])


def _finish(problem: Problem, ss: SteadyStates, Theta: HPolytope, ts: TrackingSet,
            tight: np.ndarray, K_f: np.ndarray, P: np.ndarray, g: np.ndarray,
            extra: list[Check]) -> TrackingDesign:
    T = OFFSET_WEIGHT * (ss.M_x.T @ P @ ss.M_x + ss.M_u.T @ problem.R @ ss.M_u)
    T = 0.5 * (T + T.T)
    checks = tracking_checks(ts, Theta, ss) + extra
    info = {"facets": ts.Omega.n_facets, "certified_margin": ts.pi_margin,
            "containment_margin": ts.containment, "iterations": ts.iterations,
            "lambda": LAMBDA, "steady_state_dim": ss.dim}
    return TrackingDesign(ss, Theta, ts.Omega, T, tight, K_f, checks, info, g)


@dataclass(frozen=True, eq=False)
class FixedTarget:
    """One setpoint per mission (smpc-mwps, mwcc-dp): steady states and the λ-admissible
    targets Θ_λ in the untightened stage set; the target is computed once before the
    mission and the cost is measured from it, the mission's safe event is unchanged (no
    invariant set for tracking: r does not change during a mission)."""

    ss: SteadyStates
    Theta: HPolytope
    checks: list[Check]
    info: dict

    def target(self, r: np.ndarray) -> Target:
        """The admissible target of setpoint r (:func:`target`)."""
        return target(self.ss, self.Theta, r)


def fixed_target(problem: Problem) -> FixedTarget:
    """Steady states and Θ_λ for a method that holds ``problem.reference.r`` per mission."""
    ss = steady_states(problem)
    Y = problem.stage_constraints()
    Theta = admissible_rows(Y, np.zeros(Y.n_rows), ss)
    origin = float(np.min(Theta.b, initial=np.inf))
    checks = [Check("steady states: 0 ∈ int Θ_λ", origin > 0.0, origin,
                    f"n_θ = {ss.dim} steady-state directions, λ = {LAMBDA}, one target per "
                    "mission", "tracking")]
    return FixedTarget(ss, Theta, checks, {"lambda": LAMBDA, "steady_state_dim": ss.dim,
                                           "per_mission": True})
