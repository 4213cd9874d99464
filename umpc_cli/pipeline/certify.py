"""``umpc verify-mwps``: mission-wide probability of safety: exact fixed-n bounds, or an
anytime-valid sequential certificate (``--missions auto``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.identity import run_identity
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.artifacts.publish import artifact_set
from umpc_cli.artifacts.runs import ChunkStore, check_run_size, mission_check
from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification import mwps, sequential
from umpc_cli.core.verification.verdict import certificate_verdict
from umpc_cli.distributed.chunks import Executor, InProcess, run_chunks
from umpc_cli.distributed.tasks import MissionChunks
from umpc_cli.errors import BadInputError
from umpc_cli.pipeline.budget import stage_progress
from umpc_cli.pipeline.stages import (
    assert_checks,
    check_initial_state,
    initial_state,
    obtain_design,
    output_dir,
    require_initial_law,
    select_policy,
)
from umpc_cli.report.documents import certificate_document
from umpc_cli.report.schemas import validate_document
from umpc_cli.spec import inputs, load_document, load_problem


@dataclass
class CertificateRun:
    problem: Problem
    design: Design
    document: dict[str, Any]
    path: Path


DEFAULT_MAX_MISSIONS = 1_000_000
"""``--max-missions`` default of ``--missions auto``."""

CERTIFY_CHUNK = 2000
"""Missions per chunk of ``verify-mwps`` (and the largest check of ``--missions auto``, so
``umpc.verify_mwps(missions="auto")`` checks after the same missions)."""


def design_target(design: Design, problem: Problem) -> tuple[float | None, str]:
    """The default threshold: the MWPS the design is built for, and where it comes from.

    smpc-mwps: S = S₀·Πγ_k (7.16); mwcc-dp: 1 − controller.mission.risk. Other methods
    state no MWPS target (``--threshold`` is then required).
    """
    if "S" in design.info:
        return float(design.info["S"]), "design target S = S0·Πγ_k"
    risk = (problem.options.get("mission") or {}).get("risk")
    if risk is not None:
        return 1.0 - float(risk), "design target 1 − controller.mission.risk"
    return None, ""


def method_guarantee(design: Design) -> dict[str, Any] | None:
    """The method's a-priori MWPS guarantee, as what it is (a statement about the design,
    not the empirical certificate): smpc-mwps's S over the scenario draws at 1 − β."""
    g = design.info.get("mwps_guarantee")
    if g is not None:
        return dict(g)
    if "S" in design.info:
        g = scenario_guarantee(float(design.info["S"]), float(design.info.get("beta", 0.0)),
                               str(design.info.get("pools", "fixed")))
        rows = design.info.get("stage_rows")
        if rows:  # input, mixed and output rows of (7.26): what holds for them, and how
            g["statement"] += f"; {rows['statement']}"
            g["stage_rows"] = list(rows["labels"])
        tracking = design.info.get("tracking")
        if tracking:  # a fixed setpoint per mission: what it changes (the cost) and not
            g["statement"] += f". {tracking['statement']}"
        return g
    return None


def scenario_guarantee(S: float, beta: float, pools: str) -> dict[str, Any]:
    """smpc-mwps's a-priori statement, true as written for each ``pools`` mode.

    Corollary 7.1 applies the scenario theorem at every step to N_k samples drawn afresh
    for the problem at hand. ``per-mission`` draws them so (each mission its own), and
    ``shared`` leaves each mission's law unchanged (missions of a group are dependent, which
    matters for certificates, not for this per-mission statement). ``fixed`` reuses one pool
    drawn from the design seed at every state the closed loop visits: the states depend on
    the pool, the scenario theorem is stated for a fixed problem, so the statement is not
    proved for it and the Monte Carlo certificate (conditional on the pool) is the
    guarantee."""
    if pools == "fixed":
        return {"mwps": S, "confidence": None, "pools": pools, "applies": False,
                "statement": f"none a priori: S = S0·Πγ_k = {S:.6g} is the design target, but "
                             "the scenario guarantee (7.16, Corollary 7.1) does not apply to "
                             "pools: fixed, where one sample pool drawn from the design seed "
                             "is reused at every state the closed loop visits (the theorem "
                             "is stated for samples drawn afresh for a fixed problem); the "
                             "Monte Carlo certificate, conditional on the pool, is the "
                             "guarantee (pools: per-mission has the a-priori statement)"}
    return {"mwps": S, "confidence": 1.0 - beta, "pools": pools, "applies": True,
            "statement": f"MWPS ≥ S = S0·Πγ_k = {S:.6g} (7.16, Corollary 7.1) with probability "
                         f"≥ 1 − β = {1.0 - beta:.10g} over the scenario samples each "
                         f"mission's controller draws afresh (pools: {pools}), if every "
                         "assumption of the method holds"}


