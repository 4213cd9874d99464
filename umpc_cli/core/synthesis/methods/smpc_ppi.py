"""``smpc-ppi``: robustifying MPC of stage-wise chance-constrained systems (thesis ch. 4).

Offline: the Chebyshev ellipsoids ``E(Σ_ω, μ_ω, n/ε)`` (4.12) for ``ε_x`` and ``ε_u``, the
PPI polytopes ``R_x = R^{ε_x}(q*)`` and ``R_u = R^{ε_u}(q*)`` by Trodden's LP (4.23), the
tightened sets ``Z``, ``V`` (4.26) and the terminal set ``Z_f`` (Assumption 4.5). Only
``μ_ω`` and ``Σ_ω`` of the disturbance are used (Assumption 4.1-3).

Online (4.24): a nominal MPC on ``z`` alone, so one QP per step serves every run with the
same ``x₀``. The QP is kept sparse in ``(z_0..z_N, v_0..v_{N−1})``; per step only the
equality right-hand side ``z_{0|k} = z_k`` changes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from umpc_cli.core.distributions import Distribution, Gaussian, Moments
from umpc_cli.core.linalg import min_eig_sym
from umpc_cli.core.moments import DesignMoments, design_moments
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import LinearImage
from umpc_cli.core.sets.invariant import certify_rpi
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.solvers.qp import DenseQP
from umpc_cli.core.synthesis import ppi
from umpc_cli.core.synthesis.common import Timer, gains, raise_on_failure, schur_check
from umpc_cli.core.synthesis.registry import Design, register
from umpc_cli.core.synthesis.tube import max_facets
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError

METHOD = "smpc-ppi"
DEFAULT_RISK = 0.2  # the thesis's ε_x = ε_u of §4.5, when the spec gives none
NORMALS_SEED = 0  # random template directions for n > 2 (fixed: designs are reproducible)


@dataclass(frozen=True, eq=False)
class ErrorModel:
    """The error ``s`` the PPI sets bound, ``s⁺ = A s + G ω`` (4.9) with ω's safe moments
    ``mom`` (Assumption 4.1-3), and how the true state and input read it:
    ``x = z + M_x s``, ``u = v + M_u s`` (4.6)–(4.7).

    Full state: ``s = x − z``, ``A = A_K``, ``G = E`` (``w = E d``; ``None``: I),
    ``M_x = I``, ``M_u = K``. Output feedback: the stacked ``ξ = [e; x̂ − z]``
    (:class:`~umpc_cli.core.output_feedback.StackedError`), ``ω = [d; η]``. ``hard`` is the
    bounded set of ``G ω`` for hard constraints (``None``: none is known); ``dim`` the
    dimension of ω, the Chebyshev level ``dim/ε`` (4.12)."""

    A: np.ndarray
    G: np.ndarray | None
    mom: DesignMoments
    M_x: np.ndarray
    M_u: np.ndarray
    hard: ConvexSet | None
    stacked: object | None = None  # the StackedError of output feedback

    @property
    def dim(self) -> int:
        return int(self.mom.mean.size)


def error_model(problem: Problem, K: np.ndarray) -> ErrorModel:
    """The :class:`ErrorModel` of the design: full state, or the stacked error of output
    feedback (``problem.output_feedback``: the observer gain L of the lift)."""
    A_K = problem.A + problem.B @ K
    lift = problem.output_feedback
    if lift is None:
        hard = problem.W if problem.W is not None and bounded_law(problem.d_distribution) \
            else None
        return ErrorModel(A_K, problem.E, moments(problem), np.eye(problem.n), K, hard)
    from umpc_cli.core.output_feedback import noise_source, source_set, stacked_error

    base = lift.base
    S = stacked_error(base, K, lift.L)
    law, V = noise_source(base)
    mom = stacked_moments(moments(base), design_moments(law))
    hard = None
    if base.W is not None and bounded_law(base.d_distribution) and (
            law is None or (V is not None and bounded_law(law))):
        hard = source_set(base, S)
    return ErrorModel(S.Phi, S.Gamma, mom, S.M_x, S.M_u, hard, S)


def stacked_moments(d: DesignMoments, v: DesignMoments | None) -> DesignMoments:
    """The safe pair of ``ω = [d; η]`` (d, η independent): ``c = (c_d, c_η)`` and
    ``M = blkdiag(M_d, M_η)``. Its cross term ``E[(d − c_d)(η − c_η)ᵀ] = a bᵀ`` (a, b the
    offsets of the centres from the means) vanishes when either pair is exact; otherwise
    ``2 blkdiag(M_d, M_η)`` dominates ``blkdiag(Cov) + [a; b][a; b]ᵀ`` and is used."""
    if v is None:
        return d
    k = 1.0 if d.exact or v.exact else 2.0
    cov = k * np.block([[d.cov, np.zeros((d.cov.shape[0], v.cov.shape[0]))],
                        [np.zeros((v.cov.shape[0], d.cov.shape[0])), v.cov]])
    how = f"w: {d.how}; v: {v.how}" + ("" if k == 1.0 else " (×2: both centres estimated)")
    return DesignMoments(np.concatenate([d.mean, v.mean]), cov, d.exact and v.exact, how,
                         d.beta + v.beta)


class SparseOCP:
    """Sizes and splitting of a sparse MPC QP over ``y = (z_0, …, z_N, v_0, …, v_{N−1})``
    (the subclass provides ``H``, ``A_eq``, ``C``, ``n``, ``m``, ``N``)."""

    H: np.ndarray
    A_eq: np.ndarray
    C: np.ndarray
    n: int
    m: int
    N: int

    @property
    def size(self) -> dict[str, int]:
        return {"variables": self.H.shape[0], "equalities": self.A_eq.shape[0],
                "inequalities": self.C.shape[0]}

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(z (N+1, n), v (N, m))`` from a solution vector."""
        n, m, N = self.n, self.m, self.N
        return y[: (N + 1) * n].reshape(N + 1, n), y[(N + 1) * n:].reshape(N, m)


