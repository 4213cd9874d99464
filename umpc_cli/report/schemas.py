"""Versioned JSON Schemas of the artifacts, generated from one pydantic model per kind.

The same models validate a document before it is written (:func:`validate_document`)
and when ``umpc report`` reads it back, so the published schema (``umpc schema
--artifact NAME``) and the check are one definition. Contract fields are required and
typed; everything else is allowed (``extra="allow"``): a method may add fields.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from umpc_cli.artifacts.atomic import to_jsonable
from umpc_cli.errors import ArtifactError

SCHEMA_VERSION = 1
"""Bumped when a required field changes meaning or type (additions keep the version)."""

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"

Vector = list[float]
Matrix = list[list[float]]
Numeric = float | list[float] | list[list[float]] | list[list[list[float]]]
Probability = Field(ge=0.0, le=1.0)


class _Open(BaseModel):
    """Typed fields plus any others (methods add their own). Each field's docstring is
    its description in the published schema."""

    model_config = ConfigDict(extra="allow", use_attribute_docstrings=True)


class Header(_Open):
    """Fields every artifact has (contract: ``umpc_version`` … ``created``)."""

    umpc_version: str
    """Version of umpc that wrote the artifact."""
    kind: str
    """Artifact kind: design, simulation, comparison or mwps-certificate."""
    spec_name: str
    """The spec's `name` (also names the default output folder)."""
    spec_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    """SHA-256 of the spec file's bytes: artifacts with the same hash come from the same spec."""
    method: str
    """The controller method (controller.method or --method); a comparison lists its
    methods comma-separated."""
    created: str = Field(description="ISO 8601 time of writing")


class InitialStateLawDoc(BaseModel):
    """A law of initial states (``simulation.x0`` as a distribution): exactly one of
    ``uniform`` (a set: box, polytope, vertices, ball) or ``samples`` (``file``, ``rows``);
    ``given`` (``rows``) for per-run states passed to the Python API."""

    model_config = ConfigDict(extra="forbid", use_attribute_docstrings=True,
                              json_schema_extra={"minProperties": 1, "maxProperties": 1})

    uniform: dict[str, Any] | None = None
    """The set x₀ is uniform on, as written in the spec."""
    samples: dict[str, Any] | None = None
    """``{file, rows}``: x₀ drawn with replacement from the rows of ``file``."""
    given: dict[str, Any] | None = None
    """``{rows}``: one given x₀ per run."""

    @model_validator(mode="after")
    def _one(self) -> InitialStateLawDoc:
        if sum(v is not None for v in (self.uniform, self.samples, self.given)) != 1:
            raise ValueError("a law of x0 has exactly one of uniform, samples, given")
        return self


class Polytope(_Open):
    """``{x : A x ≤ b}``."""

    A: Matrix
    """Rows of the inequalities A x ≤ b (one row per facet)."""
    b: Vector
    """Right-hand sides b, one per row of A."""

    @model_validator(mode="after")
    def _rows_match(self) -> Polytope:
        if len(self.A) != len(self.b):
            raise ValueError(f"A has {len(self.A)} rows but b has {len(self.b)} entries")
        return self


class CheckDoc(_Open):
    """One checked assumption."""

    name: str
    """The assumption or property checked, with its thesis reference."""
    ok: bool
    """Whether the check passed (a tolerance may only err on the safe side)."""
    value: float | None = None
    """The computed quantity the check compares (e.g. a spectral radius or a margin),
    where it has one."""
    detail: str
    """What was computed and compared, in words."""


class QPSize(_Open):
    """Size of the online problem (thesis Table 3.2)."""

    variables: int = Field(ge=0)
    """Decision variables of the online problem."""
    equalities: int = Field(ge=0)
    """Equality constraints of the online problem."""
    inequalities: int = Field(ge=0)
    """Inequality constraints of the online problem."""


class DPDoc(_Open):
    """``mwcc-dp`` grid results: expected cost and MWPS of each policy."""

    grid: dict[str, Any]
    """Grid sizes: {states, inputs} points per dimension."""
    discretization_error: Numeric | dict[str, Any]
    """Bound on the error of the grid discretization."""
    policies: dict[str, dict[str, Any]]
    """Per policy (lp, lagrangian, unconstrained): expected cost and MWPS on the grid."""


