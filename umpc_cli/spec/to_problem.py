"""Validated spec → :class:`umpc_cli.core.problem.Problem` (the only module that knows both).

Continuous time is discretized (Euler or zero-order hold, with ``disturbance.input_c``
jointly with the system), constraint sets become
H-polytopes, the disturbance set and law become core sets and distributions, and the CLI
overrides (``--method``, ``--disturbance``, ``--runs``, ``--steps``, ``--seed``,
``--horizon``) are applied and validated.
"""

from __future__ import annotations

import warnings
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from umpc_cli.core.distributions import (
    Distribution,
    Empirical,
    Gaussian,
    LinearMap,
    Moments,
    TruncatedGaussian,
    UniformOnSet,
    VerticesOf,
)
from umpc_cli.core.initial_state import (
    EmpiricalStates,
    InitialState,
    UniformBox,
    uniform_on_polytope,
)
from umpc_cli.core.problem import Measurement, Outputs, Problem, Reference
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.sets.basic import Box, Ellipsoid, LinearImage, NormBall, VPolytope
from umpc_cli.core.sets.polytope import HPolytope, hull_to_hpolytope
from umpc_cli.errors import BadInputError, SpecError, UmpcWarning
from umpc_cli.spec.files import contained, npy_problem
from umpc_cli.spec.models import (
    DISTRIBUTION_TYPES,
    METHODS,
    ContinuousSystem,
    GaussianDist,
    GeneralOptions,
    InitialStateLaw,
    InitialStateSamples,
    SamplesDist,
    SetSpec,
    Spec,
    TruncatedGaussianDist,
)

if TYPE_CHECKING:
    from umpc_cli.spec import LoadedSpec


def discretize(
    Ac: np.ndarray, Bc: np.ndarray, dt: float, method: str, Ec: np.ndarray | None = None
) -> tuple[np.ndarray, ...]:
    """``(A, B)`` of ``ẋ = Ac x + Bc u`` sampled with period ``dt``; ``(A, B, E)`` with a
    continuous-time disturbance input ``Ec`` (``ẋ = Ac x + Bc u + Ec d``).

    u and d are held over each period. Euler: ``A = I + dt Ac``, ``B = dt Bc``,
    ``E = dt Ec``. Zero-order hold of ``[Ac Bc Ec]`` jointly: the blocks of
    ``expm([[Ac, Bc, Ec], [0, 0, 0], [0, 0, 0]] dt) = [[A, B, E], [0, I, 0], [0, 0, I]]``,
    i.e. ``A = e^{Ac dt}``, ``[B E] = ∫₀^dt e^{Ac s} ds [Bc Ec]``.
    """
    G = Bc if Ec is None else np.hstack([Bc, Ec])
    n, m = Bc.shape
    if method == "euler":
        Ad, Gd = np.eye(n) + dt * Ac, dt * G
    else:
        from scipy.linalg import expm

        k = G.shape[1]
        M = np.zeros((n + k, n + k))
        M[:n, :n], M[:n, n:] = Ac, G
        X = expm(M * dt)
        Ad, Gd = X[:n, :n], X[:n, n:]
    return (Ad, Gd) if Ec is None else (Ad, Gd[:, :m], Gd[:, m:])


def constraint_polytope(S: SetSpec, dim: int) -> HPolytope | None:
    """A constraint set as ``{x : A x ≤ b}``; a box drops its infinite bounds (``None`` if
    no row is left). Balls of norm 2 and ellipsoids are rejected by the semantic checks."""
    v = S.value
    if S.kind == "box":
        lo, up = np.array(v.lower), np.array(v.upper)
        n = lo.size
        A = np.vstack([np.eye(n), -np.eye(n)])
        b = np.concatenate([up, -lo])
        keep = np.isfinite(b)
        return HPolytope(A[keep], b[keep]) if keep.any() else None
    if S.kind == "polytope":
        return HPolytope(np.array(v.A), np.array(v.b))
    if S.kind == "vertices":
        return hull_to_hpolytope(np.array(v))
    if S.kind == "ball" and v.norm != 2:
        return _ball(v, dim).to_hpolytope()
    raise BadInputError(f"a {S.kind} is not polytopic and cannot be a constraint set")


