"""``umpc compare``: one problem, several methods, the same disturbance samples."""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.identity import run_identity
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.artifacts.publish import artifact_set
from umpc_cli.artifacts.runs import ChunkStore, simulation_check
from umpc_cli.core.controllers.base import Controller, build_controller
from umpc_cli.core.initial_state import initial_state_data
from umpc_cli.core.problem import Problem
from umpc_cli.core.simulation.closed_loop import ClosedLoopResult
from umpc_cli.core.simulation.summary import (
    design_targets,
    summarize,
    trajectory_stage_costs,
)
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification.verdict import Verdict, comparison_verdict, simulation_verdict
from umpc_cli.distributed.chunks import Executor, InProcess
from umpc_cli.errors import (
    AssumptionError,
    BadInputError,
    NegativeResultError,
    SolverError,
    SpecError,
)
from umpc_cli.pipeline.budget import stage_progress
from umpc_cli.pipeline.stages import (
    check_initial_state,
    initial_state,
    obtain_design,
    output_dir,
    simulate_chunks,
)
from umpc_cli.report.documents import comparison_document, simulation_document
from umpc_cli.report.schemas import validate_document
from umpc_cli.spec import load_problem
from umpc_cli.spec.models import METHODS


@dataclass
class ComparisonRun:
    problem: Problem
    document: dict[str, Any]
    path: Path | None


def _domain_doc(ctrl: Controller) -> dict[str, Any] | None:
    from umpc_cli.core.controllers.output_feedback import OutputFeedbackController
    from umpc_cli.core.controllers.parametric import ParametricController
    from umpc_cli.core.verification.domain import effective_domain

    if isinstance(ctrl, OutputFeedbackController):  # the domain of x̂₀ = x₀
        ctrl = ctrl.inner
    if not isinstance(ctrl, ParametricController):
        return None
    qp = ctrl.qp
    n = ctrl.design.problem.n  # tracking: p = (x, θ_r), and θ_r enters the cost only
    note = None
    try:
        D = effective_domain(qp.G_p[:, :n], qp.G, qp.h)
    except SolverError as exc:  # e.g. tracking's Ω_λ: facets 1e-8 apart, a polygon of slivers
        if "polygon" not in str(exc):
            raise
        D = effective_domain(qp.G_p[:, :n], qp.G, qp.h, polygon=False)
        note = f"polygon not drawn ({exc}); the support values are exact"
    doc: dict[str, Any] = {"support": {"directions": D.directions, "values": D.support}}
    if note is not None:
        doc["note"] = note
    if D.vertices is not None:
        doc["vertices"] = D.vertices
        doc["area"] = D.area
    return doc


def _x0_doc(spec: Path, base: Problem, start: Any) -> Any:  # noqa: ANN401
    """The shared x₀ for comparison.json: a point, or the spec's law as written."""
    if start is base.initial_state and start is not None:
        from umpc_cli.spec import load_document
        from umpc_cli.spec.inputs import initial_state_law

        return initial_state_law(load_document(spec).doc.data, start)
    return initial_state_data(start)


def refused(reason: str, entry: dict[str, Any] | None = None) -> dict[str, Any]:
    """A method compare could not run on this problem: ``status: refused`` and why (its
    design refused, a failed check, x₀ outside its domain, a field it does not use)."""
    return {"qp_size": None, "domain": None, **(entry or {}), "status": "refused",
            "reason": reason, "note": reason, "mean_cost_per_step": None,
            "solve_time_s": None}


def _run_verdict(design: Design, arrays: dict[str, np.ndarray], fallbacks: int,
                 start: Any) -> Verdict:  # noqa: ANN401
    """The verdict ``umpc simulate`` would give these runs (rules 1–7 of
    :mod:`umpc_cli.core.verification.verdict`): a method whose runs break a claim failed."""
    z = None if np.isnan(arrays["z"]).all() else arrays["z"]
    res = ClosedLoopResult(arrays["x"], arrays["u"], arrays["w"], z, arrays["status"],
                           arrays["value"], arrays["solve_time_s"], fallbacks,
                           xhat=arrays.get("xhat"), v=arrays.get("v"))
    summary = summarize(design, res, seed=design.problem.seed, x0=start)
    doc = simulation_document(design, summary, {})
    return simulation_verdict(doc, [c.as_dict() for c in design.checks])


COMPARE_CHUNK = 1000
"""Runs per chunk of each method's simulation (chunk files under ``DIR/.chunks/compare-*``)."""