class StageRows(_Open):
    """Normalized constraint rows ``c_iᵀx + d_iᵀu ≤ 1`` (3.3), one per column of ``f``."""

    C: Matrix
    """State coefficients c_iᵀ of the normalized rows c_iᵀx + d_iᵀu ≤ 1 (3.3)."""
    D: Matrix
    """Input coefficients d_iᵀ of the same rows."""
    labels: list[str] | None = None
    """Which spec constraint each row comes from (e.g. state[0], input[1])."""


class SetInfo(BaseModel):
    """``sets_info[name]``: facet count, the margin of the certificate behind the set
    (RPI/PI: worst facet margin; outer approximations: ``min_i b_i − h(F, a_i)``), and for
    an ε-outer minimal RPI set the ε it achieves."""

    model_config = ConfigDict(extra="allow", use_attribute_docstrings=True)

    facets: int = Field(ge=0)
    """Number of inequalities of the set."""
    certified_margin: float | None = None
    """Margin of the certificate behind the set (≥ 0 certifies; RPI/PI sets: worst facet margin)."""
    epsilon_achieved: float | None = None
    """For an ε-outer minimal RPI set: the ε it achieves."""
    containment_margin: float | None = None
    """For a terminal set Z_f: ``min_i b_i − h(Z_f, a_i)`` over the rows of the set it must
    lie in (fresh LPs; ≥ 0 certifies the containment)."""


class Labels(_Open):
    """Names (or units) of the states and inputs, in order."""

    states: list[str]
    """One entry per state, in order."""
    inputs: list[str]
    """One entry per input, in order."""
    outputs: list[str] | None = None
    """One entry per output y = C x + D u (with ``outputs`` or ``constraints.output``)."""


class ChanceGroup(_Open):
    """One constraint group: ``hard`` or ``chance`` with its risk; ``source`` says whether
    the spec gave it or it is the documented default."""

    kind: Literal["hard", "chance"]
    """hard (never violated) or chance (violated with probability ≤ risk)."""
    risk: float | None = Field(default=None, gt=0.0, lt=1.0)
    """Allowed violation probability ε of a chance constraint."""
    source: Literal["spec", "default"]
    """spec: given in the spec; default: the documented default."""


class VerdictReason(_Open):
    claim: str
    """The claim or assumption that does not hold (or, in ``notes``, was left by request)."""
    detail: str
    """What the run showed."""


class VerdictDoc(_Open):
    """The command's one verdict (:mod:`umpc_cli.core.verification.verdict`): the exit code,
    the console, JUnit and the report render it."""

    ok: bool
    """True iff every claim and every assumption behind it held (exit 0)."""
    reasons: list[VerdictReason]
    """Why it is negative (empty when ok)."""
    notes: list[VerdictReason] = []
    """Failed assumptions reported but not counted: runs outside W by request."""
    cases: list[dict[str, Any]] = []
    """Every case checked: ``{claim, ok, detail, kind: claim|assumption, note}``."""


class DesignDoc(Header):
    """``design.json``."""

    model_config = ConfigDict(extra="allow", json_schema_extra={
        "if": {"properties": {"method": {"const": "mwcc-dp"}}},
        "then": {"required": ["dp"]}})

    kind: Literal["design"]
    """Always ``design``."""
    K: Matrix | None = None
    """Feedback gain of u = v + K(x − z) (m × n)."""
    P: Matrix | None = None
    """Terminal cost weight P (n × n)."""
    K_f: Matrix | None = None
    """Terminal feedback gain, where the method has one."""
    horizon: int | None = Field(default=None, ge=1)
    """Prediction horizon N."""
    sets: dict[str, Polytope]
    """Sets by thesis name (X_f, X_O, S, Z_f, R_x, R_u, Z, V, ...), each {x : A x ≤ b}."""
    tightening: dict[str, Numeric]
    """Constants the online problem uses, e.g. f (horizon × rows) and g (ch. 3)."""
    checks: list[CheckDoc]
    """Every assumption of the method, each checked."""
    qp_size: QPSize
    """Size of the online problem (compare thesis Table 3.2)."""
    timings_s: dict[str, float]
    """Seconds per offline step; total is the wall time of the whole design."""
    sets_info: dict[str, SetInfo] | None = None
    """Per set: facets, certified margin and, for ε-outer sets, the ε achieved."""
    dp: DPDoc | None = None
    """mwcc-dp only: grid, discretization error and the policies' cost and MWPS."""
    constraints: StageRows | None = None
    """The normalized stage constraint rows the tightenings refer to."""
    names: Labels | None = None
    """Names of the states and inputs (spec `names`, else x1…, u1…)."""
    units: Labels | None = None
    """Units of the states and inputs (spec `units`, else empty)."""
    dt: float | None = Field(default=None, gt=0.0)
    """Sampling time in seconds, when the spec gave a continuous-time system."""
    chance: dict[str, ChanceGroup] | None = None
    """smpc-*: per constraint group, hard or chance with its risk."""

    @model_validator(mode="after")
    def _dp_for_mwcc(self) -> DesignDoc:
        if self.method == "mwcc-dp" and self.dp is None:
            raise ValueError("method mwcc-dp needs the field dp")
        return self


