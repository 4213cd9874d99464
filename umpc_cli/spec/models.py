"""Pydantic models of the spec, version 1 (the contract: ``../shared/CONTRACT.md``).

Every model forbids unknown keys, is frozen and strict (no bool or string where a number
is expected). Shapes across fields are checked later, in :mod:`umpc_cli.spec.semantic`.
Method options are one small model each; :class:`Controller` lists them.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from umpc_cli.spec.matrices import BoundVector, Matrix, MatrixOrLqr, Vector

METHODS: tuple[str, ...] = (
    "nominal",
    "tube-tvcs",
    "tube-chisci",
    "tube-mayne-langson",
    "tube-rigid",
    "smpc-ppi",
    "smpc-prs",
    "smpc-mwps",
    "mwcc-dp",
)
DISTRIBUTION_TYPES: tuple[str, ...] = (
    "uniform",
    "gaussian",
    "truncated_gaussian",
    "moments",
    "vertices",
    "samples",
)

Method = Literal[METHODS]  # type: ignore[valid-type]
Real = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
OpenUnit = Annotated[float, Field(gt=0, lt=1)]
HalfOpenUnit = Annotated[float, Field(gt=0, le=1)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


# --- systems -----------------------------------------------------------------------------


class DiscreteSystem(_Model):
    """``x⁺ = A x + B u + w``."""

    A: Matrix
    B: Matrix


class ContinuousSystem(_Model):
    """``ẋ = Ac x + Bc u``, sampled with period ``dt`` (Euler or zero-order hold)."""

    Ac: Matrix
    Bc: Matrix
    dt: Positive
    discretization: Literal["euler", "zoh"]


def _system_kind(v: Any) -> str:  # noqa: ANN401
    if isinstance(v, dict) and {"Ac", "Bc", "dt", "discretization"} & set(v):
        return "continuous"
    if isinstance(v, ContinuousSystem):
        return "continuous"
    return "discrete"


System = Annotated[
    Annotated[DiscreteSystem, Tag("discrete")] | Annotated[ContinuousSystem, Tag("continuous")],
    Discriminator(_system_kind),
]


# --- sets --------------------------------------------------------------------------------


class BoxSet(_Model):
    """``{x : lower ≤ x ≤ upper}``; ±inf allowed (checked by context)."""

    lower: BoundVector
    upper: BoundVector


class BallSet(_Model):
    """``{x : ‖x − center‖_norm ≤ radius}``."""

    norm: Literal[1, 2, "inf"]
    radius: Positive
    center: Vector | None = None

    @field_validator("norm", mode="before")
    @classmethod
    def _inf_norm(cls, v: Any) -> Any:  # noqa: ANN401
        return "inf" if isinstance(v, float) and math.isinf(v) and v > 0 else v


class EllipsoidSet(_Model):
    """``{x : (x − c)ᵀ shape⁻¹ (x − c) ≤ radius²}``."""

    shape: Matrix
    center: Vector | None = None
    radius: Positive = 1.0


class PolytopeSet(_Model):
    """``{x : A x ≤ b}``."""

    A: Matrix
    b: Vector


SET_KINDS: tuple[str, ...] = ("box", "ball", "ellipsoid", "polytope", "vertices")


class SetSpec(_Model):
    """A set: exactly one of its representations."""

    model_config = ConfigDict(json_schema_extra={"minProperties": 1, "maxProperties": 1})

    box: BoxSet | None = None
    ball: BallSet | None = None
    ellipsoid: EllipsoidSet | None = None
    polytope: PolytopeSet | None = None
    vertices: Matrix | None = None

    @model_validator(mode="before")
    @classmethod
    def _exactly_one(cls, v: Any) -> Any:  # noqa: ANN401
        if isinstance(v, dict):
            given = [k for k in SET_KINDS if k in v]
            if len(given) != 1 and set(v) <= set(SET_KINDS):
                got = ", ".join(given) if given else "none"
                raise PydanticCustomError(
                    "set_kind",
                    "a set needs exactly one of box, ball, ellipsoid, polytope, vertices "
                    "(got {got})",
                    {"got": got},
                )
        return v

    @property
    def kind(self) -> str:
        """Which representation was given."""
        return next(k for k in SET_KINDS if getattr(self, k) is not None)

    @property
    def value(self) -> Any:  # noqa: ANN401
        """The representation's model (or the vertex rows)."""
        return getattr(self, self.kind)


