"""Cross-field checks of a validated spec: shapes against A, symmetry, definiteness, the
origin strictly inside the constraint sets (so that rows normalize to ``c_iᵀx + d_iᵀu ≤ 1``,
eq. (3.3)), and what each distribution needs. Every issue is collected, none raised here.
"""

from __future__ import annotations

import numpy as np
from pydantic_core import PydanticCustomError

from umpc_cli.core.initial_state import MWCC_DP_NEEDS_POINT
from umpc_cli.core.linalg import asymmetry, min_eig_sym
from umpc_cli.core.sets.polytope import HPolytope, hull_to_hpolytope
from umpc_cli.core.tolerances import DEFAULT_TOLERANCES
from umpc_cli.spec.fields import mission_steps_conflict, unused_fields
from umpc_cli.spec.matrices import matrix_of, vector_of
from umpc_cli.spec.models import (
    ContinuousSystem,
    GaussianDist,
    InitialStateLaw,
    MomentsDist,
    ObserverPoles,
    SetSpec,
    Spec,
    TruncatedGaussianDist,
)
from umpc_cli.spec.sizes import MAX_SYSTEM_ENTRY, set_issues, size_issues
from umpc_cli.spec.to_problem import discretize, output_names, tracked_indices

Issue = tuple[str, str]
_ORIGIN = (
    "the origin must be strictly inside the constraint set so that its rows normalize to "
    "c_iᵀx + d_iᵀu ≤ 1 (eq. (3.3))"
)


class _Collector:
    """Issues as ``(path, message)``, in the order found."""

    def __init__(self) -> None:
        self.issues: list[Issue] = []

    def add(self, path: str, message: str) -> None:
        self.issues.append((path, message))

    def shape(
        self, path: str, M: np.ndarray, rows: int | None, cols: int | None, why: str = ""
    ) -> bool:
        """Check ``M`` is ``rows × cols`` (``None`` = any); report rows first, then columns."""
        ok = True
        if rows is not None and M.shape[0] != rows:
            self.add(path, f"expected {rows} rows{why}, got {M.shape[0]}")
            ok = False
        if cols is not None and M.shape[1] != cols:
            self.add(path, f"expected {cols} columns{why}, got {M.shape[1]}")
            ok = False
        return ok

    def length(self, path: str, v: np.ndarray, size: int, why: str = "") -> bool:
        if v.size != size:
            self.add(path, f"expected {size} entries{why}, got {v.size}")
            return False
        return True

    def symmetric(self, path: str, M: np.ndarray, name: str) -> bool:
        a = asymmetry(M)
        if a > DEFAULT_TOLERANCES.symmetry:
            gap = float(np.linalg.norm(M - M.T))
            self.add(path, f"must be symmetric; ‖{name} − {name}ᵀ‖_F = {gap:.3g}")
            return False
        return True

    def definite(self, path: str, M: np.ndarray, strict: bool, what: str) -> None:
        lam = min_eig_sym(M)
        scale = max(1.0, float(np.abs(M).max()))
        if (strict and lam <= 1e-12 * scale) or (not strict and lam < -1e-10 * scale):
            kind = "positive definite" if strict else "positive semidefinite"
            self.add(path, f"{what} must be {kind} (min eigenvalue {lam:.3g})")


def _arr(v: tuple) -> np.ndarray:
    return np.array(v, dtype=float)