class Interval(_Open):
    """Per-step Clopper–Pearson interval."""

    lower: list[float]
    """Lower end of the exact two-sided Clopper–Pearson interval, per step."""
    upper: list[float]
    """Upper end of the interval, per step."""


class SolveTimes(_Open):
    median: float = Field(ge=0.0)
    """Median seconds per online step."""
    p95: float = Field(ge=0.0)
    """95th percentile, seconds."""
    max: float = Field(ge=0.0)
    """Largest, seconds."""


class SolverDoc(_Open):
    """Online solver outcomes over all steps of all runs."""

    status_counts: dict[str, int]
    """Number of online steps per solver outcome (optimal, infeasible, ...)."""
    fallbacks: int = Field(ge=0)
    """Steps where the first solver failed and a fallback solved the problem."""
    solve_time_s: SolveTimes
    """Seconds per online step: the online problem's solve and its checks."""


class SimulationDoc(Header):
    """``simulation.json``."""

    verdict: VerdictDoc | None = None
    """The command's verdict: ok, and the reasons when it is negative."""

    kind: Literal["simulation"]
    """Always ``simulation``."""
    runs: int = Field(ge=1)
    """Monte Carlo runs."""
    steps: int = Field(ge=1)
    """Closed-loop steps per run."""
    seed: int = Field(ge=0)
    """Root seed: the same seed gives the same disturbances and artifacts."""
    x0: Vector | InitialStateLawDoc
    """Initial state of every run, or the law each run drew its x₀ from (simulation.x0 as
    written, e.g. ``{"uniform": {"box": {"lower": [...], "upper": [...]}}}`` or
    ``{"samples": {"file": "x0.npy", "rows": k}}``; trajectories.npz ``x[:, 0]`` holds the
    drawn states)."""
    state_violation_rate: list[float]
    """Per step k = 1..T: fraction of runs with x_k outside the state constraints."""
    input_violation_rate: list[float]
    """Per step k = 0..T−1: fraction of runs with u_k outside the input constraints."""
    state_violation_interval: Interval | None = None
    """Exact Clopper–Pearson interval of each per-step state violation rate."""
    input_violation_interval: Interval | None = None
    """Exact Clopper–Pearson interval of each per-step input violation rate."""
    mixed_violation_rate: list[float] | None = None
    """With ``constraints.mixed``: per step k = 0..T−1, the fraction of runs whose pair
    (x_k, u_k) violates a row of C x + D u ≤ b (outputs y = Cx + Du)."""
    mixed_violation_interval: Interval | None = None
    """Exact Clopper–Pearson interval of each per-step mixed violation rate."""
    output_violation_rate: list[float] | None = None
    """With ``constraints.output``: per step k = 0..T−1, the fraction of runs whose output
    y_k = C x_k + D u_k lies outside the output constraint set."""
    output_violation_interval: Interval | None = None
    """Exact Clopper–Pearson interval of each per-step output violation rate."""
    input_rate_violation_rate: list[float] | None = None
    """With ``constraints.input_rate``: per step k = 0..T−1, the fraction of runs whose
    Δu_k = u_k − u_{k−1} (u_{−1} = ``simulation.u_prev``) lies outside the rate set."""
    input_rate_violation_interval: Interval | None = None
    """Exact Clopper–Pearson interval of each per-step input-rate violation rate."""
    disturbance_outside: dict[str, Any] | None = None
    """Methods whose guarantee assumes w ∈ W (tube methods, smpc-prs): ``steps`` (per step
    k = 0..T−1, the runs whose drawn w_k lies outside W; of d outside D with
    ``disturbance.input``), ``runs`` (runs with any), ``draws`` (all such w_k), ``source``
    (``spec`` or ``--disturbance KIND``) and ``set_probability`` (W declared a confidence
    region, or null). Those runs are outside the assumptions of the guarantee."""
    tracking: dict[str, Any] | None = None
    """With a reference (MPC for tracking; smpc-mwps, mwcc-dp: one target per mission):
    ``outputs`` (the tracked outputs), ``tolerance`` (how settling and offset are
    defined), ``segments`` (per constant piece of the schedule: ``start``, ``end``,
    ``r``, ``target`` — the admissible steady state {x_s, u_s, y_s, admissible,
    distance, margin} the controller steers to — ``settling_step`` {per_run, max,
    median, unsettled_runs} within 2 % of the step, ``settling_step_band`` (the same within
    max(2 %, the guaranteed band)) and ``offset`` {to_r, to_target}), ``guaranteed_band``
    ({half_width per tracked output, set}: max over e in the method's tube cross-section
    of |(C_t + D_t K) e|, the band the method guarantees around its target; 0 and set
    null without a tube), ``targets`` (the targets
    used, in order), ``error_per_step`` and ``target_error_per_step`` ({mean, max} over
    runs of max_i |y_i − r_i| and of max_i |y_i − y*_i|, k = 0..T−1) and
    ``infeasible_steps`` (run-steps whose online problem was not solved), ``steady_offset``
    ({to_r per tracked output, relative}: the largest steady offset over the pieces, and
    relative to max(|r_i|, 1)); with ``feedback.offset_free`` the targets are those of the
    disturbance-free model (the controller's moved targets are per run and step)."""
    mission_success_rate: float = Probability
    """Fraction of runs whose whole trajectory x_1..x_T stayed in the state constraint set
    (and, with ``constraints.mixed`` / ``constraints.output``, whose every pair (x_k, u_k),
    k = 0..T−1, met those rows)."""
    max_excess: dict[str, float | None] | None = None
    """``state``/``input``/``mixed``/``output``: the largest amount by which any x_k (u_k,
    (x_k, u_k)) of any run lies outside its constraints, max over rows of ``A x − b``
    (``C x + D u − b``; for outputs ``H_y y − h``), floored at 0 (null: no such constraint;
    ``mixed``/``output`` only with ``constraints.mixed``/``constraints.output``).
    A violation counts at any excess, so a rate caused by rounding shows here as ~1e-15."""
    mean_cost: float
    """Mean over runs of Σ_k ℓ(x_k, u_k) with the spec's stage cost ℓ = xᵀQx + uᵀRu; with a
    reference, measured from the target in force at step k: (x−x_s)ᵀQ(x−x_s) +
    (u−u_s)ᵀR(u−u_s) (the tracking block's targets)."""
    mean_value_per_step: list[float | None] | None = None
    """Mean over runs of the online problem's optimal value per step (null where no run solved)."""
    entry_step: dict[str, int | None]
    """Per design set: the first step by which every run had entered it, or null."""
    entry_fraction: dict[str, list[float]] | None = None
    """Per design set: the fraction of runs inside it at each step."""
    chance_constraints: dict[str, dict[str, Any]] | None = None
    """Per constraint group (``state``, ``input``, ``output``, ``mixed``): risk (0 for a hard
    constraint), confidence, met, failed steps; ``mission``: successes and interval, and
    where the design claims an MWPS, its ``target`` and ``met``."""
    closed_loop_checks: list[CheckDoc] | None = None
    """Properties checked along the simulated trajectories (e.g. cost decrease 3.39)."""
    solver: SolverDoc
    """Online solver outcomes, fallbacks and solve times."""
    timings_s: dict[str, float]
    """Seconds of design, simulation and the whole command (total)."""
    names: Labels | None = None
    """Names of the states and inputs."""
    units: Labels | None = None
    """Units of the states and inputs."""
    dt: float | None = Field(default=None, gt=0.0)
    """Sampling time in seconds, when the spec gave one."""
    disturbance_law: dict[str, str] | None = None
    """The law the disturbances of this run were drawn from: ``distribution`` in words (of
    d with ``disturbance.input``) and ``source``: ``spec`` or ``--disturbance`` (an override
    such as ``vertices``, the worst case for robust checks)."""
    plant: Literal["user"] | None = None
    """``user``: the runs simulated a plant of the user's own (``umpc.simulate(...,
    plant=f)``), not the model x⁺ = Ax + Bu + w; absent for the model."""
    plant_guarantee: str | None = None
    """With ``plant: user``: the design's guarantees and checks are for the linear model
    only; the numbers are this plant's, measured."""

    @model_validator(mode="after")
    def _per_step(self) -> SimulationDoc:
        for name in ("state_violation_rate", "input_violation_rate", "mixed_violation_rate",
                     "output_violation_rate", "input_rate_violation_rate"):
            rate = getattr(self, name)
            if rate is None:
                continue
            if len(rate) != self.steps:
                raise ValueError(f"{name} has {len(rate)} entries, expected steps = {self.steps}")
            if any(not 0.0 <= r <= 1.0 for r in rate):
                raise ValueError(f"{name}: every rate must lie in [0, 1]")
        return self


