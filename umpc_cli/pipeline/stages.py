"""The pipelines behind the commands: spec → problem → design → simulation/certificate →
report. Each command calls one function here and renders its result."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.designs import Rejected, design_path, load_design, save_design
from umpc_cli.artifacts.identity import design_key, run_identity
from umpc_cli.artifacts.keys import SPEC_FILE, seal
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.artifacts.publish import artifact_set, read_manifest
from umpc_cli.artifacts.runs import ChunkStore, check_run_size, simulation_check
from umpc_cli.core.budget import Budget
from umpc_cli.core.controllers.base import Controller, build_controller
from umpc_cli.core.initial_state import (
    EmpiricalStates,
    InitialState,
    PointState,
    is_point,
)
from umpc_cli.core.output_feedback import noiseless_output
from umpc_cli.core.problem import Problem
from umpc_cli.core.simulation.closed_loop import ClosedLoopResult
from umpc_cli.core.simulation.plant import UserPlant
from umpc_cli.core.simulation.summary import summarize
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design, design_function
from umpc_cli.core.verification.checks import (
    Check,
    initial_law_in_constraints,
    initial_state_in_constraints,
)
from umpc_cli.core.verification.verdict import design_verdict, simulation_verdict
from umpc_cli.distributed.chunks import Executor, InProcess, run_chunks
from umpc_cli.distributed.tasks import STATS_PREFIX, SimulationChunks
from umpc_cli.errors import ArtifactError, AssumptionError, BadInputError, InfeasibleStateError
from umpc_cli.pipeline.budget import stage_progress
from umpc_cli.report.documents import design_document, simulation_document
from umpc_cli.report.schemas import validate_document
from umpc_cli.spec import describe_law, load_document, load_problem
from umpc_cli.spec.inputs import initial_state_law

DEFAULT_OUT = Path("umpc-out")


def output_dir(out: Path | None, problem: Problem) -> Path:
    """``-o`` or the contract's default ``./umpc-out/<spec name>/``, which must be a real
    folder right under ``umpc-out/`` (a name is one path component, and neither
    ``umpc-out`` nor its subfolder may be a symlink a checkout brought along).

    Raises
    ------
    BadInputError
        The default folder would lie elsewhere.
    """
    if out is not None:
        return out
    folder = DEFAULT_OUT / problem.name
    if (folder.parent != DEFAULT_OUT or problem.name.startswith(".")
            or DEFAULT_OUT.is_symlink() or folder.is_symlink()
            or folder.resolve().parent != DEFAULT_OUT.resolve()):
        raise BadInputError(f"output folder {str(folder)!r} would lie outside "
                            f"{DEFAULT_OUT}/ (a symlink, or a name that is not one folder "
                            "name); pass -o DIR")
    return folder


def make_design(problem: Problem) -> Design:
    """Run the method's offline design (raises on a failed assumption, exit 1)."""
    try:
        fn = design_function(problem.method)
    except KeyError as exc:
        raise BadInputError(str(exc.args[0])) from None
    if (problem.measurement is not None and problem.output_feedback is None
            and problem.offset_free is None):  # offset_free: its (x, d) estimator reads y
        from functools import partial

        from umpc_cli.core.synthesis.output_feedback import design as output_feedback

        fn = partial(output_feedback, fn=fn)  # the method designed for the estimate x̂
    from dataclasses import replace

    from umpc_cli.pipeline.budget import current

    budget = current()
    outer = budget.stage if budget is not None else None
    if budget is not None:  # the command's time limit and progress reach the core
        problem = replace(problem, budget=budget)
        budget.enter(f"{problem.method} design")
    t = time.perf_counter()
    design = fn(problem)
    design.timings_s["total"] = time.perf_counter() - t
    if budget is not None:
        budget.stage = outer  # back in the caller's stage (e.g. compare's Monte Carlo)
    return design


Notice = Callable[[str], None]


def keep_design(folder: Path, design: Design, key: str) -> None:
    """Keep a design whose checks all pass for the next command in ``folder``
    (:mod:`umpc_cli.artifacts.designs`), without the command's time budget."""
    if design.ok:
        p = design.problem
        save_design(folder, replace(design, problem=replace(p, budget=Budget())), key,
                    method=p.method, spec_sha256=p.spec_sha256)