def check_spec(spec: Spec, method: str | None = None, how: str = "", *,
               defer_method: bool = False) -> list[Issue]:
    """Every semantic issue of a model-valid spec, as ``(path, message)``.

    ``method`` (from ``--method``, named by ``how``) is the method that will run: the fields
    it does not use are refused, not those the spec's own ``controller.method`` ignores.
    ``defer_method``: the checks that depend on the method that runs (:func:`method_issues`)
    are left out, for the caller to make once that method is known (an API ``Spec`` whose
    ``design(spec, method=…)`` may run another method than its own)."""
    c = _Collector()
    run = method if method is not None else spec.controller.method
    how = how if method is not None and method != spec.controller.method else ""
    c.issues += set_issues(spec)  # before any check that works on the sets' rows
    if c.issues:
        return c.issues
    sysm = spec.system
    is_ct = isinstance(sysm, ContinuousSystem)
    a_name, b_name = ("Ac", "Bc") if is_ct else ("A", "B")
    A = _arr(sysm.Ac if is_ct else sysm.A)
    B = _arr(sysm.Bc if is_ct else sysm.B)
    if A.shape[0] != A.shape[1]:
        c.add(f"system.{a_name}", f"must be square, got {A.shape[0]}×{A.shape[1]}")
        return c.issues
    n = A.shape[0]
    if not c.shape(f"system.{b_name}", B, n, None, f" (A is {n}×{n})"):
        return c.issues
    m = B.shape[1]
    dims = f" (n = {n})"
    _check_system(c, spec, A, B, a_name, b_name)
    _check_cost(c, spec, n, m)
    for key, K in (("K", spec.feedback.K), ("K_f", spec.feedback.K_f)):
        if not isinstance(K, str):
            c.shape(f"feedback.{key}", _arr(K), m, n, f" (K is m×n = {m}×{n})")
    if isinstance(spec.simulation.x0, InitialStateLaw):
        _check_initial_law(c, spec, spec.simulation.x0, n)
    elif spec.simulation.x0 is not None:
        c.length("simulation.x0", _arr(spec.simulation.x0), n, dims)
    p_out = _check_outputs(c, spec, n, m)
    _check_constraints(c, spec, n, m, p_out)
    _check_rate(c, spec, n, m)
    _check_disturbance(c, spec, n)
    _check_measurement(c, spec, n)
    _check_offset_free(c, spec, n)
    _check_labels(c, spec, n, m)
    _check_reference(c, spec, n)
    opts = spec.controller.options
    if opts is not None and opts.max_facets is not None and opts.max_facets < 2 * n:
        c.add("controller.options.max_facets",
              f"must be ≥ 2n = {2 * n} (n = {n}): a bounded template polytope needs at least "
              f"the normals ±e_i, got {opts.max_facets}")
    grid = spec.controller.grid
    if grid is not None and isinstance(grid.states, list):
        c.length("controller.grid.states", np.array(grid.states), n, dims)
    if not defer_method:
        c.issues += method_issues(spec, run, how)
    if not c.issues:
        c.issues += size_issues(spec, n, m)
    return c.issues


def method_issues(spec: Spec, method: str, how: str = "") -> list[Issue]:
    """The issues of a spec that depend on the method that runs: the fields it does not use,
    mwcc-dp's refusal of a law of x₀, the per-mission methods' one setpoint and smpc-mwps's
    mission length (``how`` names where the method came from, e.g. ``" (method=)"``)."""
    c = _Collector()
    if method == "mwcc-dp" and isinstance(spec.simulation.x0, InitialStateLaw):
        c.add("simulation.x0", MWCC_DP_NEEDS_POINT)
    c.issues += unused_fields(spec, method, how)
    _check_per_mission(c, spec, method)
    conflict = mission_steps_conflict(method, spec.simulation.steps, _mission_length(spec))
    if conflict and "steps" in spec.simulation.model_fields_set:  # else: steps = length
        c.add("simulation.steps", conflict)
    return c.issues


def _mission_length(spec: Spec) -> int:
    """``controller.mission.length``, default ``horizon`` (as the methods read it)."""
    mission = spec.controller.mission
    return mission.length if mission is not None else spec.horizon


def _check_initial_law(c: _Collector, spec: Spec, law: InitialStateLaw, n: int) -> None:
    """``simulation.x0`` as a law: a polytopic set of the right size (its boundedness and
    full dimension are checked where the sampler is built), or a samples file (checked
    when loaded). (mwcc-dp, which designs its policy for one x₀, refuses a law: in
    :func:`method_issues`.)"""
    if law.uniform is None:
        return
    S = law.uniform
    if not _polytopic(S):
        c.add(f"simulation.x0.uniform.{S.kind}",
              f"uniform initial states need a polytopic set (box, polytope, vertices or a "
              f"ball of norm 1 or inf), not a {S.kind}"
              + (" of norm 2" if S.kind == "ball" else ""))
        return
    _check_set(c, "simulation.x0.uniform", S, n, "n", constraint=False,
               what="a set of initial states")




def _check_system(c: _Collector, spec: Spec, A: np.ndarray, B: np.ndarray, a_name: str,
                  b_name: str) -> None:
    """Entries of sane magnitude (≤ :data:`MAX_SYSTEM_ENTRY`), and a finite sampled system."""
    big = False
    for name, M in ((a_name, A), (b_name, B)):
        worst = float(np.abs(M).max())
        if worst > MAX_SYSTEM_ENTRY:
            i, j = np.unravel_index(int(np.abs(M).argmax()), M.shape)
            c.add(f"system.{name}", f"entries must be at most {MAX_SYSTEM_ENTRY:g} in "
                  f"magnitude, got {M[i, j]:.3g} at [{i}][{j}]; rescale the states or inputs")
            big = True
    sysm = spec.system
    if big or not isinstance(sysm, ContinuousSystem):
        return
    with np.errstate(all="ignore"):
        Ad, Bd = discretize(A, B, sysm.dt, sysm.discretization)
    if not (np.isfinite(Ad).all() and np.isfinite(Bd).all()):
        c.add("system.dt", f"{sysm.discretization} with dt = {sysm.dt:g} gives a non-finite "
              "sampled A or B (overflow); use a smaller dt")
    elif max(float(np.abs(Ad).max()), float(np.abs(Bd).max())) > MAX_SYSTEM_ENTRY:
        c.add("system.dt", f"{sysm.discretization} with dt = {sysm.dt:g} gives sampled A, B "
              f"entries above {MAX_SYSTEM_ENTRY:g} in magnitude; use a smaller dt")


