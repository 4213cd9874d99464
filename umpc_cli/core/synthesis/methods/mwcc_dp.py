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
thresholds of the discretization checks. ``controller.mission``: ``length``, ``risk`` = ε.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from umpc_cli.core.problem import Problem
from umpc_cli.core.solvers.status import SolveStatus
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
from umpc_cli.core.synthesis.mwcc_dp.occupation_lp import OccupationLPResult, solve_occupation_lp
from umpc_cli.core.synthesis.mwcc_dp.transitions import (
    Kernel,
    NoiseModel,
    build_kernel,
    noise_model,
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
    kernel: Kernel
    cost: StageCost
    N: int
    x0: np.ndarray
    P: np.ndarray
    A: np.ndarray


def _opt(problem: Problem, group: str, key: str, default: Any) -> Any:
    g = problem.options.get(group) or {}
    v = g.get(key) if isinstance(g, dict) else None
    return default if v is None else v


def build_model(problem: Problem, states: Any = None, *, refine: int = 1) -> GridModel:
    """Grid, kernel and costs from the problem and its ``grid``/``mission`` options."""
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
    kernel = build_kernel(grid, inputs, problem.A, problem.B, noise, x0)
    P = problem.P if problem.P is not None else dlqr(problem.A, problem.B, problem.Q,
                                                    problem.R, problem.tolerances).P
    N = int(_opt(problem, "mission", "length", problem.N))
    if N < 1:
        raise BadInputError("controller.mission.length: must be ≥ 1")
    cost = quadratic_cost(grid, inputs, x0, problem.Q, problem.R, P, problem.x_ref)
    return GridModel(grid, inputs, noise, kernel, cost, N, x0, P, problem.A)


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


@register("mwcc-dp")
def design_mwcc_dp(problem: Problem) -> Design:
    """Unconstrained, Lagrangian and LP-optimal grid policies with their cost and MWPS."""
    t: dict[str, float] = {}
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
    lag = solve_lagrangian(lm, alpha)
    t["lagrangian"] = time.perf_counter() - s

    s = time.perf_counter()
    mode = str(_opt(problem, "grid", "lp", "auto"))
    if mode not in ("auto", "always", "never"):
        raise BadInputError(f"controller.grid.lp: expected auto, always or never, got {mode!r}")
    n_lp = K.n_u * (1 + (N - 1) * int(g.safe.sum()))
    max_lp = int(_opt(problem, "grid", "lp_max_variables", _LP_MAX_VARIABLES))
    skip = mode == "never" or (mode == "auto" and (lag.slack or n_lp > max_lp))
    if skip:  # slack: the unconstrained optimum is optimal; never: the optimal mixture stands in
        pi = replace(unc if lag.slack else lag.up.policy, name="lp")
        lp = OccupationLPResult(SolveStatus.OPTIMAL, lag.mixture_cost, lag.mixture_mwps,
                                0.0 if lag.slack else lag.lam, pi,
                                {"variables": 0, "skipped": 1}, 0.0)
    else:
        lp = solve_occupation_lp(K, g.safe, c, N, alpha, v_unc.C_failed, act, lag.up.policy)
    t["lp"] = time.perf_counter() - s

    s = time.perf_counter()
    pols = {"lp": lp.policy, "lagrangian": lag.up.policy, "unconstrained": unc}
    if lag.low is not None:
        pols["mixture_low"] = lag.low.policy
    vals: dict[str, PolicyValue] = {k: evaluate_policy(K, g.safe, c, p) for k, p in pols.items()}
    lp_is_mixture = skip and not lag.slack
    if lp_is_mixture:  # report the mixture (cost = LP optimum by duality) under "lp"
        vals["lp"] = replace(vals["lp"], cost=lag.mixture_cost, mwps=lag.mixture_mwps)
    t["evaluation"] = time.perf_counter() - s

    err = _errors(model)
    s = time.perf_counter()
    r = int(_opt(problem, "grid", "refine", 3 if problem.n == 1 else 2))
    refined: dict[str, float] = {}
    if r > 1:
        fine = build_model(problem, refine=r)
        for k in pols:
            if k == "lp" and lp_is_mixture:
                continue
            pv = evaluate_policy(fine.kernel, fine.grid.safe, fine.cost,
                                 refine_policy(pols[k], g, fine.grid))
            refined[k], refined[k + "_cost"] = pv.mwps, pv.cost
        if lp_is_mixture:
            for q in ("", "_cost"):
                refined["lp" + q] = (lag.p_up * refined["lagrangian" + q]
                                     + (1 - lag.p_up) * refined["mixture_low" + q])
        err["refine_factor"] = float(r)
        err["mwps_refinement_change"] = float(max(abs(refined[k] - vals[k].mwps)
                                                  for k in ("lp", "lagrangian", "unconstrained")))
    t["refinement"] = time.perf_counter() - s
    mwps_err = err.get("mwps_refinement_change", err["mwps_bound"])
    max_leak = float(_opt(problem, "grid", "max_leak", 1e-3))
    max_err = float(_opt(problem, "grid", "max_error", max(0.1 * float(eps), 1e-4)))

    gap = vals["lagrangian"].cost - lp.cost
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
        Check("MWPS ≥ 1 − ε feasible", v_safest.mwps >= alpha, v_safest.mwps,
              f"largest MWPS on the grid from x0 vs 1 − ε = {alpha:g}", "controller.mission.risk"),
        Check("LP optimal", lp.status.value == "optimal", lp.cost,
              ("constraint slack at λ = 0: the unconstrained optimum is the LP optimum"
               if lag.slack else f"LP not solved ({n_lp} variables > {max_lp} or grid.lp = "
               "never): the Lagrangian mixture, optimal by strong duality, stands in")
              if skip else
              f"occupation-measure LP, {lp.size['variables']} variables, HiGHS "
              f"{lp.solve_time_s:.3g} s"),
        Check("LP policy MWPS ≥ 1 − ε", vals["lp"].mwps >= alpha - 1e-6, vals["lp"].mwps,
              f"on the grid; discretization error of the MWPS ≈ {mwps_err:.3g}"
              + (f" (refined ×{r}: {refined['lp']:.6g})" if refined else ""),
              "controller.mission.risk"),
        Check("MWPS discretization error", mwps_err <= max_err, mwps_err,
              f"change of the policies' MWPS on a ×{r} finer grid; limit {max_err:g}; rigorous "
              f"bound (N−1)·TV = {err['mwps_bound']:.3g}", "controller.grid.states"),
        Check("LP cost ≤ Lagrangian cost", gap >= -1e-6 * (1 + abs(lp.cost)), gap,
              "duality gap of the feasible Lagrangian policy to the LP optimum"),
    ]
    dp = {
        "grid": {"states": list(g.shape), "inputs": list(model.inputs.shape),
                 "h": g.h.tolist(), "margin": g.margin.tolist(), "safe_cells": int(g.safe.sum())},
        "horizon": N, "risk": float(eps),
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
    data = {"grid": g, "inputs": model.inputs, "policies": pols, "values": vals,
            "p_up": lag.p_up, "policy": "mixture" if lp_is_mixture else "lp",
            "x0": model.x0, "N": N, "S": problem.X}
    return Design("mwcc-dp", problem, None, model.P, None, checks=checks,
                  qp_size={"variables": 0, "equalities": 0, "inequalities": 0},
                  timings_s=t, info={"dp": dp}, data=data)