@dataclass(frozen=True, eq=False)
class NominalOCP(SparseOCP):
    """The QP (4.24) as ``min ½yᵀHy s.t. A_eq y = b(z), C y ≤ u`` over
    ``y = (z_0, …, z_N, v_0, …, v_{N−1})``; ``H`` is twice the thesis cost (4.25), so the
    QP value is ``V_N⁰(z)``."""

    H: np.ndarray
    A_eq: np.ndarray
    C: np.ndarray
    u: np.ndarray
    n: int
    m: int
    N: int

    def b(self, z: np.ndarray) -> np.ndarray:
        """Equality right-hand side for the nominal state ``z_k``."""
        out = np.zeros(self.A_eq.shape[0])
        out[: self.n] = z
        return out

    def qp(self, problem: Problem) -> DenseQP:
        """A fresh solver object (built once per controller)."""
        return DenseQP(self.H, self.A_eq, self.C, tol=problem.tolerances)

    def solve(self, solver: DenseQP, z: np.ndarray):  # noqa: ANN201 - QPResult
        l = np.full(self.C.shape[0], -np.inf)
        return solver.solve(np.zeros(self.H.shape[0]), self.b(z), l, self.u)


def cost_hessian(Q: np.ndarray, R: np.ndarray, P: np.ndarray, N: int) -> np.ndarray:
    """``H`` with ``½yᵀHy = Σ_{t<N} z_tᵀQz_t + v_tᵀRv_t + z_NᵀPz_N`` (4.25), over
    ``y = (z_0, …, z_N, v_0, …, v_{N−1})``."""
    n, m = Q.shape[0], R.shape[0]
    nz = (N + 1) * n
    H = np.zeros((nz + N * m, nz + N * m))
    for t in range(N):
        H[t * n:(t + 1) * n, t * n:(t + 1) * n] = 2 * Q
        H[nz + t * m: nz + (t + 1) * m, nz + t * m: nz + (t + 1) * m] = 2 * R
    H[N * n: nz, N * n: nz] = 2 * P
    return H


def dynamics_rows(A: np.ndarray, B: np.ndarray, N: int) -> np.ndarray:
    """Rows of ``z_{t+1} − A z_t − B v_t = 0``, t = 0..N−1, over the same ``y``."""
    n, m = B.shape
    nz = (N + 1) * n
    A_eq = np.zeros((N * n, nz + N * m))
    for t in range(N):
        r = t * n
        A_eq[r: r + n, (t + 1) * n: (t + 2) * n] = np.eye(n)
        A_eq[r: r + n, t * n: (t + 1) * n] = -A
        A_eq[r: r + n, nz + t * m: nz + (t + 1) * m] = -B
    return A_eq