def _check_cost(c: _Collector, spec: Spec, n: int, m: int) -> None:
    cost = spec.cost
    Q, R = _arr(cost.Q), _arr(cost.R)
    if c.shape("cost.Q", Q, n, n, f" (Q is n×n = {n}×{n})") and c.symmetric("cost.Q", Q, "Q"):
        c.definite("cost.Q", Q, False, "Q")
    if c.shape("cost.R", R, m, m, f" (R is m×m = {m}×{m})") and c.symmetric("cost.R", R, "R"):
        c.definite("cost.R", R, True, "R")
    if not isinstance(cost.P, str):
        P = _arr(cost.P)
        if c.shape("cost.P", P, n, n, f" (P is n×n = {n}×{n})") and c.symmetric("cost.P", P, "P"):
            c.definite("cost.P", P, False, "P")
    if cost.x_ref is not None:
        c.length("cost.x_ref", _arr(cost.x_ref), n, f" (n = {n})")


def _check_outputs(c: _Collector, spec: Spec, n: int, m: int) -> int | None:
    """``outputs``: C is p × n, D p × m, one name and unit per output, names distinct.
    Returns p (n without outputs: y = x), ``None`` when C is malformed."""
    o = spec.outputs
    if o is None:
        return n
    C = _arr(o.C)
    p = C.shape[0]
    ok = c.shape("outputs.C", C, None, n, f" (C is p×n, n = {n})")
    if o.D is not None:
        ok &= c.shape("outputs.D", _arr(o.D), p, m, f" (D is p×m, C has p = {p} rows, m = {m})")
    for key, v in (("names", o.names), ("units", o.units)):
        if v is None:
            continue
        if len(v) != p:
            c.add(f"outputs.{key}", f"expected {p} entries (one per row of outputs.C), "
                  f"got {len(v)}")
        elif key == "names" and len(set(v)) != len(v):
            dup = next(x for x in v if v.count(x) > 1)
            c.add("outputs.names", f"names must be distinct; '{dup}' appears {v.count(dup)} "
                  "times")
    return p if ok else None


def rate_augmented(spec: Spec) -> bool:
    """``constraints.input_rate`` or ``cost.R_delta``: the methods design for ξ = (x, u_{k−1})."""
    return spec.constraints.input_rate is not None or spec.cost.R_delta is not None


_AUGMENTED = ("with constraints.input_rate or cost.R_delta the methods design for "
              "ξ = (x, u_{k−1}) with input Δu")


def _check_rate(c: _Collector, spec: Spec, n: int, m: int) -> None:
    """The rate set Δ (on Δu, m-dimensional, 0 strictly inside: holding the input is
    always allowed), R_delta (m × m, positive definite: the input weight of the augmented
    problem), u_prev (m entries, in U: it is the u-block of ξ₀ ∈ X × U), and what the
    augmentation cannot take (matrices of the x-problem's P, K, K_f; a law of x₀)."""
    con, cost, sim = spec.constraints, spec.cost, spec.simulation
    if con.input_rate is not None:
        _check_set(c, "constraints.input_rate", con.input_rate, m, "m", constraint=True)
    if cost.R_delta is not None:
        R = _arr(cost.R_delta)
        if c.shape("cost.R_delta", R, m, m, f" (R_delta is m×m = {m}×{m})") and \
                c.symmetric("cost.R_delta", R, "R_delta"):
            c.definite("cost.R_delta", R, True, "R_delta")
    elif con.input_rate is not None:
        c.add("cost.R_delta", "required with constraints.input_rate: the input of the "
              "augmented problem ξ = (x, u_{k−1}) is Δu, and R_delta (m × m, positive "
              "definite) is its weight in the stage cost xᵀQx + uᵀRu + ΔuᵀR_delta Δu")
    if sim.u_prev is not None:
        if not rate_augmented(spec):
            c.add("simulation.u_prev", "u_prev is u_{−1}, the input before the run, used only "
                  "with constraints.input_rate or cost.R_delta; remove it or give one of them")
        elif c.length("simulation.u_prev", _arr(sim.u_prev), m, f" (m = {m})") and \
                con.input is not None and _polytopic(con.input):
            from umpc_cli.spec.to_problem import constraint_polytope

            U = constraint_polytope(con.input, m)
            u = _arr(sim.u_prev)
            if U is not None and np.any(U.A @ u > U.b):
                i = int(np.argmax(U.A @ u - U.b))
                c.add("simulation.u_prev", f"u_prev = {u.tolist()} lies outside "
                      f"constraints.input (row {i}: {float(U.A[i] @ u):.6g} > "
                      f"{float(U.b[i]):.6g}); u_{{−1}} must lie in U")
    if not rate_augmented(spec):
        return
    for path, v in (("cost.P", cost.P), ("feedback.K", spec.feedback.K),
                    ("feedback.K_f", spec.feedback.K_f)):
        if not isinstance(v, str):
            size = f"{n + m}×{n + m}" if path == "cost.P" else f"{m}×{n + m}"
            c.add(path, f"{_AUGMENTED}, for which {path.split('.')[1]} is {size}; give lqr "
                  "(computed for ξ)")
    if isinstance(sim.x0, InitialStateLaw):
        c.add("simulation.x0", f"{_AUGMENTED}; a law of initial states is not lifted to ξ "
              "yet: give one x0")


