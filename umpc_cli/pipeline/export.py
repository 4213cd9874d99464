"""``umpc export DIR``: the designed controller of ``DIR/design.json`` as data and code.

design.json holds the design's results (K, P, sets, tightenings) but not everything the
online QP is built from (the cost Q, R and the method's internal rows), so the design is
rebuilt from its spec: the file recorded in design.json (``spec_file``) or ``--spec``,
accepted only if its sha256 is the one design.json records (checked before it is parsed),
and the rebuilt design must reproduce design.json's K, P, sets and tightenings (else the
artifact is refused).

A folder can arrive in a pull request, so it is read as ``report`` reads it (manifest,
schema, self-consistency), and a ``spec_file`` outside the folder is opened only if this
machine's umpc sealed it for that design.json (:func:`recorded_spec`). The export itself
is an artifact set (:func:`publish_export`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.atomic import to_jsonable
from umpc_cli.artifacts.keys import SPEC_FILE, check_seal
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.artifacts.publish import artifact_set, verify_folder
from umpc_cli.core.controllers.export import (
    NO_STATIONARY_LAW,
    ExplicitLaw,
    ExportedQP,
    TargetQP,
    explicit_law,
    export_qp,
)
from umpc_cli.core.solvers.ldp import DenseLDP, dense_ldp
from umpc_cli.core.solvers.mpqp import Enumeration, enumerate_regions
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification.explicit_law import LawVerification, verify_law
from umpc_cli.core.verification.iterations import (
    IterationCertificate,
    certify_iterations,
    feasible_parameters,
)
from umpc_cli.errors import (
    ArtifactError,
    AssumptionError,
    BadInputError,
    NegativeResultError,
    NumericalError,
)
from umpc_cli.pipeline.stages import obtain_design
from umpc_cli.report.bundle import load_document
from umpc_cli.report.controller import controller_document
from umpc_cli.report.documents import design_document
from umpc_cli.report.schemas import validate_document
from umpc_cli.spec import DigestMismatch, load_problem

FORMATS = ("json", "c")
LAWS = ("auto", "explicit", "implicit")
"""``--law``: auto is the explicit law where it is enumerated (and verified) within the
budget, else the implicit one (the QP solved online by DAQP)."""
CERTIFY_SAMPLES = 2000
"""Feasible parameters at which DAQP's iteration count is measured (the empirical maximum,
and the check that the certificate is not below any of them)."""




@dataclass
class ExportRun:
    design: Design | None
    document: dict[str, Any]
    paths: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _close(a: Any, b: Any) -> bool:  # noqa: ANN401
    a, b = to_jsonable(a), to_jsonable(b)
    if a is None or b is None:
        return a is b
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    try:
        x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        return a == b
    return x.shape == y.shape and bool(np.all(np.abs(x - y) <= 1e-9 * (1.0 + np.abs(y))))


def design_entry(folder: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """``folder/design.json`` and its manifest entry, checked as ``report`` checks them:
    the folder against manifest.json (every file listed with its hash, one spec), the
    document against its schema and against itself; an edited or forged set is an
    :class:`ArtifactError` naming the file and the field (exit 2)."""
    sets = verify_folder(folder)
    doc = load_document(folder, "design")
    if doc is None:
        raise BadInputError(f"{folder / 'design.json'}: no such file (give the output "
                            "folder of umpc design)")
    entry = next(s for s in sets.values() if "design.json" in s["files"])
    return doc, entry


def recorded_spec(folder: Path, doc: dict[str, Any], entry: dict[str, Any]) -> Path:
    """The spec file design.json's ``spec_file`` names, if it may be read: resolved, and
    either inside ``folder`` or sealed by this machine's key for this very design.json
    (``spec_file_mac`` of its manifest entry, :mod:`umpc_cli.artifacts.keys`). A path
    from a committed, edited or foreign folder that points elsewhere (``/etc/shadow``) is
    refused before anything is opened. Its bytes are then checked against
    ``spec_sha256`` before they are parsed (:func:`rebuild_design`)."""
    where = folder / "design.json"
    recorded = doc.get("spec_file")
    if recorded is None:
        raise BadInputError(f"{where} does not record its spec file; pass --spec SPEC")
    if not isinstance(recorded, str) or not recorded or "\x00" in recorded \
            or len(recorded) > 4096:
        raise ArtifactError(f"{where}: field 'spec_file' is not a path")
    path = Path(recorded) if Path(recorded).is_absolute() else folder / recorded
    try:
        path = path.resolve()
        inside = path.is_relative_to(folder.resolve())
    except (OSError, RuntimeError):
        raise ArtifactError(f"{where}: field 'spec_file' cannot be resolved") from None
    if not inside and not check_seal(entry.get("spec_file_mac"), SPEC_FILE,
                                     entry["files"]["design.json"], recorded,
                                     doc["spec_sha256"]):
        raise ArtifactError(
            f"{where}: field 'spec_file' names a file outside {folder} that this machine's "
            "umpc did not record for this design.json (no valid seal in manifest.json: the "
            "folder was committed, edited or made with another key), so it is not read; "
            "pass --spec SPEC with the spec the design was made from")
    return path


def rebuild_design(folder: Path, spec: Path | None, *, redesign: bool = False,
                   notes: list[str] | None = None) -> tuple[Design, dict[str, Any], str]:
    """The design behind ``folder/design.json``, rebuilt from its spec (or the authenticated
    design kept in ``folder`` for that spec, unless ``redesign``) and checked against it;
    returns ``(design, design.json, sha256 of design.json)``."""
    path = folder / "design.json"
    doc, entry = design_entry(folder)
    failed = [c for c in doc["checks"] if not c["ok"]]
    if failed:
        raise AssumptionError(f"{path}: refusing to export a design whose checks failed: "
                              f"'{failed[0]['name']}' ({failed[0]['detail']})",
                              check=failed[0]["name"])
    where = spec if spec is not None else recorded_spec(folder, doc, entry)
    try:
        problem = load_problem(Path(where), method=doc["method"],
                               expect_sha256=doc["spec_sha256"])
    except DigestMismatch:
        field = "--spec" if spec is not None else f"{path}: field 'spec_file'"
        raise BadInputError(f"{field}: spec '{where}' is not the one {path} was designed "
                            f"from (its sha256 is not spec_sha256 {doc['spec_sha256'][:12]}…; "
                            "not parsed); run umpc design again or pass --spec with the "
                            "original file") from None
    if problem.rate is not None:
        raise BadInputError(f"{path}: export of a rate-augmented design (constraints."
                            "input_rate / cost.R_delta) is not implemented: its QP's parameter "
                            "is ξ = (x, u_{k−1}) and its output Δu, so the exported law would "
                            "need the previous input as memory; design without them to export")
    design = obtain_design(problem, folder, redesign=redesign,
                           notice=None if notes is None else notes.append)
    again = design_document(design)
    for key in ("K", "P", "K_f", "sets", "tightening"):
        if not _close(again.get(key), doc.get(key)):
            raise ArtifactError(f"{path}: its '{key}' differs from the design rebuilt from "
                                f"'{where}' (written by umpc {doc['umpc_version']}); run umpc "
                                "design again")
    return design, doc, entry["files"]["design.json"]


def enumerate_law(qp: ExportedQP, max_regions: int, max_seconds: float, *,
                  refuse: bool = True
                  ) -> tuple[ExplicitLaw | None, Enumeration, str | None, LawVerification | None]:
    """The explicit law within the budget, verified (:mod:`umpc_cli.core.verification.
    explicit_law`), or ``None`` with the reason; a law that fails its verification is
    never returned: NumericalError naming the failed check, or with ``refuse=False``
    (``--law auto``, which has the implicit law to fall back on) ``None`` with that
    reason."""
    cols = qp.qp_columns()
    H, F, G, g, G_p = qp.H, qp.F[:, cols], qp.G, qp.g, -qp.E[:, cols]
    en = enumerate_regions(H, F, G, g, G_p, max_regions=max_regions, max_seconds=max_seconds)
    if en.stopped is not None:
        return None, en, (f"explicit law not exported: enumeration stopped at the "
                          f"{en.stopped} ({len(en.regions)} regions found in "
                          f"{en.seconds:.1f} s, parameter dimension {cols.size}); the QP is "
                          "exported alone (raise --max-regions / --max-seconds to try more)"
                          ), None
    if not en.complete:
        return None, en, (f"explicit law not exported: {en.unresolved_facets} facet(s) could "
                          "not be resolved (degenerate active sets), so the partition is not "
                          "certified complete; the QP is exported alone"), None
    ver = verify_law(H, F, G, g, G_p, en.regions, samples=verification_samples(len(en.regions)))
    if not ver.ok:
        bad = ver.failed
        why = (f"its verification failed the '{bad.name}' check ({bad.detail}); "
               f"{len(en.regions)} regions enumerated, none written")
        if refuse:
            raise NumericalError(f"explicit law not published: {why}")
        return None, en, f"explicit law not exported: {why}; the QP is exported alone", ver
    return explicit_law(qp, en.regions), en, None, ver


def verification_samples(regions: int) -> int:
    """Sampled points of the law's verification: 4000, and 4 per region beyond 1000."""
    return max(4000, 4 * regions)