def _center(v: Any, dim: int | None) -> np.ndarray:  # noqa: ANN401
    if v.center is not None:
        return np.array(v.center, dtype=float)
    return np.zeros(dim if dim is not None else 0)


def _ball(v: Any, dim: int) -> NormBall:  # noqa: ANN401
    p = np.inf if v.norm == "inf" else float(v.norm)
    return NormBall(p, v.radius, _center(v, dim))


def core_set(S: SetSpec, dim: int) -> ConvexSet:
    """The disturbance set as the matching core set."""
    v = S.value
    if S.kind == "box":
        return Box(np.array(v.lower), np.array(v.upper))
    if S.kind == "ball":
        return _ball(v, dim)
    if S.kind == "ellipsoid":
        return Ellipsoid(np.array(v.shape), _center(v, dim), v.radius)
    if S.kind == "polytope":
        return HPolytope(np.array(v.A), np.array(v.b))
    return VPolytope(np.array(v))


def set_vertices(W: ConvexSet) -> np.ndarray:
    """Vertices of a polytopic core set (rows)."""
    if isinstance(W, Box | VPolytope | HPolytope) or (isinstance(W, NormBall) and W.is_polytopic):
        return W.vertices()
    raise BadInputError(f"a {type(W).__name__} has no vertices (it is not polytopic)")


def _load_samples(d: SamplesDist | InitialStateSamples, path: str, n: int, loaded: LoadedSpec,
                  one_row_ok: bool = False) -> np.ndarray:
    """The rows of a samples file (k × n); ``one_row_ok``: n entries are one row."""
    file, refused = contained(loaded.folder, d.file)
    if refused is None:
        refused = npy_problem(file)
        refused = None if refused is None else f"samples file '{file}' {refused}"
    if refused is not None:
        raise SpecError([loaded.issue(f"{path}.file", refused)], loaded.source)
    try:
        data = np.load(file, allow_pickle=False)
    except (OSError, ValueError, EOFError) as e:
        issue = loaded.issue(f"{path}.file", f"cannot read samples file '{file}': {e}")
        raise SpecError([issue], loaded.source) from None
    if data.ndim == 1 and n == 1:
        data = data.reshape(-1, 1)
    elif data.ndim == 1 and one_row_ok and data.size == n:
        data = data.reshape(1, n)
    problem = None
    if not np.issubdtype(data.dtype, np.number) or data.ndim != 2:
        problem = f"must hold a 2-D numeric array (samples × {n}), got shape {data.shape}"
    elif data.shape[1] != n or data.shape[0] < 1:
        problem = (f"expected shape (samples, {n})" + (f" or ({n},)" if one_row_ok else "")
                   + f", got {data.shape}")
    elif not np.all(np.isfinite(data)):
        problem = "contains NaN or infinite values"
    if problem:
        raise SpecError([loaded.issue(f"{path}.file", f"'{d.file}' {problem}")], loaded.source)
    return data.astype(float)


def initial_state_law(loaded: LoadedSpec, n: int) -> InitialState | None:
    """``simulation.x0`` as a core law (``None`` for a point or no x₀): a box exactly, any
    other polytope by rejection (refused, exit 2, if hopeless), samples from their file."""
    law = loaded.spec.simulation.x0
    if not isinstance(law, InitialStateLaw):
        return None
    if law.samples is not None:
        return EmpiricalStates(_load_samples(law.samples, "simulation.x0.samples", n, loaded,
                                             one_row_ok=True))
    S = law.uniform
    path = f"simulation.x0.uniform.{S.kind}"
    from scipy.spatial import QhullError

    try:
        if S.kind == "box":
            return UniformBox(np.array(S.value.lower), np.array(S.value.upper))
        return uniform_on_polytope(constraint_polytope(S, n))
    except BadInputError as e:
        raise SpecError([loaded.issue(path, e.message)], loaded.source) from None
    except (QhullError, ValueError):
        raise SpecError([loaded.issue(path, "the vertices do not span a full-dimensional "
                                      "polytope: a uniform law on a flat set cannot be drawn "
                                      "by rejection; give samples instead")],
                        loaded.source) from None


ROBUST_METHODS = ("tube-tvcs", "tube-chisci", "tube-mayne-langson", "tube-rigid")
"""Methods whose guarantees need W ⊇ the support of the disturbance."""