def nominal_ocp(problem: Problem, P: np.ndarray, Z: HPolytope, V: HPolytope,
                Z_f: HPolytope) -> NominalOCP:
    """(4.24): ``z_{t+1} = Az_t + Bv_t``, ``z_t ∈ Z`` for t = 1..N−1, ``v_t ∈ V`` for
    t = 0..N−1, ``z_N ∈ Z_f``, ``z_0 = z_k``; cost (4.25)."""
    A, B, N = problem.A, problem.B, problem.N
    n, m = problem.n, problem.m
    nz = (N + 1) * n
    nv = N * m
    H = cost_hessian(problem.Q, problem.R, P, N)
    init = np.zeros((n, nz + nv))
    init[:, :n] = np.eye(n)
    A_eq = np.vstack([init, dynamics_rows(A, B, N)])
    rows, rhs = [], []
    for t in range(1, N):
        blk = np.zeros((Z.n_facets, nz + nv))
        blk[:, t * n:(t + 1) * n] = Z.A
        rows.append(blk)
        rhs.append(Z.b)
    for t in range(N):
        blk = np.zeros((V.n_facets, nz + nv))
        blk[:, nz + t * m: nz + (t + 1) * m] = V.A
        rows.append(blk)
        rhs.append(V.b)
    blk = np.zeros((Z_f.n_facets, nz + nv))
    blk[:, N * n: nz] = Z_f.A
    rows.append(blk)
    rhs.append(Z_f.b)
    return NominalOCP(H, A_eq, np.vstack(rows), np.concatenate(rhs), n, m, N)


def moments(problem: Problem) -> DesignMoments:
    """The mean and covariance of d the design uses (Assumption 4.1-3; ``d = w`` without a
    disturbance input): exact where the law has them in closed form, else a safe pair
    ``M ⪰ E[(d − c)(d − c)ᵀ]`` (:mod:`umpc_cli.core.moments`); nothing else of the law is
    used. :func:`requirements` ran before, so a pair exists."""
    got = design_moments(problem.d_distribution)
    assert got is not None  # noqa: S101 - requirements() refused the spec otherwise
    return got


def requirements(problem: Problem) -> None:
    """Everything the method needs, checked at once: one message names every gap.

    Raises
    ------
    AssumptionError
        The law of d has no known mean and covariance, ``constraints.mixed`` is given, no
        input polytope U, or hard input constraints (no ``input_risk``) without a bounded law.
    """
    needs: list[tuple[str, str]] = []
    d = problem.d_distribution
    lift = problem.output_feedback
    if lift is not None:
        from umpc_cli.core.output_feedback import noise_source

        law, _ = noise_source(lift.base)
        if not lift.base.measurement.exact and design_moments(law) is None:
            needs.append(("measurement.noise.distribution",
                          "the mean and covariance of the measurement noise v (its law: "
                          "e.g. {type: gaussian, mean, cov}, or {type: uniform} on "
                          "measurement.noise.set)"))
    if design_moments(d) is None:
        needs.append(("disturbance.distribution",
                      "the mean and covariance of w (Assumption 4.1-3): give a law that has "
                      "them, e.g. {type: gaussian, mean, cov}, {type: truncated_gaussian, "
                      "mean, cov} on disturbance.set, {type: uniform} on a box, ball, "
                      "ellipsoid or full-dimensional polytope of dimension ≤ 6, or "
                      "{type: moments, mean, cov}"))
    if problem.mixed is not None:
        needs.append(("constraints.mixed", "no mixed constraints (ch. 4 has state and input "
                      "constraints only): remove constraints.mixed"))
    if problem.U is None:
        needs.append(("constraints.input", "an input constraint polytope U "
                      "(Assumption 4.1-2)"))
    _, eps_u = risks(problem)
    if eps_u is None and problem.U is not None and (problem.W is None or not bounded_law(d)):
        why = ("w is drawn from a law with unbounded support (Gaussian)" if not bounded_law(d)
               else "no bounded disturbance.set is given")
        needs.append(("controller.chance.input_risk",
                      "a chance constraint on u, controller.chance.input_risk (e.g. 0.2 as in "
                      f"§4.5): inputs are hard without it, and {why}; or else a bounded law "
                      "(disturbance.set with type uniform, truncated_gaussian, vertices or "
                      "samples)"))
    if needs:
        listed = ("; ".join(f"({i}) {what} [{field}]" for i, (field, what) in
                            enumerate(needs, 1)) if len(needs) > 1
                  else f"{needs[0][1]} [{needs[0][0]}]")
        head = f"{METHOD} needs " + (f"{len(needs)} more things: " if len(needs) > 1 else "")
        raise AssumptionError(head + listed,
                              check=needs[0][0], field=needs[0][0],
                              fields=[f for f, _ in needs])


def risks(problem: Problem) -> tuple[float, float | None]:
    """``(ε_x, ε_u)`` from ``controller.chance``: ``ε_x`` defaults to 0.2 (the thesis's
    §4.5); ``ε_u = None`` (no ``input_risk``) means hard input constraints."""
    chance = problem.options.get("chance") or {}
    eps_x = chance.get("state_risk")
    eps_u = chance.get("input_risk")
    return (float(DEFAULT_RISK if eps_x is None else eps_x),
            None if eps_u is None else float(eps_u))


