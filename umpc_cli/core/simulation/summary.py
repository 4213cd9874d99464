"""Monte Carlo summaries: violation rates with exact intervals, chance-constraint
verdicts, set entry steps, closed-loop cost, solver statistics."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from umpc_cli.core.initial_state import InitialState, is_point
from umpc_cli.core.problem import Problem
from umpc_cli.core.simulation.closed_loop import ClosedLoopResult
from umpc_cli.core.status import STATUS_LEGEND, SolveStatus
from umpc_cli.core.synthesis.common import ASSUMES_W
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification.stats import clopper_pearson, clopper_pearson_vec

VIOLATION_TOL = 0.0
"""A point counts as a violation when it is outside its constraint set by any amount (as
``verify-mwps`` counts a mission failed): applied inputs are put on a box U's bound when
they exceed it by rounding only (:func:`~umpc_cli.core.controllers.base.applied_input`);
a tolerance here would count a state 1e-8 outside as safe."""


@dataclass(frozen=True, eq=False)
class SimulationSummary:
    """Everything ``simulation.json`` reports (besides the header)."""

    runs: int
    steps: int
    seed: int
    x0: np.ndarray | InitialState  # a point, or the law each run drew its x₀ from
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
    max_excess: dict[str, float | None] = field(default_factory=dict)
    mixed_violation_rate: np.ndarray | None = None  # steps 0..T-1 (None: no mixed rows)
    mixed_interval: tuple[np.ndarray, np.ndarray] | None = None
    output_violation_rate: np.ndarray | None = None  # steps 0..T-1 (None: no output set)
    output_interval: tuple[np.ndarray, np.ndarray] | None = None
    input_rate_violation_rate: np.ndarray | None = None  # steps 0..T-1 (None: no rate set)
    input_rate_interval: tuple[np.ndarray, np.ndarray] | None = None
    disturbance_outside: dict[str, Any] | None = None  # methods that assume w ∈ W
    tracking: dict[str, Any] | None = None  # setpoint tracking (core/simulation/tracking.py)
    estimation: dict[str, Any] | None = None  # output feedback: e = x − x̂ (estimation_doc)


def violations(P, X: np.ndarray, tol: float = VIOLATION_TOL) -> np.ndarray:  # noqa: ANN001
    """Boolean array: the points X (…, dim) outside the polytope P by more than tol."""
    if P is None:
        return np.zeros(X.shape[:-1], dtype=bool)
    return np.max(X @ P.A.T - P.b, axis=-1) > tol


def max_excess(P, X: np.ndarray) -> float | None:  # noqa: ANN001
    """The largest amount by which a point of X (…, dim) lies outside the polytope P,
    ``max (A x − b)`` over points and rows, floored at 0 (0: none outside; None: no P).
    Beside a violation rate it tells a real violation from one of rounding (~1e-15)."""
    if P is None:
        return None
    if X.size == 0:
        return 0.0
    return max(0.0, float(np.max(X @ P.A.T - P.b)))


def mixed_excess(mixed: tuple[np.ndarray, np.ndarray, np.ndarray] | None, x: np.ndarray,
                 u: np.ndarray) -> np.ndarray | None:
    """``max_i (c_iᵀx_k + d_iᵀu_k − b_i)`` per run and step k = 0..T−1 of the rows of
    ``constraints.mixed`` or of ``constraints.output`` lowered (imposed on every pair
    (x_k, u_k) as in (3.3)); ``None`` without such rows. Rows with ``b_i = +∞`` never bind."""
    if mixed is None:
        return None
    C, D, b = mixed
    finite = np.isfinite(b)
    if not finite.any():
        return None
    C, D, b = C[finite], D[finite], b[finite]
    return np.max(x[:, :-1] @ C.T + u @ D.T - b, axis=-1)


OUTSIDE_TOL = 1e-9
"""Relative slack of the w ∈ W test: a uniform or vertex draw lies in W exactly, and one
mapped back through E (w = E d) by rounding only."""


def disturbances_outside(p: Problem, w: np.ndarray) -> np.ndarray | None:
    """Boolean (runs, steps): the applied w_k outside W (with ``w = E d``: d = E⁺w outside D,
    E of full column rank); ``None`` where membership cannot be decided (no W, a rank-
    deficient E, a set without a membership test)."""
    from umpc_cli.core.distributions import contains

    S = p.d_set
    if S is None:
        return None
    R, T, n = w.shape
    d = w.reshape(-1, n)
    if p.E is not None:
        if np.linalg.matrix_rank(p.E) < p.E.shape[1]:
            return None
        d = d @ np.linalg.pinv(p.E).T
    scale = 1.0 + float(np.abs(S.support(np.vstack([np.eye(S.dim), -np.eye(S.dim)]))).max())
    try:
        inside = contains(S, d, OUTSIDE_TOL * scale)
    except TypeError:
        return None
    return ~inside.reshape(R, T)


def outside_doc(p: Problem, w: np.ndarray) -> dict[str, Any] | None:
    """``{steps: [runs with w_k ∉ W per step k], runs: runs with some w_k ∉ W, draws,
    source}`` (simulation.json ``disturbance_outside``)."""
    out = disturbances_outside(p, w)
    if out is None:
        return None
    return {"steps": out.sum(axis=0).tolist(), "runs": int(out.any(axis=1).sum()),
            "draws": int(out.sum()), "source": p.disturbance_source,
            "set_probability": p.set_probability}


def entry_steps(sets: dict, x: np.ndarray, tol: float = 1e-9) -> tuple[dict, dict]:
    """Per set: the first step by which every run had entered it (None if some never did),
    and the fraction of runs inside at each step."""
    steps, fractions = {}, {}
    for name, S in sets.items():
        if S.dim != x.shape[-1]:
            continue
        inside = np.ones(x.shape[:-1], dtype=bool)  # (R, T+1), one row at a time: the
        for a, b in zip(S.A, S.b, strict=True):  # (R, T+1, rows) array is 137 MB at 10⁴×26×66
            inside &= x @ a - b <= tol
        fractions[name] = inside.mean(axis=0).tolist()
        ever = inside.any(axis=1)
        first = np.where(ever, inside.argmax(axis=1), -1)
        steps[name] = int(first.max()) if ever.all() else None
    return steps, fractions


def stage_costs(design: Design, res: ClosedLoopResult) -> np.ndarray:
    """``ℓ(x_k, u_k)`` per run and step (:func:`trajectory_stage_costs`), measured from the
    target in force at step k when the design tracks a reference."""
    return trajectory_stage_costs(design.problem, res.x, res.u, design_targets(design,
                                                                              res.u.shape[1]))


def design_targets(design: Design, T: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``(x_s(k), u_s(k))`` for k = 0..T−1 in x and u: the admissible target the design
    steers to under the setpoint in force at step k; ``None`` without a reference."""
    if "tracking" not in design.data:
        return None
    from umpc_cli.core.simulation.tracking import target_path

    return target_path(design, T)


