"""Artifact documents (the contract's JSON fields) built from core results."""

from __future__ import annotations

import datetime as _dt
from typing import Any

import numpy as np

from umpc_cli import __version__
from umpc_cli.core.initial_state import initial_state_data
from umpc_cli.core.problem import Problem
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.synthesis.registry import Design


def header(kind: str, problem: Problem, method: str) -> dict[str, Any]:
    """Fields every artifact has."""
    return {
        "umpc_version": __version__,
        "kind": kind,
        "spec_name": problem.name,
        "spec_sha256": problem.spec_sha256,
        "method": method,
        "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
    }


def polytope_doc(P: HPolytope) -> dict[str, Any]:
    """``{A, b}`` meaning ``{x : A x ≤ b}``."""
    return {"A": P.A, "b": P.b}


def labels_doc(problem: Problem) -> dict[str, Any]:
    """``names``, ``units`` of states and inputs (defaults filled in) and ``dt`` [s] when
    the spec gives a sampling period (time axis ``k·dt`` seconds)."""
    doc: dict[str, Any] = {
        "names": {"states": list(problem.state_names), "inputs": list(problem.input_names)},
        "units": {"states": list(problem.state_units), "inputs": list(problem.input_units)},
    }
    if problem.outputs is not None or problem.Y_out is not None:
        o = problem.output_map
        doc["names"]["outputs"], doc["units"]["outputs"] = list(o.names), list(o.units)
    if problem.dt is not None:
        doc["dt"] = float(problem.dt)
    return doc