def _reused_from(folder: Path, key: str, kept: Path) -> Path:
    """``DIR/design.json`` when the manifest's design set is this very design, else the
    kept file (a design kept by ``simulate`` etc. has no design.json)."""
    try:
        entry = ((read_manifest(folder) or {}).get("sets") or {}).get("design") or {}
    except ArtifactError:
        return kept
    return folder / "design.json" if entry.get("design_key") == key else kept


def obtain_design(problem: Problem, folder: Path | None, *, redesign: bool = False,
                  notice: Notice | None = None) -> Design:
    """The design of ``problem``: the one an earlier command kept in ``folder`` when its
    :func:`~umpc_cli.artifacts.identity.design_key` (spec content, method, options, x₀,
    seed, umpc version) is this problem's and it is authenticated — unless ``redesign`` —
    else a fresh one (:func:`make_design`), kept for the next command. ``notice`` hears
    which (reused, or a stored design refused and why). No ``folder``: a fresh design, not
    kept (a call that writes nothing)."""
    if folder is None:
        return make_design(problem)
    key = design_key(problem)
    if not redesign:
        got = load_design(folder, problem.method, key)
        if isinstance(got, Design) and got.method == problem.method:
            if notice is not None:
                where = _reused_from(folder, key, design_path(folder, problem.method, key))
                notice(f"design reused from {where} (same spec, method, options and umpc "
                       "version; --redesign to design again)")
            return replace(got, problem=relift(got.problem, problem))
        if isinstance(got, Rejected) and notice is not None:
            notice(f"stored design {got.path} not used ({got.reason}); designing again")
    design = make_design(problem)
    keep_design(folder, design, key)
    return design


def relift(kept: Problem, problem: Problem) -> Problem:
    """``problem`` (this command's runs, steps, law, budget) as the kept design saw it: with
    an output-feedback design, the problem of x̂ rebuilt from the kept observer and E
    (:func:`umpc_cli.core.output_feedback.lift`, no synthesis)."""
    of = kept.output_feedback
    if of is None or problem.output_feedback is not None:
        return problem
    from umpc_cli.core.output_feedback import lift

    return lift(problem, of.L, of.E, gain=of.gain, rho=of.rho)


@dataclass
class DesignRun:
    problem: Problem
    design: Design
    document: dict[str, Any]
    path: Path


def run_design(spec: Path, out: Path | None, method: str | None) -> DesignRun:
    """``umpc design``: design.json, written atomically."""
    problem = load_problem(spec, method=method)
    folder = output_dir(out, problem)
    design = make_design(problem)
    kept = replace(design, checks=list(design.checks))  # as simulate etc. design it
    design.checks.extend(initial_state_checks(design))
    doc = design_document(design)
    doc["verdict"] = design_verdict(doc["checks"]).as_dict()
    doc["spec_file"] = str(Path(spec).resolve())  # lets `umpc export` rebuild the online QP
    doc = validate_document("design", doc)
    key = design_key(problem)
    with folder_lock(folder), artifact_set(folder, "design", spec_sha256=problem.spec_sha256,
                                           method=problem.method, design_key=key) as staged:
        path = staged.write_json("design.json", doc)
        keep_design(folder, kept, key)
        staged.meta["spec_file_mac"] = seal(SPEC_FILE, staged.files["design.json"],
                                            doc["spec_file"], doc["spec_sha256"])
    return DesignRun(problem, design, doc, path)


def initial_state_checks(design: Design) -> list[Check]:
    """The spec's x₀, checked by ``design``: inside the state constraints (unless the method
    constrains only t ≥ 1, ``info["x0_outside_X_allowed"]``, as smpc-ppi's (4.24)) and
    feasible for the online problem (unless the method checks that on simulation.x0).
    A law of x₀ is checked on its whole support (:func:`initial_law_checks`)."""
    problem = design.problem
    if problem.initial_state is not None:
        return initial_law_checks(design, problem.initial_state)
    if problem.x0 is None:
        return []
    x0 = np.asarray(problem.x0, dtype=float)
    out = ([initial_state_in_constraints(problem.X, x0)]
           if problem.X is not None and not design.info.get("x0_outside_X_allowed") else [])
    if not any(c.field == "simulation.x0" for c in design.checks):
        try:
            check_initial_state(design, x0)
            out.append(Check("online problem feasible at x₀", True, None,
                             f"the {design.method} online problem is feasible at the spec's "
                             "x₀", "simulation.x0"))
        except InfeasibleStateError as exc:
            out.append(Check("online problem feasible at x₀", False, None, str(exc),
                             "simulation.x0"))
    return out


