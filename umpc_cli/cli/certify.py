"""``umpc verify-mwps``: mission-wide probability of safety with an exact lower bound."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.atomic import write_json
from umpc_cli.artifacts.runs import ChunkStore
from umpc_cli.cli.pipeline import (
    assert_checks,
    check_initial_state,
    initial_state,
    make_design,
    output_dir,
    select_policy,
)
from umpc_cli.core.controllers.base import Controller
from umpc_cli.core.problem import Problem
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification import mwps
from umpc_cli.errors import BadInputError, InterruptedRun
from umpc_cli.report.documents import certificate_document
from umpc_cli.report.schemas import validate_document
from umpc_cli.spec import load_problem


@dataclass
class CertificateRun:
    problem: Problem
    design: Design
    document: dict[str, Any]
    path: Path


def run_certificate(spec: Path, out: Path | None, *, missions: str | None, confidence: float,
                    threshold: float | None, seed: int | None, method: str | None,
                    length: int | None = None, policy: str | None = None,
                    chunk: int = 2000, progress=None) -> CertificateRun:  # noqa: ANN001
    """``umpc verify-mwps``: MWPS estimate and its exact one-sided lower bound."""
    problem = load_problem(spec, method=method, seed=seed)
    if not 0.0 < confidence < 1.0:
        raise BadInputError(f"--confidence must lie in (0, 1), got {confidence}")
    design = make_design(problem)
    assert_checks(design)
    select_policy(design, policy)
    if problem.X is None:
        raise BadInputError("verify-mwps needs a safe set: constraints.state")
    x0 = initial_state(problem)
    ctrl = check_initial_state(design, x0)
    length = length or int((problem.options.get("mission") or {}).get("length") or problem.steps)
    risk = (problem.options.get("mission") or {}).get("risk")
    guarantee = design.info.get("S", None if risk is None else 1.0 - float(risk))
    thr = threshold if threshold is not None else guarantee
    if thr is None:
        raise BadInputError("--threshold is required: this method states no MWPS guarantee")
    if missions == "auto":
        pilot = _missions(design, ctrl, x0, 1000, length, problem, chunk, None, progress)
        need = mwps.missions_needed(pilot.estimate, float(thr), confidence)
        count = need if need is not None else 1000
    else:
        try:
            count = int(missions) if missions is not None else problem.runs
        except ValueError:
            raise BadInputError(f"--missions: expected an integer or 'auto', got {missions!r}"
                                ) from None
        if count < 1:
            raise BadInputError("--missions must be ≥ 1")
    counts = _missions(design, ctrl, x0, count, length, problem, chunk, out, progress)
    cert = mwps.certify(counts, confidence, float(thr))
    extra: dict[str, Any] = {
        "mission_length": length, "seed": problem.seed,
        "threshold_source": ("--threshold" if threshold is not None else
                             "method guarantee (S = S0·Πγ_k)" if "S" in design.info
                             else "method guarantee (1 − mission.risk)"),
        "stagewise": mwps.stagewise(counts, float(thr), confidence),
        "missions_needed": mwps.missions_needed(cert.estimate, float(thr), confidence),
    }
    if missions == "auto":
        extra["missions_auto"] = True
    doc = certificate_document(design, cert, extra)
    path = write_json(output_dir(out, problem) / "certificate.json",
                      validate_document("certificate", doc))
    return CertificateRun(problem, design, doc, path)


def _missions(design: Design, ctrl: Controller, x0: np.ndarray, missions: int, length: int,
              problem: Problem,
              chunk: int, out: Path | None, progress):  # noqa: ANN001, ANN202
    """Missions in resumable chunks (chunk files under the output folder)."""
    store = ChunkStore(output_dir(out, problem), "verify-mwps", {
        "spec_sha256": problem.spec_sha256, "method": problem.method, "seed": problem.seed,
        "missions": missions, "length": length, "chunk": chunk,
        "policy": design.data.get("policy"), "version": __import__("umpc_cli").__version__})
    parts = []
    n_chunks = math.ceil(missions / chunk)
    with progress("missions", missions) as advance:
        try:
            for i in range(n_chunks):
                cached = store.load(i)
                if cached is None:
                    c = mwps.run_chunk(design, x0, index=i, chunk=chunk, missions=missions,
                                       length=length, seed=problem.seed, safe_set=problem.X,
                                       controller=ctrl)
                    cached = {"missions": np.array(c.missions), "successes": np.array(c.successes),
                              "stage_safe": c.stage_safe, "independent": np.array(c.independent)}
                    store.save(i, cached)
                parts.append(mwps.MissionCounts(
                    int(cached["missions"]), int(cached["successes"]), cached["stage_safe"],
                    (int(cached["successes"]),), chunk, bool(cached["independent"])))
                advance(int(cached["missions"]))
        except KeyboardInterrupt:
            raise InterruptedRun(
                f"interrupted after {len(parts)} of {n_chunks} chunks of missions; finished "
                "chunks are kept: run the same command again to resume") from None
    store.clear()
    return mwps.combine(parts)