def _check_constraints(c: _Collector, spec: Spec, n: int, m: int, p: int | None = None
                       ) -> None:
    con = spec.constraints
    if con.state is not None:
        _check_set(c, "constraints.state", con.state, n, "n", constraint=True)
    if con.input is not None:
        _check_set(c, "constraints.input", con.input, m, "m", constraint=True)
    if con.output is not None and p is not None:
        _check_set(c, "constraints.output", con.output, p,
                   "p" if spec.outputs is not None else "p (y = x without outputs)",
                   constraint=True)
    if con.mixed is not None:
        C, D, b = _arr(con.mixed.C), _arr(con.mixed.D), _arr(con.mixed.b)
        r = b.size
        c.shape("constraints.mixed.C", C, r, n, f" (b has {r} entries, n = {n})")
        c.shape("constraints.mixed.D", D, r, m, f" (b has {r} entries, m = {m})")
        _positive_rhs(c, "constraints.mixed.b", b)


def _positive_rhs(c: _Collector, path: str, b: np.ndarray) -> None:
    for i in np.flatnonzero(~(b > 0)):
        c.add(f"{path}[{i}]", f"row {i} has b = {b[i]:.6g} ≤ 0; {_ORIGIN}")


def _check_set(
    c: _Collector, path: str, S: SetSpec, dim: int, dim_name: str, *, constraint: bool,
    what: str = "a disturbance set",
) -> None:
    """Dimension, well-formedness, and (constraint) polytopic with 0 inside / (W) bounded."""
    kind, v = S.kind, S.value
    p = f"{path}.{kind}"
    why = f" ({dim_name} = {dim})"
    if kind == "box":
        lo, up = _arr(v.lower), _arr(v.upper)
        if not (c.length(f"{p}.lower", lo, dim, why) & c.length(f"{p}.upper", up, dim, why)):
            return
        for i in np.flatnonzero(lo > up):
            c.add(f"{p}.lower[{i}]", f"lower[{i}] = {lo[i]:.6g} > upper[{i}] = {up[i]:.6g}")
        if constraint:
            for i in np.flatnonzero(~(up > 0)):
                c.add(f"{p}.upper[{i}]", f"upper[{i}] = {up[i]:.6g} must be > 0; {_ORIGIN}")
            for i in np.flatnonzero(~(lo < 0)):
                c.add(f"{p}.lower[{i}]", f"lower[{i}] = {lo[i]:.6g} must be < 0; {_ORIGIN}")
        else:
            for name, x in (("lower", lo), ("upper", up)):
                for i in np.flatnonzero(~np.isfinite(x)):
                    c.add(f"{p}.{name}[{i}]", f"{what} must be bounded (finite bounds)")
    elif kind == "ball":
        center = np.zeros(dim) if v.center is None else _arr(v.center)
        if v.center is not None and not c.length(f"{p}.center", center, dim, why):
            return
        if constraint:
            if v.norm == 2:
                c.add(
                    f"{p}.norm",
                    "a 2-norm ball is not polytopic; constraint sets must be "
                    "polytopes (use norm 1 or inf, a box, a polytope or vertices)",
                )
                return
            # 0 ∈ int{x : ‖x − c‖_p ≤ r}  ⇔  ‖c‖_p < r
            dist = np.linalg.norm(center, ord=np.inf if v.norm == "inf" else 1)
            if not dist < v.radius:
                c.add(f"{p}.center", f"‖center‖ = {dist:.6g} ≥ radius {v.radius:.6g}; {_ORIGIN}")
    elif kind == "ellipsoid":
        M = _arr(v.shape)
        if c.shape(f"{p}.shape", M, dim, dim, why) and c.symmetric(f"{p}.shape", M, "shape"):
            c.definite(f"{p}.shape", M, True, "shape")
        if v.center is not None:
            c.length(f"{p}.center", _arr(v.center), dim, why)
        if constraint:
            c.add(p, "an ellipsoid is not polytopic; constraint sets must be polytopes")
    elif kind == "polytope":
        H, b = _arr(v.A), _arr(v.b)
        if not c.shape(f"{p}.A", H, b.size, dim, f" (b has {b.size} entries, {dim_name} = {dim})"):
            return
        if constraint:
            _positive_rhs(c, f"{p}.b", b)
        else:
            _bounded(c, p, HPolytope(H, b), what)
    else:  # vertices
        V = _arr(v)
        if not c.shape(p, V, None, dim, why) or not constraint:
            return
        from scipy.spatial import QhullError

        try:
            P = hull_to_hpolytope(V)
        except (QhullError, ValueError):
            c.add(p, "the vertices do not span a full-dimensional polytope")
            return
        if not np.all(P.b > 0):
            c.add(p, f"the origin is not strictly inside conv(vertices); {_ORIGIN}")


