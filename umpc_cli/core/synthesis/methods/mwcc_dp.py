"""``mwcc-dp``: mission-wide chance-constrained optimal control on a grid (thesis ch. 6).

Solves (6.4), ``min_π E[Σ ℓ + ℓ_N]  s.t.  P[x_{1..N} ∈ 𝕊 | x₀, π] ≥ 1 − ε``, for n ≤ 2 on a
cell grid: the unconstrained DP, the Lagrangian DP of Proposition 6.1 (feasible, possibly
suboptimal) with its optimal mixture, and the exact occupation-measure LP on the
binary-augmented state (papers.md §6; the finite stand-in for the functional state F_k of
Proposition 6.3). Horizon = mission length; 𝕊 = X; x₀ = the spec's ``simulation.x0``.

Options (``controller.grid``): ``states`` (per axis; default 201 / 51), ``inputs`` (per input
axis; 21), ``margin`` (default: one step's reach out of 𝕊: drift of A, max |Bu|, 6σ),
``refine`` (re-evaluate the policies on a grid ×refine finer for the discretization error;
default 3 for n = 1, 2 for n = 2, 0 = off), ``lp`` (``auto``: solve the occupation LP unless
the constraint is slack or it has more than ``lp_max_variables`` = 40 000 variables, when
the unconstrained optimum resp. the Lagrangian mixture — optimal by strong duality — is the
``lp`` policy; ``always``; ``never``), ``max_leak`` (1e-3) and ``max_error`` (max(ε/10, 1e-4))
thresholds of the discretization checks, ``check_missions`` (20 000) and ``check_confidence``
(0.99) of the continuous-state Monte Carlo check. ``controller.mission``: ``length``,
``risk`` = ε.

The claimed policies are designed at a computed ε′ < ε (:mod:`..mwcc_dp.margin`: the loss
of the ε-optimum off the grid plus the Monte Carlo check's headroom) and must meet 1 − ε on
the grid, on a ×refine finer grid and by Monte Carlo of the continuous system (one-sided
bound at ``check_confidence``, a seed apart from every mission's); the optimum at ε itself
is reported under ``dp.at_risk``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from umpc_cli.core.problem import Problem
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.lqr import check_weights, dlqr
from umpc_cli.core.synthesis.mwcc_dp.evaluate import (
    GridPolicy,
    PolicyValue,
    StageCost,
    evaluate_policy,
    quadratic_cost,
    refine_policy,
    unconstrained_dp,
)
from umpc_cli.core.synthesis.mwcc_dp.grid import (
    InputGrid,
    StateGrid,
    bounding_box,
    make_input_grid,
    make_state_grid,
)
from umpc_cli.core.synthesis.mwcc_dp.lagrangian import LagrangianModel, safest, solve_lagrangian
from umpc_cli.core.synthesis.mwcc_dp.margin import check_seed, design_risk, headroom
from umpc_cli.core.synthesis.mwcc_dp.occupation_lp import OccupationLPResult, solve_occupation_lp
from umpc_cli.core.synthesis.mwcc_dp.transitions import (
    Kernel,
    NoiseModel,
    build_kernel,
    noise_model,
    policy_kernel,
    tv_step_bound,
)
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError, BadInputError

_LP_MAX_VARIABLES = 40_000  # HiGHS simplex: ~9k variables 2 s, ~28k 26 s (2-D rows, 60 nnz)


@dataclass(frozen=True, eq=False)
class GridModel:
    """The gridded MDP of one problem: grids, noise, kernel, costs, horizon, x₀."""

    grid: StateGrid
    inputs: InputGrid
    noise: NoiseModel
    kernel: Kernel | None  # None: built per use on the rows a policy needs (finer grids)
    cost: StageCost
    N: int
    x0: np.ndarray
    P: np.ndarray
    A: np.ndarray
    B: np.ndarray


def _opt(problem: Problem, group: str, key: str, default: Any) -> Any:
    g = problem.options.get(group) or {}
    v = g.get(key) if isinstance(g, dict) else None
    return default if v is None else v


def build_model(problem: Problem, states: Any = None, *, refine: int = 1,
                kernel: bool = True) -> GridModel:
    """Grid, kernel and costs from the problem and its ``grid``/``mission`` options
    (``kernel=False``: no kernel, built later on the rows a policy needs)."""
    n, m = problem.n, problem.m
    if problem.E is not None:
        raise BadInputError(
            "disturbance.input: mwcc-dp integrates a full-dimensional law of w over grid "
            "cells and does not take a disturbance input w = E d; give the law of w "
            "itself (a Gaussian or a uniform box in ℝⁿ), or use smpc-mwps")
    if n > 2 or m > 2:
        raise AssumptionError(f"mwcc-dp grids n ≤ 2 states and m ≤ 2 inputs (n = {n}, m = {m})",
                              check="n ≤ 2")
    if problem.X is None or not problem.X.is_bounded():
        raise AssumptionError("mwcc-dp needs a bounded state constraint set X (the safe set 𝕊)",
                              check="grid covers 𝕊")
    if problem.x0 is None:
        raise BadInputError("mwcc-dp needs the mission's initial state simulation.x0")
    check_weights(problem.Q, problem.R, problem.tolerances)
    noise = noise_model(problem.distribution, problem.W, n)
    inputs = make_input_grid(problem.U, _opt(problem, "grid", "inputs", 21), m)
    margin = _opt(problem, "grid", "margin", None)
    if margin is None:
        margin = list(_default_margin(problem, inputs, noise))
    states = states if states is not None else _opt(problem, "grid", "states",
                                                    201 if n == 1 else 51)
    grid = make_state_grid(problem.X, states, margin)
    if refine > 1:
        grid = grid.refine(refine)
    x0 = np.asarray(problem.x0, float).ravel()
    K = build_kernel(grid, inputs, problem.A, problem.B, noise, x0) if kernel else None
    P = problem.P if problem.P is not None else dlqr(problem.A, problem.B, problem.Q,
                                                    problem.R, problem.tolerances).P
    N = int(_opt(problem, "mission", "length", problem.N))
    if N < 1:
        raise BadInputError("controller.mission.length: must be ≥ 1")
    x_ref, u_ref = problem.x_ref, None
    if problem.reference is not None:  # one setpoint per mission: the cost's target
        from umpc_cli.core.synthesis.tracking import fixed_target

        t = fixed_target(problem).target(problem.reference.r)
        x_ref, u_ref = t.x_s, t.u_s
    cost = quadratic_cost(grid, inputs, x0, problem.Q, problem.R, P, x_ref, u_ref)
    return GridModel(grid, inputs, noise, K, cost, N, x0, P, problem.A, problem.B)


def _default_margin(problem: Problem, inputs: InputGrid, noise: NoiseModel) -> np.ndarray:
    """How far one step can leave 𝕊's bounding box: drift of A over its corners, plus the
    largest |Bu|, plus the noise window — so rows from 𝕊 (the b = 1 states) stay on the grid."""
    lo, hi = bounding_box(problem.X)
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True), indexing="ij")).reshape(
        problem.n, -1).T
    AV = corners @ problem.A.T
    drift = np.maximum(np.maximum(AV.max(axis=0) - hi, lo - AV.min(axis=0)), 0.0)
    a, b = noise.support()
    reach = np.abs(inputs.points @ problem.B.T).max(axis=0)
    return drift + reach + np.maximum(np.abs(a), np.abs(b))


def _errors(model: GridModel) -> dict[str, float]:
    """Discretization error of the grid chain (rows from b = 1 states: safe cells and x₀)."""
    g, K = model.grid, model.kernel
    rows = (np.flatnonzero(g.safe)[:, None] * K.n_u + np.arange(K.n_u)).ravel()
    leave = np.concatenate([K.leave[rows], K.leave0])
    bnd = np.asarray(K.T[rows][:, g.straddle].sum(axis=1)).ravel() if g.straddle.any() else [0]
    trunc = float(max(K.truncated.max(), K.truncated0.max()))
    tv = tv_step_bound(g, model.A, model.noise)
    N = model.N
    return {"leave_grid_max": float(leave.max()), "leave_grid_mean": float(leave.mean()),
            "truncated_max": trunc, "boundary_mass_max": float(np.max(bnd)),
            "tv_step": tv,
            "mwps_bound": float(min(1.0, (N - 1) * tv + N * (trunc + float(np.max(bnd)))))}


def policy_table(pol: GridPolicy, tol: float = 1e-9) -> dict:
    """A grid policy as plain tables for design.json: the most likely input index per
    (stage, state) on the still-safe layer, its first-stage choice from x₀, the failed-layer
    indices, and every randomized row in full (``{k, i, probabilities}``; i = −1 is x₀)."""
    rand = [{"k": int(k), "i": int(i), "probabilities": pol.safe[k, i]}
            for k, i in zip(*np.nonzero(pol.safe.max(axis=2) < 1 - tol), strict=True)]
    if pol.x0.max() < 1 - tol:
        rand.append({"k": 0, "i": -1, "probabilities": pol.x0})
    return {"safe_action": pol.safe.argmax(axis=2), "x0_action": int(pol.x0.argmax()),
            "failed_action": pol.failed, "randomized": rand}


@dataclass(frozen=True, eq=False)
class _Solved:
    """The Lagrangian and LP policies at one level α = 1 − ε, evaluated and refined."""

    lag: Any
    lp: OccupationLPResult
    skip: bool
    mixture: bool
    pols: dict[str, GridPolicy]
    vals: dict[str, PolicyValue]
    refined: dict[str, float]


def _optimize(model: GridModel, fine: GridModel | None, lm: LagrangianModel,
              unc: GridPolicy, act: np.ndarray, v_unc: PolicyValue, alpha: float, mode: str,
              n_lp: int, max_lp: int, seen: list | None = None) -> _Solved:
    """Lagrangian DP, the occupation LP (or its stand-in), values on the grid and on the
    finer grid ``fine``, all at the level ``alpha``."""
    g, K, c, N = model.grid, model.kernel, model.cost, model.N
    lag = solve_lagrangian(lm, alpha, seen=seen)
    skip = mode == "never" or (mode == "auto" and (lag.slack or n_lp > max_lp))
    if skip:  # slack: the unconstrained optimum is optimal; never: the optimal mixture stands in
        pi = replace(unc if lag.slack else lag.up.policy, name="lp")
        lp = OccupationLPResult(SolveStatus.OPTIMAL, lag.mixture_cost, lag.mixture_mwps,
                                0.0 if lag.slack else lag.lam, pi,
                                {"variables": 0, "skipped": 1}, 0.0)
    else:
        lp = solve_occupation_lp(K, g.safe, c, N, alpha, v_unc.C_failed, act, lag.up.policy)
    pols = {"lp": lp.policy, "lagrangian": lag.up.policy, "unconstrained": unc}
    if lag.low is not None:
        pols["mixture_low"] = lag.low.policy
    vals = {k: evaluate_policy(K, g.safe, c, p) for k, p in pols.items()}
    mixture = skip and not lag.slack
    if mixture:  # report the mixture (cost = LP optimum by duality) under "lp"
        vals["lp"] = replace(vals["lp"], cost=lag.mixture_cost, mwps=lag.mixture_mwps)
    refined: dict[str, float] = {}
    if fine is not None:
        fpols = {k: refine_policy(p, g, fine.grid) for k, p in pols.items()
                 if not (k == "lp" and mixture)}
        fk = fine_kernel(fine, fpols.values())
        for k, fp in fpols.items():
            pv = evaluate_policy(fk, fine.grid.safe, fine.cost, fp)
            refined[k], refined[k + "_cost"] = pv.mwps, pv.cost
        if mixture:
            for q in ("", "_cost"):
                refined["lp" + q] = (lag.p_up * refined["lagrangian" + q]
                                     + (1 - lag.p_up) * refined["mixture_low" + q])
    return _Solved(lag, lp, skip, mixture, pols, vals, refined)


def fine_kernel(fine: GridModel, policies: Any) -> Kernel:  # noqa: ANN401
    """The finer grid's kernel on the rows the (refined) policies use: ``π_k(u | x_i) > 0``
    or ``u`` the failed-layer input at some stage (:func:`policy_kernel`); the full kernel
    when ``fine`` has one."""
    if fine.kernel is not None:
        return fine.kernel
    need = np.zeros((fine.grid.n_x, fine.inputs.n_u), dtype=bool)
    cells = np.arange(fine.grid.n_x)
    for pol in policies:
        need |= (pol.safe > 0).any(axis=0)
        for k in range(pol.N):
            need[cells, pol.failed[k]] = True
    return policy_kernel(fine.grid, fine.inputs, fine.A, fine.B, fine.noise, fine.x0, need)


@dataclass(frozen=True, slots=True)
class _MonteCarlo:
    k: int
    lower: float


def _monte_carlo(design: Design, missions: int, seed: int, confidence: float) -> _MonteCarlo:
    """Missions of the continuous system under the design's policy (its controller), from
    x₀, with the check's own seed: safe count and the one-sided Clopper–Pearson bound."""
    from umpc_cli.core.simulation.closed_loop import run_closed_loop
    from umpc_cli.core.verification.mwps import mission_outcomes
    from umpc_cli.core.verification.stats import clopper_pearson_lower

    d = design.data
    res = run_closed_loop(design, d["x0"], steps=d["N"], runs=missions, seed=seed)
    ok, _ = mission_outcomes(res.x, d["S"])
    k = int(ok.sum())
    return _MonteCarlo(k, clopper_pearson_lower(k, missions, confidence))


