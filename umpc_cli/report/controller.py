"""``controller.json`` (kind ``controller``): the online controller of a design as data."""

from __future__ import annotations

from typing import Any

from umpc_cli.core.controllers.base import INPUT_ROUNDING
from umpc_cli.core.controllers.export import (
    INSIDE_TOL,
    NEAREST_TOL,
    ExplicitLaw,
    ExportedQP,
)
from umpc_cli.core.solvers.mpqp import Enumeration
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification.explicit_law import LawVerification
from umpc_cli.report.documents import header

ORDER = ("sequential in the stored order (decreasing Chebyshev radius), the previous step's "
         "region first; inside iff S p <= s + {inside} (1 + |s|) row-wise; a point in no "
         "region by at most {nearest} (1 + |p|_inf) takes the nearest region, farther out the "
         "fallback")


def qp_doc(qp: ExportedQP) -> dict[str, Any]:
    """The ``qp`` block."""
    return {"H": qp.H, "F": qp.F, "f": qp.f, "G": qp.G, "g": qp.g, "E": qp.E, "U": qp.U,
            "V": qp.V, "u0": qp.u0}


def explicit_doc(law: ExplicitLaw, en: Enumeration,
                 verification: LawVerification | None = None) -> dict[str, Any]:
    """The ``explicit`` block: regions in point-location order and how they were found."""
    regions = []
    for k in range(law.count):
        r: dict[str, Any] = {"S": law.S[k], "s": law.s[k], "D": law.D[k], "e": law.e[k],
                             "chebyshev_radius": float(law.radius[k])}
        if law.Dz is not None:
            r["Dz"], r["ez"] = law.Dz[k], law.ez[k]
        regions.append(r)
    return {"regions": regions, "count": law.count,
            "order": ORDER.format(inside=INSIDE_TOL, nearest=NEAREST_TOL),
            "tolerances": {"inside": INSIDE_TOL, "nearest": NEAREST_TOL},
            "complete": en.complete,
            "enumeration": {"method": "exact critical regions, explored across every facet",
                            "facets_to_neighbours": en.facets_to_neighbours,
                            "facets_on_boundary": en.facets_on_boundary,
                            "unresolved_facets": en.unresolved_facets,
                            "regions_from_samples": en.repaired,
                            "qp_solves": en.qp_solves, "seconds": en.seconds},
            "verification": None if verification is None else verification.as_dict()}


def estimator_doc(design: Design, qp: ExportedQP) -> dict[str, Any]:
    """The ``estimator`` block of an output-feedback design: the observer, its order in the
    step and what the law's parameter then is."""
    est = qp.estimator
    assert est is not None
    lift = design.problem.output_feedback
    E = None if lift is None or lift.E is None else {"A": lift.E.A, "b": lift.E.b}
    return {"A": est.A, "B": est.B, "C": est.C, "L": est.L, "n_y": est.n_y,
            "form": "predictor (Mayne, Raković, Findeisen & Allgöwer 2006, (4))",
            "initial": "x̂_0 = x_0, the known initial state (C: umpc_set_estimate)",
            "order": "at step k: u_k = the law at p with x = x̂_k (y_k is not used for u_k); "
                     "then x̂_{k+1} = A x̂_k + B u_k + L (y_k − C x̂_k), u_k the applied input",
            "parameter": "the block x of p is the estimate x̂_k, never the measurement",
            "error_set": E,
            "guarantee": "the design's constraints hold for the true state while the "
                         "estimation error x − x̂ stays in error_set (certified RPI set of "
                         "A − LC under the disturbance and noise sets; null: certainty "
                         "equivalence, no guarantee)"}


def controller_document(design: Design, design_sha256: str, *, qp: ExportedQP | None = None,
                        law: ExplicitLaw | None = None, enumeration: Enumeration | None = None,
                        omitted: str | None = None, tables: dict[str, Any] | None = None,
                        verification: LawVerification | None = None,
                        implicit: dict[str, Any] | None = None) -> dict[str, Any]:
    """``controller.json``: the QP (or, for gridded policies, the tables), the parameter's
    definition, the fallback, the design's identity and, where enumerated, the explicit law."""
    p = design.problem
    doc = header("controller", p, design.method)
    doc["design_sha256"] = design_sha256
    doc["n_x"], doc["n_u"] = p.n, p.m
    if qp is None:
        doc["parameter"] = "x"
        doc["law"] = "table"
        doc["tables"] = tables
        doc["note"] = omitted
        return doc
    doc["law"] = "parametric-qp"
    doc["parameter"] = qp.parameter[0] if len(qp.parameter) == 1 else f"({', '.join(qp.parameter)})"
    doc["parameter_blocks"] = list(qp.parameter)
    doc["parameter_definition"] = qp.definition
    doc["n_p"] = qp.n_p
    doc["qp"] = qp_doc(qp)
    doc["fallback"] = {"description": qp.fallback, "V": qp.fallback_V}
    if qp.input_box is not None:
        doc["input_box"] = {"lower": qp.input_box[0], "upper": qp.input_box[1],
                            "rounding": INPUT_ROUNDING,
                            "rule": "an input over a bound by at most rounding (1 + |bound|) "
                                    "is put on the bound, as simulate does"}
    if qp.memory is not None:
        doc["nominal"] = {"M_d": qp.memory.M_d, "M_p": qp.memory.M_p,
                          "fallback": qp.memory.fallback, "initial": "z0 = x0",
                          "update": "z+ = M_d d + M_p p (explicit: z+ = Dz p + ez per region)"}
    if qp.estimator is not None:
        doc["estimator"] = estimator_doc(design, qp)
    if qp.target is not None:
        t = qp.target
        doc["tracking"] = {
            "N": t.N, "Theta": {"A": t.Theta_A, "b": t.Theta_b}, "tie_break": t.tie_break,
            "n_r": t.n_r, "n_theta": t.n_t,
            "target": "θ_r(r) = argmin ‖N θ − r‖² + tie_break ‖θ‖² s.t. Θ.A θ ≤ Θ.b (exact "
                      "on its active set), then scaled by min_i b_i / (a_iᵀθ) over a_iᵀθ > 0 "
                      "where a row is exceeded by rounding; computed when r changes",
            "parameter": "the last n_theta entries of p are θ_r; they enter F only (the QP's "
                         "constraints do not depend on r)",
            "target_qp": {"H": t.H, "F": t.F, "G": t.G, "g": t.g}}
    if law is not None and enumeration is not None:
        doc["explicit"] = explicit_doc(law, enumeration, verification)
    else:
        doc["explicit"] = None
        doc["explicit_omitted"] = omitted
    doc["implicit"] = implicit
    doc["evaluator"] = "explicit" if doc["explicit"] else "implicit" if implicit else None
    return doc