# --- distributions -----------------------------------------------------------------------


class Uniform(_Model):
    """Uniform over ``disturbance.set``."""

    type: Literal["uniform"]


class GaussianDist(_Model):
    """``N(mean, cov)``."""

    type: Literal["gaussian"]
    mean: Vector
    cov: Matrix


class TruncatedGaussianDist(_Model):
    """``N(mean, cov)`` conditioned on ``disturbance.set``."""

    type: Literal["truncated_gaussian"]
    mean: Vector
    cov: Matrix


class VerticesDist(_Model):
    """Uniform over the vertices of ``disturbance.set``."""

    type: Literal["vertices"]


class SamplesDist(_Model):
    """Rows of a ``.npy`` file (relative to the spec's folder), drawn with replacement."""

    type: Literal["samples"]
    file: Annotated[str, Field(pattern=r"\.npy$", min_length=5)]


SampleAs = Annotated[
    Uniform | GaussianDist | TruncatedGaussianDist | VerticesDist | SamplesDist,
    Field(discriminator="type"),
]


class MomentsDist(_Model):
    """Only mean and covariance are known to the design; simulation draws from ``sample_as``
    (default without ``disturbance.set``: the Gaussian with these moments)."""

    type: Literal["moments"]
    mean: Vector
    cov: Matrix
    sample_as: SampleAs | None = None


DistributionSpec = Annotated[
    Uniform | GaussianDist | TruncatedGaussianDist | MomentsDist | VerticesDist | SamplesDist,
    Field(discriminator="type"),
]


class Disturbance(_Model):
    """Bounded support (when there is one) and how w is drawn.

    With ``input`` (a matrix E, n × q) the disturbance is ``w = E d``: ``set`` and
    ``distribution`` then describe the q-dimensional d, and W = E D may be flat. With a
    continuous-time system, ``input_c`` (Ec, ẋ = Ac x + Bc u + Ec d) is sampled with it
    instead (d held over each period); the two are exclusive.
    ``set_probability`` declares ``set`` a confidence region of a law with unbounded
    support (P[w ∈ W] per step), so that robust methods may be given such a law.
    """

    input: Matrix | None = None
    input_c: Matrix | None = None
    set: SetSpec | None = None
    distribution: DistributionSpec | None = None
    set_probability: OpenUnit | None = None  # W declared a confidence region: P[w ∈ W]

    @model_validator(mode="after")
    def _something(self) -> Disturbance:
        if self.set is None and self.distribution is None:
            raise PydanticCustomError("disturbance", "give a set, a distribution, or both")
        return self


class Noise(_Model):
    """The measurement noise v of ``y = C x + v``: bounded set and/or law, as for the
    disturbance; with ``input`` (F, p × q) ``v = F η`` and set and law are of η."""

    input: Matrix | None = None
    set: SetSpec | None = None
    distribution: DistributionSpec | None = None

    @model_validator(mode="after")
    def _something(self) -> Noise:
        if self.set is None and self.distribution is None:
            raise PydanticCustomError("noise", "give a set, a distribution, or both")
        return self


class Measurement(_Model):
    """What the controller measures: ``y_k = C x_k + v_k`` (p outputs); without ``noise``,
    ``v = 0``."""

    C: Matrix
    noise: Noise | None = None


# --- constraints, cost, feedback ---------------------------------------------------------


class MixedConstraints(_Model):
    """Rows of ``C x + D u ≤ b``."""

    C: Matrix
    D: Matrix
    b: Vector


class Constraints(_Model):
    """State, input, output (a set on y = Cx + Du) and mixed constraints; at least one
    group."""

    state: SetSpec | None = None
    input: SetSpec | None = None
    output: SetSpec | None = None
    mixed: MixedConstraints | None = None
    input_rate: SetSpec | None = None  # a set on Δu_k = u_k − u_{k−1}

    @model_validator(mode="after")
    def _at_least_one(self) -> Constraints:
        if self.state is None and self.input is None and self.mixed is None \
                and self.output is None and self.input_rate is None:
            raise PydanticCustomError("constraints",
                                      "give at least one of state, input, output, mixed, "
                                      "input_rate")
        return self


