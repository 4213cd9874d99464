"""``smpc-mwps``: scenario-based shrinking-horizon SMPC with a mission-wide probability of
safety (thesis ch. 7, Algorithm 2).

Offline: the feedback K and Q_N (spec or LQR), the schedule S₀, γ_k, β, the guaranteed
MWPS ``S = S₀ ∏_{k=1}^{N̄−1} γ_k`` (7.16, Corollary 7.1), the scenario sample sizes N_k
under both bounds and both readings of d_k, and the condensed QP (7.26) per remaining
horizon. Online (:mod:`umpc_cli.core.controllers.methods.smpc_mwps`): S_k by Monte Carlo
(7.22), N_k scenarios (7.25), tightening 𝓘 and the QP (7.26).

Options (``controller.mission``): ``length`` N̄ (default ``horizon``), ``S0``, ``gamma``
(scalar or N̄−1 values, default 0.99), ``beta`` (1e-6), ``sample_bound`` (``thesis`` =
(7.25) | ``campi-garatti``), ``d_k`` (``inputs`` | ``states-and-inputs``),
``estimate_samples`` (Monte Carlo rollouts for S_k, 1000), ``pools`` (``fixed`` | ``per-mission`` |
``shared``), ``pool_batch`` (missions per shared pool, 1000), ``max_samples`` (cap on N_k,
10⁵).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.linalg import min_eig_sym
from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.common import Timer, raise_on_failure, schur_check
from umpc_cli.core.synthesis.condensed import predict
from umpc_cli.core.synthesis.lqr import dlqr
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.synthesis.scenario import (
    D_K_READINGS,
    SAMPLE_BOUNDS,
    d_k,
    sample_size,
)
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import BadInputError

METHOD = "smpc-mwps"
POOLS = ("fixed", "per-mission", "shared")


@dataclass(frozen=True, slots=True)
class MissionOptions:
    """The validated ``controller.mission`` options (module docstring)."""

    length: int
    S0: float
    gamma: np.ndarray  # γ_1..γ_{N̄−1}
    beta: float
    sample_bound: str
    d_k: str
    estimate_samples: int
    pools: str
    max_samples: int
    pool_batch: int


def mission_options(problem: Problem) -> MissionOptions:
    """Read ``options["mission"]`` with the defaults of the module docstring."""
    o = {k: v for k, v in dict(problem.options.get("mission", {}) or {}).items()
         if v is not None}
    length = int(o.get("length", problem.N))
    if length < 1:
        raise BadInputError(f"controller.mission.length must be ≥ 1, got {length}")
    g = np.atleast_1d(np.asarray(o.get("gamma", 0.99), dtype=float))
    if g.size == 1:
        g = np.full(max(length - 1, 0), float(g[0]))
    if g.size != max(length - 1, 0):
        raise BadInputError(f"controller.mission.gamma needs 1 or {length - 1} values, "
                            f"got {g.size}")
    opt = MissionOptions(
        length=length, S0=float(o.get("S0", 0.98)), gamma=g, beta=float(o.get("beta", 1e-6)),
        sample_bound=str(o.get("sample_bound", "thesis")), d_k=str(o.get("d_k", "inputs")),
        estimate_samples=int(o.get("estimate_samples", 1000)),
        pools=str(o.get("pools", "fixed")), max_samples=int(o.get("max_samples", 100_000)),
        pool_batch=int(o.get("pool_batch", 1000)),
    )
    for name, val, allowed in (("sample_bound", opt.sample_bound, SAMPLE_BOUNDS),
                               ("d_k", opt.d_k, D_K_READINGS), ("pools", opt.pools, POOLS)):
        if val not in allowed:
            raise BadInputError(f"controller.mission.{name} = {val!r}; expected one of "
                                f"{', '.join(allowed)}")
    if min(opt.estimate_samples, opt.max_samples, opt.pool_batch) < 1:
        raise BadInputError("controller.mission.estimate_samples, max_samples and pool_batch "
                            "must be ≥ 1")
    return opt


def condensed(A: np.ndarray, B: np.ndarray, L: int) -> tuple[np.ndarray, np.ndarray]:
    """``s̄_{k+τ} = Φ_τ s_k + Γ_τ ā`` for τ = 0..L: Φ (L+1, n, n), Γ (L+1, n, mL)."""
    pred = predict(A, B, np.zeros((B.shape[1], A.shape[0])), L)
    return pred.Phi, pred.Gamma


@dataclass(frozen=True, eq=False)
class HorizonQP:
    """QP (7.26) over L remaining steps, condensed on s̄_k = s_k:
    ``J = āᵀHā + 2 s_kᵀFᵀā + s_kᵀY s_k`` s.t. ``G ā ≤ −vec(𝓘) − G_s s_k`` (states at
    τ = 1..L) and, with input, mixed or output rows ``C_y s + D_y a ≤ b_y``,
    ``G_y ā ≤ vec(b_y − 𝓘_y) − G_ys s_k`` (at τ = 0..L−1)."""

    L: int
    Phi: np.ndarray
    Gam: np.ndarray
    H: np.ndarray
    F: np.ndarray
    Y: np.ndarray
    G: np.ndarray
    G_s: np.ndarray
    G_y: np.ndarray | None = None
    G_ys: np.ndarray | None = None


@dataclass(frozen=True, eq=False)
class StageRows:
    """Input, mixed and output rows ``C_y s + D_y a ≤ b_y`` of (7.26), planned robustly over
    the scenarios like the states: under the feedback reading ``a_t = ā_t + K ẽ_t`` the
    rows at offset τ are ``C_y s̄_τ + D_y ā_τ + η ẽ_τ ≤ b_y`` with ``η = C_y + D_y K``, so
    𝓘_y[τ] = max over the N_k scenarios of ``η ẽ_τ`` (ẽ_0 = 0: the applied ā_k meets them
    exactly)."""

    C: np.ndarray
    D: np.ndarray
    b: np.ndarray
    eta: np.ndarray
    labels: tuple[str, ...]


def stage_rows(problem: Problem, K: np.ndarray) -> StageRows | None:
    """The input (U), mixed and output rows of the problem (``None`` without any)."""
    n = problem.n
    C, D, b, labels = [], [], [], []

    def add(Ci: np.ndarray, Di: np.ndarray, bi: np.ndarray, group: str) -> None:
        keep = np.isfinite(bi)
        C.append(Ci[keep])
        D.append(Di[keep])
        b.append(bi[keep])
        labels.extend(f"{group}[{i}]" for i in np.flatnonzero(keep))

    if problem.U is not None:
        add(np.zeros((problem.U.n_facets, n)), problem.U.A, problem.U.b, "input")
    out = problem.output_rows()
    if out is not None:
        add(*out, "output")
    if problem.mixed is not None:
        add(*problem.mixed, "mixed")
    if not labels:
        return None
    Cy, Dy = np.vstack(C), np.vstack(D)
    return StageRows(Cy, Dy, np.concatenate(b), Cy + Dy @ K, tuple(labels))


def horizon_qp(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Q_N: np.ndarray,
               C: np.ndarray, L: int, rows: StageRows | None = None) -> HorizonQP:
    """The condensed (7.26a)–(7.26d) for L remaining steps (cost (7.26a), rows (7.26d)),
    with the stage rows ``rows`` at τ = 0..L−1 when given."""
    m = B.shape[1]
    Phi, Gam = condensed(A, B, L)
    W = [Q] * L + [Q_N]
    H = sum(Gam[t].T @ W[t] @ Gam[t] for t in range(L + 1)) + np.kron(np.eye(L), R)
    F = sum(Gam[t].T @ W[t] @ Phi[t] for t in range(L + 1))
    Y = sum(Phi[t].T @ W[t] @ Phi[t] for t in range(L + 1))
    G = np.vstack([C @ Gam[t] for t in range(1, L + 1)]).reshape(-1, m * L)
    G_s = np.vstack([C @ Phi[t] for t in range(1, L + 1)])
    G_y = G_ys = None
    if rows is not None:
        blocks = []
        for t in range(L):
            pick = np.zeros((m, m * L))
            pick[:, t * m:(t + 1) * m] = np.eye(m)
            blocks.append(rows.C @ Gam[t] + rows.D @ pick)
        G_y = np.vstack(blocks)
        G_ys = np.vstack([rows.C @ Phi[t] for t in range(L)])
    return HorizonQP(L, Phi, Gam, 0.5 * (H + H.T), F, Y, G, G_s, G_y, G_ys)


def _checks(problem: Problem, K: np.ndarray, Q_N: np.ndarray, opt: MissionOptions) -> list[Check]:
    A_K = problem.A + problem.B @ K
    dist = problem.distribution
    mean = None if dist is None else dist.mean
    zero_mean = mean is not None and float(np.abs(mean).max(initial=0.0)) <= 1e-12
    g = opt.gamma
    return [
        schur_check("A_K Schur (K stabilizing, §7.5.1)", A_K, problem, "feedback.K"),
        Check("safe set S = {s : Cs + c ≤ 0} given (7.18)", problem.X is not None, None,
              "constraints.state is the safe set", "constraints.state"),
        Check("disturbance distribution given", dist is not None, None,
              "scenarios and S_k are sampled from it", "disturbance.distribution"),
        Check("w zero-mean (§7.5.1)", zero_mean,
              None if mean is None else float(np.abs(mean).max(initial=0.0)),
              "known zero mean needed for the certainty-equivalent cost", "disturbance"),
        Check("S₀ ∈ (0, 1) (7.13)", 0.0 < opt.S0 < 1.0, opt.S0, f"S₀ = {opt.S0}",
              "controller.mission.S0"),
        Check("γ_k ∈ (0, 1] (Proposition 7.1)", bool(np.all((g > 0) & (g <= 1))),
              float(g.min(initial=1.0)), f"γ ∈ [{g.min(initial=1):.4g}, {g.max(initial=1):.4g}]",
              "controller.mission.gamma"),
        Check("β ∈ (0, 1)", 0.0 < opt.beta < 1.0, opt.beta, f"β = {opt.beta:g}",
              "controller.mission.beta"),
        Check("R ≻ 0", min_eig_sym(problem.R) > 0, min_eig_sym(problem.R),
              f"min eigenvalue {min_eig_sym(problem.R):.4g}", "cost.R"),
        Check("Q ⪰ 0 and Q_N ⪰ 0 (convex QP (7.26))",
              min(min_eig_sym(problem.Q), min_eig_sym(Q_N)) >= -1e-12,
              min(min_eig_sym(problem.Q), min_eig_sym(Q_N)), "smallest eigenvalue", "cost"),
    ]


def sample_size_tables(opt: MissionOptions, n: int, m: int, S: float) -> dict[str, np.ndarray]:
    """N_k for k = 0..N̄−1 at the level S_k = S under both bounds and both d_k readings."""
    out: dict[str, np.ndarray] = {}
    for reading in D_K_READINGS:
        dk = np.array([d_k(opt.length, k, n, m, reading) for k in range(opt.length)])
        key = reading.replace("-", "_")
        out[f"d_k_{key}"] = dk.astype(float)
        for bound in SAMPLE_BOUNDS:
            out[f"N_k_{bound.replace('-', '_')}_{key}"] = np.array(
                [sample_size(1.0 - S, opt.beta, int(d), bound) for d in dk], dtype=float)
    return out


@register(METHOD)
def design(problem: Problem) -> Design:
    """Gains, schedule S₀, γ_k, β, S (7.16), N_k tables, QP (7.26) per horizon."""
    timer = Timer(problem.budget)
    opt = mission_options(problem)
    with timer("gains"):
        lqr = dlqr(problem.A, problem.B, problem.Q, problem.R, problem.tolerances) \
            if problem.K is None or problem.P is None else None
        K = problem.K if problem.K is not None else lqr.K
        Q_N = problem.P if problem.P is not None else lqr.P
    checks = _checks(problem, K, Q_N, opt)
    raise_on_failure(checks, METHOD)
    n, m, Nb = problem.n, problem.m, opt.length
    S = float(opt.S0 * np.prod(opt.gamma))
    C, c = problem.X.A, -problem.X.b  # thesis form C s + c ≤ 0
    rows = stage_rows(problem, K)
    with timer("QP (7.26) per horizon"):
        qps = {L: horizon_qp(problem.A, problem.B, problem.Q, problem.R, Q_N, C, L, rows)
               for L in range(1, Nb + 1)}
    with timer("sample sizes"):
        tables = sample_size_tables(opt, n, m, opt.S0)
        used = np.array([sample_size(1.0 - opt.S0, opt.beta, d_k(Nb, k, n, m, opt.d_k),
                                     opt.sample_bound) for k in range(Nb)], dtype=float)
    n_c = C.shape[0]
    n_y = 0 if rows is None else rows.b.size
    info = {
        "mission_length": Nb, "S0": opt.S0, "gamma": opt.gamma.tolist(), "beta": opt.beta,
        "S": S, "sample_bound": opt.sample_bound, "d_k_reading": opt.d_k,
        "estimate_samples": opt.estimate_samples, "pools": opt.pools,
        "missions_independent": opt.pools != "shared",
        "N_0": int(used[0]),
        "qp_condensed": {"variables": Nb * m, "inequalities": Nb * (n_c + n_y)},
        "horizon": "shrinking: N̄ − k at time k",
        **({} if rows is None else {"stage_rows": {
            "labels": list(rows.labels),
            "statement": STAGE_ROWS_STATEMENT.format(groups=_groups(rows))}}),
    }
    return Design(
        method=METHOD, problem=problem, K=K, P=Q_N, checks=checks,
        tightening={"N_k_at_S0": used, **tables},
        qp_size={"variables": Nb * m + (Nb + 1) * n, "equalities": (Nb + 1) * n,
                 "inequalities": Nb * (n_c + n_y)},
        timings_s=timer.timings, info=info,
        data={"options": opt, "qps": qps, "C": C, "c": c, "A_K": problem.A + problem.B @ K,
              "rows": rows, **_target(problem, checks, info)},
    )


PER_MISSION_SENTENCE = (
    "The setpoint r is fixed for the mission: the cost (7.26a) is measured from the "
    "admissible steady state (x_s, u_s) closest to r, computed once before the mission; the "
    "constraints, sample sizes and the mission-wide safe event are those without it.")


def _target(problem: Problem, checks: list, info: dict) -> dict:
    """``{"tracking": FixedTarget}`` with a reference (its check added), else ``{}``."""
    if problem.reference is None:
        return {}
    from umpc_cli.core.synthesis.tracking import fixed_target

    ft = fixed_target(problem)
    checks.extend(ft.checks)
    info["tracking"] = {**ft.info, "statement": PER_MISSION_SENTENCE}
    return {"tracking": ft}


STAGE_ROWS_STATEMENT = (
    "the {groups} rows are hard constraints of the scenario program (7.26), robust over its "
    "N_k scenarios like the states (a_t = ā_t + K ẽ_t): the applied input a_k = ā_k meets "
    "them exactly at every step where (7.26) is feasible; at a step where it is not, the "
    "previous policy's a_k = ā_k + K(s_k − s̄_k) (Corollary 7.2) may leave them (counted by "
    "simulate); they are not part of the mission's safe event, which is of the states")


def _groups(rows: StageRows) -> str:
    seen = dict.fromkeys(lab.split("[")[0] for lab in rows.labels)
    return ", ".join(seen)