def confidence_set(problem: Problem, mu: np.ndarray, Sigma: np.ndarray, eps: float,
                   G: np.ndarray | None | str = "E") -> tuple[ConvexSet, float]:
    """``Pr(w ∈ C) ≥ 1 − ε`` from the moments alone, and ``1 − μᵀΣ⁻¹μ ε/q`` (> 0 iff
    0 ∈ int of the ellipsoid, Assumption 4.3).

    ``C = E(Σ_ω, μ_ω, n/ε)`` (4.12); with ``w = E d`` the Chebyshev ellipsoid is built on d,
    ``C = E·E(Σ_d, μ_d, q/ε)`` (support ``μ_dᵀEᵀy + √(q yᵀEΣ_dEᵀy/ε)``): no inverse of the
    singular ``Cov[w] = EΣ_dEᵀ`` is taken, and the bound is the exact Chebyshev bound for d.
    ``G`` (default ``"E"``: the problem's E) maps the ellipsoid instead: output feedback's
    ``Γ`` of ``ω = [d; η]``, so that ``Pr(Γω ∈ Γ·E(Σ_ω, μ_ω, (q+p)/ε)) ≥ 1 − ε``.
    """
    Ed = ppi.chebyshev_ellipsoid(mu, Sigma, eps)
    om = ppi.origin_margin(Ed)
    G = problem.E if isinstance(G, str) else G
    return (Ed if G is None else LinearImage(G, Ed)), om


def _ppi(model: ErrorModel, eps: float | None, normals: np.ndarray | None, label: str,
         problem: Problem, checks: list[Check], rows: np.ndarray | None = None,
         sets_info: dict | None = None) -> ppi.TroddenResult:
    """R^ε(q*) with Assumption 4.3, the LP status, Prop. 4.3 and boundedness checked, for
    the error ``s⁺ = A s + G ω`` of ``model`` (full state: A_K; output feedback: Φ).

    ``eps = None`` (hard constraints): R is RPI for every ``G ω`` in its bounded set (the
    same LP with ``d_i = h(G(D × V), p_i)``), so the constraint holds with probability one.
    """
    A_K = model.A
    of = model.stacked is not None
    sym = "q+p" if of else ("q" if problem.E is not None else "n")
    if eps is None:
        E = hard_support_set(problem) if not of else _hard_stacked(model)
        what = (f"R_{label} RPI for every w ∈ W" + (", v ∈ V" if of else "")
                + " (hard constraints)")
    else:
        E, om = confidence_set(problem, model.mom.mean, model.mom.cov, eps,
                               G=model.G if of else "E")
        on_d = " on ω = (d, η), mapped by Γ" if of else (" on d" if problem.E is not None
                                                         else "")
        checks.append(Check(f"0 ∈ int E(Σ, μ, {sym}/ε_{label}){on_d} (Assumption 4.3)", om > 0,
                            om, f"1 − μᵀΣ⁻¹μ ε/{model.dim} = {om:.4g}",
                            "disturbance.distribution"))
        what = (f"R_{label} PPI with probability 1 − ε_{label} = {1 - eps:g} (Prop. 4.3)"
                + (" for ξ = (e, x̂ − z)" if of else ""))
    try:
        res = _r_set(A_K, E, normals, label, problem, rows)
    except AssumptionError as exc:
        checks.append(Check(f"Trodden LP (4.23) for R_{label} bounded", False, None,
                            exc.message, "feedback.K"))
        raise AssumptionError(f"{METHOD}: {exc.message}", check=exc.check,
                              field="feedback.K", checks=checks,
                              rho=exc.context.get("rho")) from exc
    checks.append(Check(f"Trodden LP (4.23) for R_{label} optimal", True, float(res.c.sum()),
                        f"Σc* = {res.c.sum():.6g}, {res.lp_iterations} simplex iterations"
                        if res.lp_iterations else f"Σc* = {res.c.sum():.6g} on "
                        f"{res.R.n_facets} adaptive normals (fixed point of (4.23) by policy "
                        "iteration)"))
    res = _strict(A_K, res, E)
    margins = ppi.ppi_margins(A_K, res.R, E)
    worst = float(margins.min())
    ok = worst >= 0.0
    if sets_info is not None:
        sets_info[f"R_{label}"] = {"facets": res.R.n_facets, "certified_margin": worst,
                                   **({"space": "xi = [e; x_hat - z]"} if of else {})}
    why = (("w ∈ W, v ∈ V almost surely" if of else "w ∈ W almost surely") if eps is None
           else ("Pr(ξ_k ∈ R) ≥ 1 − ε by the Chebyshev bound (4.12) on ω = (d, η)" if of
                 else "Pr(s_k ∈ R) ≥ 1 − ε by the Chebyshev bound (4.12)"))
    A_name = "Φ" if of else "A_K"
    checks.append(Check(
        what, ok, worst,
        f"min_j q_j − h(R, {A_name}ᵀp_j) − h(E, p_j) = {worst:.3g} over {len(margins)} "
        f"normals ({A_name} R ⊕ E ⊆ R, (4.17)); {why}"))
    bounded = res.R.is_bounded()
    checks.append(Check(f"R_{label} bounded", bounded, None,
                        "finite support on ±e_i (the normals span ℝⁿ positively)",
                        "controller.normals"))
    return res


