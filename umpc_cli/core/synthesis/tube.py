"""Offline ingredients of the chapter-3 tube MPCs (thesis §3.3, §3.5.1, Table 3.1).

* time-varying cross-sections (this chapter, [11]): ``X_f`` = maximal RPI set
  (Assumption 3.3), stage tightenings ``f_(k,i)`` (3.18) and terminal ``g_i`` (3.20);
* rigid cross-section ([12], [13]): ``S`` = ε-outer approximation of the minimal RPI set
  and ``Z_f`` = maximal PI set of ``z⁺ = A_{K_f} z`` under the S-tightened constraints.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.problem import Problem, StageConstraints
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.flat import mrpi_outer_relint
from umpc_cli.core.sets.invariant import MRPIResult, certify_rpi, max_pi, max_rpi
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.common import (
    Gains,
    Timer,
    disturbance_set,
    gains,
    law_in_set_check,
    raise_on_failure,
    support_sums,
    tightening_checks,
)
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.synthesis.template import (
    DEFAULT_MAX_FACETS,
    base_normals,
    certified,
    template_rpi,
)
from umpc_cli.core.tolerances import CERTIFICATE_ROOM as ROOM
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import NotConvergedError


@dataclass(frozen=True, eq=False)
class RobustBase:
    """What every robust method needs: gains, W, Y, ``η_i = c_i + Kᵀd_i``, the ε-outer
    minimal RPI set ``F(α, s)`` (implicit: support functions only) and an explicit outer
    polytope ``X_O`` of bounded complexity for the artifact and figures."""

    gains: Gains
    W: ConvexSet
    Y: StageConstraints
    eta: np.ndarray
    mrpi: MRPIResult
    X_O: HPolytope
    X_O_info: dict
    checks: list[Check]


def max_facets(problem: Problem) -> int:
    """``controller.options.max_facets``: the facet budget of template sets."""
    return int(problem.options.get("max_facets", DEFAULT_MAX_FACETS))


def robust_base(problem: Problem, method: str, timer: Timer) -> RobustBase:
    """Gains, W and the minimal-RPI test (3.16) ``h(X_O, η_i) < 1``, checked in order.

    (3.16) needs only ``h(F, η) = (1 − α)⁻¹ Σ_{j<s} h(W, (A_Kʲ)ᵀη)``: no H-representation.
    The explicit ``X_O`` (design.json, figures) is, for n = 2, the edge-normal polygon of
    F (near-parallel normals merged; the ε it achieves is reported), and for n > 2 the
    template outer polytope ``{x : p_iᵀx ≤ h(F, p_i)}`` on :func:`base_normals` — at most
    ``max_facets`` rows, each a support value of F, so ``F ⊆ X_O``.
    """
    with timer("gains"):
        g = gains(problem)
    checks = list(g.checks)
    raise_on_failure(checks, method)
    W, wchecks = disturbance_set(problem, method)
    checks += wchecks
    raise_on_failure(checks, method)
    Y = problem.stage_constraints()
    eta = Y.eta(g.K)
    A_K = problem.A + problem.B @ g.K
    eps = float(problem.options.get("mrpi_epsilon", 1e-4))
    with timer("X_O (ε-outer mRPI)"):
        mrpi = mrpi_outer_relint(A_K, W, eps)
    h = mrpi.set.support(eta)
    worst = int(np.argmax(h))
    checks.append(Check("X_O ⊆ int X_0 (3.16)", bool(h.max() < 1.0), float(h.max()),
                        f"max_i h(X_O, η_i) = {h.max():.4g} at {Y.labels[worst]} "
                        f"(outer approximation, ε = {mrpi.epsilon:.1e}, s = {mrpi.s})",
                        "constraints"))
    raise_on_failure(checks, method)
    checks.append(law_in_set_check(problem, method))  # a ✗ here: the design is shown, exit 1
    with timer("X_O outer polytope"):
        X_O, info = explicit_outer(mrpi, eta, W, max_facets(problem))
    return RobustBase(g, W, Y, eta, mrpi, X_O, info, checks)


def explicit_outer(mrpi: MRPIResult, eta: np.ndarray, W: ConvexSet, budget: int
                   ) -> tuple[HPolytope, dict]:
    """An explicit polytope ``⊇ F(α, s) ⊇`` minimal RPI set, with its ``sets_info`` entry.

    n = 2 with polytopic W: the edge-normal polygon (exact up to merged near-parallel
    normals); ``epsilon_achieved`` = ε of F plus the merge excess, so that the polygon is
    inside ``X_O ⊕ B∞(epsilon_achieved)``. Otherwise the template outer polytope.
    """
    F = mrpi.set
    n = F.dim
    if n == 2 and W.is_polytopic:
        P = mrpi.to_hpolytope()
        excess = max(merge_excess(mrpi, P), 0.0)
        return P, {"facets": P.n_facets, "certified_margin": containment_margin(F, P),
                   "epsilon_requested": mrpi.requested, "epsilon_achieved": mrpi.epsilon + excess}
    normals = base_normals(n, eta, W, budget)
    P = HPolytope(normals, F.support(normals))
    return P, {"facets": P.n_facets, "certified_margin": containment_margin(F, P),
               "epsilon_requested": mrpi.requested, "epsilon_of_F": mrpi.epsilon}


def containment_margin(F: ConvexSet, P: HPolytope) -> float:
    """``min_i b_i − h(F, a_i)``: ≥ 0 certifies ``F ⊆ P`` (each row is a support value)."""
    return float(np.min(P.b - F.support(P.A)))


def merge_excess(mrpi: MRPIResult, P: HPolytope) -> float:
    """n = 2: the least e with ``P ⊆ F ⊕ B∞(e)``.

    In the plane the facets of ``F ⊕ B∞(e)`` have the edge normals of F and ``±e_i``; so
    ``e = max_d (h(P, d) − h(F, d)) / ‖d‖₁`` over exactly those normals (exact, no sampling).
    """
    from umpc_cli.core.sets.invariant import _edge_normals_2d

    D = np.vstack([np.eye(2), -np.eye(2)] + [_edge_normals_2d(t) for t in mrpi.set.terms])
    D = D / np.linalg.norm(D, axis=1, keepdims=True)
    return float(np.max((P.support(D) - mrpi.set.support(D)) / np.abs(D).sum(axis=1)))


@dataclass(frozen=True, eq=False)
class TimeVaryingTube:
    """``X_f`` and the tightenings ``f`` (N × n_Y) and ``g`` (n_f) of (3.18), (3.20)."""

    X_f: HPolytope
    f: np.ndarray
    g: np.ndarray
    iterations: int
    checks: list[Check]
    margin: float


def time_varying_tube(problem: Problem, base: RobustBase, method: str, timer: Timer
                      ) -> TimeVaryingTube:
    """``X_f`` (Assumption 3.3, finitely determined, RPI-certified) and f, g (Remark 3.1)."""
    A_K = problem.A + problem.B @ base.gains.K
    X0 = HPolytope(base.eta, np.ones(base.Y.n_rows))
    budget = int(problem.options.get("max_iterations", 200))
    with timer("X_f (maximal RPI)"):
        res = max_rpi(A_K, X0, base.W, max_iter=budget, name="X_f",
                      progress=problem.budget.tick)
    X_f = res.set
    checks = []
    cert = res.certificate  # weak duality over X_f's own rows, inside max_rpi
    checks.append(Check("X_f robustly positively invariant (certificate)", cert.worst >= 0.0,
                        cert.worst, f"worst facet margin {cert.worst:.3g} over {X_f.n_facets} "
                        "facets (a weak-duality bound per facet over x ∈ X_f, w ∈ W: "
                        f"{cert.fresh_lps} by a fresh LP, the others by the iteration's "
                        "multipliers)"))
    checks.append(Check("X_f finitely determined (Assumption 3.4)", True, res.iterations,
                        f"{res.iterations} iterations, {X_f.n_facets} irredundant facets"))
    normalized = np.all(X_f.b > 0)
    checks.append(Check("0 ∈ int X_f", bool(normalized), float(X_f.b.min()),
                        "X_f is a polyhedral proper D-set (b > 0)"))
    raise_on_failure(checks, method)
    r = X_f.A / X_f.b[:, None]
    X_f = HPolytope(r, np.ones(r.shape[0]))
    N = problem.N
    with timer("tightenings f, g"):
        f = support_sums(A_K, base.W, base.eta, N - 1)  # k = 0..N-1
        g = support_sums(A_K, base.W, r, N)[N]
    checks.append(tightening_checks("stage tightenings nonempty: f_(k,i) < 1 (3.18)", 1 - f,
                                    lambda i: base.Y.labels[i]))
    checks.append(tightening_checks("terminal tightening nonempty: g_i < 1 (3.20)", 1 - g,
                                    lambda i: f"X_f facet {i}"))
    raise_on_failure(checks, method)
    return TimeVaryingTube(X_f, f, g, res.iterations, checks, cert.worst)


@dataclass(frozen=True, eq=False)
class RigidTube:
    """``S`` (outer RPI, certified), ``h(S, η_i)`` and ``Z_f`` (nominal terminal set)."""

    S: HPolytope
    hS: np.ndarray
    Z_f: HPolytope
    iterations: int
    checks: list[Check]
    sets_info: dict


def cross_section(problem: Problem, base: RobustBase, timer: Timer) -> tuple[HPolytope, dict]:
    """The rigid cross-section S: an RPI outer approximation of the minimal RPI set.

    n = 2 with polytopic W and ≤ max_facets edges: the explicit ε-outer set (thesis
    numbers). Otherwise the template RPI set of :func:`template_rpi` (≤ max_facets facets).
    """
    A_K = problem.A + problem.B @ base.gains.K
    budget = max_facets(problem)
    if problem.n == 2 and base.W.is_polytopic and base.X_O.n_facets <= budget:
        # the explicit polygon is RPI in exact arithmetic, its margins 0 ± rounding on some
        # facets (Ex. 3.1 at ε = 1e-6: −5.6e-17); θ·X_O, θ − 1 of that order, passes on ≥ 0
        with timer("S certificate"):
            S, _ = certified(A_K, base.X_O, base.W, problem.tolerances)
        info = dict(base.X_O_info)
        if S is not base.X_O:
            info["scaled_from_X_O"] = float(np.max(S.b / base.X_O.b))
        return S, info
    with timer("S (template RPI)"):
        t = template_rpi(A_K, base.W, base.mrpi.set, base.eta, max_facets=budget,
                         tol=problem.tolerances, name="S", progress=problem.budget.tick)
    return t.set, {"facets": t.set.n_facets, "certified_margin": t.margin,
                   "excess_over_F": t.excess, "refinement_rounds": t.rounds}


def rigid_tube(problem: Problem, base: RobustBase, method: str, timer: Timer) -> RigidTube:
    """S and Z_f of [12], [13] (thesis §3.5.1 "Tubes Terminal Constraints").

    ``Z_f`` is the maximal PI set of ``z⁺ = (A + BK_f) z`` under
    ``(c_i + K_fᵀd_i)ᵀz ≤ 1 − h(S, η_i)``; ``h(S, η_i)`` is S's own support (by LP), the
    set the online problem uses, so ``h(S, η_i) ≥ h(X_O, η_i)``.

    Raises
    ------
    AssumptionError
        If the tightened set or Z_f is empty, or S fails its certificate.
    """
    A_K = problem.A + problem.B @ base.gains.K
    S, s_info = cross_section(problem, base, timer)
    checks = []
    with timer("S certificate"):
        cert = certify_rpi(A_K, S, base.W)
        hS = S.support(base.eta)
    s_info["certified_margin"] = cert.worst
    checks.append(Check("S robustly positively invariant (certificate)",
                        cert.worst >= 0.0, cert.worst,
                        f"worst facet margin {cert.worst:.3g} over {S.n_facets} facets"))
    checks.append(tightening_checks("tightened constraints nonempty: h(S, η_i) < 1", 1 - hS,
                                    lambda i: base.Y.labels[i]))
    raise_on_failure(checks, method)
    K_f = base.gains.K_f
    rows = (base.Y.C + base.Y.D @ K_f) / (1 - hS)[:, None]
    budget = int(problem.options.get("max_iterations", 200))
    A_Kf = problem.A + problem.B @ K_f
    # Z_f is built inside the tightened set Y_f = {rows·z ≤ 1} shrunk by ROOM: its own rows
    # then lie ROOM inside Y_f, and the independent containment LPs below see a margin ≥ 0
    # (a set built on the bound gives ±1e-16, which only a tolerance would pass)
    Y_in = HPolytope(rows, np.full(rows.shape[0], 1.0 - ROOM))
    with timer("Z_f (maximal PI)"):
        try:
            res = max_pi(A_Kf, Y_in, max_iter=budget, name="Z_f", progress=problem.budget.tick,
                         max_facets=max_facets(problem))
        except NotConvergedError:
            res = None
    if res is not None and res.set.n_facets <= max_facets(problem):
        Z_f, iterations = res.set, res.iterations
        how = f"maximal PI set, {iterations} iterations, {Z_f.n_facets} facets"
    else:  # bounded complexity: a scaled PI template inside the maximal PI set
        with timer("Z_f (scaled template)"):
            Z_f = scaled_terminal_set(problem, base, S, A_Kf, Y_in)
        iterations = 0 if res is None else res.iterations
        how = (f"θ·(template PI set), {Z_f.n_facets} facets: the maximal PI set "
               + ("was not finitely determined within the budget" if res is None else
                  f"has {res.set.n_facets} > max_facets facets"))
    with timer("Z_f certificate"):
        zc = certify_rpi(A_Kf, Z_f, None).worst
        inside = float(np.min(1.0 - Z_f.support(rows)))
    checks.append(Check("Z_f PI (certificate), 0 ∈ int Z_f, Z_f in the tightened set",
                        bool(np.all(Z_f.b > 0)) and zc >= 0.0 and inside >= 0.0,
                        min(zc, inside),
                        f"{how}; worst PI margin {zc:.3g}, tightened-set margin {inside:.3g} "
                        "(fresh LPs over Z_f; both must be ≥ 0)"))
    raise_on_failure(checks, method)
    info = {"S": s_info, "X_O": dict(base.X_O_info),
            "Z_f": {"facets": Z_f.n_facets, "certified_margin": zc,
                    "containment_margin": inside,
                    "exact_maximal": res is not None and Z_f is res.set}}
    return RigidTube(S, hS, Z_f, iterations, checks, info)


def scaled_terminal_set(problem: Problem, base: RobustBase, S: HPolytope, A_Kf: np.ndarray,
                        Y_f: HPolytope) -> HPolytope:
    """``θR`` with R an RPI template for ``z⁺ = A_{K_f} z + w`` (S itself when K_f = K) and
    ``θ = min_i 1/h(R, y_i)`` over the rows of the tightened set ``Y_f = {y_iᵀz ≤ 1}``.

    ``A_{K_f} R ⊆ A_{K_f} R ⊕ W ⊆ R`` (0 ∈ W), so θR is PI; it lies in Y_f, hence inside
    the maximal PI set, and has at most ``max_facets`` facets.
    """
    if np.array_equal(A_Kf, problem.A + problem.B @ base.gains.K):
        R = S
    else:
        F = mrpi_outer_relint(A_Kf, base.W,
                              float(problem.options.get("mrpi_epsilon", 1e-4))).set
        R = template_rpi(A_Kf, base.W, F, Y_f.A, max_facets=max_facets(problem),
                         tol=problem.tolerances, name="Z_f template",
                         progress=problem.budget.tick).set
    theta = float(np.min(Y_f.b / R.support(Y_f.A)))
    return HPolytope(R.A, theta * R.b)


from collections.abc import Callable  # noqa: E402

QPSize = Callable[..., dict[str, int]]


def design_time_varying(problem: Problem, method: str, qp_size: QPSize) -> Design:
    """Design of a time-varying-cross-section method (this chapter, [11])."""
    timer = Timer(problem.budget)
    base = robust_base(problem, method, timer)
    tube = time_varying_tube(problem, base, method, timer)
    sets = {"X_f": tube.X_f, "X_O": base.X_O}
    sets_info = {"X_f": {"facets": tube.X_f.n_facets, "certified_margin": tube.margin},
                 "X_O": dict(base.X_O_info)}
    checks = base.checks + tube.checks
    data = {"eta": base.eta, "Y": base.Y}
    size = qp_size(tube.X_f.n_facets, base.Y.n_rows)
    if problem.reference is not None:  # Limon et al. (2010) with the cross-sections of (3.18)
        from umpc_cli.core.synthesis.tracking import design_tracking_time_varying

        with timer("Omega_t (invariant set for tracking)"):
            tr = design_tracking_time_varying(problem, base.Y, base.mrpi.set.support(base.eta),
                                              base.gains.K, base.gains.P, base.W)
        checks += tr.checks
        raise_on_failure(checks, method)
        sets["Omega_t"] = tr.Omega
        sets_info["Omega_t"] = tr.info
        data["tracking"] = tr
        size["variables"] += tr.ss.dim
        size["inequalities"] += tr.Omega.n_facets - tube.X_f.n_facets
    return Design(
        method=method, problem=problem, K=base.gains.K, P=base.gains.P, K_f=None,
        sets=sets, tightening={"f": tube.f, "g": tube.g},
        checks=checks, qp_size=size,
        timings_s=timer.timings, sets_info=sets_info,
        info={"X_f_iterations": tube.iterations, "X_f_facets": tube.X_f.n_facets,
              "mrpi_s": base.mrpi.s, "mrpi_alpha": base.mrpi.alpha,
              "mrpi_epsilon": base.mrpi.epsilon},
        data=data,
    )


def design_rigid(problem: Problem, method: str, qp_size: QPSize) -> Design:
    """Design of a rigid-cross-section method ([12], [13])."""
    timer = Timer(problem.budget)
    base = robust_base(problem, method, timer)
    tube = rigid_tube(problem, base, method, timer)
    sets = {"S": tube.S, "X_O": base.X_O, "Z_f": tube.Z_f}
    checks = base.checks + tube.checks
    data = {"eta": base.eta, "Y": base.Y}
    n_term = tube.Z_f.n_facets
    if problem.reference is not None:  # Limon et al. (2010): the tube of [13] for tracking
        from umpc_cli.core.synthesis.tracking import design_tracking

        with timer("Omega_t (invariant set for tracking)"):
            tr = design_tracking(problem, base.Y, tube.hS, base.gains.K_f, base.gains.P)
        checks += tr.checks
        raise_on_failure(checks, method)
        sets["Omega_t"] = tr.Omega
        tube.sets_info["Omega_t"] = tr.info
        data["tracking"] = tr
        n_term = tr.Omega.n_facets
    size = qp_size(tube.S.n_facets, n_term, base.Y.n_rows)
    if problem.reference is not None:
        size["variables"] += data["tracking"].ss.dim
    return Design(
        method=method, problem=problem, K=base.gains.K, P=base.gains.P, K_f=base.gains.K_f,
        sets=sets, sets_info=tube.sets_info,
        tightening={"h_S": tube.hS},
        checks=checks,
        qp_size=size,
        timings_s=timer.timings,
        info={"Z_f_iterations": tube.iterations, "S_facets": tube.S.n_facets,
              "Z_f_facets": tube.Z_f.n_facets, "mrpi_s": base.mrpi.s,
              "mrpi_alpha": base.mrpi.alpha, "mrpi_epsilon": base.mrpi.epsilon},
        data=data,
    )