def check_target(target: Path) -> None:
    """An output folder that exists as a file, or cannot be written, is bad input (checked
    before any work, so nothing is half written)."""
    import os

    probe = target
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if probe.exists() and not probe.is_dir():
        raise BadInputError(f"{probe}: is a file, not a folder (give -o a folder to write "
                            "the controller into)")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise BadInputError(f"{probe}: not writable (give -o a folder you can write)")


def run_export(folder: Path, fmt: str, out: Path | None, *, spec: Path | None = None,
               max_regions: int = 5000, max_seconds: float = 120.0,
               redesign: bool = False, law: str = "auto", certify_seconds: float = 60.0
               ) -> ExportRun:
    """``umpc export``: controller.json (and, with ``--format c``, the C controller)."""
    if fmt not in FORMATS:
        raise BadInputError(f"--format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
    if law not in LAWS:
        raise BadInputError(f"--law: expected one of {', '.join(LAWS)}, got {law!r}")
    if max_regions < 1 or not max_seconds > 0 or not certify_seconds > 0:
        raise BadInputError("--max-regions must be ≥ 1, --max-seconds and --certify-seconds "
                            "> 0")
    folder = Path(folder)
    if not folder.is_dir():
        raise BadInputError(f"{folder}: no such directory (give the output folder of "
                            "umpc design)")
    target = Path(out) if out is not None else folder
    check_target(target)
    doc, entry = design_entry(folder)
    if doc["method"] == "mwcc-dp":
        return export_tables(folder, doc, target, fmt, entry["files"]["design.json"])
    if doc["method"] in NO_STATIONARY_LAW:
        raise BadInputError(f"export: {NO_STATIONARY_LAW[doc['method']]}")
    notes: list[str] = []
    design, _, sha = rebuild_design(folder, spec, redesign=redesign, notes=notes)
    run = export_design(design, sha, target, fmt, max_regions=max_regions,
                        max_seconds=max_seconds, law=law, certify_seconds=certify_seconds)
    run.notes[:0] = notes
    return run


START_SAMPLES = 200
"""Initial states drawn from a law of ``simulation.x0`` for :func:`start_parameters`."""


def start_parameters(design: Design, qp: ExportedQP, ldp: DenseLDP) -> np.ndarray:
    """The feasible parameters where the design's closed loops start: ``p = x₀`` (with a
    nominal state, ``(x₀, z₀ = x₀)``) at ``simulation.x0``, or at 200 draws of its law.
    Hit-and-run samples of the feasible set can miss them (Ex. 3.1 with output feedback:
    DAQP needs 12 iterations at x₀ = (10, 0), at most 4 at the 2000 samples), so they are
    counted with the samples and an empirical limit covers the loop's first step."""
    from umpc_cli.core.initial_state import initial_states
    from umpc_cli.core.verification.iterations import dual_active_set

    law = design.problem.x0_law
    if law is None:
        return np.zeros((0, qp.n_p))
    X = np.atleast_2d(initial_states(law, 0, 0, START_SAMPLES))
    P = X if qp.memory is None else np.hstack([X, X])
    ref = design.problem.reference
    if qp.target is not None and ref is not None:  # with the target of each setpoint given
        tr = design.data["tracking"]
        thetas = [tr.target(r).theta for r in [ref.r] + [v for _, v in ref.schedule]]
        P = np.vstack([np.hstack([P, np.broadcast_to(t, (len(P), t.size))]) for t in thetas])
    if P.shape[1] != qp.n_p:
        return np.zeros((0, qp.n_p))
    ok = [ldp.parameter_ok(p) and dual_active_set(ldp, ldp.rhs(p))[0] == "optimal"
          for p in P]
    return P[np.asarray(ok, dtype=bool)]


def implicit_law(qp: ExportedQP, certify_seconds: float, samples: int = CERTIFY_SAMPLES,
                 starts: np.ndarray | None = None) -> tuple[DenseLDP, IterationCertificate]:
    """DAQP's LDP of ``qp`` and the certificate of its iteration count over the feasible
    parameters (:mod:`umpc_cli.core.verification.iterations`); ``starts`` (feasible
    parameters, rows) are counted with the sampled ones (:func:`start_parameters`)."""
    ldp = dense_ldp(qp)
    cols = qp.qp_columns()
    G, g, E = parameter_set(qp)
    theta = feasible_parameters(G, g, E[:, cols], samples, np.random.default_rng(0))
    P = np.zeros((len(theta), qp.n_p))
    P[:, cols] = theta
    if starts is not None and len(starts):
        P = np.vstack([P, starts])
    cert = certify_iterations(ldp, cols, G, g, E, P, max_seconds=certify_seconds)
    return ldp, cert


def parameter_set(qp: ExportedQP) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(G, g, E)`` of the parameters the certificate is over, ``{p : ∃d, G d ≤ g + E p}``:
    the QP's feasible set, and with a reference ``θ_r ∈ Θ_λ`` (every target lies in the
    λ-admissible set, which bounds the θ_r the QP meets; the QP's rows do not involve θ_r)."""
    if qp.target is None:
        return qp.G, qp.g, qp.E
    t = qp.target
    rows = t.Theta_A.shape[0]
    E_t = np.zeros((rows, qp.n_p))
    E_t[:, qp.n_p - t.n_t:] = -t.Theta_A
    return (np.vstack([qp.G, np.zeros((rows, qp.n_d))]), np.concatenate([qp.g, t.Theta_b]),
            np.vstack([qp.E, E_t]))


def setpoint_box(t: TargetQP) -> tuple[np.ndarray, np.ndarray]:
    """The setpoints the target QP's certificate is over: the bounding box of the admissible
    steady outputs ``N Θ_λ``, widened by its width on each side (so inadmissible setpoints
    up to one width beyond are covered)."""
    from umpc_cli.core.sets.lp import solve_lp

    lo, hi = np.zeros(t.n_r), np.zeros(t.n_r)
    for i in range(t.n_r):
        for sign, out in ((1.0, lo), (-1.0, hi)):
            res = solve_lp(sign * t.N[i], t.Theta_A, t.Theta_b)
            if not res.ok:
                raise NumericalError("export: the admissible targets Θ_λ are unbounded, so the "
                                     "target QP's iterations cannot be certified on a box")
            out[i] = float(t.N[i] @ res.x)
    width = hi - lo
    return lo - width, hi + width


def target_law(t: TargetQP, certify_seconds: float, samples: int = CERTIFY_SAMPLES
               ) -> tuple[DenseLDP, IterationCertificate, tuple[np.ndarray, np.ndarray]]:
    """DAQP's LDP of the target QP (parameter r) and its iteration certificate over the
    setpoints of :func:`setpoint_box`."""
    ldp = dense_ldp(t)
    lo, hi = setpoint_box(t)
    nr = t.n_r
    G = np.vstack([t.G, np.zeros((2 * nr, t.n_t))])
    g = np.concatenate([t.g, hi, -lo])
    E = np.vstack([t.E, -np.eye(nr), np.eye(nr)])
    cols = np.arange(nr)
    R = feasible_parameters(G, g, E, samples, np.random.default_rng(1))
    R = np.vstack([R, lo, hi, 0.5 * (lo + hi)])
    cert = certify_iterations(ldp, cols, G, g, E, R, max_seconds=certify_seconds)
    return ldp, cert, (lo, hi)


def export_design(design: Design, sha: str, target: Path, fmt: str, *,
                  max_regions: int = 5000, max_seconds: float = 120.0, law: str = "auto",
                  certify_seconds: float = 60.0) -> ExportRun:
    """controller.json (and the C files) of a design whose design.json has sha256 ``sha``.

    Every file's content is made before the first is written, so a refusal or a failure
    leaves no partial set."""
    if fmt not in FORMATS:
        raise BadInputError(f"format: expected one of {', '.join(FORMATS)}, got {fmt!r}")
    if law not in LAWS:
        raise BadInputError(f"law: expected one of {', '.join(LAWS)}, got {law!r}")
    if not design.ok:
        bad = next(c for c in design.checks if not c.ok)
        raise AssumptionError(f"refusing to export a design whose checks failed: "
                              f"'{bad.name}' ({bad.detail})", check=bad.name)
    qp = export_qp(design)
    ex, en, omitted, ver = None, None, None, None
    if qp.target is not None and law != "implicit":
        omitted = ("explicit law not exported: with a reference the step first solves the "
                   "target QP θ_r(r), and the law is one on p = (x, θ_r) "
                   f"({qp.n_p} parameters); an explicit form of the two is not implemented "
                   "for tracking designs; the QP is exported alone")
    elif law != "implicit":
        ex, en, omitted, ver = enumerate_law(qp, max_regions, max_seconds,
                                             refuse=law == "explicit")
    if law == "explicit" and ex is None and fmt == "c":
        why = (omitted or "").removeprefix("explicit law not exported: ").replace(
            "; the QP is exported alone", "")
        raise NegativeResultError(
            f"--format c --law explicit: nothing written (no explicit law): {why}; "
            "--law implicit (or auto) exports the QP with its solver instead")
    implicit, setpoint = None, None
    if law == "implicit" or (law == "auto" and ex is None):
        implicit = implicit_law(qp, certify_seconds,
                                starts=start_parameters(design, qp, dense_ldp(qp)))
        if qp.target is not None:
            setpoint = target_law(qp.target, certify_seconds)
        if omitted:
            omitted = omitted.replace("the QP is exported alone",
                                      "the implicit law (QP and solver) is exported instead")
    cdoc = controller_document(design, sha, qp=qp, law=ex, enumeration=en, omitted=omitted,
                               verification=ver, implicit=None if implicit is None
                               else implicit_doc(qp, *implicit, target=setpoint))
    run = ExportRun(design, cdoc)
    if omitted:
        run.notes.append(omitted)
    if setpoint is not None and setpoint[1].method == "empirical":
        run.notes.append(f"the target QP's iteration count is not certified "
                         f"({setpoint[1].reason}); its limit is {setpoint[1].limit}")
    if implicit is not None and implicit[1].method == "empirical":
        run.notes.append(f"DAQP's iteration count is not certified ({implicit[1].reason}); "
                         f"the C step's limit is {implicit[1].limit}, twice the largest count "
                         f"met at {implicit[1].samples} feasible parameters (samples and "
                         "the loop's initial states)")
    files: dict[str, str | bytes] = {}
    if fmt == "c":
        from umpc_cli.artifacts import controller_code as cc

        if implicit is not None:
            ldp, cert = implicit
            tgt = None if setpoint is None else (
                setpoint[0], setpoint[1].limit,
                certificate_comment(setpoint[1], "the target QP's", target_set(setpoint[2])))
            files.update(cc.implicit_sources(qp, ldp, cert.limit, certificate_comment(cert),
                                             design.method, sha, design.problem.name, tgt))
            files.update(cc.daqp_sources())
        else:
            files.update(cc.c_sources(qp, ex, design.method, sha, design.problem.name))
    run.paths = publish_export(target, validate_document("controller", cdoc), files)
    return run


def target_set(box: tuple[np.ndarray, np.ndarray]) -> str:
    """The setpoints the target QP's certificate is over, in words."""
    lo, hi = (", ".join(f"{v:.6g}" for v in b) for b in box)
    return f"the setpoints r in the box [{lo}] .. [{hi}]"


def certificate_comment(cert: IterationCertificate, what: str = "DAQP's",
                        where: str = "the feasible parameter set") -> str:
    """What ``UMPC_MAX_ITERATIONS`` (or the target QP's limit) is, for the C header."""
    if cert.method == "exact":
        return (f"certified worst case of {what} iterations over {where} "
                f"(exact: partition along the iterations, {cert.leaves} leaves)")
    if cert.method == "bound":
        return (f"certified upper bound of {what} iterations over {where} "
                "(partition along the iterations, every blocking candidate followed)")
    return (f"NOT certified ({cert.reason}): twice the largest iteration count "
            f"({cert.empirical_max}) met at {cert.samples} feasible parameters (samples and "
            "the loop's initial states); "
            "DAQP stops there (fallback)")


def implicit_doc(qp: ExportedQP, ldp: DenseLDP, cert: IterationCertificate,
                 target: tuple[DenseLDP, IterationCertificate, tuple[np.ndarray, np.ndarray]]
                 | None = None) -> dict[str, Any]:
    """The ``implicit`` block of controller.json (with a reference: the target QP's
    solver rows and certificate under ``target``)."""
    from umpc_cli.artifacts.controller_code import DAQP_PRIMAL_TOL, DAQP_VERSION

    extra: dict[str, Any] = {}
    if target is not None:
        tl, tc, (lo, hi) = target
        extra["parameter_set"] = ("the feasible set of the QP in (x, z) and θ_r in Θ_λ "
                                  "(every target lies in Θ_λ)")
        extra["target"] = {"qp_size": {"variables": tl.n_d, "inequalities": tl.n_c},
                           "setpoint_box": {"lower": lo, "upper": hi},
                           "certificate_over": target_set((lo, hi)) + ": the bounding box "
                           "of the admissible steady outputs N Θ_λ widened by its width on "
                           "each side; outside it the count is not certified",
                           "certificate": tc.as_dict()}
    return {**extra, "solver": f"DAQP {DAQP_VERSION} (dual active-set, daqp_ldp; MIT licence)",
            "qp_size": {"variables": ldp.n_d, "inequalities": int(qp.G.shape[0]),
                        "solver_rows": ldp.n_c, "parameter_rows": int(ldp.zero_rows.size)},
            "start": "empty working set at every step",
            "primal_tolerance": DAQP_PRIMAL_TOL,
            "certificate": cert.as_dict()}


def publish_export(target: Path, cdoc: dict[str, Any], sources: dict[str, str | bytes]
                   ) -> list[Path]:
    """controller.json and the C files as one artifact set of ``target`` (set ``export``):
    staged beside it, fsynced, renamed into place with manifest.json last, so a reader
    never accepts a controller.json, .h and .c of different exports (a set published
    halfway does not match the manifest and is refused); files of an earlier export that
    this one does not rewrite (its C pair) are removed with the set they belonged to."""
    with folder_lock(target), artifact_set(
            target, "export", spec_sha256=cdoc["spec_sha256"], method=cdoc["method"],
            design_sha256=cdoc["design_sha256"]) as staged:
        paths = [staged.write_json("controller.json", cdoc)]
        paths += [staged.write_bytes(name, text.encode("utf-8") if isinstance(text, str)
                                     else text)
                  for name, text in sources.items()]
    return paths


def export_tables(folder: Path, doc: dict[str, Any], target: Path, fmt: str,
                  sha: str) -> ExportRun:
    """mwcc-dp: no parametric law; its (randomized) policy tables are exported instead
    (``sha``: design.json's sha256)."""
    path = folder / "design.json"
    failed = [c for c in doc["checks"] if not c["ok"]]
    if failed:
        raise AssumptionError(f"{path}: refusing to export a design whose checks failed: "
                              f"'{failed[0]['name']}'", check=failed[0]["name"])
    tables = (doc.get("dp") or {}).get("tables")
    if tables is None:
        raise ArtifactError(f"{path}: holds no dp.tables to export")
    note = ("mwcc-dp has no parametric QP: exported its gridded policy tables instead "
            "(per stage and grid state, the input index of each policy, randomized rows with "
            "their probabilities; nearest grid point, flag b of the binary augmentation)")
    cdoc = {k: doc[k] for k in ("umpc_version", "spec_name", "spec_sha256", "method")}
    cdoc.update({"kind": "controller", "created": doc["created"],
                 "design_sha256": sha,
                 "parameter": "x", "law": "table", "tables": tables, "note": note})
    if fmt == "c":
        raise NegativeResultError("--format c: no C evaluator for mwcc-dp's gridded policy "
                                  "tables; export them with --format json")
    run = ExportRun(None, cdoc, notes=[note])
    run.paths = publish_export(target, validate_document("controller", cdoc), {})
    return run