class Domain(_Open):
    """Effective domain C_N: support on ±e_i; for n = 2 the polygon and its area."""

    vertices: Matrix | None = None
    """n = 2: the polygon C_N (counter-clockwise vertices)."""
    area: float | None = Field(default=None, ge=0.0)
    """n = 2: area of C_N."""
    support: dict[str, Any] = Field(description="{directions: [[...]], values: [...]}")


class MethodTimes(_Open):
    median: float = Field(ge=0.0)
    """Median seconds per online step."""
    p95: float = Field(ge=0.0)
    """95th percentile, seconds."""


class ClosedLoopCost(_Open):
    """The spec's stage cost ℓ(x, u) = xᵀQx + uᵀRu along the simulated trajectories: the
    same cost for every method, so the methods can be ranked by it. With a reference it is
    measured from the target in force at each step, ℓ = (x−x_s)ᵀQ(x−x_s) + (u−u_s)ᵀR(u−u_s)
    (each method's admissible target: the same for all when r is admissible for all)."""

    mean: float = Field(ge=0.0, description="Mean over runs of Σ_{k=0}^{T−1} ℓ(x_k, u_k).")
    per_step: list[float] = Field(description="Mean over runs of ℓ(x_k, u_k), per step k.")


class MethodResult(_Open):
    """One method of a comparison (``None`` where x0 is outside its domain; see ``note``)."""

    status: Literal["ok", "refused", "failed"] = "ok"
    """``ok``: designed and simulated, every claim held; ``refused``: not run (its design
    refused the problem, a design check failed, x₀ outside its domain, a spec field it does
    not use); ``failed``: run, and its verdict is negative."""
    reason: str = ""
    """Why the method was refused or failed (empty when ok)."""
    domain: Domain | None
    """Effective domain C_N: the states where the online problem is feasible."""
    mean_cost_per_step: list[float | None] | None
    """Mean over runs of the method's own optimal value per step (definitions differ
    between methods)."""
    qp_size: QPSize | None
    """Size of the method's online problem (null where its design was refused)."""
    solve_time_s: MethodTimes | None
    """Seconds per online step (null where x0 is outside the domain)."""
    closed_loop_cost: ClosedLoopCost | None = None
    """The common stage cost along the trajectories: comparable across methods."""