def conditional_guarantee(cert: mwps.Certificate, design: Design, problem: Problem
                          ) -> mwps.Certificate:
    """The certificate's ``guarantee`` with its own sentence on what it is conditional on,
    where the controller is a function of the design seed (smpc-mwps with fixed pools)."""
    if design.info.get("pools") != "fixed":
        return cert
    from dataclasses import replace

    return replace(cert, guarantee=(
        f"{cert.guarantee}. It is conditional on the design seed {problem.seed} and the "
        f"sample pools drawn from it (pool seed {problem.seed}): it certifies this "
        "controller, and another seed is another controller"))


def certifies(problem: Problem, design: Design, data: dict[str, Any], folder: Path,
              length: int) -> dict[str, Any]:
    """The probability space the certificate is about, in data (contract ``certifies``):
    ``data``/``folder`` are the spec's plain mapping and the folder its files are in."""
    pools = design.info.get("pools")
    out: dict[str, Any] = {
        "method": design.method, "design_seed": problem.seed,
        "x0": inputs.initial_state_law(data, problem.initial_state), "length": length,
        "disturbance": inputs.disturbance_law(data),
        "inputs_sha256": inputs.input_hashes(data, folder), "mission_seed": problem.seed,
    }
    if design.data.get("policy") is not None:
        out["policy"] = design.data.get("policy")
    lift = design.problem.output_feedback
    if lift is not None:  # output feedback: the noise of y = C x + v, and the estimator's L
        out["measurement"] = dict(data.get("measurement") or {})
        out["observer"] = {"L": lift.L.tolist(), "gain": lift.gain, "x_hat_0": "x0"}
    ref = problem.reference
    if ref is not None:  # the setpoints the missions track (spec or --reference)
        out["reference"] = {"outputs": list(ref.outputs), "r": ref.r.tolist(),
                            "schedule": [{"step": k, "r": r.tolist()} for k, r in ref.schedule]}
    if pools is not None:
        out["pool_seed"] = problem.seed
        out["pools"] = pools
        if pools == "fixed":
            out["note"] = ("fixed sample pools are drawn from the seed: each seed is a "
                           "different controller, and this certificate is about this one")
    return out


def run_certificate(spec: Path, out: Path | None, *, missions: str | None, confidence: float,
                    threshold: float | None, seed: int | None, method: str | None,
                    length: int | None = None, policy: str | None = None,
                    max_missions: int | None = None, chunk: int = CERTIFY_CHUNK,
                    progress=None,  # noqa: ANN001
                    executor: Executor | None = None,
                    notice=None, redesign: bool = False,  # noqa: ANN001
                    reference: str | None = None) -> CertificateRun:
    """``umpc verify-mwps``: fixed-n Clopper–Pearson, or (``auto``) the sequential procedure;
    chunks run on ``executor`` (default in-process); the design kept in the folder is reused
    unless ``redesign`` (:func:`~umpc_cli.pipeline.stages.obtain_design`)."""
    progress = stage_progress(progress)  # each loop a stage of the budget
    executor = executor if executor is not None else InProcess()
    problem = load_problem(spec, method=method, seed=seed, reference=reference)
    loaded = load_document(spec)
    if not 0.0 < confidence < 1.0:
        raise BadInputError(f"--confidence must lie in (0, 1), got {confidence}")
    auto = missions == "auto"
    count = 0
    if not auto:
        try:
            count = int(missions) if missions is not None else problem.runs
        except ValueError:
            raise BadInputError(f"--missions: expected an integer or 'auto', got {missions!r}"
                                ) from None
        if count < 1:
            raise BadInputError("--missions must be ≥ 1")
        if max_missions is not None:
            raise BadInputError("--max-missions goes with --missions auto")
    elif max_missions is not None and max_missions < 1:
        raise BadInputError("--max-missions must be ≥ 1")
    if threshold is not None and not 0.0 < threshold < 1.0:
        raise BadInputError(f"--threshold must lie in (0, 1), got {threshold}")
    length = length or int((problem.options.get("mission") or {}).get("length") or problem.steps)
    check_run_size("verify-mwps", chunk, length, problem.n, problem.m,  # a chunk at a time
                   "shorten the mission (--length)")
    folder = output_dir(out, problem)
    design = obtain_design(problem, folder, redesign=redesign, notice=notice)
    assert_checks(design)
    select_policy(design, policy)
    if problem.X is None:
        raise BadInputError("verify-mwps needs a safe set: constraints.state")
    x0 = initial_state(problem)
    require_initial_law(design)  # a law: supp x₀ ⊆ 𝕏 and feasible on it, else exit 1
    check_initial_state(design, x0)
    target, source = design_target(design, problem)
    thr = threshold if threshold is not None else target
    if thr is None:
        raise BadInputError("--threshold is required: this method states no MWPS target")
    if threshold is not None:
        source = "--threshold"
    with folder_lock(folder):
        return _certify(design, problem, loaded, x0, folder, float(thr), source, confidence,
                        auto, count, max_missions, chunk, length, progress, executor, notice)


