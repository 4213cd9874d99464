"""The normalized problem the core works on: ``x⁺ = Ax + Bu + w`` with constraints.

Built by the spec layer (``umpc_cli.spec.to_problem``) from a validated spec; the core
never sees YAML. Constraint rows are kept in the groups the user wrote (state, input,
output, mixed) and also offered as the thesis's normalized stage set (3.3)
``Y = {(x, u) : c_iᵀx + d_iᵀu ≤ 1}``; an output constraint ``H_y y ≤ h`` on
``y = C_y x + D_y u`` is lowered to the rows ``H_y C_y x + H_y D_y u ≤ h`` there, so every
method and certificate that reads Y sees it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from umpc_cli.core.budget import Budget
from umpc_cli.core.distributions import Distribution, LinearMap
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.polytope import HPolytope
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES, Tolerances

if TYPE_CHECKING:
    from umpc_cli.core.initial_state import InitialState


@dataclass(frozen=True, eq=False)
class StageConstraints:
    """``Y = {(x, u) : C x + D u ≤ 1}`` (3.3), rows labelled ``state[i]``, ``input[i]``,
    ``output[i]``, ``mixed[i]`` after the spec entries they came from."""

    C: np.ndarray
    D: np.ndarray
    labels: tuple[str, ...]

    @property
    def n_rows(self) -> int:
        return self.C.shape[0]

    def eta(self, K: np.ndarray) -> np.ndarray:
        """``η_i = c_i + Kᵀd_i`` as rows: the constraint on x when ``u = Kx``."""
        return self.C + self.D @ K


@dataclass(frozen=True, eq=False)
class Reference:
    """A setpoint ``r`` of the tracked outputs ``y_t = (Cx + Du)[outputs]`` (``reference``),
    piecewise constant in time: ``schedule`` holds ``(step, r)`` pairs with strictly
    increasing steps (``simulation.reference`` / ``--reference``); before the first of
    them, and without a schedule, ``r`` holds."""

    r: np.ndarray
    outputs: tuple[int, ...]
    schedule: tuple[tuple[int, np.ndarray], ...] = ()

    def at(self, k: int) -> np.ndarray:
        """The setpoint in force at step k."""
        r = self.r
        for step, value in self.schedule:
            if step > k:
                break
            r = value
        return r

    def segments(self, steps: int) -> list[tuple[int, int, np.ndarray]]:
        """``(first, end, r)`` of each constant piece on steps ``0..steps−1``."""
        starts = [0] + [s for s, _ in self.schedule if 0 < s < steps]
        ends = starts[1:] + [steps]
        return [(a, b, self.at(a)) for a, b in zip(starts, ends, strict=True)]


@dataclass(frozen=True, eq=False)
class Outputs:
    """``y = C x + D u`` (``outputs`` of the spec): p outputs, their names and units."""

    C: np.ndarray
    D: np.ndarray
    names: tuple[str, ...] = ()
    units: tuple[str, ...] = ()

    @property
    def p(self) -> int:
        return self.C.shape[0]


@dataclass(frozen=True, eq=False)
class Measurement:
    """``y_k = C x_k + v_k`` (``measurement``): what an output-feedback controller reads.

    ``V`` and ``noise`` are the bounded set and the law of the p-dimensional v (with a noise
    input F, ``v = F η``: ``LinearImage(F, ·)`` and ``LinearMap(F, ·)`` of η's, as for w);
    both ``None``: an exact measurement, ``v = 0``. ``L`` is ``feedback.L`` (the observer
    gain of ``x̂⁺ = A x̂ + B u + L (y − C x̂)``), ``poles`` the eigenvalues of ``A − LC`` to
    place instead; both ``None``: the steady-state Kalman gain
    (:mod:`umpc_cli.core.synthesis.observer`) of the covariances ``Q_w`` and ``R_v``, those
    of the spec's laws of w and v (fixed with the spec: ``--disturbance`` changes how runs
    draw w, not the design)."""

    C: np.ndarray
    V: ConvexSet | None = None
    noise: Distribution | None = None
    F: np.ndarray | None = None
    L: np.ndarray | None = None
    poles: np.ndarray | None = None
    Q_w: np.ndarray | None = None
    R_v: np.ndarray | None = None

    @property
    def p(self) -> int:
        """Number of measured outputs."""
        return self.C.shape[0]

    @property
    def exact(self) -> bool:
        """No noise (``v = 0``)."""
        return self.V is None and self.noise is None


@dataclass(frozen=True, eq=False)
class DisturbanceModel:
    """``feedback.offset_free``: integrating disturbances ``d⁺ = d`` entering
    ``x⁺ = A x + B u + B_d d`` and ``y = C x + C_d d`` (``B_d`` n × n_d, ``C_d`` p × n_d);
    ``kind``: ``input`` (B_d = B, C_d = 0), ``output`` (B_d = 0, C_d = I) or ``matrices``
    (:mod:`umpc_cli.core.synthesis.offset_free`)."""

    Bd: np.ndarray
    Cd: np.ndarray
    kind: str

    @property
    def n_d(self) -> int:
        """Number of integrating disturbances."""
        return self.Bd.shape[1]


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything a method needs, as arrays and sets; immutable.

    ``P``, ``K``, ``K_f`` are ``None`` where the spec says ``lqr``. ``options`` holds the
    validated method options (plain values). Simulation defaults live here too.

    ``W`` and ``distribution`` are always those of the n-dimensional ``w``. With a
    disturbance input ``E`` (``disturbance.input``, ``w = E d``) they are
    ``LinearImage(E, D)`` and ``LinearMap(E, law of d)``: W may then be flat, and the
    assumptions on the disturbance are checked on d (:attr:`d_set`, :attr:`d_distribution`).
    ``names``/``units`` label states and inputs (``x1``…, ``u1``… and ``""`` by default);
    ``dt`` is the sampling period in seconds when the spec gives one.

    ``x0`` is the spec's initial state when it is a point; when ``simulation.x0`` is a
    law of initial states, ``x0`` is ``None`` and ``initial_state`` holds the law
    (:mod:`umpc_cli.core.initial_state`), each run drawing its own x₀.
    """

    name: str
    A: np.ndarray
    B: np.ndarray
    X: HPolytope | None
    U: HPolytope | None
    mixed: tuple[np.ndarray, np.ndarray, np.ndarray] | None
    W: ConvexSet | None
    distribution: Distribution | None
    Q: np.ndarray
    R: np.ndarray
    P: np.ndarray | None = None
    K: np.ndarray | None = None
    K_f: np.ndarray | None = None
    x_ref: np.ndarray | None = None
    N: int = 10
    method: str = "tube-tvcs"
    options: Mapping[str, Any] = field(default_factory=dict)
    x0: np.ndarray | None = None
    steps: int = 20
    runs: int = 100
    seed: int = 0
    tolerances: Tolerances = DEFAULT_TOLERANCES
    spec_sha256: str = ""
    budget: Budget = field(default_factory=Budget)  # time limit, progress (set by the edge)
    E: np.ndarray | None = None
    E_form: str = ""  # how E was obtained (given discrete, or sampled from Ec), for validate
    names: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    units: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    dt: float | None = None
    initial_state: InitialState | None = None
    set_probability: float | None = None  # disturbance.set_probability: W a confidence region
    disturbance_source: str = "spec"  # or "--disturbance KIND": the law asked for explicitly
    reference: Reference | None = None  # setpoint tracking (Limon et al. 2010); None: regulate
    outputs: Outputs | None = None  # y = C x + D u; None: y = x
    Y_out: HPolytope | None = None  # constraints.output, {y : H_y y ≤ h}
    rate: RateLift | None = None  # input_rate / R_delta: this is the problem of ξ = (x, u_{k−1})
    measurement: Measurement | None = None  # y = C x + v: output feedback; None: x is read
    offset_free: DisturbanceModel | None = None  # feedback.offset_free (nominal tracking)
    output_feedback: OutputFeedbackLift | None = None  # this is the problem of the estimate x̂

    @property
    def n(self) -> int:
        """State dimension."""
        return self.A.shape[0]

    @property
    def plant(self) -> Problem:
        """The problem in x and u: itself, or what the rate augmentation or the
        output-feedback lift (the problem of x̂) started from."""
        p = self if self.output_feedback is None else self.output_feedback.base
        return p if p.rate is None else p.rate.base

    @property
    def m(self) -> int:
        """Input dimension."""
        return self.B.shape[1]

    @property
    def q(self) -> int:
        """Dimension of d (``= n`` without a disturbance input)."""
        return self.n if self.E is None else self.E.shape[1]

    @property
    def d_set(self) -> ConvexSet | None:
        """The bounded set of d (``= W`` without a disturbance input)."""
        return self.W.inner if self.E is not None and self.W is not None else self.W

    @property
    def d_distribution(self) -> Distribution | None:
        """The law of d (``= distribution`` without a disturbance input)."""
        D = self.distribution
        return D.inner if self.E is not None and isinstance(D, LinearMap) else D

    @property
    def state_names(self) -> tuple[str, ...]:
        """``names.states`` or ``x1, …, xn``."""
        return tuple(self.names.get("states") or (f"x{i + 1}" for i in range(self.n)))

    @property
    def input_names(self) -> tuple[str, ...]:
        """``names.inputs`` or ``u1, …, um``."""
        return tuple(self.names.get("inputs") or (f"u{i + 1}" for i in range(self.m)))

    @property
    def state_units(self) -> tuple[str, ...]:
        """``units.states`` or empty strings."""
        return tuple(self.units.get("states") or ("",) * self.n)

    @property
    def input_units(self) -> tuple[str, ...]:
        """``units.inputs`` or empty strings."""
        return tuple(self.units.get("inputs") or ("",) * self.m)

    def state_label(self, i: int) -> str:
        """``name [unit]`` of state i (``name`` alone without a unit)."""
        u = self.state_units[i]
        return f"{self.state_names[i]} [{u}]" if u else self.state_names[i]

    def input_label(self, i: int) -> str:
        """``name [unit]`` of input i."""
        u = self.input_units[i]
        return f"{self.input_names[i]} [{u}]" if u else self.input_names[i]

    def describe_state(self, x: np.ndarray, precision: int = 4) -> str:
        """``position = 0.6 m, velocity = 0 m/s`` (names and units of :attr:`state_names`)."""
        parts = []
        for name, unit, v in zip(self.state_names, self.state_units, np.ravel(x), strict=True):
            parts.append(f"{name} = {float(v):.{precision}g}" + (f" {unit}" if unit else ""))
        return ", ".join(parts)

    @property
    def output_map(self) -> Outputs:
        """The outputs ``y = C x + D u``: the spec's, else ``y = x`` labelled as the states."""
        if self.outputs is not None:
            o = self.outputs
            names = o.names or tuple(f"y{i + 1}" for i in range(o.p))
            return Outputs(o.C, o.D, names, o.units or ("",) * o.p)
        return Outputs(np.eye(self.n), np.zeros((self.n, self.m)), self.state_names,
                       self.state_units)

    def output_label(self, i: int) -> str:
        """``name [unit]`` of output i."""
        o = self.output_map
        return f"{o.names[i]} [{o.units[i]}]" if o.units[i] else o.names[i]

    def output_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``constraints.output`` lowered to rows ``(H_y C, H_y D, h)`` of ``C x + D u ≤ b``
        (``None`` without an output constraint)."""
        if self.Y_out is None:
            return None
        o = self.output_map
        return self.Y_out.A @ o.C, self.Y_out.A @ o.D, self.Y_out.b

    @property
    def x0_law(self) -> np.ndarray | InitialState | None:
        """The initial state as the simulation takes it: the law, else the point x0."""
        return self.initial_state if self.initial_state is not None else self.x0

    def stage_constraints(self) -> StageConstraints:
        """All constraints as normalized rows ``c_iᵀx + d_iᵀu ≤ 1`` (3.3).

        Rows with ``b_i = +∞`` are dropped; ``b_i ≤ 0`` cannot be normalized (the origin
        would not be in the interior of Y) and is rejected by the spec layer first.
        """
        n, m = self.n, self.m
        Cs, Ds, labels = [], [], []

        def add(C: np.ndarray, D: np.ndarray, b: np.ndarray, group: str) -> None:
            for i in range(b.size):
                if np.isfinite(b[i]):
                    Cs.append(C[i] / b[i])
                    Ds.append(D[i] / b[i])
                    labels.append(f"{group}[{i}]")

        if self.X is not None:
            add(self.X.A, np.zeros((self.X.n_facets, m)), self.X.b, "state")
        if self.U is not None:
            add(np.zeros((self.U.n_facets, n)), self.U.A, self.U.b, "input")
        out = self.output_rows()
        if out is not None:
            add(*out, "output")
        if self.mixed is not None:
            add(*self.mixed, "mixed")
        return StageConstraints(
            np.array(Cs).reshape(-1, n), np.array(Ds).reshape(-1, m), tuple(labels)
        )

    def with_method(self, method: str, options: Mapping[str, Any] | None = None) -> Problem:
        """The same problem under another method (``--method``)."""
        from dataclasses import replace

        return replace(self, method=method, options=dict(options or self.options))


@dataclass(frozen=True, eq=False)
class RateLift:
    """What the augmentation of :func:`umpc_cli.core.rate.augment` started from: the
    problem in x and u (``base``), the rate set Δ (``None``: no limit), ``R_delta`` and
    ``u_prev`` (u_{−1})."""

    base: Problem
    Delta: HPolytope | None
    R_delta: np.ndarray
    u_prev: np.ndarray

    def xi(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``ξ_k = (x_k, u_{k−1})``, k = 0..T, of trajectories x (…, T+1, n), u (…, T, m)."""
        lead = np.broadcast_to(self.u_prev, (*u.shape[:-2], 1, u.shape[-1]))
        return np.concatenate([x, np.concatenate([lead, u], axis=-2)], axis=-1)

    def rate_excess(self, u: np.ndarray) -> np.ndarray | None:
        """``max_i (a_iᵀΔu_k − b_i)`` per run and step k = 0..T−1 of the rate set Δ (``None``
        without one), less the rounding of ``u_k − u_{k−1}``: ``u_k = u_{k−1} + Δu_k`` was
        formed in floating point, so the difference recovers Δu_k within
        ``4ε(|u_k| + |u_{k−1}|)`` per component, not exactly."""
        if self.Delta is None:
            return None
        lead = np.broadcast_to(self.u_prev, (*u.shape[:-2], 1, u.shape[-1]))
        prev = np.concatenate([lead, u[..., :-1, :]], axis=-2)
        H, h = self.Delta.A, self.Delta.b
        slack = 4 * np.finfo(float).eps * ((np.abs(u) + np.abs(prev)) @ np.abs(H).T)
        return np.max((u - prev) @ H.T - h - slack, axis=-1)

    def du(self, u: np.ndarray) -> np.ndarray:
        """``Δu_k = u_k − u_{k−1}`` (…, T, m), with ``u_{−1} = u_prev``."""
        lead = np.broadcast_to(self.u_prev, (*u.shape[:-2], 1, u.shape[-1]))
        return u - np.concatenate([lead, u[..., :-1, :]], axis=-2)


@dataclass(frozen=True, eq=False)
class OutputFeedbackLift:
    """What the output-feedback lift of :func:`umpc_cli.core.output_feedback.lift` started
    from (``base``, the problem of the true x) and its ingredients: the observer gain L,
    ``A − LC``, the certified RPI set E of the estimation error e = x − x̂ (``None``:
    certainty equivalence, nominal), the set ``D̄ = CE ⊕ V`` of ``C e + v`` (the x̂-problem's
    disturbance is ``L D̄``) and ``hE``, the support of E on each tightened row."""

    base: Problem
    L: np.ndarray
    E: HPolytope | None
    D_bar: ConvexSet | None
    hE: Mapping[str, np.ndarray] = field(default_factory=dict)
    gain: str = "kalman"  # kalman | poles | given
    rho: float = float("nan")  # ρ(A − LC)

    @property
    def C(self) -> np.ndarray:
        """The measurement matrix."""
        assert self.base.measurement is not None
        return self.base.measurement.C

    @property
    def A_L(self) -> np.ndarray:
        """``A − LC``, the estimation-error dynamics."""
        return self.base.A - self.L @ self.C
