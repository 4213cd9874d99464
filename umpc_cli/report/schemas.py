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
    """Typed fields plus any others (methods add their own)."""

    model_config = ConfigDict(extra="allow")


class Header(_Open):
    """Fields every artifact has (contract: ``umpc_version`` … ``created``)."""

    umpc_version: str
    kind: str
    spec_name: str
    spec_sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    method: str
    created: str = Field(description="ISO 8601 time of writing")


class Polytope(_Open):
    """``{x : A x ≤ b}``."""

    A: Matrix
    b: Vector

    @model_validator(mode="after")
    def _rows_match(self) -> Polytope:
        if len(self.A) != len(self.b):
            raise ValueError(f"A has {len(self.A)} rows but b has {len(self.b)} entries")
        return self


class CheckDoc(_Open):
    """One checked assumption."""

    name: str
    ok: bool
    value: float | None = None
    detail: str


class QPSize(_Open):
    """Size of the online problem (thesis Table 3.2)."""

    variables: int = Field(ge=0)
    equalities: int = Field(ge=0)
    inequalities: int = Field(ge=0)


class DPDoc(_Open):
    """``mwcc-dp`` grid results: expected cost and MWPS of each policy."""

    grid: dict[str, Any]
    discretization_error: Numeric | dict[str, Any]
    policies: dict[str, dict[str, Any]]


class StageRows(_Open):
    """Normalized constraint rows ``c_iᵀx + d_iᵀu ≤ 1`` (3.3), one per column of ``f``."""

    C: Matrix
    D: Matrix
    labels: list[str] | None = None


class SetInfo(BaseModel):
    """``sets_info[name]``: facet count, the margin of the certificate behind the set
    (RPI/PI: worst facet margin; outer approximations: ``min_i b_i − h(F, a_i)``), and for
    an ε-outer minimal RPI set the ε it achieves."""

    model_config = ConfigDict(extra="allow")

    facets: int = Field(ge=0)
    certified_margin: float | None = None
    epsilon_achieved: float | None = None


class Labels(_Open):
    """Names (or units) of the states and inputs, in order."""

    states: list[str]
    inputs: list[str]


class ChanceGroup(_Open):
    """One constraint group: ``hard`` or ``chance`` with its risk; ``source`` says whether
    the spec gave it or it is the documented default."""

    kind: Literal["hard", "chance"]
    risk: float | None = Field(default=None, gt=0.0, lt=1.0)
    source: Literal["spec", "default"]


class DesignDoc(Header):
    """``design.json``."""

    model_config = ConfigDict(extra="allow", json_schema_extra={
        "if": {"properties": {"method": {"const": "mwcc-dp"}}},
        "then": {"required": ["dp"]}})

    kind: Literal["design"]
    K: Matrix | None = None
    P: Matrix | None = None
    K_f: Matrix | None = None
    horizon: int | None = Field(default=None, ge=1)
    sets: dict[str, Polytope]
    tightening: dict[str, Numeric]
    checks: list[CheckDoc]
    qp_size: QPSize
    timings_s: dict[str, float]
    sets_info: dict[str, SetInfo] | None = None
    dp: DPDoc | None = None
    constraints: StageRows | None = None
    names: Labels | None = None
    units: Labels | None = None
    dt: float | None = Field(default=None, gt=0.0)
    chance: dict[str, ChanceGroup] | None = None

    @model_validator(mode="after")
    def _dp_for_mwcc(self) -> DesignDoc:
        if self.method == "mwcc-dp" and self.dp is None:
            raise ValueError("method mwcc-dp needs the field dp")
        return self


class Interval(_Open):
    """Per-step Clopper–Pearson interval."""

    lower: list[float]
    upper: list[float]


class SolveTimes(_Open):
    median: float = Field(ge=0.0)
    p95: float = Field(ge=0.0)
    max: float = Field(ge=0.0)


class SolverDoc(_Open):
    """Online solver outcomes over all steps of all runs."""

    status_counts: dict[str, int]
    fallbacks: int = Field(ge=0)
    solve_time_s: SolveTimes