def trajectory_stage_costs(p: Problem, x: np.ndarray, u: np.ndarray,
                           targets: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """The spec's stage cost ``ℓ(x_k, u_k) = (x−x_ref)ᵀQ(x−x_ref) + uᵀRu`` of trajectories
    ``x`` (runs × (T+1) × n) and ``u`` (runs × T × m), per run and step k = 0..T−1: one
    cost for every method, unlike each method's own value function. With ``targets``
    ``(x_s, u_s)`` (T × n, T × m: the tracking target in force at each step), it is
    measured from them, ``(x−x_s)ᵀQ(x−x_s) + (u−u_s)ᵀR(u−u_s)`` (Limon et al. 2008's
    stage cost), so a plant held at its setpoint costs 0. With a rate augmentation,
    ``+ Δu_kᵀR_delta Δu_k`` (the cost the augmented design minimizes, up to the constant
    ``u_{−1}ᵀR u_{−1}``)."""
    lift, p = p.rate, p.plant
    if targets is not None:
        dx, du_s = x[:, :-1] - targets[0][None], u - targets[1][None]
    else:
        dx, du_s = x[:, :-1] - (p.x_ref if p.x_ref is not None else 0.0), u
    ell = (np.einsum("rti,ij,rtj->rt", dx, p.Q, dx)
           + np.einsum("rti,ij,rtj->rt", du_s, p.R, du_s))
    if lift is not None:
        du = lift.du(u)
        ell = ell + np.einsum("rti,ij,rtj->rt", du, lift.R_delta, du)
    return ell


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


MISSION_METHODS = ("smpc-mwps", "mwcc-dp")
"""Methods whose state constraints are one mission-wide chance constraint (MWPS ≥ target,
judged over whole missions, chapters 6 and 7), not a per-step one."""


def group_risks(design: Design) -> dict[str, float]:
    """The risk each constraint group is held to per step: the design's ``chance`` block
    (a hard group has risk 0), else every group hard (robust and nominal methods). The
    state constraints of :data:`MISSION_METHODS` are mission-wide: no per-step risk."""
    block = design.info.get("chance")
    if block:
        return {g: (0.0 if v["kind"] == "hard" else float(v["risk"])) for g, v in block.items()}
    if design.method in MISSION_METHODS:
        return {"input": 0.0}
    return {"state": 0.0, "input": 0.0}


def mission_target(design: Design) -> float | None:
    """The MWPS the design claims: S = S₀·Πγ_k (smpc-mwps, 7.16) or 1 − mission.risk
    (mwcc-dp, 6.4); ``None`` for methods that claim none."""
    if "S" in design.info:
        return float(design.info["S"])
    risk = (design.problem.options.get("mission") or {}).get("risk")
    return None if risk is None else 1.0 - float(risk)


def mission_verdict(design: Design, successes: int, lower: float, upper: float,
                    confidence: float) -> dict[str, Any]:
    """The runs' mission successes with their exact interval; where the design claims an
    MWPS target (:func:`mission_target`), ``met`` is False when the interval's upper end is
    below it (the runs refute the claim at this confidence)."""
    out: dict[str, Any] = {"successes": successes, "lower": lower, "upper": upper,
                           "confidence": confidence}
    target = mission_target(design)
    if target is not None:
        out.update({"target": target, "met": bool(upper >= target)})
    return out


def cost_decrease_check(design: Design, res: ClosedLoopResult, tol: float = 1e-6
                        ) -> dict[str, Any] | None:
    """(3.39): ``V(x_{k+1}) ≤ V(x_k) − (z₀ᵀQz₀ + v₀ᵀRv₀)`` along every trajectory."""
    if res.z is None or not np.isfinite(res.value).any():
        return None
    if "tracking" in design.data:
        return tracking_cost_check(design, res, tol)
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


def tracking_cost_check(design: Design, res: ClosedLoopResult, tol: float = 1e-6
                        ) -> dict[str, Any]:
    """MPC for tracking (Limon et al. 2008, proof of Theorem 1): while r is constant,
    ``V(x_{k+1}) ≤ V(x_k) − ℓ(z₀ − x_s*, v₀ − u_s*) ≤ V(x_k)`` (the shifted plan with the
    same artificial steady state); checked on every step pair inside one piece of the
    schedule (the value jumps where r changes: θ_r enters the cost)."""
    V = res.value
    T = V.shape[1]
    same = np.ones(T - 1, dtype=bool)
    for step, _ in design.problem.reference.schedule:
        if 0 < step < T:
            same[step - 1] = False
    lhs = (V[:, 1:] - V[:, :-1])[:, same]
    scale = 1.0 + np.abs(V[:, :-1][:, same])
    ok = np.isfinite(lhs)
    worst = float(np.max(np.where(ok, lhs / scale, -np.inf))) if ok.any() else 0.0
    return {"name": "tracking cost non-increasing while r is constant (Limon et al. 2008)",
            "ok": bool(worst <= tol), "value": worst,
            "detail": f"max over steps inside a piece of [V(x_k+1) − V(x_k)]/(1+V) = "
                      f"{worst:.3g}"}


def error_moments_check(design: Design, res: ClosedLoopResult) -> dict[str, Any] | None:
    """Theorem 4.1: ``s_k = x_k − z_k`` follows ``s⁺ = A_K s + w``, so its mean and covariance
    obey ``μ_{k+1} = A_K μ_k + μ_w``, ``Σ_{k+1} = A_K Σ_k A_Kᵀ + Σ_w`` (s₀ = x₀ − z₀) and tend to
    the stationary ``μ_∞ = (I − A_K)⁻¹μ_w``, ``Σ_∞ = A_K Σ_∞ A_Kᵀ + Σ_w``. Compares the
    empirical means with the recursion (largest z-score over steps and coordinates)."""
    import scipy.linalg as sla

    p = design.problem
    if p.output_feedback is not None:
        return stacked_moments_check(design, res)
    d = p.distribution
    if res.z is None or d is None or d.mean is None or d.cov is None or design.K is None:
        return None
    A_K = p.A + p.B @ design.K
    S = res.x[:, :-1] - res.z  # (R, T, n)
    if not np.all(np.isfinite(S)):
        return None
    R, T, n = S.shape
    mu, Sig = S[:, 0].mean(axis=0), np.zeros((n, n))
    worst = 0.0
    for k in range(1, T):
        mu = A_K @ mu + d.mean
        Sig = A_K @ Sig @ A_K.T + d.cov
        se = np.sqrt(np.maximum(np.diag(Sig), 1e-300) / R)
        worst = max(worst, float(np.max(np.abs(S[:, k].mean(axis=0) - mu) / se)))
    mu_inf = np.linalg.solve(np.eye(n) - A_K, d.mean)
    Sig_inf = sla.solve_discrete_lyapunov(A_K, d.cov)
    emp = np.cov(S[:, -1].T).reshape(n, n)
    return {"name": "error s_k = x_k − z_k follows its mean/covariance recursion (Theorem 4.1)",
            "ok": bool(worst <= 5.0), "value": worst,
            "detail": f"largest z-score of the empirical mean over steps = {worst:.2f}; "
                      f"stationary mean {np.round(mu_inf, 6).tolist()}, stationary std "
                      f"{np.round(np.sqrt(np.diag(Sig_inf)), 6).tolist()}, empirical std at the "
                      f"last step {np.round(np.sqrt(np.diag(emp)), 6).tolist()}"}


def stacked_moments_check(design: Design, res: ClosedLoopResult) -> dict[str, Any] | None:
    """Output feedback (smpc-ppi): ``x_k − z_k = M_x ξ_k`` with ``ξ⁺ = Φ ξ + Γ ω``
    (:class:`~umpc_cli.core.output_feedback.StackedError`, ξ₀ = 0), so the mean and the
    covariance of the true-state error obey ``μ_{k+1} = Φ μ_k + Γ μ_ω``,
    ``Σ_{k+1} = Φ Σ_k Φᵀ + Γ Σ_ω Γᵀ``. Compares the empirical mean of x − z at every step
    and its variance per coordinate at the last step with them (z-scores, the variance's
    from the empirical spread of the squared deviations); the laws' own moments."""
    import scipy.linalg as sla

    from umpc_cli.core.output_feedback import noise_source, stacked_error

    lift = design.problem.output_feedback
    base = lift.base
    d, (v, _) = base.d_distribution, noise_source(base)
    laws = [d] if base.measurement.exact else [d, v]
    if res.z is None or design.K is None or any(
            law is None or law.mean is None or law.cov is None for law in laws):
        return None
    S = stacked_error(base, design.K, lift.L)
    mu_w = np.concatenate([np.atleast_1d(law.mean) for law in laws])
    Q = S.Gamma @ sla.block_diag(*(np.atleast_2d(law.cov) for law in laws)) @ S.Gamma.T
    D = res.x[:, :-1] - res.z  # (R, T, n)
    if not np.all(np.isfinite(D)):
        return None
    R, T, n = D.shape
    mu, Sig = np.zeros(S.Phi.shape[0]), np.zeros_like(S.Phi)
    worst = 0.0
    for k in range(1, T):
        mu = S.Phi @ mu + S.Gamma @ mu_w
        Sig = S.Phi @ Sig @ S.Phi.T + Q
        var = np.diag(S.M_x @ Sig @ S.M_x.T)
        se = np.sqrt(np.maximum(var, 1e-300) / R)
        worst = max(worst, float(np.max(np.abs(D[:, k].mean(axis=0) - S.M_x @ mu) / se)))
    name = ("error x_k − z_k = e_k + ŝ_k follows the recursion of the stacked ξ = (e, ŝ), "
            "e = x − x̂, ŝ = x̂ − z (Theorem 4.1, output feedback)")
    if T < 2 or R < 2:  # no step after ξ₀ = 0, or one run: no spread to test the variance by
        return {"name": name, "ok": bool(worst <= 5.0), "value": worst,
                "detail": f"largest z-score of the empirical mean over steps = {worst:.2f}; "
                          f"the variance is not tested ({R} run(s), {T} step(s))"}
    dev2 = (D[:, -1] - S.M_x @ mu) ** 2
    z_var = np.abs(dev2.mean(axis=0) - var) / np.maximum(dev2.std(axis=0) / np.sqrt(R),
                                                         1e-300)
    worst_var = float(z_var.max())
    return {"name": name,
            "ok": bool(worst <= 5.0 and worst_var <= 5.0), "value": max(worst, worst_var),
            "detail": f"largest z-score of the empirical mean over steps = {worst:.2f}, of "
                      f"the variance at the last step = {worst_var:.2f}; predicted std "
                      f"{np.round(np.sqrt(var), 6).tolist()}, empirical std "
                      f"{np.round(np.sqrt(dev2.mean(axis=0)), 6).tolist()}"}


CLOSED_LOOP_CHECKS = {
    "tube-tvcs": (cost_decrease_check,),  # Proposition 3.3
    "smpc-ppi": (error_moments_check,),  # Theorem 4.1
}


TRUE_STATE_CHECKS = (error_moments_check,)
"""Closed-loop checks on the true x (Theorem 4.1's x − z; with output feedback
x − z = [I I]ξ), not on the estimate the method's sets are drawn for."""


def summarize(design: Design, res: ClosedLoopResult, *, seed: int,
              x0: np.ndarray | InitialState,
              controller_stats: dict | None = None, confidence: float = 0.99,
              user_plant: bool = False) -> SimulationSummary:
    """Summary of one Monte Carlo run of ``design``. ``user_plant``: the runs simulated a
    plant of the user's own, so the closed-loop checks — properties of the model's closed
    loop (the cost decrease (3.39), Theorem 4.1's error recursion) — are not claims."""
    lift, p = design.problem.rate, design.problem.plant  # counted in x and u
    R, T = res.u.shape[:2]
    sv = violations(p.X, res.x[:, 1:])
    uv = violations(p.U, res.u)
    row_ex = {g: e for g, e in (("mixed", mixed_excess(p.mixed, res.x, res.u)),
                                ("output", mixed_excess(p.output_rows(), res.x, res.u)))
              if e is not None}
    xi_res = res
    if lift is not None:  # Δu_k ∈ Δ (k = 0..T−1, u_{−1} = u_prev); sets and checks on ξ
        if lift.Delta is not None:
            row_ex["input_rate"] = lift.rate_excess(res.u)
        xi_res = replace(res, x=lift.xi(res.x, res.u), u=lift.du(res.u))
    if res.xhat is not None:  # output feedback: the method's sets and checks are on x̂
        xi_res = replace(res, x=res.xhat)
    ks, ku = sv.sum(axis=0), uv.sum(axis=0)
    s_lo, s_hi = clopper_pearson_vec(ks, R, confidence)
    u_lo, u_hi = clopper_pearson_vec(ku, R, confidence)
    steps, fractions = entry_steps({k: S for k, S in design.sets.items() if k != "E"},
                                   xi_res.x)
    costs = stage_costs(design, res)
    risks = group_risks(design)
    chance = {}
    for group, present, k, lo, hi in (("state", p.X is not None, ks, s_lo, s_hi),
                                      ("input", p.U is not None, ku, u_lo, u_hi)):
        if present and group in risks:
            chance[group] = chance_verdicts(k / R, lo, hi, risks[group], R, confidence)
    rates: dict[str, tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]] = {}
    unsafe = sv.any(axis=1)
    for group, ex in row_ex.items():  # rows of C x + D u ≤ b: hard, as in (3.3)
        bad = ex > VIOLATION_TOL
        km = bad.sum(axis=0)
        rates[group] = (km / R, clopper_pearson_vec(km, R, confidence))
        chance[group] = chance_verdicts(km / R, *rates[group][1], 0.0, R, confidence)
        unsafe = unsafe | bad.any(axis=1)
    mission = ~unsafe
    mi = clopper_pearson(int(mission.sum()), R, confidence)
    checks = []
    for check in () if user_plant else CLOSED_LOOP_CHECKS.get(design.method, ()):
        c = check(design, res if check in TRUE_STATE_CHECKS else xi_res)
        if c is not None:
            checks.append(c)
    solved = res.status == SolveStatus.OPTIMAL.code
    count = solved.sum(axis=0)
    total = np.where(solved, res.value, 0.0).sum(axis=0)
    mean_value = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    return SimulationSummary(
        runs=R, steps=T, seed=seed,
        x0=(np.asarray(x0)[:p.n] if lift is not None else np.asarray(x0)) if is_point(x0) else x0,
        state_violation_rate=ks / R, input_violation_rate=ku / R,
        state_interval=(s_lo, s_hi), input_interval=(u_lo, u_hi),
        mission_success_rate=float(mission.mean()),
        mean_cost=float(costs.sum(axis=1).mean()),
        mean_value=mean_value,
        entry_step=steps, entry_fraction=fractions,
        solver=solver_stats(res, controller_stats),
        chance=dict(chance, mission=mission_verdict(design, int(mission.sum()), mi.lower,
                                                    mi.upper, confidence)),
        closed_loop_checks=checks,
        max_excess={"state": max_excess(p.X, res.x[:, 1:]), "input": max_excess(p.U, res.u),
                    **{g: max(0.0, float(e.max(initial=0.0))) for g, e in row_ex.items()}},
        mixed_violation_rate=rates.get("mixed", (None, None))[0],
        mixed_interval=rates.get("mixed", (None, None))[1],
        output_violation_rate=rates.get("output", (None, None))[0],
        output_interval=rates.get("output", (None, None))[1],
        input_rate_violation_rate=rates.get("input_rate", (None, None))[0],
        input_rate_interval=rates.get("input_rate", (None, None))[1],
        disturbance_outside=outside_doc(p, res.w) if design.method in ASSUMES_W else None,
        tracking=_tracking(design, res),
        estimation=estimation_doc(design, res),
    )


