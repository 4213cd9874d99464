"""Which method uses which spec field: a field the chosen method does not use is an error
(exit 2) naming the field, the method and the methods that use it, never silently ignored.

:data:`FIELD_USERS` lists every field that only some methods read (found by reading each
method's design and controller). A field given explicitly in the spec (pydantic's
``model_fields_set``: a default never counts) is checked against the most specific entry
that covers it; a refused block is reported once, not per key inside it. Fields not listed
describe the plant, its constraints, its disturbance, the cost weights Q and R, the
horizon, the simulation, names and units: every method uses them (to design, to simulate or
to report). ``tests/spec/test_fields.py`` enumerates fields × methods, so a new field must
be entered here to be accepted at all.
"""

from __future__ import annotations

from collections.abc import Iterator

from pydantic import BaseModel

from umpc_cli.spec.models import METHODS, Spec

TUBES = ("tube-tvcs", "tube-chisci", "tube-mayne-langson", "tube-rigid")
_MWPS_ONLY = ("smpc-mwps",)
OUTPUT_FEEDBACK = (*TUBES, "nominal", "smpc-ppi", "smpc-prs")
"""Methods designed on the estimate x̂ by the output-feedback lift (core/output_feedback.py):
the tubes and nominal on x̂ (Mayne et al. 2006), smpc-ppi by the stacked error
ξ = [e; x̂ − z], smpc-prs by E, W̄ and the one-step law of w."""
TRACKING = ("tube-rigid", "tube-mayne-langson", "tube-tvcs", "tube-chisci", "nominal",
            "smpc-ppi", "smpc-prs", "smpc-mwps", "mwcc-dp")
"""Methods that track a setpoint ``reference`` (all but :data:`PER_MISSION`: a schedule)."""
PER_MISSION = ("smpc-mwps", "mwcc-dp")
"""Methods that hold one setpoint per mission: the target is computed once, a schedule
with more than one piece is refused (:func:`schedule_issue`)."""

FIELD_USERS: dict[str, tuple[str, ...]] = {
    # the state form of the setpoint: mwcc-dp's stage cost reads it (as it reads the target
    # of `reference`); every other method is given the migration message to `reference`
    "cost.x_ref": ("mwcc-dp",),
    # setpoint tracking (Limon et al. 2008/2010): the methods whose invariant set for
    # tracking and online problem are implemented (core/synthesis/tracking.py)
    "reference": TRACKING,
    "simulation.reference": TRACKING,
    # output rows are mixed rows H_y C x + H_y D u ≤ h of the stage set (3.3): the methods
    # that read the stage set take them; ch. 4-7 tighten state and input sets only
    "constraints.output": (*TUBES, "nominal", "smpc-mwps"),  # smpc-mwps: rows of (7.26)
    # mixed rows C x + D u ≤ b: the readers of constraints.output (mwcc-dp accepted and
    # ignored them before; smpc-ppi/smpc-prs refused them only in their design)
    "constraints.mixed": (*TUBES, "nominal", "smpc-mwps"),
    # the rate augmentation ξ = (x, u_{k−1}) (core/rate.py) turns U into a state constraint
    # of ξ and adds the rows [C D] ξ + D Δu ≤ b: hard state sets and mixed rows
    "constraints.input_rate": (*TUBES, "nominal"),
    "cost.R_delta": (*TUBES, "nominal"),
    "simulation.u_prev": (*TUBES, "nominal"),
    # output feedback (Mayne et al. 2006): the estimation error set E tightens the method's
    # constraints and its disturbance set becomes W̄ = LCE ⊕ LV (core/output_feedback.py);
    # smpc-ppi's PPI sets bound the stacked error ξ = [e; x̂ − z], smpc-prs's last step is
    # A e + w (e ∈ E robust, w by its law)
    "measurement": OUTPUT_FEEDBACK,
    # offset-free (Maeder et al. 2009): certainty equivalence on (x̂, d̂), nominal only
    "feedback.offset_free": ("nominal",),
    "feedback.L": OUTPUT_FEEDBACK,
    "cost.P": METHODS,
    "feedback.K": (*TUBES, "nominal", "smpc-ppi", "smpc-prs", "smpc-mwps"),
    "feedback.K_f": ("tube-mayne-langson", "tube-rigid", "smpc-ppi"),
    "disturbance.set_probability": TUBES,
    "controller.chance": ("smpc-ppi", "smpc-prs"),
    "controller.chance.state_risk": ("smpc-ppi", "smpc-prs"),
    "controller.chance.input_risk": ("smpc-ppi",),  # smpc-prs keeps inputs hard (ch. 5)
    "controller.normals": ("smpc-ppi",),
    "controller.mission": ("smpc-mwps", "mwcc-dp"),
    "controller.mission.length": ("smpc-mwps", "mwcc-dp"),
    "controller.mission.risk": ("mwcc-dp",),
    "controller.mission.S0": _MWPS_ONLY,
    "controller.mission.gamma": _MWPS_ONLY,
    "controller.mission.beta": _MWPS_ONLY,
    "controller.mission.sample_bound": _MWPS_ONLY,
    "controller.mission.d_k": _MWPS_ONLY,
    "controller.mission.estimate_samples": _MWPS_ONLY,
    "controller.mission.pools": _MWPS_ONLY,
    "controller.mission.pool_batch": _MWPS_ONLY,
    "controller.mission.max_samples": _MWPS_ONLY,
    "controller.grid": ("mwcc-dp",),
    "controller.mrpi_epsilon": TUBES,
    "controller.max_iterations": (*TUBES, "nominal", "smpc-ppi", "smpc-prs"),
    "controller.options.max_facets": (*TUBES, "smpc-ppi"),
}
"""Field path → the methods that read it (all others refuse it)."""