class ComparisonDoc(Header):
    """``comparison.json``."""

    verdict: VerdictDoc | None = None
    """The command's verdict: ok, and the reasons when it is negative."""

    kind: Literal["comparison"]
    """Always ``comparison``."""
    methods: dict[str, MethodResult] = Field(min_length=1)
    """Per method: domain, value per step, QP size, solve times, common cost."""
    runs: int = Field(ge=1)
    """Monte Carlo runs per method (the same disturbance samples for all)."""
    steps: int = Field(ge=1)
    """Closed-loop steps per run."""
    seed: int = Field(ge=0)
    """Root seed of the shared disturbances."""
    x0: Vector | InitialStateLawDoc
    """Common initial state, or the law of x₀ (each run drew its own: the same draws for
    every method)."""


class CertificateDoc(Header):
    """``certificate.json`` (kind ``mwps-certificate``)."""

    verdict: VerdictDoc | None = None
    """The command's verdict: ok, and the reasons when it is negative."""

    kind: Literal["mwps-certificate"]
    """Always ``mwps-certificate``."""
    missions: int = Field(ge=1)
    """Missions simulated."""
    successes: int = Field(ge=0)
    """Missions whose states all stayed in the constraint set."""
    estimate: float = Probability
    """successes / missions."""
    confidence: float = Field(gt=0.0, lt=1.0)
    """Confidence level of the bounds."""
    lower_bound: float = Probability
    """Lower confidence bound on the MWPS."""
    threshold: float = Probability
    """MWPS to certify."""
    certified: bool
    """lower_bound ≥ threshold."""
    design: dict[str, Any]
    """The design certified: method, horizon, checks_ok and its scalars."""
    procedure: str = Field(description='"clopper-pearson" (missions fixed in advance) or the '
                           "name of the sequential procedure (--missions auto)")
    upper_bound: float = Probability
    """Upper confidence bound on the MWPS."""
    decision: Literal["certified", "refuted", "undecided"] = Field(
        description="certified: lower_bound ≥ threshold; refuted: upper_bound < threshold; "
                    "undecided: neither")
    guarantee: str = Field(description="what the bounds mean, with the error probabilities")
    certifies: dict[str, Any] = Field(
        description="the probability space certified: method, design_seed, pool_seed?, x0 "
                    "(or its distribution), length, disturbance, inputs_sha256, mission_seed")
    method_guarantee: dict[str, Any] | None = Field(
        None, description="the method's a-priori MWPS guarantee, where it has one (not the "
                          "empirical bound)")
    stagewise: dict[str, Any] | None = None
    """Per-stage probabilities of safety with intervals, and the stage-wise bound (7.8)."""
    plant: Literal["user"] | None = None
    """``user``: the missions ran a plant of the user's own (``umpc.verify_mwps(...,
    plant=f)``): the bound is that plant's, empirical; absent for the model."""

    @model_validator(mode="after")
    def _consistent(self) -> CertificateDoc:
        if self.successes > self.missions:
            raise ValueError(f"successes ({self.successes}) > missions ({self.missions})")
        if self.certified != (self.lower_bound >= self.threshold):
            raise ValueError("certified must equal (lower_bound ≥ threshold)")
        expect = ("certified" if self.certified else
                  "refuted" if self.upper_bound < self.threshold else "undecided")
        if self.decision != expect:
            raise ValueError(f"decision must be {expect!r} for these bounds")
        return self