def _hard_stacked(model: ErrorModel) -> ConvexSet:
    """``Γ (D × V)`` for hard constraints with output feedback.

    Raises
    ------
    AssumptionError
        Without bounded sets and laws of both w and v.
    """
    if model.hard is None:
        raise AssumptionError(
            f"{METHOD}: input constraints are hard unless controller.chance.input_risk is "
            "given; with output feedback u = v + K(x̂ − z) moves with L(Ce + v), so a hard "
            "constraint needs bounded laws on disturbance.set and measurement.noise.set; "
            "give controller.chance.input_risk or the sets",
            check="hard input constraints", field="controller.chance.input_risk")
    return model.hard


def _strict(A_K: np.ndarray, res: ppi.TroddenResult, E: ConvexSet) -> ppi.TroddenResult:
    """``R`` with an independent (4.17) margin ≥ 0: the LP (4.23)'s optimum ``q*`` is a fixed
    point, so its active rows have margin 0 ± rounding (DC-DC: −9e-17); ``θR``, θ − 1 of
    the order of that defect (:func:`~umpc_cli.core.synthesis.template.certified`), has
    margin ≥ 0 by fresh LPs. The caller's check passes on that margin, never a tolerance."""
    from umpc_cli.core.synthesis.template import certified

    R, _ = certified(A_K, res.R, E)
    return res if R is res.R else replace(res, R=R, q=R.b)


def _r_set(A_K: np.ndarray, E: ConvexSet, normals: np.ndarray | None, label: str,
           problem: Problem, rows: np.ndarray | None) -> ppi.TroddenResult:
    """R on the given normals by the LP (4.23); with ``normals = None`` (the default for
    n > 2), or when the 2-D default of 66 normals admits no RPI set, on adaptive normals
    (:func:`umpc_cli.core.synthesis.template.adaptive_ppi`: bounded, within 5 % of the
    ellipsoid's minimal RPI bound or ``controller.options.max_facets`` facets); ``rows``
    are the directions the tightenings (4.26) use."""
    from umpc_cli.core.synthesis.template import DEFAULT_MAX_FACETS, adaptive_ppi, unit_rows

    if normals is not None:
        try:
            return ppi.trodden_lp(A_K, normals, E.support(normals), tol=problem.tolerances,
                                  name=f"R_{label}")
        except AssumptionError:
            if problem.options.get("normals") is not None:
                raise
    rows = unit_rows(rows) if rows is not None and rows.size else np.zeros((0, problem.n))
    res, _ = adaptive_ppi(A_K, E, rows, tol=problem.tolerances, name=f"R_{label}",
                          progress=problem.budget.tick,
                          max_facets=int(problem.options.get("max_facets", DEFAULT_MAX_FACETS)))
    return res


def hard_support_set(problem: Problem) -> ConvexSet:
    """W, for constraints that must hold for every disturbance (no risk given).

    Raises
    ------
    AssumptionError
        Without a bounded ``disturbance.set``, or when w is drawn from a Gaussian (whose
        support is unbounded, so no constraint on ``u = v + K s`` can be hard).
    """
    fix = "give controller.chance.input_risk (a chance constraint on u)"
    if problem.W is None:
        raise AssumptionError(
            f"{METHOD}: input constraints are hard unless controller.chance.input_risk is "
            f"given, and a hard constraint needs a bounded disturbance.set; {fix} or the set",
            check="hard input constraints", field="controller.chance.input_risk")
    if not bounded_law(problem.d_distribution):
        raise AssumptionError(
            f"{METHOD}: input constraints are hard unless controller.chance.input_risk is "
            f"given, but w is drawn from a law with unbounded support (Gaussian); {fix}",
            check="hard input constraints", field="controller.chance.input_risk")
    return problem.W


def bounded_law(d: Distribution | None) -> bool:
    """The law draws from a bounded set (not a Gaussian, nor moments sampled as one)."""
    if isinstance(d, Moments):
        return bounded_law(d.sample_as)
    return not isinstance(d, Gaussian)