_WHY = {
    "cost.x_ref": "a setpoint is written reference: {r: [...], outputs: [...]} (with "
                  "outputs: {C: I} for a state setpoint), which every method tracks with its "
                  "guarantees kept",
    "constraints.output": "output rows H_y C x + H_y D u ≤ h are mixed rows, and it "
                          "tightens state and input sets only (mwcc-dp: its grids are the "
                          "state and input boxes)",
    "constraints.mixed": "mixed rows C x + D u ≤ b are not part of it: smpc-ppi and "
                         "smpc-prs tighten state and input sets only (ch. 4, 5), mwcc-dp "
                         "grids the state and input boxes",
    **dict.fromkeys(("constraints.input_rate", "cost.R_delta", "simulation.u_prev"),
                    "rate limits and penalties augment the state to ξ = (x, u_{k−1}), which "
                    "makes the hard input limits U a state constraint of ξ and the mixed "
                    "rows [C D] ξ + D Δu ≤ b; it has neither hard state sets nor mixed rows"),
    **dict.fromkeys(("measurement", "feedback.L"),
                    "output feedback is implemented for the tubes and nominal (the "
                    "estimation-error set E of Mayne et al. 2006) and for smpc-ppi and "
                    "smpc-prs (their error bounds extended by e = x − x̂); a mission-wide "
                    "sample program (smpc-mwps) or a grid DP over the true state (mwcc-dp) "
                    "would need the law of x given the measurements, i.e. the estimate's "
                    "error inside every sampled mission or grid cell: not implemented"),
}
_WHY["feedback.offset_free"] = (
    "the estimate d̂ moves the steady state and with it the constraints of the online "
    "problem at every step, so the recursive-feasibility argument of a tube or of a "
    "probabilistic tightening no longer holds (a robust version needs d̂ in a certified "
    "set and the constraints tightened by it: not implemented); nominal MPC for tracking "
    "uses it by certainty equivalence, without a constraint guarantee")
_TRACKING_WHY: dict[str, str] = {}
"""Why a method refuses ``reference`` / ``simulation.reference``."""


def why_unused(path: str, method: str) -> str:
    """The reason ``method`` does not use ``path``."""
    if path in ("reference", "simulation.reference") and method in _TRACKING_WHY:
        return _TRACKING_WHY[method]
    return _WHY.get(path, "it would be ignored")


def schedule_issue(method: str, pieces: int) -> str | None:
    """A schedule of ``pieces`` constant pieces for a method that holds one setpoint per
    mission (:data:`PER_MISSION`): the reason it is refused, else ``None``."""
    if method not in PER_MISSION or pieces <= 1:
        return None
    why = ("its sample sizes and scenario program (7.26) certify one mission-wide safe "
           "event, with the cost measured from one target computed before the mission"
           if method == "smpc-mwps" else
           "its grid DP computes one policy per mission, for one stage cost measured from "
           "one target")
    return (f"method {method} holds a fixed setpoint per mission ({why}); the schedule has "
            f"{pieces} pieces: give one setpoint (reference.r or a single entry at step 0)")


def given_fields(model: BaseModel, prefix: str = "") -> Iterator[str]:
    """Dotted paths of the fields set explicitly in ``model`` and its sub-models, parents
    before children."""
    for name in sorted(model.model_fields_set):
        path = f"{prefix}{name}"
        yield path
        value = getattr(model, name)
        if isinstance(value, BaseModel):
            yield from given_fields(value, f"{path}.")


def users_of(path: str) -> tuple[str, ...] | None:
    """The methods that read ``path`` (its most specific entry), ``None``: every method."""
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        users = FIELD_USERS.get(".".join(parts[:i]))
        if users is not None:
            return users
    return None


def unused_fields(spec: Spec, method: str, how: str = "") -> list[tuple[str, str]]:
    """``(path, message)`` for every field of ``spec`` that ``method`` does not use;
    ``how`` says where the method came from (e.g. ``" (--method)"``)."""
    out: list[tuple[str, str]] = []
    refused: list[str] = []
    for path in given_fields(spec):
        if any(path.startswith(f"{r}.") for r in refused):
            continue
        users = users_of(path)
        if users is None or method in users:
            continue
        refused.append(path)
        why = why_unused(path, method)
        out.append((path, f"method {method}{how} does not use {path} ({why}); it is used "
                          f"by {', '.join(users)}: remove it or choose one of those methods"))
    return out


def mission_steps_conflict(method: str, steps: int, length: int, flag: str = "simulation.steps"
                           ) -> str | None:
    """smpc-mwps plans one mission of ``length`` steps over a shrinking horizon and has no
    law after it: simulating longer is refused before any work (issue 19: it failed after
    the design and the first chunk)."""
    if method != "smpc-mwps" or steps <= length:
        return None
    return (f"{flag} = {steps} exceeds controller.mission.length = {length}: smpc-mwps "
            f"controls one mission of {length} steps (a shrinking horizon) and has no law "
            f"after it; simulate at most {length} steps or lengthen the mission")
