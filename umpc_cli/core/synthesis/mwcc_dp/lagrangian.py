"""Lagrangian DP (Proposition 6.1 with an affine ζ) and the search for the multiplier λ.

For the affine penalty ``ζ(V) = −λ·V`` (Remark 6.2 with Δ = 0; ``λ(1 − V)`` differs by the
constant λ) Assumption 6.1 holds and the DP recursion (6.8) on the binary-augmented state
``(x, b)`` solves ``min_π E[cost] − λ·MWPS`` exactly: ``J̃_N = ℓ_N − λ·1_𝕊`` on b = 1,
``J̃ = C_failed`` (the unconstrained cost-to-go; λ·0) on b = 0. Each pass also carries the
cost ``C`` and MWPS ``V`` of the policy it builds, so ``J̃ = C − λV`` needs no second pass.

The multiplier meeting ``MWPS ≥ α = 1 − ε`` is bracketed (λ = 0 and growing λ), then the
bracket ``[λ_low, λ_up]`` (MWPS below / at least α) is shrunk by safeguarded bisection whose
trial point is the λ where the two bracketing lines ``C − λV`` cross (Kelley's cutting
plane for the concave dual; the midpoint when that fails). It stops when the best dual
bound ``max_λ min_π C + λ(α − V)`` and the mixture of the bracketing policies (papers.md
§6 [40]: draw π_up once per mission with probability ``p_up``; MWPS exactly α) agree.
The policy at λ_up is feasible and possibly suboptimal; the mixture is optimal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from umpc_cli.core.synthesis.mwcc_dp.evaluate import GridPolicy, StageCost, continuation
from umpc_cli.core.synthesis.mwcc_dp.transitions import Kernel
from umpc_cli.errors import AssumptionError, NotConvergedError


@dataclass(frozen=True, eq=False)
class LagrangianDP:
    """One pass of (6.8) at multiplier ``lam``: its policy, cost, MWPS and tables."""

    lam: float
    policy: GridPolicy
    cost: float
    mwps: float
    C: np.ndarray
    V: np.ndarray

    def dual(self, alpha: float) -> float:
        """``min_π C_π + λ(α − V_π)``: a lower bound on the constrained optimum."""
        return self.cost + self.lam * (alpha - self.mwps)


class LagrangianModel:
    """The grid MDP restricted to what the b = 1 layer needs, built once for many λ."""

    def __init__(self, kernel: Kernel, safe: np.ndarray, cost: StageCost, N: int,
                 failed: np.ndarray, C_failed: np.ndarray) -> None:
        self.kernel, self.safe, self.cost, self.N = kernel, safe, cost, N
        self.failed, self.C_failed = failed, C_failed
        n_u = kernel.n_u
        self.idx = np.flatnonzero(safe)
        rows = (self.idx[:, None] * n_u + np.arange(n_u)).ravel()
        self.T_safe = kernel.T[rows]
        self.ell_safe = cost.ell[self.idx]

    def dp(self, lam: float) -> LagrangianDP:
        """Proposition 6.1 for ``ζ(V) = −λV``: the minimizing policy and its C, V."""
        k_, n_x, n_u, N = self.kernel, self.kernel.n_x, self.kernel.n_u, self.N
        C, V = np.empty((N + 1, n_x)), np.empty((N + 1, n_x))
        C[N], V[N] = self.cost.ell_N, self.safe.astype(float)
        act = self.failed.copy()
        for k in range(N - 1, -1, -1):
            Z = continuation(self.safe, C[k + 1], V[k + 1], self.C_failed[k + 1])
            if k > 0:  # only safe cells carry b = 1 at k ≥ 1
                Y, ell, idx = self.T_safe @ Z, self.ell_safe, self.idx
                C[k], V[k] = self.C_failed[k], 0.0
            else:  # x₀ is unconstrained: every cell may start a mission
                Y, ell, idx = k_.T @ Z, self.cost.ell, np.arange(n_x)
            Yc = ell + Y[:, 0].reshape(-1, n_u)
            Yv = Y[:, 1].reshape(-1, n_u)
            a = np.argmin(Yc - lam * Yv, axis=1)
            act[k, idx] = a
            C[k, idx] = np.take_along_axis(Yc, a[:, None], axis=1)[:, 0]
            V[k, idx] = np.take_along_axis(Yv, a[:, None], axis=1)[:, 0]
        Y0 = k_.T0 @ continuation(self.safe, C[1], V[1], self.C_failed[1])
        q0c, q0v = self.cost.ell0 + Y0[:, 0], Y0[:, 1]
        a0 = int(np.argmin(q0c - lam * q0v))
        pol = GridPolicy.deterministic(act, a0, self.failed, n_u, name=f"lagrangian(λ={lam:.6g})")
        return LagrangianDP(float(lam), pol, float(q0c[a0]), float(q0v[a0]), C, V)


@dataclass(frozen=True, eq=False)
class LagrangianResult:
    """``up``: feasible bracket (the Lagrangian policy), ``low``: infeasible bracket (None if
    the constraint is slack at λ = 0), the mixture weight ``p_up`` and its cost, the best
    dual bound, the number of DP passes."""

    up: LagrangianDP
    low: LagrangianDP | None
    p_up: float
    mixture_cost: float
    mixture_mwps: float
    lower_bound: float
    passes: int

    @property
    def lam(self) -> float:
        return self.up.lam

    @property
    def slack(self) -> bool:
        return self.low is None


def safest(model: LagrangianModel) -> LagrangianDP:
    """The policy of largest MWPS (λ → ∞, ties broken by cost): ``max_π V`` feasibility test."""
    scale = 1.0 + float(np.abs(model.cost.ell).max() + np.abs(model.cost.ell_N).max())
    return model.dp(1e9 * scale * model.N)


def solve_lagrangian(model: LagrangianModel, alpha: float, *, tol: float = 1e-6,
                     max_passes: int = 200, seen: list[LagrangianDP] | None = None
                     ) -> LagrangianResult:
    """Bracket and shrink λ until the mixture of the bracketing policies is optimal.

    λ moves to the crossing point of the two bracketing policies' lines (a 1-D cutting plane
    on the concave dual); it stops when the mixture's cost is within ``tol`` (relative) of
    the best dual bound. The default 1e-6 is far below the grid's discretization error
    (≈1e-3 in the examples) and halves the DP passes of the 2001-state benchmark against
    1e-10 (6 against 14); the exact occupation LP, where solved, closes the rest.

    ``seen``: the passes of earlier calls on the same model, each appended to it (the ε′
    search of mwcc-dp solves two levels α on one model). Every pass at λ ≥ 0 gives a valid
    dual bound at any α, and brackets α by its MWPS: the closest passes below and above α
    start the search, so a second level re-solves no pass (``passes`` counts this call's).

    Raises
    ------
    AssumptionError
        No policy reaches MWPS ≥ α from x₀ (on the grid).
    NotConvergedError
        The bracket did not close within ``max_passes`` DP passes.
    """
    def dp(lam: float) -> LagrangianDP:
        out = model.dp(lam)
        if seen is not None:
            seen.append(out)
        return out

    known = sorted(seen or [], key=lambda p: p.lam)
    below = [p for p in known if p.mwps < alpha]
    above = [p for p in known if p.mwps >= alpha]
    if known and known[0].lam == 0.0 and known[0].mwps >= alpha:
        d = known[0]
        return LagrangianResult(d, None, 1.0, d.cost, d.mwps, d.cost, 0)
    if below and above and below[-1].lam < above[0].lam:
        low, up, passes = below[-1], above[0], 0
        lb = max(p.dual(alpha) for p in known)
        return _shrink(dp, alpha, low, up, lb, passes, tol, max_passes)
    d = dp(0.0)
    if d.mwps >= alpha:
        return LagrangianResult(d, None, 1.0, d.cost, d.mwps, d.cost, 1)
    low, passes, lam = d, 1, max(1.0, abs(d.cost))
    up = None
    for _ in range(40):
        d = dp(lam)
        passes += 1
        if d.mwps >= alpha:
            up = d
            break
        low, lam = d, 8.0 * lam
    if up is None:
        s = safest(model)
        if s.mwps < alpha:
            raise AssumptionError(
                f"no policy reaches MWPS ≥ {alpha:.6g} from x0: the largest MWPS on the grid is "
                f"{s.mwps:.6g}", check="MWPS ≥ 1 − ε feasible", value=s.mwps)
        up = s
        if seen is not None:
            seen.append(s)
    return _shrink(dp, alpha, low, up, max(low.dual(alpha), up.dual(alpha)), passes, tol,
                   max_passes)


def _shrink(dp: object, alpha: float, low: LagrangianDP, up: LagrangianDP, lb: float,
            passes: int, tol: float, max_passes: int) -> LagrangianResult:
    """The safeguarded cutting-plane bisection of :func:`solve_lagrangian` on a bracket."""
    while True:
        p = (alpha - low.mwps) / (up.mwps - low.mwps)
        mix = p * up.cost + (1 - p) * low.cost
        if mix - lb <= tol * (1.0 + abs(mix)) or up.lam - low.lam <= 1e-14 * up.lam:
            return LagrangianResult(up, low, float(p), float(mix), alpha, float(lb), passes)
        if passes >= max_passes:
            raise NotConvergedError(
                f"Lagrangian DP: bracket not closed after {passes} passes "
                f"(gap {mix - lb:.3g}, λ ∈ [{low.lam:.6g}, {up.lam:.6g}])")
        lam = (up.cost - low.cost) / (up.mwps - low.mwps)
        if not low.lam < lam < up.lam:
            lam = 0.5 * (low.lam + up.lam)
        d = dp(lam)  # type: ignore[operator]
        passes += 1
        lb = max(lb, d.dual(alpha))
        if d.mwps >= alpha:
            up = d
        else:
            low = d
