"""Monte Carlo summaries: violation rates with exact intervals, chance-constraint
verdicts, set entry steps, closed-loop cost, solver statistics."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from umpc_cli.core.simulation.closed_loop import ClosedLoopResult
from umpc_cli.core.solvers.status import STATUS_LEGEND, SolveStatus
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification.stats import clopper_pearson, clopper_pearson_vec

VIOLATION_TOL = 1e-7


@dataclass(frozen=True, eq=False)
class SimulationSummary:
    """Everything ``simulation.json`` reports (besides the header)."""

    runs: int
    steps: int
    seed: int
    x0: np.ndarray
    state_violation_rate: np.ndarray  # steps 1..T
    input_violation_rate: np.ndarray  # steps 0..T-1
    state_interval: tuple[np.ndarray, np.ndarray]
    input_interval: tuple[np.ndarray, np.ndarray]
    mission_success_rate: float
    mean_cost: float
    mean_value: np.ndarray  # averaged online value per step (thesis Fig. 3.3)
    entry_step: dict[str, int | None]
    entry_fraction: dict[str, list[float]]
    solver: dict[str, Any]
    chance: dict[str, Any] = field(default_factory=dict)
    closed_loop_checks: list[dict[str, Any]] = field(default_factory=list)


def violations(P, X: np.ndarray, tol: float = VIOLATION_TOL) -> np.ndarray:  # noqa: ANN001
    """Boolean array: the points X (…, dim) outside the polytope P by more than tol."""
    if P is None:
        return np.zeros(X.shape[:-1], dtype=bool)
    return np.max(X @ P.A.T - P.b, axis=-1) > tol


def entry_steps(sets: dict, x: np.ndarray, tol: float = 1e-9) -> tuple[dict, dict]:
    """Per set: the first step by which every run had entered it (None if some never did),
    and the fraction of runs inside at each step."""
    steps, fractions = {}, {}
    for name, S in sets.items():
        if S.dim != x.shape[-1]:
            continue
        inside = np.max(x @ S.A.T - S.b, axis=-1) <= tol  # (R, T+1)
        fractions[name] = inside.mean(axis=0).tolist()
        ever = inside.any(axis=1)
        first = np.where(ever, inside.argmax(axis=1), -1)
        steps[name] = int(first.max()) if ever.all() else None
    return steps, fractions


def stage_costs(design: Design, res: ClosedLoopResult) -> np.ndarray:
    """``ℓ(x_k, u_k) = (x−x_ref)ᵀQ(x−x_ref) + uᵀRu`` per run and step."""
    p = design.problem
    dx = res.x[:, :-1] - (p.x_ref if p.x_ref is not None else 0.0)
    return (np.einsum("rti,ij,rtj->rt", dx, p.Q, dx)
            + np.einsum("rti,ij,rtj->rt", res.u, p.R, res.u))


def solver_stats(res: ClosedLoopResult, controller_stats: dict | None) -> dict[str, Any]:
    """``{status_counts, fallbacks, solve_time_s: {median, p95, max}}`` + the legend."""
    codes, counts = np.unique(res.status, return_counts=True)
    t = res.solve_time_s.ravel()
    out: dict[str, Any] = {
        "status_counts": {STATUS_LEGEND[int(c)]: int(n)
                          for c, n in zip(codes, counts, strict=True)},
        "fallbacks": int(res.fallbacks),
        "solve_time_s": {"median": float(np.median(t)), "p95": float(np.percentile(t, 95)),
                         "max": float(t.max())},
        "status_legend": {str(k): v for k, v in STATUS_LEGEND.items()},
    }
    if controller_stats:
        out["controller"] = controller_stats
    return out


def chance_verdicts(rates: np.ndarray, lo: np.ndarray, hi: np.ndarray, risk: float | None,
                    runs: int, confidence: float) -> dict[str, Any] | None:
    """Per-step verdict for a chance constraint ``P(violation) ≤ risk``: a failure when the
    lower end of the exact interval is above ``risk``."""
    if risk is None:
        return None
    failed = np.flatnonzero(lo > risk)
    return {
        "risk": float(risk), "confidence": confidence,
        "met": bool(failed.size == 0),
        "failed_steps": failed.tolist(),
        "max_rate": float(rates.max(initial=0.0)),
        "max_upper": float(hi.max(initial=0.0)),
    }


def cost_decrease_check(design: Design, res: ClosedLoopResult, tol: float = 1e-6
                        ) -> dict[str, Any] | None:
    """(3.39): ``V(x_{k+1}) ≤ V(x_k) − (z₀ᵀQz₀ + v₀ᵀRv₀)`` along every trajectory."""
    if res.z is None or not np.isfinite(res.value).any():
        return None
    p = design.problem
    V = res.value
    z0 = res.z
    v0 = res.u - (res.x[:, :-1] - z0) @ design.K.T
    dec = np.einsum("rti,ij,rtj->rt", z0, p.Q, z0) + np.einsum("rti,ij,rtj->rt", v0, p.R, v0)
    lhs = V[:, 1:] - V[:, :-1] + dec[:, :-1]
    scale = 1.0 + np.abs(V[:, :-1])
    ok = np.isfinite(lhs)
    worst = float(np.max(np.where(ok, lhs / scale, -np.inf))) if ok.any() else 0.0
    return {"name": "cost decrease (3.39) along every trajectory",
            "ok": bool(worst <= tol), "value": worst,
            "detail": f"max_k [V(x_k+1) − V(x_k) + ‖z₀‖²_Q + ‖v₀‖²_R]/(1+V) = {worst:.3g}"}


def summarize(design: Design, res: ClosedLoopResult, *, seed: int, x0: np.ndarray,
              controller_stats: dict | None = None, confidence: float = 0.99
              ) -> SimulationSummary:
    """Summary of one Monte Carlo run of ``design``."""
    p = design.problem
    R, T = res.u.shape[:2]
    sv = violations(p.X, res.x[:, 1:])
    uv = violations(p.U, res.u)
    ks, ku = sv.sum(axis=0), uv.sum(axis=0)
    s_lo, s_hi = clopper_pearson_vec(ks, R, confidence)
    u_lo, u_hi = clopper_pearson_vec(ku, R, confidence)
    steps, fractions = entry_steps(design.sets, res.x)
    costs = stage_costs(design, res)
    chance = {}
    risks = p.options.get("chance") or {}
    if risks:
        chance["state"] = chance_verdicts(ks / R, s_lo, s_hi, risks.get("state_risk"), R,
                                          confidence)
        chance["input"] = chance_verdicts(ku / R, u_lo, u_hi, risks.get("input_risk"), R,
                                          confidence)
        chance = {k: v for k, v in chance.items() if v is not None}
    mission = ~sv.any(axis=1)
    mi = clopper_pearson(int(mission.sum()), R, confidence)
    checks = []
    if design.method == "tube-tvcs":
        c = cost_decrease_check(design, res)
        if c is not None:
            checks.append(c)
    solved = res.status == SolveStatus.OPTIMAL.code
    count = solved.sum(axis=0)
    total = np.where(solved, res.value, 0.0).sum(axis=0)
    mean_value = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return SimulationSummary(
        runs=R, steps=T, seed=seed, x0=np.asarray(x0),
        state_violation_rate=ks / R, input_violation_rate=ku / R,
        state_interval=(s_lo, s_hi), input_interval=(u_lo, u_hi),
        mission_success_rate=float(mission.mean()),
        mean_cost=float(costs.sum(axis=1).mean()),
        mean_value=mean_value,
        entry_step=steps, entry_fraction=fractions,
        solver=solver_stats(res, controller_stats),
        chance=dict(chance, mission={"successes": int(mission.sum()), "lower": mi.lower,
                                     "upper": mi.upper, "confidence": confidence}),
        closed_loop_checks=checks,
    )