def _samples_in_support(D: Distribution | None, W: ConvexSet | None, method: str,
                        loaded: LoadedSpec) -> None:
    """Samples outside ``disturbance.set``: an error for a robust method (its guarantee
    assumes w ∈ W), a warning for the others."""
    src = D.sample_as if isinstance(D, Moments) else D
    if not isinstance(src, Empirical) or W is None:
        return
    S = src.data
    if W.is_polytopic:
        H = W.to_hpolytope()
        out = np.any(S @ H.A.T > H.b + 1e-9 * (1.0 + np.abs(H.b)), axis=1)
    elif isinstance(W, Ellipsoid):
        dx = S - W.center
        M = np.atleast_2d(np.asarray(W.shape, dtype=float))
        out = np.einsum("ri,ij,rj->r", dx, np.linalg.pinv(M), dx) > W.radius**2 * (1 + 1e-9)
    else:
        return
    if not out.any():
        return
    path = "disturbance.distribution" + (".sample_as" if isinstance(D, Moments) else "")
    msg = (f"{int(out.sum())} of {len(S)} samples lie outside disturbance.set "
           f"(first: row {int(np.argmax(out))})")
    if method in ROBUST_METHODS:
        raise SpecError([loaded.issue(f"{path}.file", f"{msg}; {method} needs W to contain "
                                      "every disturbance")], loaded.source)
    warnings.warn(f"{path}.file: {msg}; {method}'s design does not assume it", UmpcWarning,
                  stacklevel=2)


def core_distribution(
    d: Any,
    W: ConvexSet | None,
    n: int,
    loaded: LoadedSpec,  # noqa: ANN401
    path: str = "disturbance.distribution",
) -> Distribution:
    """The spec's distribution as the core one (the semantic checks ran before)."""
    if d.type == "uniform":
        return UniformOnSet(W)
    if d.type == "vertices":
        return VerticesOf(set_vertices(W))
    if d.type == "samples":
        return Empirical(_load_samples(d, path, n, loaded))
    G = Gaussian(np.array(d.mean), np.array(d.cov))
    if isinstance(d, GaussianDist):
        return G
    if isinstance(d, TruncatedGaussianDist):
        return TruncatedGaussian(G, W)
    if d.sample_as is None:  # the Gaussian with these moments (no set: checked before)
        return Moments(G.mu, G.sigma, G)
    return Moments(G.mu, G.sigma, core_distribution(d.sample_as, W, n, loaded, f"{path}.sample_as"))


def _known_moments(D: Distribution | None, W: ConvexSet | None) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(D, TruncatedGaussian):
        return D.base.mu, D.base.sigma
    if isinstance(D, Gaussian | Moments):
        return D.mu, D.sigma
    if W is not None:
        U = UniformOnSet(W)
        if U.mean is not None and U.cov is not None:
            return U.mean, U.cov
    raise BadInputError(
        "--disturbance: a Gaussian needs a mean and cov; the spec's distribution "
        "gives none and the uniform law on its set has no closed-form moments"
    )


def override_distribution(kind: str, D: Distribution | None, W: ConvexSet | None) -> Distribution:
    """The law of w under ``--disturbance KIND`` (``vertices``: the vertices of the set)."""
    if kind not in DISTRIBUTION_TYPES:
        raise BadInputError(
            f"--disturbance: unknown type '{kind}'; expected one of {', '.join(DISTRIBUTION_TYPES)}"
        )
    if kind in ("uniform", "vertices", "truncated_gaussian") and W is None:
        raise BadInputError(f"--disturbance {kind} needs disturbance.set in the spec")
    if kind == "uniform":
        return UniformOnSet(W)
    if kind == "vertices":
        try:
            return VerticesOf(set_vertices(W))
        except BadInputError as e:
            raise BadInputError(f"--disturbance vertices: {e.message}") from None
    if kind == "samples":
        for cand in (D, getattr(D, "sample_as", None)):
            if isinstance(cand, Empirical):
                return cand
        raise BadInputError(
            "--disturbance samples needs a samples file in the spec (distribution type samples)"
        )
    if kind == "moments":
        if isinstance(D, Moments):
            return D
        mu, sigma = _known_moments(D, W)
        return Moments(mu, sigma, D if D is not None else UniformOnSet(W))
    G = Gaussian(*_known_moments(D, W))
    return G if kind == "gaussian" else TruncatedGaussian(G, W)