class Cost(_Model):
    """Stage cost ``(x − x_ref)ᵀQ(x − x_ref) + uᵀRu``, terminal weight ``P``."""

    Q: Matrix
    R: Matrix
    P: MatrixOrLqr = "lqr"
    x_ref: Vector | None = None
    R_delta: Matrix | None = None  # weight of Δu_k = u_k − u_{k−1}


class ObserverPoles(_Model):
    """The observer gain by pole placement: the eigenvalues of ``A − LC`` (inside the unit
    disc; complex ones as ``[re, im]`` pairs are not accepted: real poles only)."""

    poles: Vector


class DisturbanceMatrices(_Model):
    """Integrating disturbances given as matrices: ``x⁺ = A x + B u + B_d d``,
    ``y = C x + C_d d``, ``d⁺ = d``."""

    Bd: Matrix
    Cd: Matrix


class OffsetFree(_Model):
    """Offset-free tracking: the estimator carries integrating disturbances and the target
    calculation uses their estimate (Pannocchia & Rawlings 2003; Maeder et al. 2009)."""

    disturbance_model: Literal["input", "output"] | DisturbanceMatrices


class Feedback(_Model):
    """Tube feedback ``u = v + K(x − z)``, terminal feedback ``K_f`` and, with
    ``measurement``, the observer gain ``L`` of ``x̂⁺ = A x̂ + B u + L (y − C x̂)`` (default:
    the steady-state Kalman gain)."""

    K: MatrixOrLqr = "lqr"
    K_f: MatrixOrLqr = "lqr"
    L: Matrix | ObserverPoles | None = None
    offset_free: OffsetFree | None = None


# --- controller options: one model per block ---------------------------------------------


class ChanceOptions(_Model):
    """Risk levels of the chance constraints (smpc-*)."""

    state_risk: OpenUnit | None = None
    input_risk: OpenUnit | None = None


class MissionOptions(_Model):
    """Mission-wide probability of safety (smpc-mwps, mwcc-dp)."""

    length: Annotated[int, Field(ge=1)]
    S0: HalfOpenUnit | None = None
    gamma: HalfOpenUnit | None = None
    beta: OpenUnit | None = None
    risk: OpenUnit | None = None
    sample_bound: Literal["thesis", "campi-garatti"] | None = None
    d_k: Literal["inputs", "states-and-inputs"] | None = None
    estimate_samples: Annotated[int, Field(ge=1)] | None = None
    pools: Literal["fixed", "per-mission", "shared"] | None = None
    pool_batch: Annotated[int, Field(ge=1)] | None = None
    max_samples: Annotated[int, Field(ge=1)] | None = None


class GridOptions(_Model):
    """Dynamic-programming grid (mwcc-dp)."""

    states: Annotated[int, Field(ge=2)] | list[Annotated[int, Field(ge=2)]]
    inputs: Annotated[int, Field(ge=2)] | list[Annotated[int, Field(ge=2)]]
    margin: (Annotated[float, Field(ge=0, allow_inf_nan=False)]
             | list[Annotated[float, Field(ge=0, allow_inf_nan=False)]] | None) = None
    refine: Annotated[int, Field(ge=0)] | None = None
    lp: Literal["auto", "always", "never"] | None = None
    lp_max_variables: Annotated[int, Field(ge=1)] | None = None
    max_leak: Annotated[float, Field(gt=0, le=1)] | None = None
    max_error: Annotated[float, Field(gt=0, le=1)] | None = None


class GeneralOptions(_Model):
    """``controller.options``: settings shared by methods."""

    max_facets: Annotated[int, Field(ge=2)] | None = None  # template sets (default 100)


class Controller(_Model):
    """The method and its options (absent blocks mean the method's defaults)."""

    method: Method
    chance: ChanceOptions | None = None
    normals: Annotated[int, Field(ge=3)] | None = None
    mission: MissionOptions | None = None
    grid: GridOptions | None = None
    mrpi_epsilon: Positive = 1e-4
    max_iterations: Annotated[int, Field(ge=1)] = 200
    options: GeneralOptions | None = None


class InitialStateSamples(_Model):
    """Initial states as the rows of a ``.npy`` file (k × n, or n entries for k = 1;
    relative to the spec's folder), drawn i.i.d. with replacement."""

    file: Annotated[str, Field(pattern=r"\.npy$", min_length=5)]