def _bounded(c: _Collector, path: str, P: HPolytope, what: str = "a disturbance set") -> None:
    if P.is_empty():
        c.add(path, "the polytope is empty")
    elif not P.is_bounded():
        c.add(path, f"{what} must be bounded; this polytope is not")


_POLYTOPIC = ("box", "polytope", "vertices")


def _check_disturbance(c: _Collector, spec: Spec, n: int) -> None:
    """Shapes of the disturbance; with ``input`` (E, n × q) the set and law are of d ∈ ℝ^q."""
    dist = spec.disturbance
    if dist is None:
        return
    q, dim_name = n, "n"
    key, given = ("input_c", dist.input_c) if dist.input_c is not None else ("input", dist.input)
    if dist.input is not None and dist.input_c is not None:
        c.add("disturbance.input_c", "give disturbance.input (a discrete-time E) or "
              "disturbance.input_c (a continuous-time Ec, sampled with the system), not both")
        return
    if key == "input_c" and not isinstance(spec.system, ContinuousSystem):
        c.add("disturbance.input_c", "a continuous-time Ec needs a continuous-time system "
              "{Ac, Bc, dt, discretization} to be sampled with; for a discrete system give "
              "disturbance.input (E)")
        return
    if given is not None:
        name = "Ec" if key == "input_c" else "E"
        E = _arr(given)
        if not c.shape(f"disturbance.{key}", E, n, None, f" ({name} is n×q, n = {n})"):
            return
        q, dim_name = E.shape[1], "q"
        for j in np.flatnonzero(~np.any(E != 0, axis=0)):
            c.add(f"disturbance.{key}",
                  f"column {j} of {name} is zero (d[{j}] would have no effect)")
    if dist.set_probability is not None and dist.set is None:
        c.add("disturbance.set_probability", "declares disturbance.set a confidence region: "
              "give disturbance.set")
    if dist.set is not None:
        _check_set(c, "disturbance.set", dist.set, q, dim_name, constraint=False)
    if dist.distribution is not None:
        _check_distribution(c, "disturbance.distribution", dist.distribution, dist.set, q,
                            dim_name)
        _nonsingular_for_ppi(c, spec, dist.distribution)