@register("mwcc-dp")
def design_mwcc_dp(problem: Problem) -> Design:
    """Unconstrained, Lagrangian and LP-optimal grid policies with their cost and MWPS."""
    t: dict[str, float] = {}
    if problem.initial_state is not None:
        from umpc_cli.core.initial_state import MWCC_DP_NEEDS_POINT

        raise BadInputError(f"simulation.x0: {MWCC_DP_NEEDS_POINT}")
    eps = _opt(problem, "mission", "risk", None)
    if eps is None or not 0.0 <= float(eps) <= 1.0:
        raise BadInputError("controller.mission.risk: the risk bound ε ∈ [0, 1] is required")
    alpha = 1.0 - float(eps)
    s = time.perf_counter()
    model = build_model(problem)
    t["grid_and_transitions"] = time.perf_counter() - s
    g, K, c, N = model.grid, model.kernel, model.cost, model.N

    s = time.perf_counter()
    act, a0, _, _ = unconstrained_dp(K, c, N)
    unc = GridPolicy.deterministic(act, a0, act, K.n_u, "unconstrained")
    v_unc = evaluate_policy(K, g.safe, c, unc)
    t["unconstrained_dp"] = time.perf_counter() - s

    s = time.perf_counter()
    lm = LagrangianModel(K, g.safe, c, N, act, v_unc.C_failed)
    v_safest = safest(lm)
    mode = str(_opt(problem, "grid", "lp", "auto"))
    if mode not in ("auto", "always", "never"):
        raise BadInputError(f"controller.grid.lp: expected auto, always or never, got {mode!r}")
    max_lp = int(_opt(problem, "grid", "lp_max_variables", _LP_MAX_VARIABLES))
    n_lp = K.n_u * (1 + (N - 1) * int(g.safe.sum()))
    r = int(_opt(problem, "grid", "refine", 3 if problem.n == 1 else 2))
    fine = build_model(problem, refine=r, kernel=False) if r > 1 else None
    t["lagrangian_and_lp"] = time.perf_counter() - s

    seen: list = []  # the Lagrangian passes, shared by the two levels of the ε′ search

    def optimize(a: float) -> _Solved:
        return _optimize(model, fine, lm, unc, act, v_unc, a, mode, n_lp, max_lp, seen)

    s = time.perf_counter()
    at_eps = optimize(alpha)  # the optimum at ε: its cost, and how much it loses off-grid
    err = _errors(model)
    loss = (at_eps.vals["lp"].mwps - at_eps.refined["lp"]) if at_eps.refined else \
        err["mwps_bound"]
    M = int(_opt(problem, "grid", "check_missions", 20_000))
    conf = float(_opt(problem, "grid", "check_confidence", 0.99))
    if M < 1 or not 0.0 < conf < 1.0:
        raise BadInputError("controller.grid.check_missions must be ≥ 1 and check_confidence "
                            "in (0, 1)")
    room = headroom(float(eps), M, conf)
    eps_d = max(design_risk(float(eps), loss, room), 0.0)
    solved = optimize(1.0 - eps_d)  # the claimed policy, designed at ε′
    t["design_margin"] = time.perf_counter() - s
    lag, lp, skip, lp_is_mixture = solved.lag, solved.lp, solved.skip, solved.mixture
    pols, vals, refined = solved.pols, solved.vals, solved.refined
    if refined:
        err["refine_factor"] = float(r)
        err["mwps_refinement_change"] = float(max(abs(refined[k] - vals[k].mwps)
                                                  for k in ("lp", "lagrangian", "unconstrained")))
    mwps_err = err.get("mwps_refinement_change", err["mwps_bound"])
    max_leak = float(_opt(problem, "grid", "max_leak", 1e-3))
    max_err = float(_opt(problem, "grid", "max_error", max(0.1 * float(eps), 1e-4)))
    data = {"grid": g, "inputs": model.inputs, "policies": pols, "values": vals,
            "p_up": lag.p_up, "policy": "mixture" if lp_is_mixture else "lp",
            "x0": model.x0, "N": N, "S": problem.X}
    s = time.perf_counter()
    mc_seed = check_seed(problem.seed)
    mc = _monte_carlo(Design("mwcc-dp", problem, None, model.P, None, data=data), M, mc_seed,
                      conf)
    t["monte_carlo_check"] = time.perf_counter() - s
    # both policies' costs evaluated exactly by (6.5) on the grid chain (not HiGHS's LP value,
    # which the extracted policy may exceed by its rounding): the check passes on gap ≥ 0
    gap = vals["lagrangian"].cost - vals["lp"].cost
    checks = [
        Check("n ≤ 2 (grid DP)", True, float(problem.n), f"{problem.n} state(s) on a grid"),
        Check("grid covers 𝕊", bool(g.safe.any()), float(g.margin.min()),
              f"grid box {g.lower.round(6).tolist()}..{g.upper.round(6).tolist()} = 𝕊 + margin "
              f"{g.margin.round(6).tolist()}; "
              + ("𝕊's faces are cell faces" if not g.straddle.any()
                 else f"{int(g.straddle.sum())} cells straddle ∂𝕊"), "controller.grid.margin"),
        Check("discretization: mass leaving the grid", err["leave_grid_max"] <= max_leak,
              err["leave_grid_max"], f"max over safe (state, input) pairs; limit {max_leak:g} "
              f"(mean {err['leave_grid_mean']:.3g})", "controller.grid.margin"),
        Check("MWPS ≥ 1 − ε′ feasible", v_safest.mwps >= 1.0 - eps_d, v_safest.mwps,
              f"largest MWPS on the grid from x0 vs 1 − ε′ = {1 - eps_d:g} (design margin "
              f"ε − ε′ = {float(eps) - eps_d:.3g})", "controller.mission.risk"),
        Check("LP optimal", lp.status.value == "optimal", lp.cost,
              ("constraint slack at λ = 0: the unconstrained optimum is the LP optimum"
               if lag.slack else f"LP not solved ({n_lp} variables > {max_lp} or grid.lp = "
               "never): the Lagrangian mixture, optimal by strong duality, stands in")
              if skip else
              f"occupation-measure LP, {lp.size['variables']} variables, HiGHS "
              f"{lp.solve_time_s:.3g} s"),
        Check("LP policy MWPS ≥ 1 − ε on the grid", vals["lp"].mwps >= alpha,
              vals["lp"].mwps, f"designed at ε′ = {eps_d:.6g} < ε = {float(eps):g}; margin "
              f"{vals['lp'].mwps - alpha:.3g}", "controller.mission.risk"),
        Check(f"LP policy MWPS ≥ 1 − ε on a ×{r} finer grid", bool(refined)
              and refined["lp"] >= alpha, refined.get("lp"),
              (f"refined MWPS {refined['lp']:.6g}, margin {refined['lp'] - alpha:.3g}"
               if refined else "controller.grid.refine = 0: not checked"),
              "controller.grid.refine"),
        Check("LP policy MWPS ≥ 1 − ε in continuous state (Monte Carlo)", mc.lower >= alpha,
              mc.lower, f"one-sided Clopper–Pearson lower bound at {conf:g} over {M} missions "
              f"of the continuous system ({mc.k} safe, seed {mc_seed}, apart from every "
              f"mission seed); margin {mc.lower - alpha:.3g}", "controller.grid.check_missions"),
        Check("MWPS discretization error", mwps_err <= max_err, mwps_err,
              f"change of the policies' MWPS on a ×{r} finer grid; limit {max_err:g}; rigorous "
              f"bound (N−1)·TV = {err['mwps_bound']:.3g}", "controller.grid.states"),
        Check("LP cost ≤ Lagrangian cost", gap >= 0.0, gap,
              f"cost of the feasible Lagrangian policy minus that of the LP policy, both "
              f"evaluated on the grid chain (LP value {lp.cost:.8g}); must be ≥ 0"),
    ]
    dp = {
        "grid": {"states": list(g.shape), "inputs": list(model.inputs.shape),
                 "h": g.h.tolist(), "margin": g.margin.tolist(), "safe_cells": int(g.safe.sum())},
        "horizon": N, "risk": float(eps), "design_risk": eps_d,
        "margin": {"loss_off_grid": float(loss), "headroom": room, "check_missions": M,
                   "check_confidence": conf, "check_seed": mc_seed,
                   "monte_carlo": {"missions": M, "successes": mc.k, "lower_bound": mc.lower,
                                   "estimate": mc.k / M}},
        "at_risk": {"cost": at_eps.vals["lp"].cost, "mwps": at_eps.vals["lp"].mwps,
                    "refined_mwps": at_eps.refined.get("lp"),
                    "note": "the LP optimum at ε itself (not claimed: it may miss 1 − ε off "
                            "the grid); the policies above are designed at ε′"},
        "discretization_error": err,
        "transitions": {"nnz": K.nnz, "megabytes": K.megabytes},
        "policies": {
            "lp": {"cost": vals["lp"].cost, "mwps": vals["lp"].mwps, "lp_value": lp.cost,
                   "source": "mixture" if lp_is_mixture else
                   ("unconstrained (slack)" if skip else "occupation LP"),
                   "lambda": lp.lam, "randomized_pairs": lp.policy.randomized_pairs()},
            "lagrangian": {"cost": vals["lagrangian"].cost, "mwps": vals["lagrangian"].mwps,
                           "lambda": lag.lam, "dp_passes": lag.passes},
            "unconstrained": {"cost": vals["unconstrained"].cost,
                              "mwps": vals["unconstrained"].mwps},
            "mixture": {"cost": lag.mixture_cost, "mwps": lag.mixture_mwps, "p_up": lag.p_up,
                        "lambda_low": lag.low.lam if lag.low else 0.0,
                        "lambda_up": lag.up.lam, "dual_bound": lag.lower_bound},
            "safest": {"cost": v_safest.cost, "mwps": v_safest.mwps},
        },
        "refined": refined,
        "duality_gap": gap,
        "lp_size": lp.size,
    }
    dp["tables"] = {"states": g.points, "inputs": model.inputs.points,
                    **{k: policy_table(pol) for k, pol in pols.items()}}
    return Design("mwcc-dp", problem, None, model.P, None, checks=checks,
                  qp_size={"variables": 0, "equalities": 0, "inequalities": 0},
                  timings_s=t, info={"dp": dp, "mwps_guarantee": {
                      "mwps": alpha, "confidence": conf,
                      "statement": f"the LP policy, designed at ε′ = {eps_d:.6g}, has MWPS ≥ "
                      f"1 − ε′ on the grid chain (exact LP) and passed 1 − ε = {alpha:g} on a "
                      f"×{r} finer grid and by {M} Monte Carlo missions of the continuous "
                      f"system (one-sided bound at {conf:g})"
                      + _PER_MISSION_SENTENCE * (problem.reference is not None)}},
                  data=_with_target(problem, data, checks))


_PER_MISSION_SENTENCE = ("; the setpoint r is fixed for the mission: the stage cost is "
                         "measured from the admissible steady state closest to r, computed "
                         "once, and the mission-wide safe event is the same as without it")


def _with_target(problem: Problem, data: dict, checks: list) -> dict:
    """``data["tracking"]``: the per-mission target (simulation.json's tracking block)."""
    if problem.reference is None:
        return data
    from umpc_cli.core.synthesis.tracking import fixed_target

    ft = fixed_target(problem)
    checks.extend(ft.checks)
    return {**data, "tracking": ft}