def chance_block(eps_x: float | None, eps_u: float | None, has_x: bool, has_u: bool,
                 explicit: dict) -> dict:
    """design.json's ``chance``: each constraint group as hard or with its risk, and
    whether the value was given or is the default."""
    out = {}
    for group, eps, has, key in (("state", eps_x, has_x, "state_risk"),
                                 ("input", eps_u, has_u, "input_risk")):
        if not has:
            continue
        src = "spec" if explicit.get(key) is not None else "default"
        out[group] = ({"kind": "hard", "source": src} if eps is None
                      else {"kind": "chance", "risk": eps, "source": src})
    return out


def _nonempty_check(name: str, S: HPolytope, field: str) -> Check:
    """``0 ∈ int S`` ⇔ every right-hand side > 0 (Assumption 4.4)."""
    worst = float(S.b.min()) if S.n_facets else np.inf
    return Check(name, worst > 0, worst if np.isfinite(worst) else None,
                 f"smallest right-hand side {worst:.6g} (0 ∈ int ⇔ all > 0)", field)


@register(METHOD)
def design(problem: Problem) -> Design:
    """Offline part of Algorithm 1: R_x, R_u, Z, V, Z_f, every assumption of ch. 4 checked.

    Raises
    ------
    AssumptionError
        Anything :func:`requirements` names (every gap at once), an unbounded Trodden
        LP (``A_K`` not stable), or an empty ``Z_f`` (:class:`EmptySetError`).
    """
    timer = Timer(problem.budget)
    requirements(problem)
    A, B, n = problem.A, problem.B, problem.n
    X = problem.X if problem.X is not None else HPolytope(np.zeros((0, n)), np.zeros(0))
    eps_x, eps_u = risks(problem)
    with timer("gains"):
        g = gains(problem)
    K, P, K_f = g.K, g.P, g.K_f
    A_K, A_Kf = A + B @ K, A + B @ K_f
    model = error_model(problem, K)
    mom = model.mom
    Sigma = mom.cov
    of = model.stacked is not None
    checks = [
        schur_check("A_K Schur (Assumption 4.2)", A_K, problem, "feedback.K"),
        schur_check("A_K_f Schur (Assumption 4.5)", A_Kf, problem, "feedback.K_f"),
        Check("Σ of ω = (d, η) ≻ 0 (Assumption 4.1-3, w and v)" if of else
              "Σ_d ≻ 0 (Assumption 4.1-3, on d)" if problem.E is not None else
              "Σ_ω ≻ 0 (Assumption 4.1-3)", min_eig_sym(Sigma) > 0, min_eig_sym(Sigma),
              f"min eigenvalue {min_eig_sym(Sigma):.3g}", "disturbance.distribution"),
        Check("mean and covariance of w and v (Assumption 4.1-3)" if of else
              "mean and covariance of d (Assumption 4.1-3)" if problem.E is not None else
              "mean and covariance of w (Assumption 4.1-3)", True, None,
              mom.how + ("" if mom.exact else "; the Chebyshev bound (4.12) holds for any "
                        "M ⪰ E[(w − c)(w − c)ᵀ]"), "disturbance.distribution"),
        Check("Q ≻ 0, R ≻ 0 (4.25)", min(min_eig_sym(problem.Q), min_eig_sym(problem.R)) > 0,
              min(min_eig_sym(problem.Q), min_eig_sym(problem.R)),
              "smallest eigenvalue of Q and R", "cost"),
        Check("P ≻ 0 (4.25)", min_eig_sym(P) > 0, min_eig_sym(P),
              f"min eigenvalue {min_eig_sym(P):.6g}", "cost.P"),
    ]
    r_opt = problem.options.get("normals")
    ns = model.A.shape[0]  # n, or 2n for the stacked error of output feedback
    r = r_opt if r_opt is not None else (66 if ns == 2 else None)  # None: adaptive normals
    normals = (None if r is None else
               ppi.template_normals(ns, r, np.random.default_rng(NORMALS_SEED)))
    with timer("R_x, R_u (Trodden LP + PPI check)"):
        # directions of the tightenings (4.26): rows of x = z + M_x s and u = v + M_u s
        rows = np.vstack([X.A @ model.M_x, problem.U.A @ model.M_u])
        sets_info: dict = {}
        res_x = _ppi(model, eps_x, normals, "x", problem, checks, rows, sets_info)
        res_u = res_x if eps_u == eps_x else _ppi(model, eps_u, normals, "u",
                                                  problem, checks, rows, sets_info)
        if res_u is res_x:
            sets_info["R_u"] = dict(sets_info["R_x"])
    with timer("Z, V (4.26)"):
        Z = ppi.tighten(X, res_x.R, model.M_x)  # X ⊖ M_x R_x
        V = ppi.tighten(problem.U, res_u.R, model.M_u)  # U ⊖ M_u R_u
    checks.append(_nonempty_check("Z nonempty, 0 ∈ int Z (Assumption 4.4)", Z, "constraints.state"))
    checks.append(_nonempty_check("V nonempty, 0 ∈ int V (Assumption 4.4)", V, "constraints.input"))
    if of:  # e widens R: say which set is empty, before Z_f's construction fails on it
        raise_on_failure(checks, METHOD)
    with timer("Z_f (maximal PI)"):
        zf = ppi.bounded_terminal_set(
            A_Kf, K_f, Z, V, None if of else res_x.R, A_K, max_facets=max_facets(problem),
            tol=problem.tolerances, max_iter=int(problem.options.get("max_iterations", 200)))
    Z_f = zf.set
    zc = certify_rpi(A_Kf, Z_f, None).worst
    Y = ppi.terminal_constraints(K_f, Z, V)
    inside = float(np.min(Y.b - Z_f.support(Y.A)))
    sets_info["Z_f"] = {"facets": Z_f.n_facets, "certified_margin": zc,
                        "containment_margin": inside, "exact_maximal": zf.exact_maximal}
    checks.append(Check("Z_f nonempty, PI (certificate), within max_facets, in Z ∩ {K_f z ∈ V} "
                        "(Assumption 4.5-1)",
                        bool(Z_f.b.min() > 0) and zc >= 0.0 and inside >= 0.0, min(zc, inside),
                        f"{zf.how}; worst PI margin {zc:.3g}, margin inside Z ∩ {{K_f z ∈ V}} "
                        f"{inside:.3g} (fresh LPs over Z_f; both must be ≥ 0)"))
    dm = ppi.decrease_margin(A_Kf, K_f, P, problem.Q, problem.R)
    dtol = ppi.DECREASE_RTOL * max(1.0, float(np.linalg.norm(P, 2)))
    checks.append(Check(
        "terminal decrease (4.28)", dm >= -dtol, dm,
        f"λ_min(P − A_KfᵀPA_Kf − Q − K_fᵀRK_f) = {dm:.3g} (tolerance −{dtol:.1e}"
        f"{'; holds only up to rounding' if -dtol <= dm < 0 else ''})", "cost.P"))
    data: dict = {"normals": normals}
    if problem.reference is not None:
        with timer("Omega_t (invariant set for tracking)"):
            data["tracking"], data["Y"] = nominal_tracking(problem, Z, V, K_f, P)
        checks += data["tracking"].checks
    with timer("QP (4.24) build"):
        ocp = nominal_ocp(problem, P, Z, V, Z_f)
    info: dict = {"normals": int(res_x.R.n_facets if normals is None else normals.shape[0]),
                  "eps_x": eps_x, "eps_u": eps_u,
                  "moments": {"mean": mom.mean, "cov": mom.cov, "exact": mom.exact,
                              "how": mom.how, "beta": mom.beta},
                  "chance": chance_block(eps_x, eps_u, problem.X is not None, True,
                                         problem.options.get("chance") or {}),
                  "trodden_lp_iterations_x": res_x.lp_iterations,
                  "trodden_lp_iterations_u": res_u.lp_iterations,
                  "Z_f_iterations": zf.iterations, "Z_f_inequalities": Z_f.n_facets,
                  "decrease_margin": dm, "x0_outside_X_allowed": True}
    if problem.x0 is not None and problem.reference is None:  # with a reference the QP
        # run is the tracking one (θ, Ω_λ; its stage 0 needs x₀ ∈ Z): the design's
        # initial-state check solves it at x₀ with the controller that runs
        with timer("V_N0(z0)"):
            checks.append(_x0_check(problem, ocp, X, info))
    R_x, R_u = res_x.R, res_u.R
    if of:  # the sets of ξ stay in data; design.json shows their images in x and u
        data.update({"R_xi_x": R_x, "R_xi_u": R_u})
        R_x, R_u = _image(model.M_x, R_x, n), _image(model.M_x, R_u, n)
        info["stacked_error"] = stacked_info(model, problem)
        for k in ("R_x", "R_u"):
            sets_info[k]["shown"] = ("outer template of M_x R (x − z = M_x ξ): the design "
                                     "uses the support of R in ξ-space")
    return Design(
        method=METHOD, problem=problem, K=K, P=P, K_f=K_f,
        sets={"R_x": R_x, "R_u": R_u, "Z": Z, "V": V, "Z_f": Z_f,
              **({"Omega_t": data["tracking"].Omega} if "tracking" in data else {})},
        tightening={"h_x": X.b - Z.b, "h_u": problem.U.b - V.b, "q_x": res_x.q,
                    "q_u": res_u.q},
        checks=checks, qp_size=ocp.size, timings_s=timer.timings, info=info,
        sets_info={**sets_info, **({"Omega_t": data["tracking"].info} if "tracking" in data
                                   else {})},
        data={"ocp": ocp, **data},
    )