def _positive_int(value: int | None, flag: str, minimum: int) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        raise BadInputError(f"{flag}: expected an integer ≥ {minimum}, got {value!r}")
    return int(value)


def to_problem(loaded: LoadedSpec) -> Problem:
    """The core problem of a validated spec, as written (no overrides); with
    ``constraints.input_rate`` or ``cost.R_delta`` that of ξ = (x, u_{k−1})
    (:mod:`umpc_cli.core.rate`)."""
    return with_rate(loaded, plant_problem(loaded))


def with_rate(loaded: LoadedSpec, base: Problem) -> Problem:
    """``base`` augmented by the spec's rate limit and penalty (unchanged without them)."""
    spec = loaded.spec
    con, cost = spec.constraints, spec.cost
    if con.input_rate is None and cost.R_delta is None:
        return base
    from umpc_cli.core.rate import augment

    m = base.m
    Delta = constraint_polytope(con.input_rate, m) if con.input_rate is not None else None
    u_prev = spec.simulation.u_prev
    return augment(base, Delta, np.array(cost.R_delta, dtype=float),
                   np.zeros(m) if u_prev is None else np.array(u_prev, dtype=float))


def plant_problem(loaded: LoadedSpec) -> Problem:
    """The core problem in x and u (no rate augmentation, no overrides)."""
    spec: Spec = loaded.spec
    sysm = spec.system
    dist = spec.disturbance
    Ec = None if dist is None or dist.input_c is None else np.array(dist.input_c, dtype=float)
    E, E_form = None, ""
    if isinstance(sysm, ContinuousSystem):
        sampled = discretize(np.array(sysm.Ac), np.array(sysm.Bc), sysm.dt,
                             sysm.discretization, Ec)
        A, B = sampled[:2]
        if Ec is not None:
            E = sampled[2]
            E_form = (f"{'ZOH' if sysm.discretization == 'zoh' else 'Euler'} of "
                      f"disturbance.input_c (Ec) with the system, dt = {sysm.dt:g} s, d held "
                      "over each period")
    else:
        A, B = np.array(sysm.A), np.array(sysm.B)
    if dist is not None and dist.input is not None:
        E = np.array(dist.input, dtype=float)
        E_form = "disturbance.input, discrete time as given"
    n = A.shape[0]
    con = spec.constraints
    X = constraint_polytope(con.state, n) if con.state is not None else None
    U = constraint_polytope(con.input, B.shape[1]) if con.input is not None else None
    mixed = None
    if con.mixed is not None:
        mixed = tuple(np.array(a) for a in (con.mixed.C, con.mixed.D, con.mixed.b))
    outputs = None
    if spec.outputs is not None:
        o = spec.outputs
        Cy = np.array(o.C, dtype=float)
        Dy = np.zeros((Cy.shape[0], B.shape[1])) if o.D is None else np.array(o.D, dtype=float)
        outputs = Outputs(Cy, Dy, tuple(o.names or ()), tuple(o.units or ()))
    measurement = None  # after W and its law: the Kalman gain's covariances are theirs
    p_out = n if outputs is None else outputs.p
    Y_out = constraint_polytope(con.output, p_out) if con.output is not None else None
    W, D = None, None
    if dist is not None:
        q = n if E is None else E.shape[1]
        if dist.set is not None:
            W = core_set(dist.set, q)
        d = dist.distribution
        D = core_distribution(d, W, q, loaded) if d is not None else UniformOnSet(W)
        _samples_in_support(D, W, spec.controller.method, loaded)
        W, D = with_input(E, W, D)

    measurement = measurement_of(loaded, A, W, D)

    def gain(v: Any) -> np.ndarray | None:  # noqa: ANN401
        return None if isinstance(v, str) else np.array(v)

    sim = spec.simulation
    problem = Problem(
        name=spec.name,
        A=A,
        B=B,
        X=X,
        U=U,
        mixed=mixed,
        W=W,
        distribution=D,
        Q=np.array(spec.cost.Q),
        R=np.array(spec.cost.R),
        P=gain(spec.cost.P),
        K=gain(spec.feedback.K),
        K_f=gain(spec.feedback.K_f),
        x_ref=None if spec.cost.x_ref is None else np.array(spec.cost.x_ref),
        N=spec.horizon,
        method=spec.controller.method,
        options={**spec.controller.model_dump(exclude={"method", "options"}, exclude_none=True),
                 **(spec.controller.options or GeneralOptions()).model_dump(exclude_none=True)},
        x0=None if sim.x0 is None or isinstance(sim.x0, InitialStateLaw) else np.array(sim.x0),
        initial_state=initial_state_law(loaded, n),
        steps=_steps(spec),
        runs=sim.runs,
        seed=sim.seed,
        spec_sha256=loaded.sha256,
        E=E,
        E_form=E_form,
        names=_labels(spec.names),
        units=_labels(spec.units),
        dt=sysm.dt if isinstance(sysm, ContinuousSystem) else None,
        set_probability=None if spec.disturbance is None else spec.disturbance.set_probability,
        reference=reference_of(spec, n),
        outputs=outputs,
        Y_out=Y_out,
        measurement=measurement,
    )
    return offset_free_of(loaded, problem)