def _check_measurement(c: _Collector, spec: Spec, n: int) -> None:
    """``y = C x + v``: C is p × n, the noise input F p × q, its set (of η ∈ ℝ^q, or of v)
    bounded with 0 in it (v = 0 is a possible noise: the estimator's error set E is built
    around it), its law as for w; ``feedback.L`` n × p (or n real poles inside the unit
    disc) and only with a measurement. Detectability of (A, C) and A − LC Schur are checked
    on the discrete A by :func:`umpc_cli.spec.to_problem.measurement_of`."""
    meas, L = spec.measurement, spec.feedback.L
    if meas is None:
        if L is not None:
            c.add("feedback.L", "an observer gain needs measurement: {C, noise} (without "
                  "it the controller reads the state x)")
        return
    if rate_augmented(spec):
        c.add("measurement", f"output feedback with a rate limit is not implemented: "
              f"{_AUGMENTED}, whose u-block the estimator would have to carry; remove "
              "constraints.input_rate / cost.R_delta or measurement")
    C = _arr(meas.C)
    if not c.shape("measurement.C", C, None, n, f" (C is p×n, n = {n})"):
        return
    p = C.shape[0]
    if isinstance(L, ObserverPoles):
        poles = _arr(L.poles)
        if c.length("feedback.L.poles", poles, n, f" (one per state, n = {n})"):
            for i in np.flatnonzero(~(np.abs(poles) < 1)):
                c.add(f"feedback.L.poles[{i}]", f"pole {poles[i]:.6g} is not inside the unit "
                      "disc: A − LC would not be Schur")
    elif L is not None:
        c.shape("feedback.L", _arr(L), n, p, f" (L is n×p, n = {n}, p = {p})")
    noise = meas.noise
    if noise is None:
        return
    q, dim_name = p, "p"
    if noise.input is not None:
        F = _arr(noise.input)
        if not c.shape("measurement.noise.input", F, p, None, f" (F is p×q, p = {p})"):
            return
        q, dim_name = F.shape[1], "q"
    if noise.set is not None:
        before = len(c.issues)
        _check_set(c, "measurement.noise.set", noise.set, q, dim_name, constraint=False,
                   what="a noise set")
        if len(c.issues) == before and not _contains_origin(noise.set):
            c.add(f"measurement.noise.set.{noise.set.kind}",
                  "the noise set must contain 0 (v = 0, an exact measurement, is a possible "
                  "noise; a biased sensor is modelled by its offset in the plant)")
    if noise.distribution is not None:
        _check_distribution(c, "measurement.noise.distribution", noise.distribution,
                            noise.set, q, dim_name, set_name="measurement.noise.set")


def _check_offset_free(c: _Collector, spec: Spec, n: int) -> None:
    """``feedback.offset_free``: a setpoint to be offset-free about (``reference``), no
    rate lift, no ``feedback.L`` (with ``measurement`` the one estimator is that of (x, d),
    its Kalman gain), and given ``{Bd, Cd}`` of shapes n × n_d and p × n_d (p: the rows of
    ``measurement.C``, else n: y = x). The detectability condition is checked on the
    discrete A and the measured C by :func:`umpc_cli.spec.to_problem.offset_free_of`."""
    of = spec.feedback.offset_free
    if of is None:
        return
    if spec.reference is None and spec.simulation.reference is None:
        c.add("feedback.offset_free", "offset-free action needs a setpoint: reference: {r} "
              "(r = 0 for regulation); the offset is measured from it")
    if spec.measurement is not None and spec.feedback.L is not None:
        c.add("feedback.L", "with feedback.offset_free the estimator is that of (x, d), "
              "x̂⁺ = A x̂ + B u + B_d d̂ + L_x (y − C x̂ − C_d d̂), d̂⁺ = d̂ + L_d (…), with the "
              "steady-state Kalman gain [L_x; L_d] of the augmented model; remove feedback.L")
    p = n
    if spec.measurement is not None:
        C = _arr(spec.measurement.C)
        if C.ndim != 2 or C.shape[1] != n:
            return  # measurement.C's own shape error is reported
        p = C.shape[0]
    if rate_augmented(spec):
        c.add("feedback.offset_free", f"offset-free tracking with a rate limit is not "
              f"implemented: {_AUGMENTED}; remove constraints.input_rate / cost.R_delta")
    model = of.disturbance_model
    if isinstance(model, str):
        return
    Bd, Cd = _arr(model.Bd), _arr(model.Cd)
    if c.shape("feedback.offset_free.disturbance_model.Bd", Bd, n, None,
               f" (B_d is n×n_d, n = {n})"):
        c.shape("feedback.offset_free.disturbance_model.Cd", Cd, p, Bd.shape[1],
                f" (C_d is p×n_d with p = {p}, "
                + ("the rows of measurement.C" if spec.measurement is not None
                   else "n: the state measured") + f", n_d = {Bd.shape[1]})")