def estimation_doc(design: Design, res: ClosedLoopResult) -> dict[str, Any] | None:
    """Output feedback: the estimation error ``e_k = x_k − x̂_k`` (k = 0..T) per state, its
    largest and mean magnitude, and ``error_outside``, how many (run, step) pairs had e
    outside the certified set E (0 when w ∈ W and v ∈ V: E is RPI and e₀ = 0), with the
    share of runs that ever left it; ``None`` without a measurement."""
    if res.xhat is None:
        return None
    e = res.x - res.xhat
    out: dict[str, Any] = {
        "max_abs_error": np.abs(e).max(axis=(0, 1)).tolist(),
        "mean_abs_error": np.abs(e).mean(axis=(0, 1)).tolist(),
        "noise_max_abs": None if res.v is None else np.abs(res.v).max(axis=(0, 1)).tolist(),
    }
    E = design.sets.get("E")
    if E is not None:
        excess = np.max(e @ E.A.T - E.b, axis=-1)
        bad = excess > 1e-9 * (1.0 + np.abs(E.b).max())  # rounding of x − x̂, not a miss
        out.update({"error_outside": int(bad.sum()),
                    "error_outside_runs": float(bad.any(axis=1).mean()),
                    "error_max_excess": max(0.0, float(excess.max()))})
    lift = design.problem.output_feedback
    out["observer"] = (lift.gain if lift is not None else
                       "kalman of (x, d) (offset_free)" if "offset_free" in design.data
                       else None)
    return out


def _tracking(design: Design, res: ClosedLoopResult) -> dict | None:
    """The tracking block (:mod:`.tracking`) when the design tracks a reference."""
    if "tracking" not in design.data:
        return None
    from umpc_cli.core.simulation.tracking import tracking_summary

    return tracking_summary(design, res.x, res.u, res.status, SolveStatus.OPTIMAL.code)