def offset_free_of(loaded: LoadedSpec, problem: Problem) -> Problem:
    """``feedback.offset_free`` as the core's :class:`DisturbanceModel` on ``problem``, its
    detectability condition and steady shift checked (exit 2 naming the field).

    Raises
    ------
    SpecError
        ``rank [[A − I, B_d], [C, C_d]] < n + n_d``, n_d > p, no steady state under some d, or
        a tracked output that is not measured.
    """
    spec = loaded.spec.feedback.offset_free
    if spec is None:
        return problem
    from dataclasses import replace

    from umpc_cli.core.synthesis import offset_free as of
    from umpc_cli.core.synthesis.tracking import tracked_outputs  # scipy: only when asked
    from umpc_cli.errors import AssumptionError
    model = spec.disturbance_model
    A, B = problem.A, problem.B
    # y = C x + v with a measurement (the estimator of (x, d) reads it), else y = x
    C = problem.measurement.C if problem.measurement is not None else np.eye(problem.n)
    if isinstance(model, str):
        dm = of.disturbance_model(model, A, B, C)
    else:
        dm = of.disturbance_model(None, A, B, C, np.array(model.Bd, dtype=float),
                                  np.array(model.Cd, dtype=float))
    try:
        of.check_offset_free(A, C, dm)
        if problem.reference is not None:
            of.steady_shift(A, B, dm, C, *tracked_outputs(problem))
    except AssumptionError as exc:
        raise SpecError([loaded.issue("feedback.offset_free.disturbance_model", exc.message)],
                        loaded.source) from None
    return replace(problem, offset_free=dm)


def measurement_of(loaded: LoadedSpec, A: np.ndarray, W: ConvexSet | None = None,
                   D: Distribution | None = None) -> Measurement | None:
    """``measurement`` and ``feedback.L`` as the core's :class:`Measurement` (``None``
    without a measurement), with (A, C) detectable, the poles placeable and a given
    ``A − LC`` Schur checked on the discrete A (exit 2 naming the field); the covariances
    of the Kalman gain from the spec's W and law D of w and those of v.

    Raises
    ------
    SpecError
        An undetectable pair, unplaceable poles, or a given L with ρ(A − LC) ≥ 1.
    """
    from umpc_cli.core.synthesis import observer as obs
    from umpc_cli.errors import AssumptionError
    from umpc_cli.spec.models import ObserverPoles

    spec = loaded.spec
    meas = spec.measurement
    if meas is None:
        return None
    C = np.array(meas.C, dtype=float)
    V, law, F = None, None, None
    noise = meas.noise
    if noise is not None:
        F = None if noise.input is None else np.array(noise.input, dtype=float)
        q = C.shape[0] if F is None else F.shape[1]
        if noise.set is not None:
            V = core_set(noise.set, q)
        d = noise.distribution
        law = (core_distribution(d, V, q, loaded, "measurement.noise.distribution")
               if d is not None else UniformOnSet(V))
        V, law = with_input(F, V, law)
    L, poles = spec.feedback.L, None
    try:
        obs.check_detectable(A, C)
        if isinstance(L, ObserverPoles):
            poles = np.array(L.poles, dtype=float)
            L = obs.place(A, C, poles)
            obs.check_schur(A, C, L, "feedback.L.poles")
        elif L is not None:
            L = np.array(L, dtype=float)
            obs.check_schur(A, C, L)
    except AssumptionError as exc:
        raise SpecError([loaded.issue(exc.check or "measurement", exc.message)],
                        loaded.source) from None
    n, p = A.shape[0], C.shape[0]
    return Measurement(C, V, law, F, L, poles, obs.covariance(D, W, n),
                       obs.covariance(law, V, p))


