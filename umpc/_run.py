"""``umpc.simulate``, ``umpc.verify_mwps`` and ``umpc.report``: the closed loop, the
mission-wide certificate and the HTML report, as the commands of the same names compute
them (same seeds, same artifacts)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from umpc._context import OnStage, running
from umpc._design import Design
from umpc._design import design as _design
from umpc._guard import public, public_class
from umpc._spec import Spec, load_spec_for
from umpc_cli.artifacts.atomic import to_jsonable
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.artifacts.publish import artifact_set
from umpc_cli.artifacts.runs import check_run_size
from umpc_cli.core.initial_state import GivenStates, InitialState
from umpc_cli.core.simulation.closed_loop import ClosedLoopResult
from umpc_cli.core.simulation.plant import PlantFunction, UserPlant
from umpc_cli.core.simulation.summary import summarize
from umpc_cli.core.verification import mwps, sequential
from umpc_cli.core.verification.verdict import certificate_verdict, simulation_verdict
from umpc_cli.distributed.chunks import Executor, run_chunks
from umpc_cli.distributed.tasks import MissionChunks
from umpc_cli.errors import BadInputError
from umpc_cli.pipeline.budget import Progress, stage_progress
from umpc_cli.pipeline.certify import (
    CERTIFY_CHUNK,
    DEFAULT_MAX_MISSIONS,
    certifies,
    conditional_guarantee,
    design_target,
    method_guarantee,
    run_certificate,
)
from umpc_cli.pipeline.stages import (
    assert_checks,
    check_initial_state,
    output_dir,
    require_initial_law,
    run_simulation,
    select_policy,
    simulate_chunks,
)
from umpc_cli.report.documents import certificate_document, simulation_document
from umpc_cli.report.schemas import validate_document
from umpc_cli.spec.inputs import initial_state_law
from umpc_cli.spec.to_problem import override_distribution

CHUNK = 1000
"""Runs per batch (as ``umpc simulate``): results do not depend on it."""


@public_class
@dataclass(frozen=True, eq=False)
class Simulation:
    """Closed-loop Monte Carlo: ``x`` (runs × (steps+1) × n, ``x[:, 0] = x₀``), ``u``
    (runs × steps × m), ``w`` (runs × steps × n), ``z`` (nominal states, or ``None``),
    ``status`` (runs × steps, codes with the legend in ``summary["solver"]``), ``value``
    (online optimal values), ``summary``: the ``simulation.json`` document, ``path``: where
    it was written (else ``None``), ``design``: the :class:`Design` that ran; with output
    feedback ``xhat`` (the estimates, like x) and ``v`` (the measurement noise)."""

    x: np.ndarray
    u: np.ndarray
    w: np.ndarray
    z: np.ndarray | None
    status: np.ndarray
    value: np.ndarray
    summary: dict[str, Any] = field(repr=False)
    path: Path | None = None
    design: Design | None = field(default=None, repr=False)
    xhat: np.ndarray | None = field(default=None, repr=False)  # output feedback: estimates
    v: np.ndarray | None = field(default=None, repr=False)  # output feedback: noise of y

    @property
    def verdict(self) -> dict[str, Any]:
        """The run's verdict, ``{ok, reasons: [{claim, detail}], notes, cases}``: ok only
        when every claim and every assumption behind it held (``umpc simulate``'s exit 0)."""
        return self.summary["verdict"]

    def save(self, folder: str | Path) -> Path:
        """Write ``folder/simulation.json`` and ``folder/trajectories.npz``; returns the
        JSON's path."""
        arrays = {"x": self.x, "u": self.u, "w": self.w, "status": self.status,
                  "value": self.value}
        if self.z is not None:
            arrays["z"] = self.z
        s = self.summary
        with folder_lock(folder), artifact_set(
                folder, "simulate", spec_sha256=s.get("spec_sha256"), runs=s.get("runs"),
                seed=s.get("seed"), method=s.get("method")) as staged:
            staged.write_npz("trajectories.npz", **arrays)
            return staged.write_json("simulation.json", s)


class Certificate(dict):
    """The ``certificate.json`` document of :func:`verify_mwps` (a ``dict``), with
    ``verdict``, ``certified``, ``path`` (where it was written, else ``None``) and
    ``design`` (the :class:`Design` it certifies)."""

    def __init__(self, document: dict[str, Any], path: Path | None = None,
                 design: Design | None = None) -> None:
        super().__init__(document)
        self.path = path
        self.design = design

    @property
    def verdict(self) -> dict[str, Any]:
        """``{ok, reasons, notes, cases}``: ok only when the certificate holds and every
        assumption behind it held (``umpc verify-mwps``'s exit 0)."""
        return self["verdict"]

    @property
    def certified(self) -> bool:
        """Whether the lower confidence bound clears the threshold."""
        return bool(self["certified"])

    def save(self, folder: str | Path) -> Path:
        """Write ``folder/certificate.json`` as a complete artifact set; returns its path."""
        with folder_lock(folder), artifact_set(
                folder, "verify-mwps", spec_sha256=self.get("spec_sha256"),
                runs=self.get("missions"), seed=self.get("seed"),
                method=self.get("method")) as staged:
            return staged.write_json("certificate.json", dict(self))


def _x0(design: Design, x0: np.ndarray | None, runs: int | None = None
        ) -> np.ndarray | InitialState:
    """The x₀ of the runs: ``x0`` (one state (n,), or one per run (runs, n)), else the
    spec's ``simulation.x0`` (a point, or a law each run draws from)."""
    p = design.core.problem
    if x0 is None:
        if p.initial_state is not None:
            return p.initial_state
        if p.x0 is None:
            raise BadInputError("x0: not given and simulation.x0 is not set in the spec")
        return np.asarray(p.x0, dtype=float)
    n = p.plant.n  # x₀ in x (a rate design starts from ξ₀ = (x₀, u_prev))
    want = f"{n} finite numbers" + (f" or a ({runs}, {n}) array" if runs is not None else "")
    try:
        raw = np.asarray(x0)
    except ValueError:  # ragged lists
        raise BadInputError(f"x0: expected {want}, got a ragged sequence") from None
    if raw.dtype.kind not in "iuf":  # complex, strings, objects (a mapping, a law)
        what = "complex numbers (x0 must be real)" if raw.dtype.kind == "c" else \
            f"a {type(x0).__name__}" + (" (a law of x0 goes in the spec's simulation.x0)"
                                        if isinstance(x0, dict) else "")
        raise BadInputError(f"x0: expected {want}, got {what}")
    x = raw.astype(float)
    if x.ndim == 2 and x.shape[1] == n and runs is not None:
        if x.shape[0] != runs:
            raise BadInputError(f"x0: one initial state per run needs a finite ({runs}, {n}) "
                                f"array, got shape {x.shape}")
        if not np.all(np.isfinite(x)):
            bad = int(np.flatnonzero(~np.isfinite(x).all(axis=1))[0])
            raise BadInputError(f"x0: row {bad} is not finite ({x[bad].tolist()}); one "
                                f"initial state per run needs a finite ({runs}, {n}) array")
        return GivenStates(x.copy())
    if x.shape != (n,):
        raise BadInputError(f"x0: expected {want}, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise BadInputError(f"x0: {x.tolist()} is not finite; expected {want}")
    return x


def _probability(value: object) -> bool:
    """A real number strictly between 0 and 1 (not a bool, a string or NaN)."""
    return isinstance(value, int | float | np.integer | np.floating) and \
        not isinstance(value, bool) and 0.0 < float(value) < 1.0


def _count(value: int | None, default: int, name: str, minimum: int = 1) -> int:
    v = default if value is None else value
    if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < minimum:
        raise BadInputError(f"{name}: expected an integer ≥ {minimum}, got {v!r}")
    return int(v)


def _route(call: str, design: Design | Spec | str | Path, method: str | None,
           policy: str | None, out: str | Path | bool | None
           ) -> tuple[bool, Path | None, str | Path | None]:
    """``(write, folder, spec file)`` of a long call on ``design``: the call is the command
    (its pipeline, its folder) when it writes and the spec comes from a file; ``folder`` is
    ``None`` for the CLI's default ``./umpc-out/<spec name>/`` (``out=True``)."""
    write = out is not None and out is not False
    folder = None if out is True or not write else Path(out)  # type: ignore[arg-type]
    if isinstance(design, Design):
        if method is not None or policy is not None:
            raise BadInputError("method and policy go with a spec; a Design has its own "
                                "method (umpc.design(spec, method=...))")
        return write, folder, None
    file = design if isinstance(design, str | Path) else design.path \
        if isinstance(design, Spec) else None
    if file is None and not isinstance(design, Spec):
        raise BadInputError(f"{call}: expected a Design, a Spec or a spec path, got "
                            f"{type(design).__name__}")
    return write, folder, file


USER_PLANT_NOTE = (
    "the runs simulated a plant of the user's own (plant=...), not the model x⁺ = Ax + Bu + "
    "w the design was made for: every guarantee and check of the design is for the linear "
    "model only; the rates, offsets and counts here are this plant's, measured, not "
    "guaranteed")
"""``simulation.json``'s ``plant_guarantee`` (and the certificate's) with a user plant."""


def _user_plant(plant: PlantFunction | None, vectorized: bool, workers: int | None,
                scheduler: str | None) -> UserPlant | None:
    """The user's plant callable, checked: callable, and run in-process (user code is not
    shipped to Dask workers)."""
    if plant is None:
        if vectorized:
            raise BadInputError("plant_vectorized goes with plant=")
        return None
    if not callable(plant):
        raise BadInputError(f"plant: expected a callable plant(x, u, w, k) -> x_next, got "
                            f"{type(plant).__name__}")
    if not isinstance(vectorized, bool):
        raise BadInputError(f"plant_vectorized: expected True or False, got {vectorized!r}")
    if workers is not None or scheduler is not None:
        raise BadInputError("plant: a plant callable runs in-process (user code is not "
                            "shipped to Dask workers); drop workers/scheduler")
    return UserPlant(plant, vectorized)


def _in_memory(reference: str | None, redesign: bool) -> None:
    """Refuse the command-only options of a call that runs in memory."""
    if reference is not None or redesign:
        raise BadInputError("reference and redesign go with a spec file and out= (the "
                            "command's pipeline); a setpoint otherwise goes in the spec")


@public
def simulate(design: Design | Spec | str | Path, runs: int | None = None,
             steps: int | None = None, seed: int | None = None, *,
             x0: np.ndarray | None = None, disturbance: str | None = None,
             method: str | None = None, policy: str | None = None,
             out: str | Path | bool | None = None, workers: int | None = None,
             scheduler: str | None = None, time_limit: float | None = None,
             on_stage: OnStage | None = None, progress: Progress | None = None,
             notice: Callable[[str], None] | None = None, redesign: bool = False,
             reference: str | None = None, plant: PlantFunction | None = None,
             plant_vectorized: bool = False) -> Simulation:
    """``runs`` closed-loop runs of ``steps`` steps from ``x0`` (defaults: the spec's
    ``simulation`` section), run i drawing w from ``SeedSequence(seed, spawn_key=(i, 0))``
    (and, when ``simulation.x0`` is a law, its x₀ from ``(i, 2)``). ``x0`` may be one state
    (n,) or one per run (runs, n), which makes ``runs`` its rows unless given; a (runs, n)
    array is checked at every row:
    the same numbers as ``umpc simulate`` with the same options. ``disturbance`` draws w
    another way (``"vertices"``: from the vertices of the bounded set, the worst case).

    ``design`` may also be a spec (a path or :class:`Spec`): it is designed first, under
    ``method`` if given (and, for mwcc-dp, runs the policy ``policy``). With a spec file and
    ``out``, the call is ``umpc simulate SPEC -o OUT``: its pipeline, its
    ``simulation.json`` and ``trajectories.npz`` in ``out`` (``True``:
    ``./umpc-out/<spec name>/``), its finished chunks kept there so an interrupted call
    resumes (``x0`` is then the spec's), the design an earlier command kept there reused
    unless ``redesign``, and ``reference`` (``--reference R|STEP:R;...``) overriding the
    spec's setpoint schedule. Otherwise ``out`` writes the result as
    :meth:`Simulation.save` does. ``workers``, ``scheduler``, ``time_limit``, ``on_stage``,
    ``progress`` and ``notice``: as for every long call (``docs/api.md``, "Long calls").

    ``plant``: a plant of the user's own, ``plant(x, u, w, k) -> x_next`` called per run
    and step (x (n,), u (m,), w (n,) the drawn disturbance, k the step), or with
    ``plant_vectorized=True`` once per step for all runs (X (R, n), U (R, m), W (R, n) →
    (R, n)), in place of the model ``A x + B u + w``: the same statistics, the design's
    claims checked on this plant's trajectories, ``plant: "user"`` in the summary (its
    guarantees are for the model only). A plant runs in-process, its runs are not
    resumable chunks (with a spec file and ``out`` the result is written as
    :meth:`Simulation.save` does).

    Raises
    ------
    umpc.errors.InfeasibleStateError
        ``x0`` is outside the feasible set of the online problem.
    umpc.errors.PlantError
        ``plant`` raised, or returned a next state of the wrong shape or not finite.
    umpc.errors.BadInputError
        A bad option.
    """
    write, folder, file = _route("simulate", design, method, policy, out)
    user = _user_plant(plant, plant_vectorized, workers, scheduler)
    if write and file is not None and user is None:  # the command
        if x0 is not None:
            raise BadInputError("x0: with a spec file and out, the runs start from the "
                                "spec's simulation.x0 (as umpc simulate does)")
        with running(time_limit, on_stage, workers, scheduler) as executor:
            run = run_simulation(Path(file), folder, method=method, runs=runs, steps=steps,
                                 seed=seed, disturbance=disturbance, policy=policy,
                                 progress=progress, executor=executor, notice=notice,
                                 redesign=redesign, reference=reference)
        spec = design if isinstance(design, Spec) else load_spec_for(file, method)
        a = run.arrays
        return Simulation(a["x"], a["u"], a["w"],
                          None if np.isnan(a["z"]).all() else a["z"], a["status"],
                          a["value"], to_jsonable(run.document),
                          run.out / "simulation.json", Design(run.design, spec))
    _in_memory(reference, redesign)
    with running(time_limit, on_stage, workers, scheduler) as executor:
        if not isinstance(design, Design):
            design = _design(design, method)
            select_policy(design.core, policy)
        sim = _simulate(design, runs, steps, seed, x0, disturbance, executor, progress,
                        user)
    if write:
        sim = replace(sim, path=sim.save(output_dir(folder, design.core.problem)))
    return sim


def _simulate(design: Design, runs: int | None, steps: int | None, seed: int | None,
              x0: np.ndarray | None, disturbance: str | None, executor: Executor,
              progress: Progress | None, plant: UserPlant | None = None) -> Simulation:
    """The runs of :func:`simulate` from a design."""
    p = design.core.problem
    if runs is None and x0 is not None and isinstance(x0, np.ndarray | list | tuple):
        try:
            given = np.shape(x0)
        except ValueError:  # ragged: _x0 says so
            given = ()
        if len(given) == 2 and given[0] >= 1:  # one x₀ per run: as many runs
            runs = int(given[0])
    runs = _count(runs, p.runs, "runs")
    steps = _count(steps, p.steps, "steps")
    seed = _count(seed, p.seed, "seed", 0)
    check_run_size("umpc.simulate", runs, steps, p.n, p.m, "lower runs or steps")  # as the CLI
    x = _x0(design, x0, runs)
    w = p.plant  # the law of the plant's w (a lifted design's is that of ξ or x̂)
    dist = None if disturbance is None else override_distribution(disturbance, w.distribution,
                                                                  w.W)
    t0 = time.perf_counter()
    ctrl = check_initial_state(design.core, x)
    with stage_progress(progress)("simulating runs", runs) as advance:
        arrays, fallbacks, stats = simulate_chunks(design.core, x, runs=runs, steps=steps,
                                                   seed=seed, disturbance=dist, store=None,
                                                   chunk=CHUNK, controller=ctrl,
                                                   advance=advance, executor=executor,
                                                   plant=plant)
    z = None if np.isnan(arrays["z"]).all() else arrays["z"]
    res = ClosedLoopResult(arrays["x"], arrays["u"], arrays["w"], z, arrays["status"],
                           arrays["value"], arrays["solve_time_s"], fallbacks,
                           xhat=arrays.get("xhat"), v=arrays.get("v"))
    summary = summarize(design.core, res, seed=seed, x0=x, controller_stats=stats,
                        user_plant=plant is not None)
    doc = simulation_document(design.core, summary,
                              {"simulation": time.perf_counter() - t0,
                               "design": float(design.core.timings_s.get("total", 0.0))})
    if x is p.initial_state:  # the law as written (samples: file, rows)
        doc["x0"] = initial_state_law(design.spec.data, p.initial_state)
    if disturbance is not None and doc.get("disturbance_outside") is not None:
        doc["disturbance_outside"]["source"] = f"disturbance={disturbance!r}"  # as asked
    if plant is not None:
        doc["plant"], doc["plant_guarantee"] = "user", USER_PLANT_NOTE
    doc["verdict"] = simulation_verdict(doc, [c.as_dict() for c in design.core.checks]
                                        ).as_dict()
    doc = to_jsonable(validate_document("simulation", doc))
    return Simulation(res.x, res.u, res.w, res.z, res.status, res.value, doc, None, design,
                      res.xhat, res.v)


@public
def verify_mwps(design: Design | Spec | str | Path, missions: int | str | None = None,
                confidence: float = 0.99, threshold: float | None = None, *,
                length: int | None = None, seed: int | None = None,
                max_missions: int | None = None, method: str | None = None,
                policy: str | None = None, out: str | Path | bool | None = None,
                workers: int | None = None, scheduler: str | None = None,
                time_limit: float | None = None, on_stage: OnStage | None = None,
                progress: Progress | None = None,
                notice: Callable[[str], None] | None = None, redesign: bool = False,
                reference: str | None = None, plant: PlantFunction | None = None,
                plant_vectorized: bool = False) -> Certificate:
    """The mission-wide probability of safety of ``design``'s closed loop, certified at
    ``confidence`` against ``threshold`` (default: the design's MWPS target, S or 1 − risk),
    over missions of ``length`` steps from the spec's x₀, mission i drawing from
    ``SeedSequence(seed, spawn_key=(i, ·))``: the same certificate as ``umpc verify-mwps``
    with the same options. Returns the ``certificate.json`` document; a certificate that does
    not hold is a result (``certified: False``, ``decision`` "refuted" or "undecided"), not
    an exception.

    * ``missions=N`` (default: the spec's ``simulation.runs``): N missions, fixed before
      any is run, and the exact one-sided Clopper–Pearson bounds (``procedure``
      ``"clopper-pearson"``).
    * ``missions="auto"``: the anytime-valid sequential certificate of ``--missions auto``
      (Robbins' beta-binomial mixture confidence sequence, ``procedure``
      ``"beta-binomial-mixture-cs"``), checked after every chunk of missions, stopping as
      soon as the lower bound clears the threshold (``decision`` "certified") or the upper
      bound falls below it ("refuted"), or when ``max_missions`` (default 1,000,000) are
      spent ("undecided"). Its error guarantee holds whatever the stopping time.

    ``decision``, ``procedure``, ``lower_bound``, ``upper_bound`` and ``guarantee`` are as
    in ``certificate.json``; ``sequential`` (auto only) gives the prior, the checks made
    and the missions per check.

    ``design`` may also be a spec (a path or :class:`Spec`), designed first under
    ``method`` (mwcc-dp: running ``policy``). With a spec file and ``out``, the call is
    ``umpc verify-mwps SPEC -o OUT``: its pipeline and its ``certificate.json`` in ``out``
    (``True``: ``./umpc-out/<spec name>/``), finished chunks of missions kept there so an
    interrupted call resumes, the design an earlier command kept there reused unless
    ``redesign``, ``reference`` (``--reference``) overriding the setpoint. Otherwise
    ``out`` writes the certificate as :meth:`Certificate.save` does. ``workers``,
    ``scheduler``, ``time_limit``, ``on_stage``, ``progress`` and ``notice``: as for every
    long call (``docs/api.md``, "Long calls").

    ``plant``, ``plant_vectorized``: the missions run a plant of the user's own, as for
    :func:`simulate`; the certificate is then this plant's empirical one (``plant:
    "user"``; the method's a-priori guarantee is for the model only).

    Raises
    ------
    umpc.errors.AssumptionError
        The design's checks failed, or the missions are not independent.
    umpc.errors.PlantError
        ``plant`` raised, or returned a next state of the wrong shape or not finite.
    umpc.errors.BadInputError
        No safe set (``constraints.state``), no threshold, or a bad option.
    """
    write, folder, file = _route("verify_mwps", design, method, policy, out)
    user = _user_plant(plant, plant_vectorized, workers, scheduler)
    if write and file is not None and user is None:  # the command
        with running(time_limit, on_stage, workers, scheduler) as executor:
            run = run_certificate(Path(file), folder, missions=missions,
                                  confidence=confidence, threshold=threshold, seed=seed,
                                  method=method, length=length, policy=policy,
                                  max_missions=max_missions, progress=progress,
                                  executor=executor, notice=notice, redesign=redesign,
                                  reference=reference)
        spec = design if isinstance(design, Spec) else load_spec_for(file, method)
        return Certificate(to_jsonable(run.document), run.path, Design(run.design, spec))
    _in_memory(reference, redesign)
    with running(time_limit, on_stage, workers, scheduler) as executor:
        if not isinstance(design, Design):
            design = _design(design, method)
            select_policy(design.core, policy)
        cert = _verify(design, missions, confidence, threshold, length, seed, max_missions,
                       executor, progress, user)
    if write:
        cert.path = cert.save(output_dir(folder, design.core.problem))
    return cert


def _verify(design: Design, missions: int | str | None, confidence: float,
            threshold: float | None, length: int | None, seed: int | None,
            max_missions: int | None, executor: Executor, progress: Progress | None,
            plant: UserPlant | None = None) -> Certificate:
    """The certificate of :func:`verify_mwps` for a design."""
    p = design.core.problem
    if not _probability(confidence):
        raise BadInputError(f"confidence must lie in (0, 1), got {confidence!r}")
    if threshold is not None and not _probability(threshold):
        raise BadInputError(f"threshold must lie in (0, 1), got {threshold!r}")
    auto = isinstance(missions, str)
    if auto and missions != "auto":
        raise BadInputError(f"missions: expected an integer or 'auto', got {missions!r}")
    if auto:
        count = _count(max_missions, DEFAULT_MAX_MISSIONS, "max_missions")
    else:
        if max_missions is not None:
            raise BadInputError("max_missions goes with missions='auto'")
        count = _count(missions, p.runs, "missions")
    assert_checks(design.core)
    if p.X is None:
        raise BadInputError("verify_mwps needs a safe set: constraints.state")
    seed = _count(seed, p.seed, "seed", 0)
    mission = p.options.get("mission") or {}
    length = _count(length, int(mission.get("length") or p.steps), "length")
    check_run_size("umpc.verify_mwps", CERTIFY_CHUNK, length, p.n, p.m,  # a chunk at a time
                   "shorten the mission (length)")
    target, source = design_target(design.core, p)
    thr = threshold if threshold is not None else target
    if thr is None:
        raise BadInputError("threshold is required: this method states no MWPS target")
    x = _x0(design, None)
    require_initial_law(design.core)  # a law: supp x₀ ⊆ 𝕏 and feasible on it
    check_initial_state(design.core, x)
    parts: list[mwps.MissionCounts] = []
    extra: dict[str, Any] = {}
    if auto:
        state = sequential.start(float(thr), confidence, count)
        size = sequential.check_size(float(thr), largest=CERTIFY_CHUNK)

        def stop(i: int, arrays: dict[str, np.ndarray]) -> bool:
            nonlocal state
            state = sequential.update(state, parts[-1].successes, parts[-1].missions)
            return state.done

        work = MissionChunks(design.core, x, count, length, seed, size, p.X, plant)
        with stage_progress(progress)("missions", count) as advance:
            run_chunks(work, executor=executor, store=None, stop=stop,
                       on_chunk=lambda i, arrays: _take(parts, arrays, size, advance))
        counts = mwps.combine(parts)
        mwps.require_independent(counts)
        cert = mwps.sequential_certificate(state)
        extra["sequential"] = {k: v for k, v in state.as_dict().items()
                               if k in ("prior", "checks", "max_missions")} | {
            "missions_per_check": size}
    else:
        work = MissionChunks(design.core, x, count, length, seed, CHUNK, p.X, plant)
        with stage_progress(progress)("missions", count) as advance:
            run_chunks(work, executor=executor, store=None,
                       on_chunk=lambda i, arrays: _take(parts, arrays, CHUNK, advance))
        counts = mwps.combine(parts)
        cert = mwps.certify(counts, confidence, float(thr))
    cert = conditional_guarantee(cert, design.core, replace(p, seed=seed))
    if plant is not None:
        cert = replace(cert, guarantee=f"{cert.guarantee}. It is an empirical bound for the "
                       "user's plant (plant=...); the design's guarantees are for the linear "
                       "model x⁺ = Ax + Bu + w only")
        extra["plant"] = "user"
    extra = {"mission_length": length, "seed": seed,
             "threshold_source": "threshold" if threshold is not None else source,
             "stagewise": mwps.stagewise(counts, float(thr), confidence),
             "certifies": certifies(replace(p, seed=seed), design.core, design.spec.data,
                                    design.spec.folder, length),
             "method_guarantee": method_guarantee(design.core)} | extra
    doc = certificate_document(design.core, cert, extra)
    doc["verdict"] = certificate_verdict(doc, [c.as_dict() for c in design.core.checks]
                                         ).as_dict()
    return Certificate(to_jsonable(validate_document("certificate", doc)), None, design)


def _take(parts: list[mwps.MissionCounts], arrays: dict[str, np.ndarray], size: int,
          advance: Callable[[int], None]) -> None:
    parts.append(MissionChunks.counts(arrays, size))
    advance(parts[-1].missions)


@public
def report(folder: str | Path) -> Path:
    """Write ``folder/report.html`` from the artifacts in ``folder``; returns its path."""
    from umpc_cli.report.html import build_report  # matplotlib: only a report loads it

    return build_report(folder).path