def _contains_origin(S: SetSpec) -> bool:
    """``0 ∈ S`` for a well-formed set (closed: the boundary counts)."""
    kind, v = S.kind, S.value
    if kind == "box":
        return bool(np.all(_arr(v.lower) <= 0) and np.all(_arr(v.upper) >= 0))
    if kind == "ball":
        if v.center is None:
            return True
        ord_ = {1: 1, 2: 2, "inf": np.inf}[v.norm]
        return bool(np.linalg.norm(_arr(v.center), ord=ord_) <= v.radius)
    if kind == "ellipsoid":
        if v.center is None:
            return True
        x = _arr(v.center)
        return bool(x @ np.linalg.solve(_arr(v.shape), x) <= v.radius**2 * (1 + 1e-12))
    if kind == "polytope":
        return bool(np.all(_arr(v.b) >= 0))
    from scipy.optimize import linprog  # vertices: 0 = Vᵀλ, λ ≥ 0, Σλ = 1

    V = _arr(v)
    res = linprog(np.zeros(len(V)), A_eq=np.vstack([V.T, np.ones(len(V))]),
                  b_eq=np.r_[np.zeros(V.shape[1]), 1.0], bounds=(0, None), method="highs")
    return bool(res.status == 0)


def _nonsingular_for_ppi(c: _Collector, spec: Spec, d: object) -> None:
    """smpc-ppi's Chebyshev ellipsoid (4.12) and its origin margin ``1 − μᵀΣ⁻¹μ ε/q`` take
    Σ⁻¹ (of d when ``disturbance.input`` is given): a singular cov is refused here."""
    if spec.controller.method != "smpc-ppi" or not isinstance(d, GaussianDist | MomentsDist):
        return
    cov = _arr(d.cov)
    if cov.shape[0] != cov.shape[1] or asymmetry(cov) > DEFAULT_TOLERANCES.symmetry:
        return  # reported by the shape and symmetry checks
    lam = min_eig_sym(cov)
    if lam > 1e-12 * max(1.0, float(np.abs(cov).max())):
        return
    c.add("disturbance.distribution.cov",
          f"smpc-ppi needs a positive definite covariance (min eigenvalue {lam:.3g}); for a "
          "disturbance acting only in some directions give disturbance.input (E, n×q) and "
          "the q×q covariance of d")


def _check_labels(c: _Collector, spec: Spec, n: int, m: int) -> None:
    """``names``/``units``: one entry per state (n) and per input (m); names distinct."""
    for key, block in (("names", spec.names), ("units", spec.units)):
        if block is None:
            continue
        for group, size, dim in (("states", n, "n"), ("inputs", m, "m")):
            v = getattr(block, group)
            if v is None:
                continue
            path = f"{key}.{group}"
            if len(v) != size:
                c.add(path, f"expected {size} entries ({dim} = {size}), got {len(v)}")
            elif key == "names" and len(set(v)) != len(v):
                dup = next(x for x in v if v.count(x) > 1)
                c.add(path, f"names must be distinct; '{dup}' appears {v.count(dup)} times")


def _check_per_mission(c: _Collector, spec: Spec, method: str) -> None:
    """smpc-mwps and mwcc-dp hold one setpoint per mission (a schedule of one piece), and
    mwcc-dp's ``cost.x_ref`` and ``reference`` would both set its stage cost's target."""
    from umpc_cli.spec.fields import schedule_issue

    ref, sched = spec.reference, spec.simulation.reference
    if sched is not None:
        pieces = len(sched) + (1 if ref is not None and sched[0].step != 0 else 0)
        issue = schedule_issue(method, pieces)
        if issue:
            c.add("simulation.reference", issue)
    if method == "mwcc-dp" and ref is not None and spec.cost.x_ref is not None:
        c.add("cost.x_ref", "both cost.x_ref and reference set the target of mwcc-dp's stage "
              "cost: keep reference (its target is the admissible steady state closest to "
              "r) and remove cost.x_ref")


def _check_reference(c: _Collector, spec: Spec, n: int) -> None:
    """``reference.outputs`` name outputs (once each); ``reference.r`` and every
    ``simulation.reference[i].r`` have one entry per tracked output; the schedule's steps
    increase strictly and lie in ``0..simulation.steps − 1``."""
    names = output_names(spec, n)
    ref, sched = spec.reference, spec.simulation.reference
    if ref is not None and ref.outputs is not None:
        for i, o in enumerate(ref.outputs):
            if isinstance(o, int) and o >= len(names):
                c.add(f"reference.outputs[{i}]", f"index {o} out of range: there are "
                      f"{len(names)} outputs ({', '.join(names)})")
            elif isinstance(o, str) and o not in names:
                c.add(f"reference.outputs[{i}]", f"unknown output '{o}'; the outputs are "
                      f"{', '.join(names)}")
        idx = tracked_indices(spec, n)
        if idx is not None and len(set(idx)) != len(idx):
            c.add("reference.outputs", "each output may be tracked once")
    idx = tracked_indices(spec, n)
    if idx is None:
        return
    why = f" (one per tracked output: {', '.join(names[i] for i in idx)})"
    if ref is not None:
        c.length("reference.r", _arr(ref.r), len(idx), why)
    if sched is None:
        return
    steps = spec.simulation.steps
    for i, entry in enumerate(sched):
        c.length(f"simulation.reference[{i}].r", _arr(entry.r), len(idx), why)
        if entry.step >= steps:
            c.add(f"simulation.reference[{i}].step", f"step {entry.step} is out of range: "
                  f"the simulation has steps 0..{steps - 1} (simulation.steps = {steps})")
        if i and entry.step <= sched[i - 1].step:
            c.add(f"simulation.reference[{i}].step", f"steps must increase strictly: "
                  f"{entry.step} follows {sched[i - 1].step}")
    if ref is None and sched[0].step != 0:
        c.add("simulation.reference[0].step", "without reference.r the schedule must start "
              f"at step 0 (it starts at {sched[0].step}): nothing says the setpoint before")