def _image(M: np.ndarray, R: HPolytope, n: int) -> HPolytope:
    """An outer template of ``M R`` in ℝⁿ: ``{y : p_iᵀy ≤ h(R, Mᵀp_i)}`` on the normals of
    (4.20) (for the report; the design uses h(R, Mᵀa) on its own rows)."""
    P = ppi.template_normals(n, 36 if n == 2 else 12 * n, np.random.default_rng(NORMALS_SEED))
    return HPolytope(P, R.support(P @ M))


def stacked_info(model: ErrorModel, problem: Problem) -> dict:
    """design.json ``info.stacked_error``: Φ, Γ and the stationary covariances of ξ, of
    the true-state error ``x − z = M_x ξ`` and of the estimation error e, next to the
    full-state ``Σ_s = A_K Σ_s A_Kᵀ + Σ_w`` (the price of measuring y instead of x)."""
    import scipy.linalg as sla

    S = model.stacked
    n = problem.n
    Sig = S.covariance(model.mom.cov)
    base = problem.output_feedback.base
    A_K = model.A[n:, n:]
    E_w = np.eye(n) if base.E is None else base.E
    M_d = model.mom.cov[:E_w.shape[1], :E_w.shape[1]]
    full = sla.solve_discrete_lyapunov(A_K, E_w @ M_d @ E_w.T)
    return {"Phi": S.Phi, "Gamma": S.Gamma, "M_x": S.M_x, "M_u": S.M_u,
            "rho_Phi": float(max(abs(np.linalg.eigvals(S.Phi)))),
            "stationary_cov_xi": Sig, "stationary_cov_x_minus_z": S.M_x @ Sig @ S.M_x.T,
            "stationary_cov_e": Sig[:n, :n], "full_state_stationary_cov": full,
            "chebyshev_dimension": model.dim}


