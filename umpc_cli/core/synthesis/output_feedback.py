"""The output-feedback design around any tube method (Mayne et al. 2006; the transformation
is :mod:`umpc_cli.core.output_feedback`): the observer gain L, the certified RPI set E of
the estimation error, the problem of x̂, then the method's own design on it, unchanged.

nominal designs by certainty equivalence on x̂ (no E, no tightening, no guarantee: its
checks say so).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from umpc_cli.core.output_feedback import ONE_STEP, STACKED, error_disturbance, lift
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.flat import mrpi_outer_relint
from umpc_cli.core.sets.invariant import certify_rpi
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.common import Timer, law_outside_set, raise_on_failure
from umpc_cli.core.synthesis.observer import covariance, observer
from umpc_cli.core.synthesis.registry import Design, DesignFn
from umpc_cli.core.synthesis.template import DEFAULT_MAX_FACETS, certified, template_rpi
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError

CERTAINTY_EQUIVALENCE = ("nominal",)
"""Methods that design on x̂ as if it were x (no error set, no guarantee)."""


def error_set(A_L: np.ndarray, W_e: ConvexSet, rows: np.ndarray, problem: Problem,
              timer: Timer) -> tuple[HPolytope, dict]:
    """E: an RPI outer approximation of the minimal RPI set of ``e⁺ = (A − LC) e + ω``,
    ``ω ∈ W_e``, as the rigid tube's S is built (:func:`~umpc_cli.core.synthesis.tube.
    cross_section`): the explicit ε-outer polygon for n = 2 (within ``max_facets``), else
    the template RPI set on the constraint normals ``rows``; certified by fresh LPs."""
    eps = float(problem.options.get("mrpi_epsilon", 1e-4))
    budget = int(problem.options.get("max_facets", DEFAULT_MAX_FACETS))
    with timer("E (ε-outer mRPI of A − LC)"):
        mrpi = mrpi_outer_relint(A_L, W_e, eps)
    if A_L.shape[0] == 2 and W_e.is_polytopic:
        with timer("E certificate"):
            P = mrpi.to_hpolytope()
            if P.n_facets <= budget:
                E, _ = certified(A_L, P, W_e, problem.tolerances)
                return E, {"epsilon_requested": eps, "epsilon_of_F": mrpi.epsilon,
                           "mrpi_s": mrpi.s}
    with timer("E (template RPI)"):
        t = template_rpi(A_L, W_e, mrpi.set, rows, max_facets=budget, tol=problem.tolerances,
                         name="E", progress=problem.budget.tick)
    return t.set, {"epsilon_requested": eps, "excess_over_F": t.excess,
                   "refinement_rounds": t.rounds, "mrpi_s": mrpi.s}


def _noise_checks(base: Problem) -> list[Check]:
    """The noise set a tube method needs (bounded, the law inside it)."""
    meas = base.measurement
    assert meas is not None
    if meas.exact:
        return [Check("exact measurement (v = 0)", True, None, "measurement.noise absent",
                      "measurement.noise")]
    if meas.V is None:
        raise AssumptionError(f"{base.method} with output feedback needs a bounded noise set "
                              "measurement.noise.set (the estimation error set E is built "
                              "on it)", check="V given", field="measurement.noise.set")
    inner = getattr(meas.noise, "inner", meas.noise) if meas.F is not None else meas.noise
    why = law_outside_set(inner, meas.V.inner if meas.F is not None else meas.V)
    return [Check("noise law supported in V (the guarantee assumes v ∈ V)", why is None,
                  None, "every v the law draws lies in V" if why is None else
                  f"{why}, but the guarantee holds only for v ∈ V",
                  "measurement.noise.distribution")]


def design(base: Problem, fn: DesignFn) -> Design:
    """The method ``fn`` designed on the problem of x̂ (module docstring), its design
    extended by the observer, E and their checks; ``design.problem`` is the lifted problem
    (``.plant`` is ``base``).

    Raises
    ------
    AssumptionError
        A check failed (the first one named), e.g. E not certified, or X ⊖ E without the
        origin inside.
    """
    meas = base.measurement
    assert meas is not None and base.output_feedback is None
    timer = Timer(base.budget)
    n, p, method = base.n, meas.p, base.method
    with timer("observer gain L"):
        ob = observer(base.A, meas.C, L=meas.L, poles=meas.poles,
                      Q_w=covariance(base.distribution, base.W, n) if meas.Q_w is None
                      else meas.Q_w,
                      R_v=covariance(meas.noise, meas.V, p) if meas.R_v is None
                      else meas.R_v)
    how = {"kalman": "steady-state Kalman gain from the covariances of w and v",
           "poles": "pole placement (feedback.L.poles)", "given": "feedback.L"}[ob.form]
    checks = [
        Check("(A, C) detectable", True, None, "PBH test on the modes |λ| ≥ 1",
              "measurement.C"),
        Check("A − LC Schur", ob.rho < 1.0, ob.rho, f"ρ(A − LC) = {ob.rho:.4g}; L: {how}",
              "feedback.L"),
    ]
    info: dict = {"gain": ob.form, "L": ob.L, "C": meas.C,
                  "A_LC": base.A - ob.L @ meas.C, "rho_A_LC": ob.rho}
    sets: dict[str, HPolytope] = {}
    sets_info: dict[str, dict] = {}
    if method in CERTAINTY_EQUIVALENCE:
        lifted = lift(base, ob.L, None, gain=ob.form, rho=ob.rho)
        checks.append(Check("output feedback by certainty equivalence (no guarantee)", True,
                            None, f"{method} designs for the estimate x̂ as if it were x: no "
                            "estimation-error set, no tightening; the true state may violate "
                            "the constraints", "measurement"))
        info["guarantee"] = "none (certainty equivalence on x̂)"
    elif method in STACKED:
        lifted = lift(base, ob.L, None, gain=ob.form, rho=ob.rho)
        checks.append(Check("chance constraints on the true x and u by the stacked error "
                            "ξ = (e, x̂ − z)", True, None, f"{method} bounds ξ⁺ = Φξ + Γω "
                            "(e = x − x̂, Φ = [[A − LC, 0], [LC, A + BK]]) by its PPI sets: "
                            "x = z + [I I]ξ, u = v + [0 K]ξ", "measurement"))
        info["guarantee"] = ("stage-wise chance constraints on the true x and u "
                             "(Chebyshev PPI of ξ = (e, x̂ − z), ch. 4)")
    else:
        if base.W is None:
            raise AssumptionError(f"{method} needs a bounded disturbance set disturbance.set",
                                  check="W given", field="disturbance.set")
        checks += _noise_checks(base)
        raise_on_failure(checks, method)
        A_L = base.A - ob.L @ meas.C
        W_e = error_disturbance(base, ob.L)
        Y = base.stage_constraints()
        rows = Y.C[np.any(Y.C != 0, axis=1)]
        E, e_info = error_set(A_L, W_e, rows, base, timer)
        with timer("E certificate"):
            cert = certify_rpi(A_L, E, W_e)
        checks.append(Check("E robustly positively invariant for A − LC under W ⊕ (−LV) "
                            "(certificate)", cert.worst >= 0.0, cert.worst,
                            f"worst facet margin {cert.worst:.3g} over {E.n_facets} facets "
                            "(fresh LPs over E)", "measurement"))
        checks.append(Check("e₀ = x₀ − x̂₀ = 0 ∈ E", bool(np.all(E.b >= 0)),
                            float(E.b.min()), "x̂₀ = x₀: the error starts at 0",
                            "measurement"))
        raise_on_failure(checks, method)
        lifted = lift(base, ob.L, E, gain=ob.form, rho=ob.rho)
        lifted_rows = [b for b in (lifted.X.b if lifted.X is not None else None,
                                   lifted.Y_out.b if lifted.Y_out is not None else None,
                                   lifted.mixed[2] if lifted.mixed is not None else None)
                       if b is not None]
        if method in ONE_STEP and lifted.X is not None:  # rows f x̂⁺ ≤ b − h(AE, f)
            lifted_rows = [lifted.X.b - lifted.output_feedback.hE["state"]]
        room = float(min(np.min(b) for b in lifted_rows)) if lifted_rows else np.inf
        checks.append(Check("constraints tightened by E keep 0 inside (X ⊖ E, rows b − h(E, ·))",
                            room > 0, room, f"least tightened right-hand side {room:.4g} "
                            "(must be > 0)", "measurement.noise.set"))
        raise_on_failure(checks, method)
        sets["E"] = E
        sets_info["E"] = {"facets": E.n_facets, "certified_margin": cert.worst, **e_info}
        info["tightening_by_E"] = dict(lifted.output_feedback.hE)
        info["guarantee"] = ("Pr(x_{k+1} ∈ X | x_k, x̂_k) ≥ 1 − ε and hard inputs for "
                             "w ∈ W, v ∈ V (E and W̄ robust, the last step's w by R_p)"
                             if method in ONE_STEP else
                             "the true x and u satisfy the constraints at every step for "
                             "w ∈ W, v ∈ V (Mayne et al. 2006)")
    inner = fn(lifted)
    timings = {**{f"output feedback: {k}": v for k, v in timer.timings.items()},
               **inner.timings_s}
    return replace(inner, problem=lifted, checks=checks + list(inner.checks),
                   sets={**sets, **inner.sets}, sets_info={**sets_info, **inner.sets_info},
                   info={**inner.info, "output_feedback": info}, timings_s=timings)