def run_comparison(spec: Path, out: Path | None, *, methods: list[str], runs: int | None,
                   steps: int | None, seed: int | None, x0: list[float] | None,
                   progress=None, executor: Executor | None = None,  # noqa: ANN001
                   write: bool = True, notice=None,  # noqa: ANN001
                   redesign: bool = False, reference: str | None = None) -> ComparisonRun:
    """``umpc compare``: the same problem and disturbance samples under several methods;
    chunks run on ``executor`` (default in-process). ``write=False`` (``umpc.compare``
    without ``out``): the same document, nothing written, no chunks kept (``path`` None).
    Each method's design kept in the folder is reused unless ``redesign``
    (:func:`~umpc_cli.pipeline.stages.obtain_design`)."""
    progress = stage_progress(progress)  # each loop a stage of the budget
    executor = executor if executor is not None else InProcess()
    base = load_problem(spec, runs=runs, steps=steps, seed=seed)
    start = np.asarray(x0, dtype=float) if x0 is not None else initial_state(base)
    if isinstance(start, np.ndarray) and start.size != base.n:
        raise BadInputError(f"--x0: expected {base.n} numbers, got {start.size}")
    if isinstance(start, np.ndarray) and not np.all(np.isfinite(start)):
        raise BadInputError(f"--x0: expected finite numbers, got {start.tolist()}")
    unknown = [m for m in methods if m not in METHODS]
    if unknown:  # a bad option, not a refusal: checked before any work
        load_problem(spec, method=unknown[0])
    result: dict[str, dict[str, Any]] = {}
    problems: dict[str, Problem] = {}
    for name in methods:  # refusals that need no computation (unused fields, steps)
        try:
            problems[name] = load_problem(spec, method=name, runs=runs, steps=steps, seed=seed,
                                          reference=reference)
        except SpecError as exc:
            result[name] = refused("; ".join(f"{i.path}: {i.message}" for i in exc.issues))
        except BadInputError as exc:
            result[name] = refused(exc.message)
    x0_doc = _x0_doc(spec, base, start)
    folder = output_dir(out, base) if write else None
    stores: list[ChunkStore] = []
    with folder_lock(folder) if folder is not None else nullcontext(), \
            progress("comparing methods", len(methods) * base.runs) as advance:
        for name, problem in problems.items():
            entry: dict[str, Any] | None = None  # what is known when a refusal comes
            try:
                design = obtain_design(problem, folder, redesign=redesign, notice=notice)
                failed = next((c for c in design.checks if not c.ok), None)
                if failed is not None:
                    raise AssumptionError(f"check '{failed.name}' failed: {failed.detail}",
                                          check=failed.name)
                ctrl = build_controller(design)
                entry = {"qp_size": dict(design.qp_size), "domain": _domain_doc(ctrl)}
                check_initial_state(design, start, ctrl)
            except (BadInputError, NegativeResultError) as exc:
                advance(base.runs)
                result[name] = refused(exc.message, entry)
                continue
            store = None if folder is None else ChunkStore(folder, "compare", run_identity(
                "compare", problem, design, seed=problem.seed, runs=problem.runs,
                steps=problem.steps, x0=x0_doc), runs=problem.runs, chunk=COMPARE_CHUNK,
                check=simulation_check(problem.steps, problem.n, problem.m))
            if store is not None:
                stores.append(store)  # Ctrl-C keeps each method's finished chunks: resume
            arrays, fallbacks, _ = simulate_chunks(
                design, start, runs=problem.runs, steps=problem.steps, seed=problem.seed,
                disturbance=None, store=store, chunk=COMPARE_CHUNK, advance=advance,
                controller=ctrl, executor=executor)
            ok = arrays["status"] == SolveStatus.OPTIMAL.code
            count = ok.sum(axis=0)
            total = np.where(ok, arrays["value"], 0.0).sum(axis=0)
            mean = [float(t / c) if c else None for t, c in zip(total, count, strict=True)]
            t = arrays["solve_time_s"].ravel()
            ell = trajectory_stage_costs(  # runs × steps, from the target under a reference
                base, arrays["x"], arrays["u"], design_targets(design, arrays["u"].shape[1]))
            verdict = _run_verdict(design, arrays, fallbacks, start)
            entry.update({"status": "ok" if verdict.ok else "failed",
                          "reason": "" if verdict.ok else "; ".join(
                              f"{c.claim}: {c.detail}" for c in verdict.reasons),
                          "mean_cost_per_step": mean,
                          "closed_loop_cost": {"mean": float(ell.sum(axis=1).mean()),
                                               "per_step": ell.mean(axis=0).tolist()},
                          "solve_time_s": {"median": float(np.median(t)),
                                           "p95": float(np.percentile(t, 95))},
                          "fallbacks": fallbacks,
                          "infeasible_steps": int((~ok).sum())})
            result[name] = entry
        result = {name: result[name] for name in methods}  # in --methods order
        doc = comparison_document(base, result, {"runs": base.runs, "steps": base.steps,
                                                 "seed": base.seed, "x0": x0_doc,
                                                 "workers": executor.workers})
        doc["verdict"] = comparison_verdict(result).as_dict()
        doc = validate_document("comparison", doc)
        path = None if folder is None else write_comparison(folder, doc)
        for store in stores:
            store.clear()
    return ComparisonRun(base, doc, path)


def write_comparison(folder: Path, doc: dict[str, Any]) -> Path:
    """``folder/comparison.json`` as a complete artifact set (with its manifest entry)."""
    with artifact_set(folder, "compare", spec_sha256=doc["spec_sha256"], runs=doc["runs"],
                      seed=doc["seed"], methods=list(doc["methods"])) as staged:
        return staged.write_json("comparison.json", doc)