class ControllerQPDoc(_Open):
    """``min ½dᵀHd + (Fp + f)ᵀd s.t. Gd ≤ g + Ep``, ``u = Ud + Vp + u0``."""

    H: Matrix
    """Hessian of the QP (positive definite), variables × variables."""
    F: Matrix
    """Linear cost term on the parameter, variables × parameter size."""
    f: Vector
    """Constant linear cost term."""
    G: Matrix
    """Constraint rows on the decision vector d."""
    g: Vector
    """Constant right-hand sides of the constraints."""
    E: Matrix
    """Parameter part of the right-hand sides, rows × parameter size."""
    U: Matrix
    """Input map from d: u = U d + V p + u0."""
    V: Matrix
    """Input map from the parameter p."""
    u0: Vector
    """Constant input offset."""


class RegionDoc(_Open):
    """A critical region ``{p : Sp ≤ s}`` with the law ``u = Dp + e``."""

    S: Matrix
    """Irredundant rows of the region (unit-norm), rows × parameter size."""
    s: Vector
    """Right-hand sides of the region's rows."""
    D: Matrix
    """Affine law in the region: u = D p + e, inputs × parameter size."""
    e: Vector
    """Offset of the affine law."""


class LawCheckDoc(_Open):
    """One check of the explicit law's verification."""

    name: str
    """``KKT law``, ``region ⊆ critical region``, ``coverage``, ``partition``,
    ``law = QP``, ``outside`` or ``samples solved``."""
    ok: bool
    """Whether it passed (a law is only written when every check passed)."""
    detail: str
    """What was measured."""


class LawVerificationDoc(_Open):
    """How the explicit law was verified, independently of its enumeration: exact LP
    checks over every region, sampled checks against an independent QP solver (DAQP)."""

    ok: bool
    """Every check passed."""
    checks: list[LawCheckDoc]
    """The checks, in order."""
    samples: int
    """Points drawn uniformly in the feasible parameter set's bounding box (plus half as
    many hit-and-run points of the feasible set, and every region's centre)."""
    feasible_samples: int
    """i.i.d. uniform feasible points behind the coverage bound."""
    uncovered_fraction_bound: float = Field(ge=0.0, le=1.0)
    """Upper bound on the volume fraction of the feasible parameter set in no region."""
    confidence: float = Field(gt=0.0, lt=1.0)
    """Confidence of that bound."""
    seconds: float = Field(ge=0.0)
    """Time the verification took."""


class ExplicitDoc(_Open):
    """The enumerated explicit law: regions in point-location order."""

    regions: list[RegionDoc]
    """Every critical region, in the order a point is located (first containing one wins)."""
    order: str
    """How a point is located: the order, tolerances and what happens outside every region."""
    complete: bool
    """Whether every facet of every region led to a known region or to infeasibility."""
    verification: LawVerificationDoc
    """The law's verification before it was written (every check passed, or no law)."""