def initial_law_checks(design: Design, law: InitialState) -> list[Check]:
    """A law D of x₀, checked on its support: ``supp D ⊆ 𝕏`` by support values (margin ≥ 0),
    and the online problem feasible at every extreme point of supp D (the vertices of the
    box or polytope, the sample rows on their convex hull). The online problems' feasible
    sets are convex in x (linear constraints: a projection of a polyhedron), so feasibility
    at the extreme points is feasibility on the whole convex hull of the support."""
    problem = design.problem
    out = ([initial_law_in_constraints(problem.X, law)]
           if problem.X is not None and not design.info.get("x0_outside_X_allowed") else [])
    pts = law.extreme_points()
    name = "online problem feasible on supp x₀"
    try:
        check_initial_state(design, law)
        out.append(Check(name, True, None,
                         f"the {design.method} online problem is feasible at all {len(pts)} "
                         f"{_points_phrase(law)} ({law.describe()}), hence on their "
                         "convex hull (its feasible set is convex)", "simulation.x0"))
    except InfeasibleStateError as exc:
        out.append(Check(name, False, None, str(exc), "simulation.x0"))
    return out


def require_initial_law(design: Design) -> None:
    """Before certifying over a law of x₀: every check of :func:`initial_law_checks` must
    pass (exit 1 naming the failed check, as ``design`` would); a point is left to
    :func:`check_initial_state`."""
    law = design.problem.initial_state
    if law is None:
        return
    for c in initial_law_checks(design, law):
        if not c.ok:
            raise AssumptionError(f"{design.method}: check '{c.name}' failed: {c.detail}",
                                  check=c.name)


def initial_state(problem: Problem) -> np.ndarray | InitialState:
    """The x₀ runs start from: the spec's point, or its law (each run draws its own)."""
    if problem.initial_state is not None:
        return problem.initial_state
    if problem.x0 is None:
        raise BadInputError("simulation.x0 is not set in the spec")
    return np.asarray(problem.x0, dtype=float)


def check_initial_state(design: Design, x0: np.ndarray | InitialState,
                        controller: Controller | None = None) -> Controller:
    """Refuse to simulate from an x₀ where the online problem is infeasible (exit 1);
    returns the controller it built (or was given), for the runs that follow. For a law,
    every extreme point of its support is checked (the first infeasible one is named)."""
    if not is_point(x0):
        return _check_extreme_points(design, x0, controller)
    if isinstance(x0, PointState):
        x0 = np.asarray(x0.x, dtype=float)
    ctrl = controller if controller is not None else build_controller(design)
    rng = np.random.default_rng(0)
    ctrl.reset(x0[None, :], [rng])
    r = ctrl.step(0, noiseless_output(design.problem, x0[None, :]))
    code = int(r.status[0])
    if code != SolveStatus.OPTIMAL.code:
        name = list(SolveStatus)[code].value
        raise InfeasibleStateError(
            f"x0 = {_vector(x0)} "
            f"({design.problem.describe_state(x0)}) is outside the feasible set of the "
            f"{design.method} online problem (solver status: {name}); choose another "
            "simulation.x0, a longer horizon, or a method with a larger domain")
    return ctrl


EXTREME_POINTS_BLOCK = 4096  # points per batched feasibility solve (2·10⁵ at once: 0.8 GB)


def _points_phrase(law: InitialState) -> str:
    """What the feasibility check solves at: the extreme points, or (samples in high
    dimension, no hull) every sample row, a superset of them."""
    if isinstance(law, EmpiricalStates) and not law.reduced_to_hull:
        return "sample rows (every extreme point of supp x₀ is one)"
    return "extreme points of supp x₀"


def _vector(x: np.ndarray) -> str:
    """``[48, -9.5]``: a state as the spec writes it (numpy's repr is ``[48.  -9.5]``)."""
    return "[" + ", ".join(f"{float(v):.6g}" for v in np.ravel(x)) + "]"