def output_names(spec: Spec, n: int) -> list[str]:
    """Names of the outputs y (``outputs.names``, ``y1…``; y = x: the state names)."""
    out = spec.outputs
    if out is not None:
        p = len(out.C)
        return list(out.names) if out.names is not None else [f"y{i + 1}" for i in range(p)]
    states = spec.names.states if spec.names is not None else None
    return list(states) if states is not None else [f"x{i + 1}" for i in range(n)]


def tracked_indices(spec: Spec, n: int) -> list[int] | None:
    """``reference.outputs`` as indices into y (all outputs by default); ``None`` if one
    of them names no output (reported by :func:`_check_reference`)."""
    names = output_names(spec, n)
    ref = spec.reference
    if ref is None or ref.outputs is None:
        return list(range(len(names)))
    out = []
    for o in ref.outputs:
        if isinstance(o, int):
            if o >= len(names):
                return None
            out.append(o)
        elif o in names:
            out.append(names.index(o))
        else:
            return None
    return out


def reference_of(spec: Spec, n: int) -> Reference | None:
    """``reference`` and ``simulation.reference`` as one :class:`Reference` (None: neither)."""
    ref, sched = spec.reference, spec.simulation.reference
    if ref is None and sched is None:
        return None
    idx = tracked_indices(spec, n) or []
    steps = tuple((e.step, np.array(e.r, dtype=float)) for e in (sched or ()))
    r = np.array(ref.r, dtype=float) if ref is not None else steps[0][1]
    return Reference(r, tuple(idx), steps)


def override_reference(text: str, problem: Problem, loaded: LoadedSpec) -> Reference:
    """``--reference``: ``R`` (a constant setpoint, entries comma-separated) or a schedule
    ``STEP:R;STEP:R;…`` (steps strictly increasing in ``0..steps−1``; the first at 0),
    on the spec's tracked outputs (``reference.outputs``, default all).

    Raises
    ------
    BadInputError
        The method does not track, or the text is not such a schedule (the message says
        which part).
    """
    from umpc_cli.spec.fields import TRACKING, why_unused

    flag = "--reference"
    if problem.method not in TRACKING:
        raise BadInputError(f"{flag}: method {problem.method} does not track a setpoint "
                            f"({why_unused('reference', problem.method)}); it is used by "
                            f"{', '.join(TRACKING)}")
    n = problem.n
    idx = tracked_indices(loaded.spec, n) or []
    names = output_names(loaded.spec, n)
    size = len(idx)

    def vector(part: str) -> np.ndarray:
        try:
            v = np.array([float(t) for t in part.split(",")], dtype=float)
        except ValueError:
            raise BadInputError(f"{flag}: {part!r} is not a comma-separated list of numbers"
                                ) from None
        if v.size != size or not np.all(np.isfinite(v)):
            raise BadInputError(f"{flag}: {part!r} has {v.size} entries; expected {size} "
                                f"finite numbers (one per tracked output: "
                                f"{', '.join(names[i] for i in idx)})")
        return v

    text = text.strip()
    if ":" not in text:
        r = vector(text)
        return Reference(r, tuple(idx), ((0, r),))
    sched: list[tuple[int, np.ndarray]] = []
    for piece in text.split(";"):
        step_text, sep, r_text = piece.partition(":")
        try:
            step = int(step_text)
        except ValueError:
            raise BadInputError(f"{flag}: {piece!r}: expected STEP:R with an integer step"
                                ) from None
        if step < 0 or step >= problem.steps:
            raise BadInputError(f"{flag}: step {step} is out of range: the simulation has "
                                f"steps 0..{problem.steps - 1}")
        if sched and step <= sched[-1][0]:
            raise BadInputError(f"{flag}: steps must increase strictly: {step} follows "
                                f"{sched[-1][0]}")
        sched.append((step, vector(r_text)))
    if sched[0][0] != 0:
        raise BadInputError(f"{flag}: the schedule must start at step 0 (it starts at "
                            f"{sched[0][0]})")
    from umpc_cli.spec.fields import schedule_issue

    issue = schedule_issue(problem.method, len(sched))
    if issue:
        raise BadInputError(f"{flag}: {issue}")
    return Reference(sched[0][1], tuple(idx), tuple(sched))