def _certify(design: Design, problem: Problem, loaded, x0: np.ndarray, folder: Path,  # noqa: ANN001
             thr: float, source: str, confidence: float, auto: bool, count: int,
             max_missions: int | None, chunk: int, length: int, progress,  # noqa: ANN001
             executor: Executor, notice) -> CertificateRun:  # noqa: ANN001
    """The missions and the certificate, under the output folder's lock."""
    if auto:
        state = sequential.start(float(thr), confidence, max_missions or DEFAULT_MAX_MISSIONS)
        size = sequential.check_size(float(thr), largest=chunk)

        def stop(part: mwps.MissionCounts) -> bool:
            nonlocal state
            state = sequential.update(state, part.successes, part.missions)
            return state.done

        counts, store = _missions(design, x0, state.max_missions, length, problem, size,
                                  folder, progress, executor, notice, stop=stop,
                                  key={"procedure": sequential.PROCEDURE})
        mwps.require_independent(counts)
        cert = mwps.sequential_certificate(state)
    else:
        counts, store = _missions(design, x0, count, length, problem, chunk, folder,
                                  progress, executor, notice)
        cert = mwps.certify(counts, confidence, float(thr))
    cert = conditional_guarantee(cert, design, problem)
    extra: dict[str, Any] = {
        "mission_length": length, "seed": problem.seed, "threshold_source": source,
        "stagewise": mwps.stagewise(counts, float(thr), confidence),
        "certifies": certifies(problem, design, loaded.doc.data, loaded.folder, length),
        "method_guarantee": method_guarantee(design),
        "workers": executor.workers,
        "provenance": store.provenance,
    }
    if auto:
        extra["sequential"] = {k: v for k, v in state.as_dict().items()
                               if k in ("prior", "checks", "max_missions")} | {
            "missions_per_check": size}
    doc = certificate_document(design, cert, extra)
    doc["verdict"] = certificate_verdict(doc, [c.as_dict() for c in design.checks]).as_dict()
    doc = validate_document("certificate", doc)
    with artifact_set(folder, "verify-mwps", spec_sha256=problem.spec_sha256,
                      runs=counts.missions, seed=problem.seed, method=problem.method,
                      run_key=store.key) as staged:
        path = staged.write_json("certificate.json", doc)
    store.clear()
    return CertificateRun(problem, design, doc, path)


def _missions(design: Design, x0: np.ndarray, missions: int, length: int, problem: Problem,
              chunk: int, folder: Path, progress,  # noqa: ANN001
              executor: Executor, notice=None,  # noqa: ANN001
              stop: Callable[[mwps.MissionCounts], bool] | None = None,
              key: dict[str, Any] | None = None) -> tuple[mwps.MissionCounts, ChunkStore]:
    """Missions in resumable chunks (chunk files under the output folder) on ``executor``,
    delivered in chunk order whatever order they finish in; ``stop(chunk counts)`` after each
    chunk ends the run early when it returns True (the rest is cancelled). A stored chunk is
    merged only if it checks out (:class:`~umpc_cli.artifacts.runs.ChunkStore`)."""
    store = ChunkStore(folder, "verify-mwps", run_identity(
        "verify-mwps", problem, design, seed=problem.seed, missions=missions, length=length,
        **(key or {})), runs=missions, chunk=chunk, check=mission_check(length))
    work = MissionChunks(design, x0, missions, length, problem.seed, chunk, problem.X)
    parts: list[mwps.MissionCounts] = []
    with progress("missions", missions) as advance:
        def take(i: int, arrays: dict[str, np.ndarray]) -> None:
            parts.append(MissionChunks.counts(arrays, chunk))
            advance(parts[-1].missions)

        ran = run_chunks(work, executor=executor, store=store, on_chunk=take,
                         stop=None if stop is None else (lambda i, arrays: stop(parts[-1])),
                         what="chunks of missions")
    if notice is not None and store.rejected_summary():
        notice(store.rejected_summary())
    resumed = sum(p.missions for i, p in enumerate(parts) if i in ran.resumed)
    store.provenance = {"missions_computed": sum(p.missions for p in parts) - resumed,
                        "missions_resumed": resumed,
                        "chunks_rejected": len(store.rejected)}
    return mwps.combine(parts), store