def _finite_info(info: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in info.items():
        if isinstance(v, float | np.floating) and not np.isfinite(v):
            continue
        out[k] = v
    return out


def design_document(design: Design) -> dict[str, Any]:
    """``design.json`` (kind ``design``) per the contract."""
    p = design.problem
    doc = header("design", p, design.method)
    if design.K is not None:
        doc["K"] = design.K
    if design.P is not None:
        doc["P"] = design.P
    if design.K_f is not None:
        doc["K_f"] = design.K_f
    doc["horizon"] = p.N
    doc["system"] = {"A": p.A, "B": p.B}
    doc.update(labels_doc(p))
    if p.W is not None and p.W.is_polytopic:
        doc["disturbance_set"] = polytope_doc(p.W.to_hpolytope())
    if p.E is not None:  # w = E d: W = E D may be flat; the set given is that of d
        D = p.d_set
        doc["disturbance_input"] = {"E": p.E}
        if D is not None and D.is_polytopic:
            doc["disturbance_input"]["set"] = polytope_doc(D.to_hpolytope())
    if p.outputs is not None or p.Y_out is not None:  # y = C x + D u (default y = x)
        o = p.plant.output_map  # in x and u, also for a rate-augmented design
        doc["outputs"] = {"C": o.C, "D": o.D,
                          **({} if p.Y_out is None else {"set": polytope_doc(p.Y_out)})}
    Y = p.stage_constraints()
    doc["constraints"] = {"C": Y.C, "D": Y.D, "labels": list(Y.labels)}  # c_iᵀx + d_iᵀu ≤ 1 (3.3)
    if p.rate is not None:  # the design is of ξ = (x, u_{k−1}) with input Δu (core/rate.py)
        lift, Yp = p.rate, p.plant.stage_constraints()
        doc["rate"] = {"state": "xi = (x, u_{k-1})", "input": "delta_u = u_k - u_{k-1}",
                       "R_delta": lift.R_delta, "u_prev": lift.u_prev,
                       **({} if lift.Delta is None else {"set": polytope_doc(lift.Delta)}),
                       "constraints": {"C": Yp.C, "D": Yp.D, "labels": list(Yp.labels)}}
    if p.output_feedback is not None:  # the estimator (core/output_feedback.py)
        doc["output_feedback"] = output_feedback_doc(p)
    doc["sets"] = {name: polytope_doc(S) for name, S in design.sets.items()}
    doc["sets_info"] = {name: {"facets": S.n_facets, **design.sets_info.get(name, {})}
                        for name, S in design.sets.items()}
    doc["tightening"] = {k: np.asarray(v) for k, v in design.tightening.items()}
    doc["checks"] = [c.as_dict() for c in design.checks]
    doc["qp_size"] = dict(design.qp_size)
    doc["timings_s"] = dict(design.timings_s)
    info = _finite_info(design.info)
    if "dp" in info:
        doc["dp"] = info.pop("dp")
    if "chance" in info:
        doc["chance"] = info.pop("chance")
    doc["info"] = info
    return doc


def _of_guarantee(method: str, has_E: bool) -> str:
    """What an output-feedback design guarantees about the true x and u."""
    if method == "smpc-ppi":
        return ("stage-wise chance constraints on the true x and u: the PPI sets bound the "
                "stacked error xi = [e; x_hat - z] (ch. 4)")
    if method == "smpc-prs":
        return ("Pr(x_{k+1} in X | x_k, x_hat_k) >= 1 - eps and hard inputs for w in W, "
                "v in V (e in E and W_bar robust, the last step's w by its law)")
    if not has_E:
        return "certainty equivalence, none"
    return "true x and u in the constraints for w in W, v in V (Mayne et al. 2006)"


def output_feedback_doc(p: Problem) -> dict[str, Any]:
    """``design.json``'s ``output_feedback``: the estimator ``x̂⁺ = A x̂ + B u + L (y − C x̂)``
    (C, L, A − LC and its spectral radius, how L was found), the error set E and the
    tightening ``h(E, a)`` of every constraint row on x it caused (``state``, ``output``,
    ``mixed``), and ``D_bar``, the set of ``C e + v`` (the x̂-problem's disturbance set is
    ``L D̄``). What an exported controller needs to run the estimator (the C export)."""
    lift = p.output_feedback
    assert lift is not None
    out: dict[str, Any] = {
        "estimator": "x_hat+ = A x_hat + B u + L (y - C x_hat), x_hat_0 = x_0",
        "C": lift.C, "L": lift.L, "A_LC": lift.A_L, "rho_A_LC": float(lift.rho),
        "gain": lift.gain, "p": int(lift.C.shape[0]),
        "guarantee": _of_guarantee(p.method, lift.E is not None),
    }
    if lift.E is not None:
        out["E"] = polytope_doc(lift.E)
        out["tightening"] = {k: np.asarray(v) for k, v in lift.hE.items()}
    if lift.D_bar is not None and lift.D_bar.is_polytopic:
        out["D_bar_vertices"] = np.asarray(lift.D_bar.vertices())
    return out


def simulation_document(design: Design, summary: Any, timings: dict[str, float]  # noqa: ANN401
                        ) -> dict[str, Any]:
    """``simulation.json`` (kind ``simulation``) from a :class:`SimulationSummary`."""
    s = summary
    doc = header("simulation", design.problem, design.method)
    doc.update({
        "runs": s.runs, "steps": s.steps, "seed": s.seed, "x0": initial_state_data(s.x0),
        "state_violation_rate": s.state_violation_rate,
        "input_violation_rate": s.input_violation_rate,
        "state_violation_interval": {"lower": s.state_interval[0], "upper": s.state_interval[1]},
        "input_violation_interval": {"lower": s.input_interval[0], "upper": s.input_interval[1]},
        **({} if s.mixed_violation_rate is None else {
            "mixed_violation_rate": s.mixed_violation_rate,
            "mixed_violation_interval": {"lower": s.mixed_interval[0],
                                         "upper": s.mixed_interval[1]}}),
        **({} if s.input_rate_violation_rate is None else {
            "input_rate_violation_rate": s.input_rate_violation_rate,
            "input_rate_violation_interval": {"lower": s.input_rate_interval[0],
                                              "upper": s.input_rate_interval[1]}}),
        **({} if s.output_violation_rate is None else {
            "output_violation_rate": s.output_violation_rate,
            "output_violation_interval": {"lower": s.output_interval[0],
                                          "upper": s.output_interval[1]}}),
        **({} if s.disturbance_outside is None else {
            "disturbance_outside": s.disturbance_outside}),
        **({} if s.tracking is None else {"tracking": s.tracking}),
        **({} if s.estimation is None else {"estimation": s.estimation}),
        "mission_success_rate": s.mission_success_rate,
        "max_excess": s.max_excess,
        "mean_cost": s.mean_cost,
        "mean_value_per_step": [None if not np.isfinite(v) else float(v) for v in s.mean_value],
        "entry_step": s.entry_step,
        "entry_fraction": s.entry_fraction,
        "chance_constraints": s.chance,
        "closed_loop_checks": s.closed_loop_checks,
        "solver": s.solver,
        "timings_s": timings,
    })
    doc.update(labels_doc(design.problem.plant))
    return doc


def comparison_document(problem: Problem, methods: dict[str, dict[str, Any]],
                        settings: dict[str, Any]) -> dict[str, Any]:
    """``comparison.json`` (kind ``comparison``): per method domain, averaged value per
    step, QP size and solve times, plus the shared run settings."""
    doc = header("comparison", problem, ",".join(methods))
    doc.update(settings)
    doc["methods"] = methods
    return doc


def certificate_document(design: Design, cert: Any, extra: dict[str, Any]  # noqa: ANN401
                         ) -> dict[str, Any]:
    """``certificate.json`` (kind ``mwps-certificate``)."""
    doc = header("mwps-certificate", design.problem, design.method)
    doc.update({
        **cert.as_dict(), "certified": bool(cert.certified),
        "design": {"method": design.method, "horizon": design.problem.N,
                   "checks_ok": bool(design.ok), "info": _finite_info(design.info)},
    })
    doc.update(extra)
    return doc