def _check_extreme_points(design: Design, law: InitialState,
                          controller: Controller | None) -> Controller:
    ctrl = controller if controller is not None else build_controller(design)
    pts = np.asarray(law.extreme_points(), dtype=float)
    status = np.empty(len(pts), dtype=int)
    for lo in range(0, len(pts), EXTREME_POINTS_BLOCK):  # memory bounded by the block
        block = pts[lo:lo + EXTREME_POINTS_BLOCK]
        ctrl.reset(block, [np.random.default_rng(0) for _ in range(len(block))])
        status[lo:lo + len(block)] = np.asarray(
            ctrl.step(0, noiseless_output(design.problem, block)).status)
    bad = np.flatnonzero(status != SolveStatus.OPTIMAL.code)
    if bad.size:
        j = int(bad[0])
        name = list(SolveStatus)[int(status[j])].value
        raise InfeasibleStateError(
            f"{law.point_label(j)} x0 = {_vector(pts[j])} "
            f"({design.problem.describe_state(pts[j])}) is outside the feasible set of the "
            f"{design.method} online problem (solver status: {name}; infeasible at {bad.size} "
            f"of the {len(pts)} {_points_phrase(law)}, {law.describe()}); shrink the "
            "set of initial states in simulation.x0, or choose a longer horizon or a method "
            "with a larger domain")
    return ctrl


_ARRAYS = ("x", "u", "w", "z", "status", "value", "solve_time_s")


def predicted_plans(design: Design, states: np.ndarray, ctrl: Controller
                    ) -> dict[str, np.ndarray]:
    """Run 1's predicted plans at every step (the tube of thesis Fig. 3.2; projected for n ≥ 3):
    ``plan_nominal`` and ``plan_centre``, steps × (N+1) × n (NaN where not solved)."""
    if design.problem.n < 2 or not getattr(ctrl, "has_plan", False):
        return {}
    N, n = design.problem.N, design.problem.n
    nominal = np.full((len(states), N + 1, n), np.nan)
    centre = np.full_like(nominal, np.nan)
    for k, x in enumerate(states):
        plan = ctrl.plan(x)
        if plan is not None:
            nominal[k], centre[k] = plan["nominal"], plan["centre"]
    return {"plan_nominal": nominal, "plan_centre": centre}


