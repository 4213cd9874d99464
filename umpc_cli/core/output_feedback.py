"""Output feedback by a problem transformation, once for every tube method (Mayne,
Raković, Findeisen and Allgöwer, "Robust output feedback model predictive control of
constrained linear systems", Automatica 42 (2006) 1217–1222).

With ``y = C x + v`` (v ∈ V) and the observer ``x̂⁺ = A x̂ + B u + L (y − C x̂)`` the
estimation error ``e = x − x̂`` and the estimate obey

    e⁺ = (A − LC) e + w − L v,                       (Mayne et al. (5))
    x̂⁺ = A x̂ + B u + δ,   δ = L (C e + v).            (Mayne et al. (4))

If E is RPI for ``e⁺ = (A − LC) e + ω``, ``ω ∈ W ⊕ (−L V)``, and ``e₀ ∈ E`` (``x̂₀ = x₀``:
``e₀ = 0``), then ``e_k ∈ E`` for all k, so ``δ_k ∈ W̄ = L (CE ⊕ V)`` and the estimate is a
system ``x̂⁺ = A x̂ + B u + δ`` with a bounded disturbance. A full-state robust method
designed for x̂ with disturbance set W̄ and the constraints tightened by E,

    x = x̂ + e ∈ X   ⇐   x̂ ∈ X ⊖ E,    (C x + D u ≤ b   ⇐   C x̂ + D u ≤ b − h(E, Cᵀ)),

keeps the TRUE x and u in the constraints at every step: :func:`lift` builds that problem
(the constraints rows tightened by the support of E, eq. (3.3) rows kept in the groups the
user wrote). ``W̄ = L D̄`` with ``D̄ = CE ⊕ V ⊂ ℝ^p`` is flat when p < n; like the rate
lift's, it is a disturbance-input image (``E_w = L``), handled by support functions.

:class:`~umpc_cli.core.controllers.output_feedback.OutputFeedbackController` keeps x̂ per
run, so that the closed loop, the API and simulation.json read y and speak of the true x.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from umpc_cli.core.problem import OutputFeedbackLift, Problem
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, LinearImage, NormBall, VPolytope
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.errors import AssumptionError


def vertices(S: ConvexSet, field: str) -> np.ndarray:
    """The vertices (rows) of a polytopic set: a box, a 1/∞-norm ball, a V- or H-polytope,
    or a linear image of one.

    Raises
    ------
    AssumptionError
        S is not polytopic (naming ``field``): the error sets are built from vertex sums.
    """
    if isinstance(S, LinearImage):
        return vertices(S.inner, field) @ S.M.T
    if isinstance(S, Box | VPolytope | HPolytope) or (isinstance(S, NormBall) and S.p != 2):
        return np.atleast_2d(S.vertices())
    raise AssumptionError(f"output feedback with a tube method needs a polytopic set, not a "
                          f"{type(S).__name__}", check=f"{field} polytopic", field=field)


def _hull(P: np.ndarray) -> np.ndarray:
    """The extreme points of the rows of P (an interval's ends for one column; all points
    when they are not full-dimensional)."""
    if P.shape[1] == 1:
        return np.array([[P.min()], [P.max()]])
    from scipy.spatial import ConvexHull, QhullError

    try:
        return P[ConvexHull(P).vertices]
    except (QhullError, ValueError):
        return P


def sum_points(*parts: np.ndarray) -> np.ndarray:
    """The extreme points of the Minkowski sum of the polytopes conv(parts[i])."""
    S = np.zeros((1, parts[0].shape[1]))
    for P in parts:
        S = _hull((S[:, None, :] + P[None, :, :]).reshape(-1, S.shape[1]))
    return S


def error_disturbance(base: Problem, L: np.ndarray) -> ConvexSet:
    """The set ``W ⊕ (−L V)`` of ``ω = w − L v`` that drives e (v = 0: W itself); a
    V-polytope, or the image ``[E_w, −L] (D × V)`` when it is flat in ℝⁿ."""
    meas = base.measurement
    assert meas is not None and base.W is not None
    if meas.exact:
        return base.W
    n = base.n
    D = base.d_set
    E_w = np.eye(n) if base.E is None else base.E
    Vd = vertices(D, "disturbance.set")
    Vv = vertices(meas.V, "measurement.noise.set")
    M = np.hstack([E_w, -L])
    if np.linalg.matrix_rank(M) == n:
        return VPolytope(sum_points(Vd @ E_w.T, Vv @ (-L).T))
    prod = np.array([np.concatenate([d, v]) for d in Vd for v in Vv])
    return LinearImage(M, VPolytope(prod))


def observation_set(C: np.ndarray, E: HPolytope, V: ConvexSet | None) -> VPolytope:
    """``D̄ = CE ⊕ V ⊂ ℝ^p``, the set of ``C e + v`` (Mayne et al.: ``δ ∈ L D̄``)."""
    parts = [E.vertices() @ C.T]
    if V is not None:
        parts.append(vertices(V, "measurement.noise.set"))
    return VPolytope(sum_points(*parts))


def tightened_rows(base: Problem, E: HPolytope) -> dict[str, np.ndarray]:
    """``h(E, a)`` for every constraint row on x: ``state`` (rows of X), ``output`` (rows
    ``H_y C_y`` of y = C_y x + D_y u) and ``mixed`` (rows C of C x + D u ≤ b)."""
    out: dict[str, np.ndarray] = {}
    if base.X is not None:
        out["state"] = E.support(base.X.A)
    rows = base.output_rows()
    if rows is not None:
        out["output"] = E.support(rows[0])
    if base.mixed is not None:
        out["mixed"] = E.support(base.mixed[0])
    return out


def lift(base: Problem, L: np.ndarray, E: HPolytope | None, *, gain: str = "kalman",
         rho: float = float("nan")) -> Problem:
    """The problem of the estimate x̂ (module docstring): disturbance ``W̄ = L (CE ⊕ V)``,
    constraint rows on x tightened by ``h(E, ·)``; U, the cost and x₀ (``x̂₀ = x₀``)
    unchanged. ``E = None``: the problem of x̂ is that of x (nominal's certainty
    equivalence; smpc-ppi, which reads the stacked error ξ from L and the base problem).
    smpc-prs (:data:`ONE_STEP`): X is kept, its one-step chance rows are tightened by
    ``hE["state"] = h(AE, f_i)`` inside the method (docs/smpc_prs.md, output feedback)."""
    meas = base.measurement
    assert meas is not None
    if E is None:  # nominal (certainty equivalence), smpc-ppi (the stacked error ξ)
        return replace(base, output_feedback=OutputFeedbackLift(base, L, None, None, {}, gain,
                                                                rho))
    D_bar = observation_set(meas.C, E, meas.V)
    if base.method in ONE_STEP:  # smpc-prs: x⁺ = A x̂ + B u + A e + w, e ∈ E
        hE = {} if base.X is None else {"state": E.support(base.X.A @ base.A)}
        return replace(
            base, W=LinearImage(L, D_bar), distribution=None, E=L,
            E_form="output-feedback lift: δ = L (C e + v) ∈ L (CE ⊕ V), e ∈ E",
            set_probability=None,
            output_feedback=OutputFeedbackLift(base, L, E, D_bar, hE, gain, rho))
    hE = tightened_rows(base, E)
    X = None if base.X is None else HPolytope(base.X.A, base.X.b - hE["state"])
    Y_out = base.Y_out
    if Y_out is not None:
        Y_out = HPolytope(Y_out.A, Y_out.b - hE["output"])
    mixed = base.mixed
    if mixed is not None:
        mixed = (mixed[0], mixed[1], mixed[2] - hE["mixed"])
    return replace(
        base, X=X, Y_out=Y_out, mixed=mixed, W=LinearImage(L, D_bar), distribution=None,
        E=L, E_form="output-feedback lift: δ = L (C e + v) ∈ L (CE ⊕ V), e ∈ E",
        set_probability=None,
        output_feedback=OutputFeedbackLift(base, L, E, D_bar, hE, gain, rho))


def noiseless_output(problem: Problem, X: np.ndarray) -> np.ndarray:
    """What a controller of ``problem`` reads at the states X without noise: ``X Cᵀ`` with
    a measurement (its first step acts on x̂₀ = x₀ alone), else X itself."""
    meas = problem.measurement
    return X if meas is None else np.asarray(X, dtype=float) @ meas.C.T


# --- stochastic output feedback (smpc-ppi, smpc-prs) ------------------------------------

STACKED = ("smpc-ppi",)
"""Methods whose chance constraints read the stacked error ξ = [e; x̂ − z] (its moments)."""
ONE_STEP = ("smpc-prs",)
"""Methods with a one-step chance constraint on the true state and a robust remainder: E
(robust) and W̄ (Mayne et al.) for the remainder, the law of w for the last step."""


@dataclass(frozen=True, eq=False)
class StackedError:
    """The error of stochastic output feedback (docs/smpc_ppi.md "Output feedback").

    With the observer ``x̂⁺ = A x̂ + B u + L (y − C x̂)``, ``y = C x + v``, the nominal
    ``z⁺ = A z + B v̄`` and ``u = v̄ + K (x̂ − z)``, the errors ``e = x − x̂`` and
    ``ŝ = x̂ − z`` obey

        e⁺ = (A − LC) e + w − L v,     ŝ⁺ = (A + BK) ŝ + L C e + L v,

    so ``ξ = [e; ŝ]`` is linear, ``ξ⁺ = Φ ξ + Γ ω`` with ``ω = [d; η]`` (``w = E_w d``,
    ``v = F η``) and

        Φ = [[A − LC, 0], [LC, A + BK]],   Γ = [[E_w, −LF], [0, LF]].

    The true state and input are ``x = z + M_x ξ``, ``M_x = [I I]``, and
    ``u = v̄ + M_u ξ``, ``M_u = [0 K]``. Its mean and covariance obey
    ``μ⁺ = Φ μ + Γ μ_ω``, ``Σ⁺ = Φ Σ Φᵀ + Γ Σ_ω Γᵀ`` (μ₀ = 0, Σ₀ = 0: x̂₀ = z₀ = x₀), the
    recursion (4.10)–(4.11) of ch. 4 with A_K → Φ; ``Φ`` is block triangular, Schur iff
    A − LC and A + BK are. An exact measurement (v = 0) drops η.
    """

    Phi: np.ndarray
    Gamma: np.ndarray
    M_x: np.ndarray
    M_u: np.ndarray

    def covariance(self, cov: np.ndarray, steps: int | None = None) -> np.ndarray:
        """``Σ_k`` of ξ after ``steps`` steps from Σ₀ = 0, or the stationary
        ``Σ_∞ = Φ Σ_∞ Φᵀ + Γ Σ_ω Γᵀ`` (discrete Lyapunov equation) for ``steps=None``."""
        Q = self.Gamma @ np.atleast_2d(cov) @ self.Gamma.T
        if steps is None:
            import scipy.linalg as sla

            return sla.solve_discrete_lyapunov(self.Phi, Q)
        S = np.zeros_like(self.Phi)
        for _ in range(steps):
            S = self.Phi @ S @ self.Phi.T + Q
        return S


def stacked_error(base: Problem, K: np.ndarray, L: np.ndarray) -> StackedError:
    """Φ, Γ, M_x, M_u of :class:`StackedError` for the problem of the true x."""
    meas = base.measurement
    assert meas is not None
    A, B, C, n = base.A, base.B, meas.C, base.n
    E_w = np.eye(n) if base.E is None else base.E
    Phi = np.block([[A - L @ C, np.zeros((n, n))], [L @ C, A + B @ K]])
    Gamma = np.vstack([E_w, np.zeros((n, E_w.shape[1]))])
    if not meas.exact:
        LF = L if meas.F is None else L @ meas.F
        Gamma = np.hstack([Gamma, np.vstack([-LF, LF])])
    return StackedError(Phi, Gamma, np.hstack([np.eye(n), np.eye(n)]),
                        np.hstack([np.zeros((K.shape[0], n)), K]))


def noise_source(base: Problem) -> tuple[object | None, ConvexSet | None]:
    """The law and the bounded set of η (``v = F η``; ``v`` itself without F); ``(None,
    None)`` for an exact measurement."""
    meas = base.measurement
    assert meas is not None
    if meas.exact:
        return None, None
    law, V = meas.noise, meas.V
    if meas.F is not None:
        law = getattr(law, "inner", law)
        V = getattr(V, "inner", V)
    return law, V


def source_set(base: Problem, S: StackedError) -> ConvexSet:
    """``Γ (D × V_η)``, the bounded set of ``Γ ω`` (hard constraints on ξ)."""
    D = base.d_set
    assert D is not None
    Vd = vertices(D, "disturbance.set")
    _, V = noise_source(base)
    if V is None:
        return LinearImage(S.Gamma, VPolytope(Vd))
    Vv = vertices(V, "measurement.noise.set")
    prod = np.array([np.concatenate([d, v]) for d in Vd for v in Vv])
    return LinearImage(S.Gamma, VPolytope(prod))
