"""Ingredients shared by the methods: gains, the Lyapunov inequality, the disturbance set.

Each function returns its value together with the :class:`Check` objects that certify
the assumptions it relies on, so a design reports every assumption it used.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.budget import Budget
from umpc_cli.core.distributions import Distribution, Gaussian
from umpc_cli.core.linalg import min_eig_sym, spectral_radius
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.synthesis.lqr import dlqr
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError


class Timer:
    """Collects ``timings_s`` of named offline steps; each step is a stage of ``budget``
    (progress shown by the edge, time limit checked on entry and exit)."""

    def __init__(self, budget: Budget | None = None) -> None:
        self.timings: dict[str, float] = {}
        self.budget = budget

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        if self.budget is not None:
            self.budget.enter(name)
        t = time.perf_counter()
        try:
            yield
        finally:
            self.timings[name] = self.timings.get(name, 0.0) + time.perf_counter() - t
        if self.budget is not None:
            self.budget.check()


@dataclass(frozen=True, slots=True)
class Gains:
    """``K`` (tube feedback), ``P`` (terminal weight), ``K_f`` (terminal feedback)."""

    K: np.ndarray
    P: np.ndarray
    K_f: np.ndarray
    checks: tuple[Check, ...]


def gains(problem: Problem) -> Gains:
    """K, P, K_f from the spec or by LQR (DARE), with Assumptions 3.2 and 3.5 checked.

    Checks: ``A_K = A + BK`` Schur (Assumption 3.2), ``A + BK_f`` Schur, ``P ≻ 0`` and the
    Lyapunov inequality ``A_KᵀPA_K ⪯ P − (Q + KᵀRK)`` (3.27), relative to ``‖P‖``.

    Raises
    ------
    AssumptionError
        From the LQR pre-/post-checks (stabilizability, detectability, definiteness).
    """
    A, B, Q, R = problem.A, problem.B, problem.Q, problem.R
    need_lqr = problem.K is None or problem.P is None or problem.K_f is None
    lqr = dlqr(A, B, Q, R, problem.tolerances) if need_lqr else None
    K = problem.K if problem.K is not None else lqr.K
    P = problem.P if problem.P is not None else lqr.P
    K_f = problem.K_f if problem.K_f is not None else K
    checks = [
        schur_check("A_K Schur (Assumption 3.2)", A + B @ K, problem, "feedback.K"),
        schur_check("A_K_f Schur", A + B @ K_f, problem, "feedback.K_f"),
        Check("P ≻ 0 (Assumption 3.5)", min_eig_sym(P) > 0, min_eig_sym(P),
              f"min eigenvalue of P = {min_eig_sym(P):.6g}", "cost.P"),
        lyapunov_check(A + B @ K, P, Q + K.T @ R @ K, "Lyapunov inequality (3.27)"),
    ]
    if lqr is not None:
        checks.append(Check("DARE residual", True, lqr.residual,
                            f"relative residual {lqr.residual:.2e}"))
    return Gains(K, P, K_f, tuple(checks))


def schur_check(name: str, M: np.ndarray, problem: Problem, field: str) -> Check:
    """``ρ(M) < 1`` with the margin of the tolerances."""
    rho = spectral_radius(M)
    ok = rho < 1.0 - problem.tolerances.stability_margin
    return Check(name, ok, rho, f"ρ = {rho:.6g}", field)


def lyapunov_check(A_K: np.ndarray, P: np.ndarray, L: np.ndarray, name: str,
                   rtol: float = 1e-6) -> Check:
    """``λ_max(A_KᵀPA_K − P + L) ≤ rtol·‖P‖`` (a tolerance: printed 4-digit P's round).

    Not a safety claim (no set, bound or constraint rests on it: it is the cost decrease
    behind convergence), and for P from the DARE the inequality holds with equality, so a
    margin ≥ 0 is not attainable in floating point; the detail says when it holds only up
    to the tolerance."""
    lam = float(np.linalg.eigvalsh(A_K.T @ P @ A_K - P + L).max())
    tol = rtol * max(1.0, np.linalg.norm(P, 2))
    note = "; holds only up to rounding" if 0.0 < lam <= tol else ""
    return Check(name, lam <= tol, lam, f"λ_max(A_KᵀPA_K − P + Q + KᵀRK) = {lam:.3g} "
                 f"(tolerance {tol:.1e}{note})", "cost.P")


def disturbance_set(problem: Problem, method: str) -> tuple[ConvexSet, list[Check]]:
    """W, which must be a proper C-set (compact, 0 in its interior; Assumption 3.1).

    With a disturbance input (``w = E d``) the assumption is checked on d: D compact with
    ``0 ∈ int D``, so that ``W = E D`` is compact with ``0 ∈ relint W`` (W may be flat).

    Raises
    ------
    AssumptionError
        If the spec has no bounded disturbance set, or 0 ∉ int W (resp. int D).
    """
    W = problem.W
    if W is None:
        raise AssumptionError(f"{method} needs a bounded disturbance set disturbance.set",
                              check="W given", field="disturbance.set")
    D = problem.d_set
    q = D.dim
    E = np.vstack([np.eye(q), -np.eye(q)])
    h = D.support(E)
    bounded = bool(np.all(np.isfinite(h)))
    interior = float(h.min())
    ok = interior > 0 and D.contains_origin_in_interior()
    if problem.E is None:
        checks = [
            Check("W bounded (Assumption 3.1)", bounded, None, "finite support on ±e_i",
                  "disturbance.set"),
            Check("0 ∈ int W (Assumption 3.1)", ok, interior,
                  f"min_i h(W, ±e_i) = {interior:.4g}", "disturbance.set"),
        ]
    else:
        checks = [
            Check("D bounded, W = E D (Assumption 3.1)", bounded, None,
                  "finite support of d's set on ±e_i", "disturbance.set"),
            Check("0 ∈ int D, so 0 ∈ relint W (Assumption 3.1 on d)", ok, interior,
                  f"min_i h(D, ±e_i) = {interior:.4g}; W = E D is "
                  f"{np.linalg.matrix_rank(problem.E)}-dimensional in ℝ^{problem.n}",
                  "disturbance.set"),
        ]
    return W, checks


ASSUMES_W = ("tube-tvcs", "tube-chisci", "tube-mayne-langson", "tube-rigid", "smpc-prs")
"""Methods whose guarantee assumes every w in W (robust tubes; smpc-prs's one-step PRS and
X_f are computed for w ∈ W, ch. 5): their runs count the drawn w outside W."""


def law_outside_set(D: Distribution | None, S: ConvexSet | None) -> str | None:
    """Why the law D of d may draw outside its set S (``None``: its support lies in S):
    a Gaussian has unbounded support; samples are checked row by row; a uniform, vertex or
    truncated law lives on S by construction; a moments law is judged by what it draws."""
    from umpc_cli.core.distributions import Empirical, Moments, contains

    if isinstance(D, Moments):
        return law_outside_set(D.sample_as, S)
    if isinstance(D, Gaussian):
        return "a Gaussian has unbounded support"
    if isinstance(D, Empirical) and S is not None:
        try:
            out = int((~contains(S, D.data, 1e-9)).sum())
        except TypeError:
            return None
        return f"{out} of {len(D.data)} samples lie outside it" if out else None
    return None


def law_in_set_check(problem: Problem, method: str) -> Check:
    """The assumption behind every robust guarantee, w ∈ W at every step (Assumption 3.1
    with the law's support, §3.1), checked on the law the runs draw from: ✗ when its support
    is not inside W (e.g. a Gaussian with a box W), unless the spec declares W a confidence
    region (``disturbance.set_probability`` p: the guarantees then hold on the runs whose
    every w lies in W, with probability ≥ p^T over T steps) or the law was asked for
    explicitly (``--disturbance``: runs outside the assumptions by request)."""
    name = "disturbance law supported in W (the guarantee assumes w ∈ W)"
    why = law_outside_set(problem.d_distribution, problem.d_set)
    W = "D" if problem.E is not None else "W"
    if why is None:
        return Check(name, True, None, f"every w the law draws lies in {W}",
                     "disturbance.distribution")
    p = problem.set_probability
    if p is not None:
        return Check(name, True, p,
                     f"{why}, and {W} is declared a confidence region: P[w ∈ {W}] = {p:g} per "
                     f"step (disturbance.set_probability); {method}'s guarantees hold with "
                     f"probability ≥ {p:g}^T over T steps (the runs whose every w is in {W})",
                     "disturbance.set_probability")
    if problem.disturbance_source != "spec":
        return Check(name, True, None,
                     f"{why}: drawn from {problem.disturbance_source} by request, outside the "
                     f"assumptions of {method}'s guarantee (the runs say how often)",
                     "disturbance.distribution")
    return Check(name, False, None,
                 f"{why}, but {method}'s guarantees hold only for w ∈ {W}: give a law on "
                 f"{W} (uniform, vertices, truncated_gaussian) or declare {W} a confidence "
                 "region with disturbance.set_probability", "disturbance.distribution")


def raise_on_failure(checks: list[Check], method: str) -> None:
    """Stop the design at the first failed check, naming it (exit code 1)."""
    for c in checks:
        if not c.ok:
            where = f" [{c.field}]" if c.field else ""
            raise AssumptionError(f"{method}: check '{c.name}' failed{where}: {c.detail}",
                                  check=c.name, field=c.field, checks=checks)


def support_sums(A_K: np.ndarray, W: ConvexSet, rows: np.ndarray, k_max: int) -> np.ndarray:
    """``F[k, i] = Σ_{j<k} h(W, (A_Kʲ)ᵀ rows_i)`` for k = 0..k_max (Remark 3.1 iteration).

    One vectorized support call for all (j, i); ``F[0] = 0``.
    """
    n = A_K.shape[0]
    dirs = np.empty((k_max, rows.shape[0], n))
    M = np.eye(n)
    for j in range(k_max):
        dirs[j] = rows @ M
        M = M @ A_K
    if k_max:
        h = W.support(dirs.reshape(-1, n)).reshape(k_max, rows.shape[0])
    else:
        h = np.zeros((0, rows.shape[0]))
    return np.vstack([np.zeros((1, rows.shape[0])), np.cumsum(h, axis=0)])


def tightening_checks(name: str, margins: np.ndarray, labels: Callable[[int], str]) -> Check:
    """Nonempty tightened sets: every remaining margin (e.g. ``1 − f_(k,i)``) must be > 0."""
    if not margins.size:
        return Check(name, True, 1.0, "no tightened rows", "constraints")
    idx = np.unravel_index(int(np.argmin(margins)), margins.shape)
    worst = float(margins[idx])
    step = f", step {idx[0]}" if margins.ndim == 2 else ""
    return Check(name, worst > 0, worst,
                 f"smallest remaining margin {worst:.4g} at {labels(int(idx[-1]))}{step}",
                 "constraints")