def _steps(spec: Spec) -> int:
    """``simulation.steps``; smpc-mwps without it simulates one mission (its length), as
    it has no law after the mission."""
    sim = spec.simulation
    if spec.controller.method != "smpc-mwps" or "steps" in sim.model_fields_set:
        return sim.steps
    mission = spec.controller.mission
    return mission.length if mission is not None else spec.horizon


def with_input(E: np.ndarray | None, W: ConvexSet | None, D: Distribution | None
               ) -> tuple[ConvexSet | None, Distribution | None]:
    """The set and law of ``w = E d`` from those of d (unchanged without an input E)."""
    if E is None:
        return W, D
    return (None if W is None else LinearImage(E, W)), (None if D is None else LinearMap(E, D))


def _labels(block: Any) -> dict[str, tuple[str, ...]]:  # noqa: ANN401
    if block is None:
        return {}
    return {k: tuple(v) for k, v in block.model_dump(exclude_none=True).items()}


def load_problem(
    path: str | Path,
    *,
    method: str | None = None,
    disturbance: str | None = None,
    runs: int | None = None,
    steps: int | None = None,
    seed: int | None = None,
    horizon: int | None = None,
    reference: str | None = None,
    expect_sha256: str | None = None,
) -> Problem:
    """Load a spec and build its :class:`Problem`, with the CLI overrides applied (with
    ``expect_sha256``, a file of other bytes is refused before it is parsed).

    Raises
    ------
    BadInputError
        Unreadable file, or a bad override (the message names the option).
    SpecError
        Invalid spec.
    """
    from umpc_cli.spec import load_document

    if method is not None and method not in METHODS:
        from umpc_cli.spec import _suggest

        raise BadInputError(
            f"--method: unknown method '{method}'{_suggest(method, list(METHODS))}"
            f"; expected one of {', '.join(METHODS)}"
        )
    checked = {
        "steps": _positive_int(steps, "--steps", 1),
        "runs": _positive_int(runs, "--runs", 1),
        "seed": _positive_int(seed, "--seed", 0),
        "N": _positive_int(horizon, "--horizon", 1),
    }
    # the fields are checked against the method that runs (--method), not the spec's own
    loaded = load_document(path, expect_sha256, method, " (--method)")
    problem = plant_problem(loaded)  # overrides on x and u, then the rate augmentation
    changes: dict[str, Any] = {k: v for k, v in checked.items() if v is not None}
    if method is not None:
        changes["method"] = method
    if method is not None or steps is not None:
        from umpc_cli.spec.fields import mission_steps_conflict

        length = int((problem.options.get("mission") or {}).get("length") or problem.N)
        given = steps is not None or "steps" in loaded.spec.simulation.model_fields_set
        conflict = mission_steps_conflict(
            changes.get("method", problem.method), changes.get("steps", problem.steps),
            length, "--steps" if steps is not None else "simulation.steps")
        if conflict and given:
            raise BadInputError(conflict)
        if conflict:  # the default steps: one mission
            changes["steps"] = length
    if reference is not None:
        changes["reference"] = override_reference(
            reference, replace(problem, **changes) if changes else problem, loaded)
    if disturbance is not None:  # drawn on d, then mapped by E (w = E d)
        law = override_distribution(disturbance, problem.d_distribution, problem.d_set)
        changes["distribution"] = with_input(problem.E, None, law)[1]
        changes["disturbance_source"] = f"--disturbance {disturbance}"
    return with_rate(loaded, replace(problem, **changes) if changes else problem)