class IterationCertificateDoc(_Open):
    """DAQP's iteration count over the feasible parameter set."""

    method: Literal["exact", "bound", "empirical"]
    """exact (partition along the iterations), bound (the same, over-approximating ratio
    tests) or empirical (no certificate: the largest count at sampled parameters)."""
    worst_case_iterations: int | None
    """The certified worst case (null when not certified)."""
    empirical_max_iterations: int
    """The largest count met at the sampled feasible parameters."""
    iteration_limit: int
    """The limit the C step passes DAQP (UMPC_MAX_ITERATIONS)."""
    reason: str | None = None
    """Why there is no certificate (budget, singular working set), if none."""
    attained_at: list[float] | None = None
    """A parameter p at the centre of the partition's worst leaf (null if none)."""
    count_at_attained_at: int | None = None
    """The reference method's count there: the worst case when it is attained."""


class ImplicitDoc(_Open):
    """The implicit law: the QP solved online by DAQP in the exported C."""

    solver: str
    """Solver and version."""
    qp_size: dict[str, int]
    """Variables, inequalities, rows handed to the solver, rows on p alone."""
    certificate: IterationCertificateDoc
    """The iteration certificate."""


class EstimatorDoc(_Open):
    """The observer of an output-feedback design, run inside the exported step."""

    A: list[list[float]]
    """The plant's A of ``x̂⁺ = A x̂ + B u + L (y − C x̂)``."""
    B: list[list[float]]
    """The plant's B."""
    C: list[list[float]]
    """The measurement matrix of ``y = C x + v``."""
    L: list[list[float]]
    """The observer gain."""
    n_y: int
    """Size of the measurement y (UMPC_NY)."""
    order: str
    """The order of the step: the law on x̂_k, then the update with y_k."""
    initial: str
    """Where the estimate starts (x̂₀ = x₀)."""


class ControllerDoc(Header):
    """``controller.json`` (kind ``controller``, written by ``umpc export``)."""

    kind: Literal["controller"]
    """Always ``controller``."""
    design_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    """sha256 of the design.json this controller was exported from."""
    parameter: str
    """What the QP parameter p is, e.g. ``x`` or ``(x, z)`` (state and stored nominal)."""
    qp: ControllerQPDoc | None = None
    """The online parametric QP exactly as the controller solves it (absent for tables)."""
    explicit: ExplicitDoc | None = None
    """The explicit law where it was enumerated within the budget (else null, and
    ``explicit_omitted`` says why)."""
    tables: dict[str, Any] | None = None
    """Gridded policy tables (mwcc-dp, which has no parametric QP)."""
    implicit: ImplicitDoc | None = None
    """The implicit law (QP + DAQP) where it is exported (``--law implicit``, or auto
    without an explicit law)."""
    evaluator: Literal["explicit", "implicit"] | None = None
    """Which law the C controller evaluates (null: the QP alone)."""
    estimator: EstimatorDoc | None = None
    """Output feedback only: the observer the step runs (the law reads its estimate x̂)."""

    @model_validator(mode="after")
    def _law(self) -> ControllerDoc:
        if self.qp is None and self.tables is None:
            raise ValueError("a controller needs qp (or, for gridded policies, tables)")
        return self


MODELS: dict[str, type[Header]] = {
    "design": DesignDoc,
    "simulation": SimulationDoc,
    "comparison": ComparisonDoc,
    "certificate": CertificateDoc,
    "controller": ControllerDoc,
}
KINDS: tuple[str, ...] = tuple(MODELS)
"""Names accepted by ``umpc schema --artifact NAME``."""

ALIASES = {"mwps-certificate": "certificate"}
FILES = {"design": "design.json", "simulation": "simulation.json",
         "comparison": "comparison.json", "certificate": "certificate.json",
         "controller": "controller.json"}
"""The file each kind is written to."""


def _array(shape: list[str], dtype: str, description: str) -> dict[str, Any]:
    return {"type": "array", "x-shape": shape, "x-dtype": dtype, "description": description}