def _check_distribution(c: _Collector, path: str, d: object, S: SetSpec | None, n: int,
                        dim_name: str = "n", set_name: str = "disturbance.set") -> None:
    kind = d.type  # type: ignore[attr-defined]
    if kind in ("uniform", "vertices", "truncated_gaussian") and S is None:
        c.add(f"{path}.type", f"type {kind} needs {set_name} (the support)")
    if kind == "vertices" and S is not None and not _polytopic(S):
        c.add(
            f"{path}.type",
            f"type vertices needs a polytopic {set_name}, not a {S.kind}"
            + (" with norm 2" if S.kind == "ball" else ""),
        )
    if isinstance(d, GaussianDist | TruncatedGaussianDist | MomentsDist):
        c.length(f"{path}.mean", _arr(d.mean), n, f" ({dim_name} = {n})")
        cov = _arr(d.cov)
        if c.shape(f"{path}.cov", cov, n, n, f" ({dim_name} = {n})") and c.symmetric(
            f"{path}.cov", cov, "cov"
        ):
            c.definite(f"{path}.cov", cov, False, "cov")
    if isinstance(d, MomentsDist) and d.sample_as is None and S is not None:
        c.add(f"{path}.sample_as", "how simulation draws w is needed with a disturbance.set: "
              "the default, the Gaussian with these moments, leaves the set; give sample_as "
              "(e.g. {type: truncated_gaussian, mean, cov} or {type: uniform}), or drop the "
              "set")
    elif isinstance(d, MomentsDist):
        if d.sample_as is not None:
            _check_distribution(c, f"{path}.sample_as", d.sample_as, S, n, dim_name,
                                set_name)


def _polytopic(S: SetSpec) -> bool:
    return S.kind in _POLYTOPIC or (S.kind == "ball" and S.value.norm != 2)


def _raw(data: object, *keys: str) -> object | None:
    for k in keys:
        if not isinstance(data, dict) or k not in data:
            return None
        data = data[k]
    return data


def _raw_matrix(data: object, *keys: str) -> np.ndarray | None:
    v = _raw(data, *keys)
    if v is None or isinstance(v, str):
        return None
    try:
        return np.array(matrix_of(v), dtype=float)
    except (PydanticCustomError, ValueError, TypeError):
        return None


def raw_shape_issues(data: object) -> list[Issue]:
    """Shape issues found on the raw YAML data, for specs whose models did not validate.

    The full semantic pass needs a valid model; this one reads only the matrices that parse
    (system, cost, feedback, x0), so a spec with both a model error and a wrong shape
    reports both at once.
    """
    c = _Collector()
    sysm = _raw(data, "system")
    ct = isinstance(sysm, dict) and "Ac" in sysm
    a_name, b_name = ("Ac", "Bc") if ct else ("A", "B")
    A, B = _raw_matrix(sysm, a_name), _raw_matrix(sysm, b_name)
    if A is None or A.shape[0] != A.shape[1]:
        return c.issues
    n = A.shape[0]
    m = None
    if B is not None:
        c.shape(f"system.{b_name}", B, n, None, f" (A is {n}×{n})")
        m = B.shape[1]
    for path, rows, cols in (("cost.Q", n, n), ("cost.R", m, m), ("cost.P", n, n),
                             ("feedback.K", m, n), ("feedback.K_f", m, n)):
        M = _raw_matrix(data, *path.split("."))
        if M is not None and None not in (rows, cols):
            c.shape(path, M, rows, cols, f" (n = {n}, m = {m})")
    x0 = _raw(data, "simulation", "x0")
    if isinstance(x0, list):
        try:
            c.length("simulation.x0", np.array(vector_of(x0)), n, f" (n = {n})")
        except (PydanticCustomError, ValueError, TypeError):
            pass
    return c.issues