class SimulationDoc(Header):
    """``simulation.json``."""

    kind: Literal["simulation"]
    runs: int = Field(ge=1)
    steps: int = Field(ge=1)
    seed: int = Field(ge=0)
    x0: Vector
    state_violation_rate: list[float]
    input_violation_rate: list[float]
    state_violation_interval: Interval | None = None
    input_violation_interval: Interval | None = None
    mission_success_rate: float = Probability
    mean_cost: float
    mean_value_per_step: list[float | None] | None = None
    entry_step: dict[str, int | None]
    entry_fraction: dict[str, list[float]] | None = None
    chance_constraints: dict[str, dict[str, Any]] | None = None
    closed_loop_checks: list[CheckDoc] | None = None
    solver: SolverDoc
    timings_s: dict[str, float]
    names: Labels | None = None
    units: Labels | None = None
    dt: float | None = Field(default=None, gt=0.0)

    @model_validator(mode="after")
    def _per_step(self) -> SimulationDoc:
        for name in ("state_violation_rate", "input_violation_rate"):
            rate = getattr(self, name)
            if len(rate) != self.steps:
                raise ValueError(f"{name} has {len(rate)} entries, expected steps = {self.steps}")
            if any(not 0.0 <= r <= 1.0 for r in rate):
                raise ValueError(f"{name}: every rate must lie in [0, 1]")
        return self


class Domain(_Open):
    """Effective domain C_N: support on ±e_i; for n = 2 the polygon and its area."""

    vertices: Matrix | None = None
    area: float | None = Field(default=None, ge=0.0)
    support: dict[str, Any] = Field(description="{directions: [[...]], values: [...]}")


class MethodTimes(_Open):
    median: float = Field(ge=0.0)
    p95: float = Field(ge=0.0)


class ClosedLoopCost(_Open):
    """The spec's stage cost ℓ(x, u) = (x−x_ref)ᵀQ(x−x_ref) + uᵀRu along the simulated
    trajectories: the same cost for every method, so the methods can be ranked by it."""

    mean: float = Field(ge=0.0, description="Mean over runs of Σ_{k=0}^{T−1} ℓ(x_k, u_k).")
    per_step: list[float] = Field(description="Mean over runs of ℓ(x_k, u_k), per step k.")


class MethodResult(_Open):
    """One method of a comparison (``None`` where x0 is outside its domain; see ``note``)."""

    domain: Domain | None
    mean_cost_per_step: list[float | None] | None
    qp_size: QPSize
    solve_time_s: MethodTimes | None
    closed_loop_cost: ClosedLoopCost | None = None


class ComparisonDoc(Header):
    """``comparison.json``."""

    kind: Literal["comparison"]
    methods: dict[str, MethodResult] = Field(min_length=1)
    runs: int = Field(ge=1)
    steps: int = Field(ge=1)
    seed: int = Field(ge=0)
    x0: Vector


class CertificateDoc(Header):
    """``certificate.json`` (kind ``mwps-certificate``)."""

    kind: Literal["mwps-certificate"]
    missions: int = Field(ge=1)
    successes: int = Field(ge=0)
    estimate: float = Probability
    confidence: float = Field(gt=0.0, lt=1.0)
    lower_bound: float = Probability
    threshold: float = Probability
    certified: bool
    design: dict[str, Any]
    procedure: str = Field(description='"clopper-pearson" (missions fixed in advance) or the '
                           "name of the sequential procedure (--missions auto)")
    upper_bound: float = Probability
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


MODELS: dict[str, type[Header]] = {
    "design": DesignDoc,
    "simulation": SimulationDoc,
    "comparison": ComparisonDoc,
    "certificate": CertificateDoc,
}
KINDS: tuple[str, ...] = tuple(MODELS)
"""Names accepted by ``umpc schema --artifact NAME``."""

ALIASES = {"mwps-certificate": "certificate"}
FILES = {"design": "design.json", "simulation": "simulation.json",
         "comparison": "comparison.json", "certificate": "certificate.json"}
"""The file each kind is written to."""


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
        For a name that is neither in :data:`KINDS` nor an alias (``mwps-certificate``).
    """
    key = ALIASES.get(name, name)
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
    return doc