TRAJECTORIES_SCHEMA: dict[str, Any] = {
    "title": "trajectories.npz",
    "description": "The closed-loop trajectories of `umpc simulate`: a NumPy .npz archive "
                   "(numpy.load) of named arrays, not JSON. Each property is one array; "
                   "x-shape names its axes (R runs, T steps, n states, m inputs, N horizon) "
                   "and x-dtype its element type. simulation.json describes the same runs.",
    "type": "object",
    "properties": {
        "x": _array(["R", "T+1", "n"], "float64",
                    "States: x[r, k] is x_k of run r; x[:, 0] = x₀."),
        "u": _array(["R", "T", "m"], "float64", "Applied inputs u_k."),
        "w": _array(["R", "T", "n"], "float64",
                    "Disturbances applied: x_{k+1} = A x_k + B u_k + w_k."),
        "z": _array(["R", "T", "n"], "float64",
                    "Nominal states z₀⁰(x_k) where the method has them (NaN elsewhere)."),
        "status": _array(["R", "T"], "int8",
                         "Solver outcome of each step as a small integer; the legend is "
                         "simulation.json solver.status_legend (0 = optimal)."),
        "value": _array(["R", "T"], "float64",
                        "Optimal value of the online problem at each step (where solved)."),
        "solve_time_s": _array(["R", "T"], "float64",
                               "Seconds of each step's online solve and its checks."),
        "xhat": _array(["R", "T+1", "n"], "float64",
                       "Output feedback only: the estimates x̂_k the controller used "
                       "(x̂₀ = x₀); x − x̂ is the estimation error."),
        "v": _array(["R", "T", "p"], "float64",
                    "Output feedback only: the measurement noise of y_k = C x_k + v_k."),
        "plan_nominal": _array(["T", "N+1", "n"], "float64",
                               "Run 1 only: the nominal predictions z_0..z_N planned at each "
                               "step (tube methods; NaN where not solved)."),
        "plan_centre": _array(["T", "N+1", "n"], "float64",
                              "Run 1 only: the tube centres z_j + s̄_j (3.12) planned at each "
                              "step."),
    },
    "required": ["x", "u", "w", "status"],
}
"""The documented layout of ``trajectories.npz`` (``umpc schema --artifact trajectories``)."""

SCHEMA_NAMES: tuple[str, ...] = (*KINDS, "trajectories")
"""Everything ``umpc schema --artifact NAME`` documents: the JSON kinds and the archive."""


def _model(name: str) -> type[Header]:
    key = ALIASES.get(name, name)
    if key not in MODELS:
        raise KeyError(name)
    return MODELS[key]


def artifact_schema(name: str) -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of an artifact kind, versioned by ``$id``.

    Raises
    ------
    KeyError
        For a name that is neither in :data:`SCHEMA_NAMES` nor an alias
        (``mwps-certificate``).
    """
    key = ALIASES.get(name, name)
    if key == "trajectories":
        return {"$schema": JSON_SCHEMA_DIALECT,
                "$id": f"urn:umpc:artifact:trajectories:v{SCHEMA_VERSION}",
                "x-umpc-schema-version": SCHEMA_VERSION, **TRAJECTORIES_SCHEMA}
    schema = _model(key).model_json_schema()
    return {"$schema": JSON_SCHEMA_DIALECT,
            "$id": f"urn:umpc:artifact:{key}:v{SCHEMA_VERSION}",
            "x-umpc-schema-version": SCHEMA_VERSION, **schema}


def _describe(exc: ValidationError, limit: int = 8) -> str:
    parts = []
    for err in exc.errors()[:limit]:
        path = ".".join(str(p) for p in err["loc"]) or "<root>"
        parts.append(f"{path}: {err['msg']}")
    more = len(exc.errors()) - limit
    return "; ".join(parts) + (f"; and {more} more" if more > 0 else "")


def validate_document(kind: str, doc: dict[str, Any], *, source: str | None = None
                      ) -> dict[str, Any]:
    """Check an artifact against its schema model and return it unchanged.

    ``kind`` is a name of :data:`KINDS` or the document kind (``mwps-certificate``);
    numpy values are accepted (converted for the check only). ``source`` names the file
    in the message.

    Raises
    ------
    ArtifactError
        Unknown kind, or the document fails the schema (message lists the field paths).
    """
    where = source or f"{kind} artifact"
    try:
        model = _model(kind)
    except KeyError:
        raise ArtifactError(f"{where}: unknown artifact kind {kind!r}; expected one of "
                            f"{', '.join(KINDS)}") from None
    try:
        model.model_validate(to_jsonable(doc), strict=True)
    except ValidationError as exc:
        raise ArtifactError(f"{where}: does not match the {kind} schema "
                            f"v{SCHEMA_VERSION}: {_describe(exc)}") from None
    if source is not None:  # a document read back: it must also agree with itself
        from umpc_cli.report.consistency import check_document

        check_document(kind, doc, source)
    return doc