def _concat(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def simulate_chunks(design: Design, x0: np.ndarray | InitialState, *, runs: int, steps: int,
                    seed: int,
                    disturbance, store: ChunkStore | None, chunk: int,  # noqa: ANN001
                    advance=None, controller: Controller | None = None,  # noqa: ANN001
                    executor: Executor | None = None, plant: UserPlant | None = None,
                    ) -> tuple[dict[str, np.ndarray], int, dict]:
    """All runs in chunks (resumed from ``store``; each chunk with its own controller, see
    :mod:`umpc_cli.distributed.tasks`), on ``executor`` (default in-process); ``plant``: the
    user's plant in place of the model."""
    work = SimulationChunks(design, x0, runs, steps, seed, chunk, disturbance, plant=plant)
    parts: list[dict[str, np.ndarray]] = []
    stats_parts: list[dict[str, np.ndarray]] = []
    fallbacks = 0

    def take(i: int, arrays: dict[str, np.ndarray]) -> None:
        nonlocal fallbacks
        fallbacks += int(arrays.pop("fallbacks", 0))
        stats_parts.append({k[len(STATS_PREFIX):]: arrays.pop(k) for k in list(arrays)
                            if k.startswith(STATS_PREFIX)})
        parts.append(arrays)
        if advance is not None:
            advance(work.size(i))

    ran = run_chunks(work, executor=executor or InProcess(), store=store, on_chunk=take)
    if store is not None:
        resumed = sum(work.size(i) for i in ran.resumed)
        store.provenance = {"runs_computed": runs - resumed, "runs_resumed": resumed,
                            "chunks_rejected": len(store.rejected)}
    ctrl = controller if controller is not None else build_controller(design)
    return _concat(parts), fallbacks, type(ctrl).merge_stats(stats_parts)


@dataclass
class SimulationRun:
    problem: Problem
    design: Design
    document: dict[str, Any]
    out: Path
    arrays: dict[str, np.ndarray]


def select_policy(design: Design, policy: str | None) -> None:
    """``--policy``: which of a design's policies the controller runs (mwcc-dp)."""
    if policy is None:
        return
    known = sorted((design.info.get("dp") or {}).get("policies") or {})
    if not known:
        raise BadInputError(f"--policy: method {design.method} has a single policy")
    if policy not in known:
        raise BadInputError(f"--policy: unknown policy {policy!r}; choose one of "
                            f"{', '.join(known)}")
    design.data["policy"] = policy


def run_simulation(spec: Path, out: Path | None, *, method: str | None, runs: int | None,
                   steps: int | None, seed: int | None, disturbance: str | None,
                   policy: str | None = None, progress=None,  # noqa: ANN001
                   chunk: int = 1000, executor: Executor | None = None,
                   notice: Notice | None = None, redesign: bool = False,
                   reference: str | None = None) -> SimulationRun:
    """``umpc simulate``: simulation.json and trajectories.npz; chunks run on ``executor``
    (default in-process); the design kept in the folder is reused unless ``redesign``
    (:func:`obtain_design`)."""
    progress = stage_progress(progress)  # each loop a stage of the budget
    executor = executor if executor is not None else InProcess()
    t0 = time.perf_counter()
    problem = load_problem(spec, method=method, runs=runs, steps=steps, seed=seed,
                           disturbance=disturbance, reference=reference)
    check_run_size("simulate", problem.runs, problem.steps, problem.n, problem.m)
    folder = output_dir(out, problem)
    design = obtain_design(problem, folder, redesign=redesign, notice=notice)
    select_policy(design, policy)
    t_design = time.perf_counter() - t0
    x0 = initial_state(problem)
    ctrl = check_initial_state(design, x0)
    with folder_lock(folder):
        store = ChunkStore(folder, "simulate", run_identity(
            "simulate", problem, design, seed=problem.seed, runs=problem.runs,
            steps=problem.steps, disturbance=disturbance, policy=policy),
            runs=problem.runs, chunk=chunk,
            check=simulation_check(problem.steps, problem.n, problem.m))
        t1 = time.perf_counter()
        with progress("simulating runs", problem.runs) as advance:
            arrays, fallbacks, stats = simulate_chunks(
                design, x0, runs=problem.runs, steps=problem.steps, seed=problem.seed,
                disturbance=None, store=store, chunk=chunk, advance=advance, controller=ctrl,
                executor=executor)
        if notice is not None and store.rejected_summary():
            notice(store.rejected_summary())
        t_sim = time.perf_counter() - t1
        res = ClosedLoopResult(arrays["x"], arrays["u"], arrays["w"],
                               None if np.isnan(arrays["z"]).all() else arrays["z"],
                               arrays["status"], arrays["value"], arrays["solve_time_s"],
                               fallbacks, xhat=arrays.get("xhat"), v=arrays.get("v"))
        summary = summarize(design, res, seed=problem.seed, x0=x0, controller_stats=stats)
        planned = arrays["xhat"] if "xhat" in arrays else arrays["x"]  # the controller's state
        arrays.update(predicted_plans(design, planned[0, :-1], ctrl))
        timings = {"design": t_design, "simulation": t_sim, "total": time.perf_counter() - t0}
        doc = simulation_document(design, summary, timings)
        if problem.initial_state is not None:  # the law as written (samples: file, rows)
            doc["x0"] = initial_state_law(load_document(spec).doc.data, problem.initial_state)
        doc["workers"] = executor.workers
        doc["provenance"] = store.provenance
        doc["disturbance_law"] = {"distribution": describe_law(problem),
                                  "source": "--disturbance" if disturbance else "spec"}
        doc["verdict"] = simulation_verdict(doc, [c.as_dict() for c in design.checks]
                                            ).as_dict()
        with artifact_set(folder, "simulate", spec_sha256=problem.spec_sha256,
                          runs=problem.runs, seed=problem.seed, method=problem.method,
                          run_key=store.key) as staged:
            staged.write_npz("trajectories.npz", **{
                k: arrays[k] for k in (*_ARRAYS, "xhat", "v", "plan_nominal", "plan_centre")
                if k in arrays})
            staged.write_json("simulation.json", validate_document("simulation", doc))
        store.clear()
    return SimulationRun(problem, design, doc, folder, arrays)


def assert_checks(design: Design) -> None:
    """A design whose reported checks failed is a negative answer (exit 1)."""
    for c in design.checks:
        if not c.ok:
            raise AssumptionError(f"{design.method}: check '{c.name}' failed: {c.detail}",
                                  check=c.name)
