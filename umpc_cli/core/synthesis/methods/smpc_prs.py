"""``smpc-prs``: stochastic MPC with robust positive invariance (thesis ch. 5, RECONSTRUCTED).

Chapter 5 is not in the thesis text. This is the reconstruction of ``papers.md`` §1.3 (an
inference from the chapter's summary, see ``docs/smpc_prs.md``), with one change: the
state chance constraints are imposed for k = 1..N (not 1..N−1), which the shifted
candidate needs for robust recursive feasibility with ``X_f ⊆ X_1`` (proof in the doc).

Data: bounded W (``problem.W``), a law of w on W, ``Pr(x_{k+1} ∈ X | x_k) ≥ 1 − ε_x``,
hard inputs. Offline: a one-step probabilistic reachable set ``R_p`` (``Pr(w ∈ R_p) ≥ p``),
``X_1 = {x : A_K x ⊕ R_p ⊆ X, Kx ∈ U}``, ``X_f`` = maximal RPI set in ``X_1``, and the
mixed tightenings ``α_{k,i} = h(A_K F_{k−1}, f_i) + h(R_p, f_i)`` (k−1 steps worst case,
the last one stochastic), ``β_{k,j} = h(F_k, Kᵀg_j)``, ``γ_l = h(F_N, r_l)``.
Online: a QP in ``(z_0, …, z_N, v)`` with ``x − z_0 ∈ S = X_f`` (ch. 3 initialization).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import gammaincinv

from umpc_cli.core.distributions import Distribution, Gaussian, LinearMap, TruncatedGaussian
from umpc_cli.core.linalg import min_eig_sym
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, Ellipsoid, LinearImage, NormBall
from umpc_cli.core.sets.invariant import max_rpi
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.synthesis import ppi
from umpc_cli.core.synthesis.common import (
    Timer,
    disturbance_set,
    gains,
    lyapunov_check,
    raise_on_failure,
    schur_check,
    support_sums,
    tightening_checks,
)
from umpc_cli.core.synthesis.methods.smpc_ppi import (
    DEFAULT_RISK,
    SparseOCP,
    chance_block,
    cost_hessian,
    dynamics_rows,
)
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError, BadInputError

METHOD = "smpc-prs"


@dataclass(frozen=True, eq=False)
class PRSOCP(SparseOCP):
    """The online QP ``min ½yᵀHy s.t. A_eq y = 0, C y ≤ u₀ − G x`` over
    ``y = (z_0, …, z_N, v_0, …, v_{N−1})``: only ``u`` depends on the measured x."""

    H: np.ndarray
    A_eq: np.ndarray
    C: np.ndarray
    u0: np.ndarray
    G: np.ndarray
    A_K: np.ndarray
    K: np.ndarray
    n: int
    m: int
    N: int

    def upper(self, x: np.ndarray) -> np.ndarray:
        """``u(x) = u₀ − G x`` (x a state, or rows of states → rows)."""
        return self.u0 - np.asarray(x, dtype=float) @ self.G.T

    def shifted(self, y: np.ndarray) -> np.ndarray:
        """The candidate of the recursive-feasibility proof at the successor state:
        ``z' = (z_1, …, z_N, A_K z_N)``, ``v' = (v_1, …, v_{N−1}, K z_N)``."""
        z, v = self.split(y)
        z2 = np.vstack([z[1:], (self.A_K @ z[-1])[None]])
        v2 = np.vstack([v[1:], (self.K @ z[-1])[None]])
        return np.concatenate([z2.ravel(), v2.ravel()])

    def violation(self, y: np.ndarray, x: np.ndarray) -> float:
        """``max(C y − u(x), |A_eq y|)``: ≤ tolerance iff y is feasible at x."""
        ineq = float(np.max(self.C @ y - self.upper(x), initial=-np.inf))
        return max(ineq, float(np.abs(self.A_eq @ y).max(initial=0.0)))

    def qp(self, problem: Problem, warm_start: bool = False) -> DenseQP:
        """The solver object, built once (cold starts: runs alternate between states)."""
        return DenseQP(self.H, self.A_eq, self.C, tol=problem.tolerances, warm_start=warm_start)

    def solve(self, solver: DenseQP, x: np.ndarray):  # noqa: ANN201 - QPResult
        l = np.full(self.C.shape[0], -np.inf)
        return solver.solve(np.zeros(self.H.shape[0]), np.zeros(self.A_eq.shape[0]), l,
                            self.upper(x))


def prs_ocp(problem: Problem, K: np.ndarray, P: np.ndarray, X: HPolytope, U: HPolytope,
            X_f: HPolytope, alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray) -> PRSOCP:
    """Rows (with ``s̄_k = A_Kᵏ(x − z_0)``): ``x − z_0 ∈ X_f``;
    ``F(z_k + s̄_k) ≤ b − α_k`` (k = 1..N); ``G(v_k + K s̄_k) ≤ b − β_k`` (k = 0..N−1);
    ``X_f.A(z_N + s̄_N) ≤ X_f.b − γ``."""
    A, B, N, n, m = problem.A, problem.B, problem.N, problem.n, problem.m
    A_K = A + B @ K
    ny = (N + 1) * n + N * m
    nz = (N + 1) * n
    Ak = [np.linalg.matrix_power(A_K, k) for k in range(N + 1)]
    rows, rhs, par = [], [], []

    def add(M_z: np.ndarray, col: int, width: int, Gk: np.ndarray, b: np.ndarray) -> None:
        blk = np.zeros((Gk.shape[0], ny))
        if M_z is not None:
            blk[:, col: col + width] = M_z
        blk[:, :n] -= Gk  # −(row)·A_Kᵏ z_0
        rows.append(blk)
        rhs.append(b)
        par.append(Gk)

    add(None, 0, 0, X_f.A, X_f.b)
    for k in range(1, N + 1):
        add(X.A, k * n, n, X.A @ Ak[k], X.b - alpha[k - 1])
    for k in range(N):
        add(U.A, nz + k * m, m, U.A @ K @ Ak[k], U.b - beta[k])
    add(X_f.A, N * n, n, X_f.A @ Ak[N], X_f.b - gamma)
    return PRSOCP(cost_hessian(problem.Q, problem.R, P, N), dynamics_rows(A, B, N),
                  np.vstack(rows), np.concatenate(rhs), np.vstack(par), A_K, K, n, m, N)


def _symmetric_about(S: ConvexSet, c: np.ndarray) -> bool:
    """S centrally symmetric about c (boxes, balls, ellipsoids; others: no)."""
    if isinstance(S, Box):
        return bool(np.allclose(0.5 * (S.lower + S.upper), c))
    if isinstance(S, NormBall | Ellipsoid):
        return bool(np.allclose(S.center, c))
    return False


def prs_ellipsoid(dist: Distribution, W: ConvexSet, eps: float) -> tuple[ConvexSet | None, str]:
    """An ellipsoid E with ``Pr(w ∈ E) ≥ 1 − ε`` and how that is known (None: use W).

    * truncated Gaussian on a set symmetric about its mean: the Gaussian quantile
      ellipsoid ``E(Σ, μ, χ²_n(1−ε))``; ``Pr_trunc(E) = Pr(E ∩ S)/Pr(S) ≥ Pr(E)`` by the
      Gaussian correlation inequality (Royen 2014; both sets symmetric convex about μ);
    * a law with known mean and covariance: the Chebyshev ellipsoid (4.12);
    * otherwise none (``R_p = W``: the tightening becomes fully robust);
    * ``w = E d`` (``disturbance.input``): the ellipsoid of d, mapped by E (flat; its
      support ``h(E·E_d, y) = h(E_d, Eᵀy)`` needs no inverse of ``Cov[w]``).
    """
    if isinstance(dist, LinearMap):
        inner, basis = prs_ellipsoid(dist.inner, W.inner, eps)
        return (None if inner is None else LinearImage(dist.E, inner)), f"{basis}, on d (w = E d)"
    n = W.dim
    if isinstance(dist, TruncatedGaussian):
        mu, S = dist.base.mean, dist.base.cov
        if _symmetric_about(dist.support, mu):
            r2 = 2.0 * float(gammaincinv(n / 2, 1.0 - eps))  # χ²_n(1 − ε), as stats.chi2.ppf
            return Ellipsoid(S, mu, np.sqrt(r2)), "Gaussian quantile χ²_n(p) (correlation ineq.)"
        return None, "worst case (truncation set not symmetric about the mean)"
    if isinstance(dist, Gaussian):
        raise _unbounded_gaussian()
    if dist.mean is not None and dist.cov is not None:
        return ppi.chebyshev_ellipsoid(dist.mean, dist.cov, eps), "Chebyshev (4.12), moments"
    return None, "worst case (no moments known)"


GAUSSIAN_REFUSED = (
    f"{METHOD} (ch. 5, reconstructed) needs w supported on a bounded disturbance.set: its "
    "robust invariance (X_f, the worst-case part of the tightening) and its hard inputs hold "
    "for every w ∈ W, and a Gaussian has unbounded support. Give disturbance.set with "
    "{type: truncated_gaussian, mean, cov} (the χ²-quantile PRS E(Σ, μ, χ²_n(1 − ε)) is used "
    "when the set is symmetric about the mean), or use smpc-ppi, which takes an untruncated "
    "Gaussian")


def _unbounded_gaussian() -> AssumptionError:
    return AssumptionError(GAUSSIAN_REFUSED, check="supp ω ⊆ W",
                           field="disturbance.distribution")


def prs_support(E: ConvexSet | None, W: ConvexSet, Y: np.ndarray) -> np.ndarray:
    """``h̄(R_p, y) = min(h(E, y), h(W, y)) ≥ h(E ∩ W, y)`` with ``R_p = E ∩ W``."""
    hW = W.support(Y)
    return hW if E is None else np.minimum(E.support(Y), hW)


def _stage_sets(problem: Problem) -> tuple[HPolytope, HPolytope]:
    n, m = problem.n, problem.m
    empty = HPolytope(np.zeros((0, n)), np.zeros(0))
    X = problem.X if problem.X is not None else empty
    U = problem.U if problem.U is not None else HPolytope(np.zeros((0, m)), np.zeros(0))
    return X, U


@register(METHOD)
def design(problem: Problem) -> Design:
    """R_p, X_1, X_f, α, β, γ and the online QP, with every assumption checked.

    Raises
    ------
    AssumptionError
        No bounded W or no distribution, mixed constraints, a failed check (first one),
        or an empty ``X_f`` (:class:`EmptySetError`).
    """
    timer = Timer(problem.budget)
    lift = problem.output_feedback  # output feedback: the problem of x̂ (one-step lift)
    base = problem if lift is None else lift.base
    if isinstance(base.d_distribution, Gaussian):  # before "needs a set": say why
        raise _unbounded_gaussian()
    W, checks = disturbance_set(base, METHOD)  # the set and law of w: R_p, Assumption 3.1
    # the robust remainder: w itself, or δ = L(Ce + v) ∈ W̄ = L(CE ⊕ V) of the x̂-system
    W_rob = W if lift is None else problem.W
    dist = base.distribution
    if dist is None:
        raise AssumptionError(f"{METHOD} needs the law of w (disturbance.distribution)",
                              check="disturbance.distribution", field="disturbance.distribution")
    if problem.mixed is not None:
        raise AssumptionError(f"{METHOD} handles state chance constraints and hard input "
                              "constraints only; constraints.mixed is not supported",
                              check="constraints.mixed", field="constraints.mixed")
    X, U = _stage_sets(problem)
    A, B, N = problem.A, problem.B, problem.N
    chance = problem.options.get("chance") or {}
    if chance.get("input_risk") is not None:
        raise BadInputError(f"controller.chance.input_risk: {METHOD} keeps the input "
                            "constraints hard (ch. 5); remove input_risk or use smpc-ppi")
    eps = float(chance.get("state_risk") or DEFAULT_RISK)
    with timer("gains"):
        g = gains(problem)
    K, P = g.K, g.P
    A_K = A + B @ K
    checks += [
        schur_check("A_K Schur", A_K, problem, "feedback.K"),
        Check("P ≻ 0", min_eig_sym(P) > 0, min_eig_sym(P), "min eigenvalue of P", "cost.P"),
        lyapunov_check(A_K, P, problem.Q + K.T @ problem.R @ K,
                       "terminal decrease A_KᵀPA_K ⪯ P − Q − KᵀRK"),
    ]
    raise_on_failure(checks, METHOD)
    with timer("R_p"):
        E, basis = prs_ellipsoid(dist, W, eps)
        h_R = prs_support(E, W, X.A)
        if lift is not None and "state" in lift.hE:  # x⁺ = A x̂ + B u + A e + w, e ∈ E
            h_R = h_R + lift.hE["state"]
    X_1 = HPolytope(np.vstack([X.A @ A_K, U.A @ K]), np.concatenate([X.b - h_R, U.b]))
    checks.append(tightening_checks("0 ∈ int X_1 (first-step chance set)", X_1.b,
                                    lambda i: f"row {i}"))
    raise_on_failure(checks, METHOD)
    with timer("X_f (maximal RPI in X_1)"):
        xf = max_rpi(A_K, X_1, W_rob, tol=problem.tolerances,
                     max_iter=int(problem.options.get("max_iterations", 200)), name="X_f")
    X_f = xf.set
    checks.append(Check("X_f nonempty, finitely determined", bool(X_f.b.min() > 0),
                        float(xf.iterations), f"{xf.iterations} iterations, "
                        f"{X_f.n_facets} inequalities"))
    cert = xf.certificate  # weak duality over X_f's own rows, inside max_rpi
    checks.append(Check("X_f robustly positively invariant (certificate)", cert.worst >= 0.0,
                        cert.worst, f"worst facet margin {cert.worst:.3g} over {X_f.n_facets} "
                        "facets (a weak-duality bound per facet over x ∈ X_f, w ∈ W: "
                        f"{cert.fresh_lps} by a fresh LP, the others by the iteration's "
                        "multipliers); must be ≥ 0"))
    with timer("tightenings α, β, γ"):
        F_x = support_sums(A_K, W_rob, X.A, N)  # F_x[k, i] = h(F_k, f_i)
        alpha = F_x[1:] - W_rob.support(X.A)[None, :] + h_R[None, :]  # k = 1..N
        beta = support_sums(A_K, W_rob, U.A @ K, N)[:N]  # k = 0..N−1
        gamma = support_sums(A_K, W_rob, X_f.A, N)[N]
    checks.append(tightening_checks("state tightening α < b (k = 1..N)",
                                    X.b[None, :] - alpha, lambda i: f"state row {i}"))
    checks.append(tightening_checks("input tightening β < b (k = 0..N−1)",
                                    U.b[None, :] - beta, lambda i: f"input row {i}"))
    checks.append(tightening_checks("terminal tightening γ < b", X_f.b - gamma,
                                    lambda i: f"X_f row {i}"))
    with timer("QP build"):
        ocp = prs_ocp(problem, K, P, X, U, X_f, alpha, beta, gamma)
    info = {"eps_x": eps, "prs_basis": basis,
            "chance": chance_block(eps, None, problem.X is not None, problem.U is not None,
                                   chance), "X_f_iterations": xf.iterations,
            "X_f_inequalities": X_f.n_facets, "initial_set": "S = X_f"}
    if problem.x0 is not None and problem.reference is None:  # with a reference: the
        # tracking QP, solved at x₀ by the design's initial-state check (the controller run)
        checks.append(_x0_check(problem, ocp, info))
    normals = ppi.template_normals(problem.n, 36 if problem.n == 2 else 12 * problem.n,
                                   np.random.default_rng(0))
    R_p = HPolytope(normals, prs_support(E, W, normals))
    sets = {"X_f": X_f, "X_1": X_1, "R_p": R_p}
    sets_info = {"X_f": {"facets": X_f.n_facets, "certified_margin": cert.worst}}
    data = {"ocp": ocp, "W": W_rob}
    if lift is not None:
        info["output_feedback"] = (
            "the x̂-system x̂⁺ = A x̂ + B u + δ, δ = L(Ce + v) ∈ W̄ = L(CE ⊕ V) carries the "
            "robust part (X_f, α's first k−1 steps, β, γ); the last step's true-state "
            "error is A e + w with e ∈ E (robust, h(AE, f)) and w ∈ R_p (stochastic)")
    if problem.reference is not None:
        with timer("Omega_t (invariant set for tracking)"):
            tr = prs_tracking(problem, K, P, X, U, W_rob, h_R)
        checks += tr.checks
        raise_on_failure(checks, METHOD)
        sets["Omega_t"], sets_info["Omega_t"], data["tracking"] = tr.Omega, tr.info, tr
        data["Y"] = problem.stage_constraints()
    return Design(
        method=METHOD, problem=problem, K=K, P=P, K_f=K, sets=sets,
        tightening={"alpha": alpha, "beta": beta, "gamma": gamma, "h_R_p": h_R},
        sets_info=sets_info,
        checks=checks, qp_size=ocp.size, timings_s=timer.timings, info=info,
        data=data,
    )


def prs_tracking(problem: Problem, K: np.ndarray, P: np.ndarray, X: HPolytope,
                 U: HPolytope, W: ConvexSet, h_R: np.ndarray):  # noqa: ANN201 - TrackingDesign
    """MPC for tracking (Limon et al. 2010) with the tightenings above: Ω_λ is robust PI
    for ``(x, θ)⁺ = A_aug(x, θ) + (w, 0)`` inside the first-step chance set of (x, θ),
    ``X_1 = {f_iᵀ(A_K x + B Lθ) ≤ b_i − h(R_p, f_i), g_jᵀ(K x + Lθ) ≤ b_j}`` (L = M_u −
    K M_x), i.e. the stage rows ``C = FA, D = FB`` and ``D = G`` of (x, u = Kx + Lθ); the
    steady states are tightened by the limits of α and β, ``h(F, A_Kᵀf_i) + h(R_p, f_i)``
    and ``h(F, Kᵀg_j)`` (F ⊇ F_∞ the ε-outer minimal RPI set), contracted by λ; terminal
    rows shrunk by ``g = h(F_N, a_x)`` as γ is for X_f."""
    from umpc_cli.core.problem import StageConstraints
    from umpc_cli.core.sets.flat import mrpi_outer_relint
    from umpc_cli.core.synthesis.tracking import design_tracking_time_varying

    A, B = problem.A, problem.B
    A_K = A + B @ K
    cap_x = X.b - h_R
    Y1 = StageConstraints(
        np.vstack([X.A @ A / cap_x[:, None], np.zeros((U.n_facets, problem.n))]),
        np.vstack([X.A @ B / cap_x[:, None], U.A / U.b[:, None]]),
        tuple(f"X_1 state[{i}]" for i in range(X.n_facets))
        + tuple(f"input[{j}]" for j in range(U.n_facets)))
    F = mrpi_outer_relint(A_K, W, float(problem.options.get("mrpi_epsilon", 1e-4))).set
    limit = np.concatenate([F.support(X.A @ A_K) / cap_x, F.support(U.A @ K) / U.b])
    return design_tracking_time_varying(problem, Y1, limit, K, P, W)


def _x0_check(problem: Problem, ocp: PRSOCP, info: dict) -> Check:
    """x₀ ∈ C_N (the QP is feasible at x₀)."""
    res = ocp.solve(ocp.qp(problem), np.asarray(problem.x0, dtype=float))
    if res.ok:
        info["V_N0_x0"] = float(res.value)
        return Check("x0 ∈ C_N", True, float(res.value), f"V_N⁰(x₀) = {res.value:.6g}",
                     "simulation.x0")
    return Check("x0 ∈ C_N", False, None, f"the QP at x₀ is {res.status.value}",
                 "simulation.x0")