def nominal_tracking(problem: Problem, Z: HPolytope, V: HPolytope, K_f: np.ndarray,
                     P: np.ndarray):  # noqa: ANN201 - (TrackingDesign, StageConstraints)
    """MPC for tracking (Limon et al. 2008) on the nominal system of (4.24): the stage set
    is ``z ∈ Z, v ∈ V`` (4.26) (normalized to ``C z + D v ≤ 1``), the steady states are
    λ-admissible in it and Ω_λ (PI for ``z⁺ = A_{K_f} z + B(M_u − K_f M_x)θ``) replaces Z_f.
    The nominal z is deterministic (4.29), so the tightening by R_x, R_u already in Z, V
    keeps each stage's chance constraint (Prop. 4.3) for every r."""
    from umpc_cli.core.problem import StageConstraints
    from umpc_cli.core.synthesis.tracking import design_tracking

    n, m = problem.n, problem.m
    C = np.vstack([Z.A / Z.b[:, None], np.zeros((V.n_facets, n))])
    D = np.vstack([np.zeros((Z.n_facets, m)), V.A / V.b[:, None]])
    labels = tuple(f"Z[{i}]" for i in range(Z.n_facets)) + tuple(
        f"V[{j}]" for j in range(V.n_facets))
    Y = StageConstraints(C, D, labels)
    tr = design_tracking(problem, Y, np.zeros(Y.n_rows), K_f, P)
    failed = [c for c in tr.checks if not c.ok]
    if failed:
        raise AssumptionError(f"{METHOD}: {failed[0].name}: {failed[0].detail}",
                              check=failed[0].name, checks=tr.checks)
    return tr, Y


def _x0_check(problem: Problem, ocp: NominalOCP, X: HPolytope, info: dict) -> Check:
    """``z_0 = x_0`` (Algorithm 1, as in §4.5) must lie in the feasible set 𝕏_N of (4.24).

    x₀ itself may lie outside X: (4.24) constrains z only for t ≥ 1 (papers.md §8.6).
    """
    x0 = np.asarray(problem.x0, dtype=float)
    res = ocp.solve(ocp.qp(problem), x0)
    outside = X.n_facets > 0 and not bool(X.contains(x0))
    note = (" x0 lies outside X, which (4.24) allows: z is constrained only for t ≥ 1,"
            " and x0 itself is not counted as a violation (k ≥ 1 in (4.2))." if outside else "")
    if res.ok:
        info["V_N0_z0"] = float(res.value)
        return Check("z_0 = x_0 ∈ 𝕏_N (Algorithm 1)", True, float(res.value),
                     f"V_N⁰(z_0) = {res.value:.6g}.{note}", "simulation.x0")
    return Check("z_0 = x_0 ∈ 𝕏_N (Algorithm 1)", False, None,
                 f"the QP (4.24) at z_0 = x_0 is {res.status.value}.{note}", "simulation.x0")