INITIAL_STATE_LAWS: tuple[str, ...] = ("uniform", "samples")
_X0_HELP = ("a vector of n numbers, or a distribution of initial states with exactly one key: "
            "{uniform: SET} (a box, polytope or vertices) or {samples: {file: X0.npy}}")


class InitialStateLaw(_Model):
    """``simulation.x0`` as a law of initial states: uniform on a set, or samples."""

    model_config = ConfigDict(json_schema_extra={"minProperties": 1, "maxProperties": 1})

    uniform: SetSpec | None = None
    samples: InitialStateSamples | None = None

    @model_validator(mode="before")
    @classmethod
    def _exactly_one(cls, v: Any) -> Any:  # noqa: ANN401
        if isinstance(v, dict) and (len(v) != 1 or not set(v) <= set(INITIAL_STATE_LAWS)):
            got = ", ".join(map(str, v)) if v else "an empty mapping"
            raise PydanticCustomError("x0_law", "expected {help}; got {got}",
                                      {"help": _X0_HELP, "got": got})
        return v

    @property
    def kind(self) -> str:
        """``uniform`` or ``samples``."""
        return "uniform" if self.uniform is not None else "samples"


def _x0_kind(v: Any) -> str:  # noqa: ANN401
    return "law" if isinstance(v, dict | InitialStateLaw) else "point"


InitialStateSpec = Annotated[
    Annotated[Vector, Tag("point")] | Annotated[InitialStateLaw, Tag("law")],
    Discriminator(_x0_kind),
]


class ReferenceStep(_Model):
    """From step ``step`` on, the setpoint is ``r`` (``simulation.reference``)."""

    step: Annotated[int, Field(ge=0)]
    r: Vector


class Simulation(_Model):
    """Closed-loop Monte Carlo defaults; ``x0`` a point or a law of initial states;
    ``reference`` a piecewise-constant schedule of setpoints (steps strictly increasing)."""

    x0: InitialStateSpec | None = None
    steps: Annotated[int, Field(ge=1)] = 20
    runs: Annotated[int, Field(ge=1)] = 100
    seed: Annotated[int, Field(ge=0)] = 0
    u_prev: Vector | None = None  # u_{−1} of the rate augmentation (default 0)
    reference: Annotated[list[ReferenceStep], Field(min_length=1)] | None = None


# --- names and units -------------------------------------------------------------------

Name = Annotated[str, Field(min_length=1, max_length=64)]
Unit = Annotated[str, Field(max_length=32)]


class Names(_Model):
    """Names of the states and inputs (defaults ``x1…xn``, ``u1…um``)."""

    states: list[Name] | None = None
    inputs: list[Name] | None = None


class Units(_Model):
    """Units of the states and inputs (default: none)."""

    states: list[Unit] | None = None
    inputs: list[Unit] | None = None


class Reference(_Model):
    """The setpoint ``r`` of the tracked outputs (``outputs``: their names or 0-based
    indices among the outputs y, default all of them; y = x without ``outputs``)."""

    r: Vector
    outputs: Annotated[list[Name | Annotated[int, Field(ge=0)]], Field(min_length=1)] | None = None


class Outputs(_Model):
    """The outputs ``y = C x + D u`` (p of them), with their names and units."""

    C: Matrix
    D: Matrix | None = None
    names: list[Name] | None = None
    units: list[Unit] | None = None


# --- root --------------------------------------------------------------------------------


class Spec(_Model):
    """A umpc problem spec, version 1."""

    model_config = ConfigDict(title="umpc spec (version 1)")

    version: int
    # names the output folder umpc-out/<name>: no leading dot, so never ".", ".." or hidden
    name: Annotated[str, Field(pattern=r"^[a-z0-9_-][a-z0-9._-]*$", max_length=128)]
    system: System
    constraints: Constraints
    disturbance: Disturbance | None = None
    cost: Cost
    feedback: Feedback = Feedback()
    horizon: Annotated[int, Field(ge=1)]
    controller: Controller
    simulation: Simulation = Simulation()
    names: Names | None = None
    units: Units | None = None
    reference: Reference | None = None
    outputs: Outputs | None = None
    measurement: Measurement | None = None

    @field_validator("version", mode="after")
    @classmethod
    def _v1(cls, v: int) -> int:
        if v != 1:
            raise PydanticCustomError(
                "version", "spec version {v} is not supported (this umpc reads version 1)", {"v": v}
            )
        return v

