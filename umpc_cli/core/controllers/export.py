"""The online problem of each method as data: one parametric QP

    min_d ½dᵀHd + (F p + f)ᵀd   s.t.   G d ≤ g + E p,        u = U d + V p + u₀,

with the parameter p defined per method (the measured state x; for methods that carry a
nominal state, p = (x, z) and the nominal update ``z⁺ = M_d d + M_p p``). The matrices are
the ones the controller solves online (:class:`~umpc_cli.core.controllers.parametric.
ParametricQP`: ``g = h``, ``E = −G_p``), so the exported law is the simulated one.

One exporter per method, registered by name (:func:`register_export`); methods without a
stationary parametric law (``smpc-mwps``: a sampled, shrinking-horizon scenario QP;
``mwcc-dp``: gridded tables) have none.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.controllers.base import applied_input, build_controller, input_box
from umpc_cli.core.controllers.output_feedback import OutputFeedbackController
from umpc_cli.core.controllers.parametric import ParametricController
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.errors import BadInputError, NumericalError


@dataclass(frozen=True, eq=False)
class NominalMemory:
    """A nominal state carried between steps: ``z⁺ = M_d d + M_p p`` (d the QP's optimizer),
    ``z₀ = x₀``; ``z⁺ = fallback p`` where the QP is infeasible."""

    M_d: np.ndarray
    M_p: np.ndarray
    fallback: np.ndarray


@dataclass(frozen=True, eq=False)
class PlanShift:
    """The previous optimal plan, shifted where the QP is infeasible (smpc-ppi): its last
    nominal state ``z_N = Z_d d + Z_p p``; the shift drops the first ``m`` entries of d,
    appends ``K_f z_N`` and moves ``z_N`` to ``A_Kf z_N``."""

    Z_d: np.ndarray
    Z_p: np.ndarray
    K_f: np.ndarray
    A_Kf: np.ndarray


@dataclass(frozen=True, eq=False)
class Estimator:
    """The observer of an output-feedback design (Mayne et al. 2006, (4)), in the order
    :class:`~umpc_cli.core.controllers.output_feedback.OutputFeedbackController` runs it:
    at step k the law acts on the estimate x̂_k (``x̂₀ = x₀``, the known initial state),
    then the measurement ``y_k`` forms the next one,
    ``x̂_{k+1} = A x̂_k + B u_k + L (y_k − C x̂_k)`` (predictor form)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    L: np.ndarray

    @property
    def n_y(self) -> int:
        """Size of the measurement y."""
        return self.C.shape[0]

    def update(self, xhat: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
        """``x̂_{k+1}`` (the same products as the online controller)."""
        innov = np.asarray(y, dtype=float) - xhat @ self.C.T
        return xhat @ self.A.T + u @ self.B.T + innov @ self.L.T


def estimator_of(design: Design) -> Estimator | None:
    """The observer of an output-feedback design (None: the law reads x)."""
    lift = design.problem.output_feedback
    if lift is None:
        return None
    return Estimator(lift.base.A, lift.base.B, lift.C, lift.L)


@dataclass(frozen=True, eq=False)
class TargetQP:
    """The target calculation of MPC for tracking (:func:`umpc_cli.core.synthesis.tracking.
    target`), the step's first QP: ``θ_r(r) = argmin ‖N θ − r‖² + τ‖θ‖² s.t. Θ θ ≤ b_Θ``
    (exact on its active set), then, where rounding leaves a row of Θ exceeded, scaled by
    ``min_i b_i / (a_iᵀθ)`` over the rows with ``a_iᵀθ > 0``. As a parametric QP in r:
    ``H = 2(NᵀN + τI)``, ``F = −2Nᵀ``, ``G = Θ``, ``g = b_Θ``, no r in the constraints."""

    N: np.ndarray
    Theta_A: np.ndarray
    Theta_b: np.ndarray
    tie_break: float

    @property
    def H(self) -> np.ndarray:
        return 2.0 * (self.N.T @ self.N + self.tie_break * np.eye(self.N.shape[1]))

    @property
    def F(self) -> np.ndarray:
        return -2.0 * self.N.T

    @property
    def f(self) -> np.ndarray:
        return np.zeros(self.N.shape[1])

    @property
    def G(self) -> np.ndarray:
        return self.Theta_A

    @property
    def g(self) -> np.ndarray:
        return self.Theta_b

    @property
    def E(self) -> np.ndarray:
        return np.zeros((self.Theta_A.shape[0], self.N.shape[0]))

    @property
    def n_r(self) -> int:
        """Size of the setpoint r."""
        return self.N.shape[0]

    @property
    def n_t(self) -> int:
        """Size of θ."""
        return self.N.shape[1]


@dataclass(frozen=True, eq=False)
class ExportedQP:
    """The parametric QP of one controller (module docstring) and what p means.

    ``parameter`` names p's blocks (``("x",)`` or ``("x", "z")``), ``definition`` says it
    in words; ``fallback`` describes what the controller applies when the QP is infeasible
    and ``fallback_V`` is that law on p, ``u = fallback_V p`` (None where the method's
    fallback depends on more than p).
    """

    method: str
    H: np.ndarray
    F: np.ndarray
    f: np.ndarray
    G: np.ndarray
    g: np.ndarray
    E: np.ndarray
    U: np.ndarray
    V: np.ndarray
    u0: np.ndarray
    parameter: tuple[str, ...]
    definition: str
    fallback: str
    fallback_V: np.ndarray | None = None
    memory: NominalMemory | None = None
    input_box: tuple[np.ndarray, np.ndarray] | None = None
    """U when it is a box: the evaluators put an input over a bound by rounding only
    (:data:`~umpc_cli.core.controllers.base.INPUT_ROUNDING`) on the bound, as simulate does."""
    plan: PlanShift | None = None
    """The online fallback of methods that shift their previous plan (the implicit C step
    does it; the explicit law, which keeps no plan, applies ``fallback_V``)."""
    estimator: Estimator | None = None
    """Output feedback: the law reads the estimate x̂ in place of x (p's block ``x``), and
    the step keeps x̂ and reads y."""
    target: TargetQP | None = None
    """MPC for tracking: p ends with θ_r, the target of the setpoint r in force, which the
    step computes from r with this QP."""

    @property
    def n_p(self) -> int:
        """Size of the parameter p."""
        return self.E.shape[1]

    @property
    def n_d(self) -> int:
        """Number of decision variables."""
        return self.H.shape[0]

    def qp_columns(self) -> np.ndarray:
        """Indices of the entries of p the QP depends on (columns of F or E not zero);
        the rest enter the law ``u`` only (e.g. x in ``u = v + K(x − z)``)."""
        used = np.any(self.F != 0, axis=0) | np.any(self.E != 0, axis=0)
        return np.flatnonzero(used)

    def input_of(self, d: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``u = U d + V p + u₀`` for rows of d and p."""
        return d @ self.U.T + p @ self.V.T + self.u0


ExportFn = Callable[[Design], ExportedQP]
_EXPORTS: dict[str, ExportFn] = {}

NO_STATIONARY_LAW = {
    "smpc-mwps": "smpc-mwps solves a scenario QP whose constraints are drawn online from "
                 "fresh samples and whose horizon shrinks with the mission step: it has no "
                 "stationary parametric law to export (its design is in design.json)",
    "mwcc-dp": "mwcc-dp's law is a (randomized) table over a state grid, not a QP: its "
               "policy tables are exported instead",
}
"""Why a method has no exported QP."""


def register_export(*names: str) -> Callable[[ExportFn], ExportFn]:
    """Decorator: register the exporter of methods ``names``."""

    def deco(fn: ExportFn) -> ExportFn:
        for name in names:
            if name in _EXPORTS:
                raise ValueError(f"exporter {name!r} registered twice")
            _EXPORTS[name] = fn
        return fn

    return deco


def exportable_methods() -> list[str]:
    """Methods with a parametric-QP exporter."""
    return sorted(_EXPORTS)


def export_qp(design: Design) -> ExportedQP:
    """The exported QP of ``design.method`` (with U's box, where U is one).

    Raises
    ------
    BadInputError
        For a method without a stationary parametric law (the message says why).
    """
    try:
        fn = _EXPORTS[design.method]
    except KeyError:
        why = NO_STATIONARY_LAW.get(design.method, f"no exporter for {design.method!r}")
        raise BadInputError(f"export: {why}") from None
    if "offset_free" in design.data:
        raise BadInputError(
            f"export: {design.method} with offset-free action (feedback.offset_free) is not "
            "exported: its step moves the state, the setpoint and the constraints by the "
            "estimated disturbance d̂ of an augmented observer, which the exported step does "
            "not carry; design without offset_free to export")
    if "tracking" in design.data:
        fn = tracking_export
    return dataclasses.replace(fn(design), input_box=input_box(design.problem.U),
                               estimator=estimator_of(design))


def _parametric(design: Design) -> ParametricController:
    ctrl = build_controller(design)
    if isinstance(ctrl, OutputFeedbackController):  # the law on x̂; the observer: Estimator
        ctrl = ctrl.inner
    if not isinstance(ctrl, ParametricController):
        raise NumericalError(f"export: the {design.method} controller is not parametric")
    return ctrl


def _selector(rows: int, cols: int, start: int) -> np.ndarray:
    S = np.zeros((rows, cols))
    S[:, start:start + rows] = np.eye(rows)
    return S


@register_export("tube-tvcs", "tube-rigid", "smpc-prs")
def free_initial_state(design: Design) -> ExportedQP:
    """``d = (z₀, c)``, ``p = x``; law (3.34) ``u = c₀ + K x``."""
    ctrl = _parametric(design)
    qp, n, m = ctrl.qp, design.problem.n, design.problem.m
    return ExportedQP(
        design.method, qp.H, qp.F, np.zeros(qp.H.shape[0]), qp.G, qp.h, -qp.G_p,
        _selector(m, qp.H.shape[0], n), design.K, np.zeros(m), ("x",),
        "p = x, the measured state", "u = K x where the QP is infeasible", design.K)


@register_export("tube-chisci", "nominal")
def fixed_initial_state(design: Design) -> ExportedQP:
    """``d = c``, ``p = x = z₀``; ``u = c₀ + K x``."""
    ctrl = _parametric(design)
    qp, m = ctrl.qp, design.problem.m
    return ExportedQP(
        design.method, qp.H, qp.F, np.zeros(qp.H.shape[0]), qp.G, qp.h, -qp.G_p,
        _selector(m, qp.H.shape[0], 0), design.K, np.zeros(m), ("x",),
        "p = x, the measured state (z₀ = x)", "u = K x where the QP is infeasible", design.K)


@register_export("tube-mayne-langson")
def stored_nominal(design: Design) -> ExportedQP:
    """[12]: the QP in ``d = c`` depends on the stored nominal z only; ``p = (x, z)``,
    ``u = c₀ + K x``, ``z⁺ = A_K z + B c₀`` (z₀ = x₀; z kept where the QP is infeasible)."""
    ctrl = _parametric(design)
    qp, p = ctrl.qp, design.problem
    n, m, nd = p.n, p.m, qp.H.shape[0]
    zero = np.zeros((n, n))
    A_K = p.A + p.B @ design.K
    U = _selector(m, nd, 0)
    return ExportedQP(
        design.method, qp.H, np.hstack([np.zeros((nd, n)), qp.F]), np.zeros(nd), qp.G, qp.h,
        np.hstack([np.zeros((qp.G.shape[0], n)), -qp.G_p]), U, np.hstack([design.K, zero[:m]]),
        np.zeros(m), ("x", "z"),
        "p = (x, z): the measured state x and the stored nominal z (z₀ = x₀, then "
        "z⁺ = A_K z + B c₀, the previous optimal nominal one step ahead)",
        "u = K x, nominal kept, where the QP is infeasible",
        np.hstack([design.K, zero[:m]]),
        NominalMemory(p.B @ U, np.hstack([zero, A_K]), np.hstack([zero, np.eye(n)])))


@register_export("smpc-ppi")
def nominal_ocp(design: Design) -> ExportedQP:
    """Ch. 4: the sparse QP (4.24) in ``y = (z_0..z_N, v_0..v_{N−1})`` condensed exactly on
    its dynamics (``y = M_z z + M_v v``, d = v); ``p = (x, z)``, ``u = v₀ + K(x − z)``,
    ``z⁺ = A z + B v₀`` (4.29)."""
    ocp = design.data["ocp"]
    prob = design.problem
    A, B, N, n, m = prob.A, prob.B, prob.N, prob.n, prob.m
    nz, nv = (N + 1) * n, N * m
    Mz = np.zeros((nz + nv, n))
    Mv = np.zeros((nz + nv, nv))
    Mv[nz:] = np.eye(nv)
    Mz[:n] = np.eye(n)
    for t in range(N):
        r, q = (t + 1) * n, t * n
        Mz[r:r + n] = A @ Mz[q:q + n]
        Mv[r:r + n] = A @ Mv[q:q + n]
        Mv[r:r + n, t * m:(t + 1) * m] += B
    z_probe = np.arange(1.0, n + 1.0)
    resid = ocp.A_eq @ (Mz @ z_probe) - ocp.b(z_probe)
    if np.abs(resid).max() > 1e-9 * (1.0 + np.abs(ocp.A_eq).max()) or np.abs(
            ocp.A_eq @ Mv).max() > 1e-9:
        raise NumericalError("export: the smpc-ppi equality constraints are not its dynamics")
    H = Mv.T @ ocp.H @ Mv
    H = 0.5 * (H + H.T)
    Fz = Mv.T @ ocp.H @ Mz
    G = ocp.C @ Mv
    Ez = -ocp.C @ Mz
    K = design.K
    U = _selector(m, nv, 0)
    zeros = np.zeros
    fallback_V = np.hstack([K, design.K_f - K])  # v = K_f z at a failed first step
    return ExportedQP(
        design.method, H, np.hstack([zeros((nv, n)), Fz]), zeros(nv), G, ocp.u,
        np.hstack([zeros((G.shape[0], n)), Ez]), U, np.hstack([K, -K]), zeros(m), ("x", "z"),
        "p = (x, z): the measured state x and the nominal state z (z₀ = x₀, then "
        "z⁺ = A z + B v₀, (4.29), no disturbance)",
        "the controller shifts its previous plan where the QP is infeasible (v = K_f z at "
        "the first step); the exported evaluators apply u = K x + (K_f − K) z",
        fallback_V, NominalMemory(B @ U, np.hstack([zeros((n, n)), A]),
                                  np.hstack([zeros((n, n)), A + B @ design.K_f])),
        plan=PlanShift(Mv[N * n:nz], np.hstack([zeros((n, n)), Mz[N * n:nz]]), design.K_f,
                       A + B @ design.K_f))


def tracking_export(design: Design) -> ExportedQP:
    """MPC for tracking (:mod:`umpc_cli.core.controllers.tracking`): the QP in
    ``d = (z₀, c, θ)`` (free start) or ``(c, θ)`` (``z₀ = x``, or the stored nominal z for
    tube-mayne-langson and smpc-ppi), ``p = (x, θ_r)`` or ``(x, z, θ_r)``; θ_r enters the
    linear term only (the feasible set does not depend on r), ``u = c₀ + K x``."""
    from umpc_cli.core.controllers.tracking import MayneLangsonTracking, TrackingController
    from umpc_cli.core.synthesis.tracking import TIE_BREAK

    ctrl = _parametric(design)
    if not isinstance(ctrl, TrackingController):
        raise NumericalError(f"export: the {design.method} controller is not MPC for tracking")
    qp, prob, tr = ctrl.qp, design.problem, design.data["tracking"]
    n, m, nd, nt = prob.n, prob.m, qp.H.shape[0], tr.ss.dim
    target = TargetQP(tr.ss.N, tr.Theta.A, tr.Theta.b, TIE_BREAK)
    U = _selector(m, nd, n if ctrl.free_start else 0)
    zero = np.zeros
    K_t = np.hstack([design.K, zero((m, nt))])
    if not isinstance(ctrl, MayneLangsonTracking):
        start = "free z₀ (x − z₀ in the tube's set)" if ctrl.free_start else "z₀ = x"
        return ExportedQP(
            design.method, qp.H, qp.F, zero(nd), qp.G, qp.h, -qp.G_p, U, K_t, zero(m),
            ("x", "θ_r"),
            f"p = (x, θ_r): the measured state x ({start}) and θ_r, the target of the setpoint "
            "r in force (the step's target QP)", "u = K x where the QP is infeasible", K_t,
            target=target)
    A_K = prob.A + prob.B @ design.K
    zx, zt = zero((nd, n)), zero((qp.G.shape[0], n))
    V = np.hstack([design.K, zero((m, n + nt))])
    return ExportedQP(
        design.method, qp.H, np.hstack([zx, qp.F]), zero(nd), qp.G, qp.h,
        np.hstack([zt, -qp.G_p]), U, V, zero(m), ("x", "z", "θ_r"),
        "p = (x, z, θ_r): the measured state x, the stored nominal z (z₀ = x₀, then "
        "z⁺ = A_K z + B c₀) and θ_r, the target of the setpoint r in force (the step's "
        "target QP)", "u = K x, nominal kept, where the QP is infeasible", V,
        NominalMemory(prob.B @ U, np.hstack([zero((n, n)), A_K, zero((n, nt))]),
                      np.hstack([zero((n, n)), np.eye(n), zero((n, nt))])),
        target=target)


# --- the explicit law on p, and its reference evaluator ---------------------------------


@dataclass(frozen=True, eq=False)
class ExplicitLaw:
    """The enumerated law on the full parameter p, regions in point-location order:
    region k is ``{p : S_k p ≤ s_k}`` with ``u = D_k p + e_k`` (and, with a nominal state,
    ``z⁺ = Dz_k p + ez_k``). ``order`` lists the regions' indices in enumeration order
    (they are stored by decreasing Chebyshev radius, the order they are tested in)."""

    S: tuple[np.ndarray, ...]
    s: tuple[np.ndarray, ...]
    D: np.ndarray  # (R, m, n_p)
    e: np.ndarray  # (R, m)
    Dz: np.ndarray | None  # (R, n, n_p)
    ez: np.ndarray | None
    radius: np.ndarray
    enumeration_index: np.ndarray

    @property
    def count(self) -> int:
        return len(self.S)


def explicit_law(qp: ExportedQP, regions: list) -> ExplicitLaw:  # noqa: ANN001 - CriticalRegion
    """Lift critical regions in the QP's own parameter θ = p[cols] to p and map the
    optimizer to the input (and nominal update)."""
    cols = qp.qp_columns()
    order = np.argsort([-r.radius for r in regions], kind="stable")
    S, s, D, e, Dz, ez = [], [], [], [], [], []
    for k in order:
        r = regions[k]
        Sk = np.zeros((r.A.shape[0], qp.n_p))
        Sk[:, cols] = r.A
        S.append(Sk)
        s.append(r.b.copy())
        Dd = np.zeros((qp.n_d, qp.n_p))
        Dd[:, cols] = r.D
        D.append(qp.U @ Dd + qp.V)
        e.append(qp.U @ r.e + qp.u0)
        if qp.memory is not None:
            Dz.append(qp.memory.M_d @ Dd + qp.memory.M_p)
            ez.append(qp.memory.M_d @ r.e)
    mem = qp.memory is not None
    return ExplicitLaw(tuple(S), tuple(s), np.array(D), np.array(e),
                       np.array(Dz) if mem else None, np.array(ez) if mem else None,
                       np.array([regions[k].radius for k in order]), order)


INSIDE_TOL = 1e-9
"""Region test ``S p ≤ s + INSIDE_TOL (1 + |s|)`` (rows are unit-normalized)."""
NEAREST_TOL = 1e-6
"""A point in no region by at most this (relative) is served by the nearest region (gaps
of rounding between neighbours); farther out it is outside the feasible set."""


def locate(law: ExplicitLaw, p: np.ndarray, hint: int = -1) -> int:
    """The first region containing p (``hint`` tried first), the nearest one within
    :data:`NEAREST_TOL`, or −1 (outside: the fallback applies). The C evaluator does the
    same, in the same order."""
    def viol(k: int) -> float:
        return float(np.max(law.S[k] @ p - law.s[k] - INSIDE_TOL * (1.0 + np.abs(law.s[k]))))

    if 0 <= hint < law.count and viol(hint) <= 0.0:
        return hint
    best, best_v = -1, np.inf
    for k in range(law.count):
        v = viol(k)
        if v <= 0.0:
            return k
        if v < best_v:
            best, best_v = k, v
    return best if best_v <= NEAREST_TOL * (1.0 + float(np.abs(p).max())) else -1


class ReferenceController:
    """The exported law evaluated in Python (the reference the C code is tested against):
    ``reset(x0)``, then ``step(x) -> (u, region)``; region −1 means the fallback law. With
    an estimator (output feedback) ``step`` takes the measurement y, the law acts on the
    estimate x̂ (``x̂₀ = x0``), and ``xhat`` is the estimate the next step uses.

    With ``law`` None the QP itself is solved (checked solver, then the exact affine law
    of its active set), so a QP-only export can be replayed too.
    """

    def __init__(self, qp: ExportedQP, law: ExplicitLaw | None) -> None:
        self.qp, self.law = qp, law
        self.n = qp.n_p if qp.memory is None else qp.n_p // 2
        self._hint = -1
        self.z: np.ndarray | None = None
        self.xhat: np.ndarray | None = None
        self._solver = None

    def reset(self, x0: np.ndarray) -> None:
        self._hint = -1
        self.z = None if self.qp.memory is None else np.array(x0, dtype=float)
        self.xhat = None if self.qp.estimator is None else np.array(x0, dtype=float)

    def parameter(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(x, float) if self.z is None else np.concatenate([x, self.z])

    def step(self, y_or_x: np.ndarray) -> tuple[np.ndarray, int]:
        est = self.qp.estimator
        if est is None:
            return self._law(np.asarray(y_or_x, dtype=float))
        if self.xhat is None:
            raise ValueError("reset(x0) first: the estimate starts at x0")
        x = self.xhat
        u, k = self._law(x)
        self.xhat = est.update(x, u, y_or_x)
        return u, k

    def _law(self, x: np.ndarray) -> tuple[np.ndarray, int]:
        p = self.parameter(x)
        if self.law is not None:
            k = locate(self.law, p, self._hint)
            self._hint = k
            if k >= 0:
                u = self.law.D[k] @ p + self.law.e[k]
                if self.z is not None:
                    self.z = self.law.Dz[k] @ p + self.law.ez[k]
                return applied_input(u, self.qp.input_box), k
        else:
            d = self._solve(p)
            if d is not None:
                u = self.qp.U @ d + self.qp.V @ p + self.qp.u0
                if self.z is not None:
                    self.z = self.qp.memory.M_d @ d + self.qp.memory.M_p @ p
                return applied_input(u, self.qp.input_box), 0
        return applied_input(self._fallback(p), self.qp.input_box), -1

    def _fallback(self, p: np.ndarray) -> np.ndarray:
        V = self.qp.fallback_V
        u = V @ p
        if self.z is not None and self.qp.memory is not None:
            self.z = self.qp.memory.fallback @ p
        return u

    def _solve(self, p: np.ndarray) -> np.ndarray | None:
        from umpc_cli.core.solvers.explicit import RegionCache, active_set
        from umpc_cli.core.solvers.qp import DenseQP

        q = self.qp
        if self._solver is None:
            self._solver = (DenseQP(q.H, np.zeros((0, q.n_d)), q.G),
                            RegionCache(q.H, q.F, q.G, q.g, -q.E))
        solver, cache = self._solver
        res = solver.solve(q.F @ p + q.f, np.zeros(0), np.full(q.G.shape[0], -np.inf),
                           q.g + q.E @ p)
        if not res.ok:
            return None
        slack = q.G @ res.x - q.g - q.E @ p
        reg = cache.build(active_set(res.z, slack))
        if reg is None or not reg.inside(p[None, :], cache.feas_tol, cache.dual_tol)[0]:
            return res.x
        return reg.solution(p[None, :])[0]


def from_document(doc: dict) -> tuple[ExportedQP, ExplicitLaw | None]:
    """The exported QP and explicit law of a ``controller.json`` document (already read
    and validated), for the reference evaluator."""
    if doc.get("tracking"):
        raise BadInputError("controller.json of a tracking design: its reference evaluator "
                            "(the target QP before the law) is the exported C step only")
    a = {k: np.asarray(v, dtype=float) for k, v in doc["qp"].items()}
    mem = None
    if doc.get("nominal"):
        nom = doc["nominal"]
        mem = NominalMemory(*(np.asarray(nom[k], dtype=float) for k in ("M_d", "M_p",
                                                                         "fallback")))
    m = int(doc["n_u"])
    box = doc.get("input_box")
    est = doc.get("estimator")
    if est:
        est = Estimator(*(np.asarray(est[k], dtype=float) for k in ("A", "B", "C", "L")))
    qp = ExportedQP(doc["method"], a["H"], a["F"], a["f"], a["G"], a["g"], a["E"],
                    a["U"].reshape(m, -1), a["V"].reshape(m, -1), a["u0"],
                    tuple(doc["parameter_blocks"]), doc["parameter_definition"],
                    doc["fallback"]["description"],
                    np.asarray(doc["fallback"]["V"], dtype=float).reshape(m, -1), mem,
                    None if not box else (np.asarray(box["lower"], dtype=float),
                                          np.asarray(box["upper"], dtype=float)),
                    estimator=est or None)
    ex = doc.get("explicit")
    if not ex:
        return qp, None
    regs = ex["regions"]
    n_p = qp.n_p

    def arr(key: str, shape: tuple[int, ...]) -> np.ndarray:
        return np.array([np.asarray(r[key], dtype=float).reshape(shape) for r in regs])

    law = ExplicitLaw(
        tuple(np.asarray(r["S"], dtype=float).reshape(-1, n_p) for r in regs),
        tuple(np.asarray(r["s"], dtype=float).ravel() for r in regs),
        arr("D", (m, n_p)), arr("e", (m,)),
        arr("Dz", (-1, n_p)) if mem else None,
        arr("ez", (-1,)) if mem else None,
        np.array([r.get("chebyshev_radius", np.nan) for r in regs]), np.arange(len(regs)))
    return qp, law
