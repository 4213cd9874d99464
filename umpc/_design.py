"""``umpc.design``: the offline design of a spec, and its online controller."""

from __future__ import annotations

from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from umpc import sets as _sets
from umpc._context import OnStage
from umpc._guard import public, public_class
from umpc._spec import Spec, load_spec_for
from umpc_cli.artifacts.atomic import dumps, to_jsonable
from umpc_cli.artifacts.keys import SPEC_FILE, seal
from umpc_cli.artifacts.lock import folder_lock
from umpc_cli.artifacts.publish import artifact_set
from umpc_cli.core.controllers.base import Controller as CoreController
from umpc_cli.core.controllers.base import applied_input, build_controller, input_box
from umpc_cli.core.seeding import CONTROLLER_STREAM, RunStreams
from umpc_cli.core.status import SolveStatus
from umpc_cli.core.synthesis.registry import Design as CoreDesign
from umpc_cli.core.verification.checks import Check
from umpc_cli.errors import AssumptionError, BadInputError
from umpc_cli.report.documents import design_document
from umpc_cli.report.schemas import validate_document

if TYPE_CHECKING:  # scipy.linalg and the explicit law load with load_controller only
    from umpc_cli.core.controllers.export import ReferenceController

_STATUS_NAMES = [s.value for s in SolveStatus]


@public_class
@dataclass(frozen=True, eq=False)
class Design:
    """The offline ingredients of one method for one spec (what ``design.json`` holds).

    ``K``, ``P``, ``K_f`` (``None`` where the method has none), ``sets`` (thesis name →
    :class:`umpc.sets.Polytope`), ``checks`` (every assumption, computed), ``ok`` (all
    checks pass). ``core`` is the underlying :class:`umpc_cli` design (its ``problem``,
    ``info``, ``qp_size``, ``timings_s``); ``path`` the ``design.json`` it was written to,
    if any.
    """

    core: CoreDesign
    spec: Spec
    path: Path | None = None
    _document: dict[str, Any] | None = field(default=None, repr=False)

    @property
    def method(self) -> str:
        """The method's name, e.g. ``"tube-tvcs"``."""
        return self.core.method

    @property
    def K(self) -> np.ndarray | None:  # noqa: N802 - thesis name
        """The feedback gain of ``u = v + K(x − z)``."""
        return self.core.K

    @property
    def P(self) -> np.ndarray | None:  # noqa: N802 - thesis name
        """The terminal cost weight."""
        return self.core.P

    @property
    def K_f(self) -> np.ndarray | None:  # noqa: N802 - thesis name
        """The terminal feedback, where the method has one."""
        return self.core.K_f

    @property
    def sets(self) -> dict[str, _sets.Polytope]:
        """The design's sets by thesis name (``X_f``, ``X_O``, ``S``, ``Z_f``, ...)."""
        return {k: _sets.Polytope._wrap(v) for k, v in self.core.sets.items()}

    @property
    def checks(self) -> list[Check]:
        """Every checked assumption: ``name``, ``ok``, ``value``, ``detail``."""
        return list(self.core.checks)

    @property
    def verdict(self) -> dict[str, Any]:
        """The design's verdict ``{ok, reasons, notes, cases}`` (one case per check), as
        ``umpc design`` writes it: ok only when every check passes."""
        from umpc_cli.core.verification.verdict import design_verdict

        return design_verdict([c.as_dict() for c in self.core.checks]).as_dict()

    @property
    def ok(self) -> bool:
        """Whether every check passed."""
        return self.core.ok

    def to_dict(self) -> dict[str, Any]:
        """The ``design.json`` document (validated against its schema), as plain JSON values:
        the one written, where the design was written by :func:`design` with ``out``."""
        if self._document is not None:
            return to_jsonable(self._document)
        doc = design_document(self.core)
        doc["verdict"] = self.verdict
        if self.spec.path is not None:
            doc["spec_file"] = str(self.spec.path)  # as `umpc design` records it
        return to_jsonable(validate_document("design", doc))

    def require_ok(self) -> None:
        """Raise :class:`umpc.errors.AssumptionError` (exit 1) naming the first failed
        check, as ``umpc design`` does after writing ``design.json``."""
        for c in self.core.checks:
            if not c.ok:
                raise AssumptionError(f"{self.method}: check '{c.name}' failed: {c.detail}",
                                      check=c.name)

    def to_json(self) -> str:
        """``design.json`` as JSON text."""
        return dumps(self.to_dict())

    def save(self, folder: str | Path) -> Path:
        """Write ``folder/design.json`` as a complete artifact set (with its
        ``manifest.json`` entry); returns its path."""
        p = self.core.problem
        doc = self.to_dict()
        with folder_lock(folder), artifact_set(folder, "design", spec_sha256=p.spec_sha256,
                                               method=p.method) as staged:
            path = staged.write_json("design.json", doc)
            if "spec_file" in doc:  # sealed: `umpc export` reads it only with this seal
                staged.meta["spec_file_mac"] = seal(SPEC_FILE, staged.files["design.json"],
                                                    doc["spec_file"], doc["spec_sha256"])
        return path

    def controller(self, seed: int = 0) -> Controller:
        """A fresh online controller (``seed`` drives methods that sample online)."""
        return Controller(self, seed)

    def export(self, folder: str | Path, format: str = "json", *,  # noqa: A002
               max_regions: int = 5000, max_seconds: float = 120.0, law: str = "auto",
               certify_seconds: float = 60.0) -> list[Path]:
        """Write ``design.json`` and ``controller.json`` into ``folder`` (as ``umpc export``):
        the online QP, the explicit law where it is enumerated within the budget, and with
        ``format="c"`` the C99 controller ``umpc_controller.h/.c`` — of the explicit law, or
        (``law="implicit"``, or auto without an explicit law) of the QP solved by DAQP,
        whose C files are written beside it (docs/export.md). Returns the paths.

        Raises
        ------
        umpc.errors.AssumptionError
            The design's checks failed.
        umpc.errors.BadInputError
            The method has no stationary law to export (smpc-mwps), or a bad option.
        """
        import hashlib

        from umpc_cli.pipeline.export import export_design, export_tables

        path = self.save(folder)
        sha = hashlib.sha256(path.read_bytes()).hexdigest()
        if self.method == "mwcc-dp":
            run = export_tables(Path(folder), self.to_dict(), Path(folder), format, sha)
        else:
            run = export_design(self.core, sha, Path(folder), format, max_regions=max_regions,
                                max_seconds=max_seconds, law=law,
                                certify_seconds=certify_seconds)
        return [path, *run.paths]

    def __repr__(self) -> str:
        return (f"Design(method={self.method!r}, spec={self.spec.name!r}, ok={self.ok}, "
                f"sets={sorted(self.core.sets)})")


@public_class
class Controller:
    """The closed-loop policy of a design: ``reset(x0)``, then ``u = ctrl(x)`` each step,
    or ``U = ctrl.step(X)`` for a batch of runs (one row per run).

    After each step, ``status`` holds the online problem's outcome per run (``"optimal"``
    or the reason the method's fallback law was applied) and ``value`` its optimal value.

    With output feedback (``measurement`` in the spec) the controller reads measurements:
    ``reset(x0)`` takes the initial state (the estimate starts there, x̂₀ = x₀), then
    ``u = ctrl(y)`` / ``U = ctrl.step(Y)`` take y = C x + v (p entries per run) and keep the
    estimate x̂ inside (``estimate``: the x̂_k of the last step, one row per run).
    """

    def __init__(self, design: Design, seed: int = 0) -> None:
        self.design = design
        self.seed = int(seed)
        self._core: CoreController = build_controller(design.core)
        self._k: int | None = None
        self._runs = 0
        self.status: list[str] = []
        self.value: np.ndarray = np.zeros(0)

    @property
    def k(self) -> int:
        """Steps taken since the last :meth:`reset`."""
        return 0 if self._k is None else self._k

    @property
    def estimate(self) -> np.ndarray | None:
        """Output feedback: the estimates x̂_k the last step used, ``(R, n)``; else ``None``."""
        return getattr(self._core, "estimate", None)

    def reset(self, x0: np.ndarray) -> None:
        """Start from ``x0``: one state ``(n,)`` or a batch ``(R, n)`` of runs."""
        X0 = self._states(x0, measured=False)
        self._core.reset(X0, RunStreams(self.seed, 0, len(X0), CONTROLLER_STREAM))
        self._runs, self._k = len(X0), 0

    def step(self, X: np.ndarray) -> np.ndarray:
        """Inputs ``(R, m)`` for the states ``X`` ``(R, n)`` of the R runs started by
        :meth:`reset` (a first call without reset starts from ``X``); with output feedback
        for the measurements ``X = Y`` ``(R, p)`` (reset first: x̂₀ is a state)."""
        X = self._states(X)
        if self._k is None:
            if self._measurement is not None:
                raise BadInputError("step: with measurement, call reset(x0) first (the "
                                    "estimate starts at x0; step takes measurements y)")
            self.reset(X)
        if len(X) != self._runs:
            raise BadInputError(f"step: {len(X)} states given, but reset started "
                                f"{self._runs} run(s)")
        r = self._core.step(self._k, X)
        self._k += 1
        self.status = [_STATUS_NAMES[int(c)] for c in r.status]
        self.value = np.asarray(r.value)
        return applied_input(np.asarray(r.u, dtype=float),
                             input_box(self.design.core.problem.plant.U))

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The input ``(m,)`` at state ``x`` ``(n,)`` (one run); with output feedback at the
        measurement ``y`` ``(p,)``."""
        x = np.asarray(x, dtype=float)
        if x.ndim != 1:
            raise BadInputError(f"ctrl(x): expected one state of shape (n,), got {x.shape}; "
                                "use ctrl.step(X) for a batch")
        return self.step(x[None, :])[0]

    @property
    def _measurement(self):  # noqa: ANN202 - Measurement | None
        return self.design.core.problem.measurement

    def _states(self, X: np.ndarray, measured: bool = True) -> np.ndarray:
        n = self.design.core.problem.plant.n  # x, also for a rate design (u_{k−1} kept inside)
        what = "states"
        if measured and self._measurement is not None:
            n, what = self._measurement.p, "measurements y"
        X = np.atleast_2d(np.asarray(X, dtype=float))
        if X.ndim != 2 or X.shape[1] != n:
            raise BadInputError(f"expected {what} with {n} entries, got shape {X.shape}")
        if not np.all(np.isfinite(X)):
            raise BadInputError(f"{what} must be finite numbers")
        return X


@public
def design(spec: Spec | str | Path, method: str | None = None, *,
           out: str | Path | bool | None = None, time_limit: float | None = None,
           on_stage: OnStage | None = None) -> Design:
    """The offline design of ``spec`` (a :class:`Spec` or a YAML path) under its method or
    ``method``: gains, invariant sets, tightenings and every assumption check.

    A failed check does not raise: it is reported in ``checks`` and ``ok`` is False
    (``umpc.verify_mwps`` and export refuse such designs; :meth:`Design.require_ok` raises).
    The spec's x₀ is checked too (in the state constraints, online problem feasible there).

    ``out``: also write ``design.json`` there as ``umpc design -o OUT`` does (``True``: in
    ``./umpc-out/<spec name>/``); ``time_limit`` and ``on_stage``: as for every long call
    (``docs/api.md``, "Long calls").

    Raises
    ------
    umpc.errors.BadInputError
        Unknown method, or a bad spec.
    umpc.errors.NegativeResultError
        The method's design is impossible for this problem (e.g. an empty terminal set).
    umpc.errors.NumericalError
        A solver failed, or an iteration did not converge within its budget.
    umpc.errors.TimeLimitError
        ``time_limit`` spent (the stage named).
    """
    from umpc_cli.pipeline.budget import current, run_budget
    from umpc_cli.pipeline.stages import (
        initial_state_checks,
        make_design,
        output_dir,
        run_design,
    )

    write = out is not None and out is not False
    folder = None if out is True or not write else Path(out)  # type: ignore[arg-type]
    file = spec if isinstance(spec, str | Path) else spec.path if isinstance(spec, Spec) \
        else None
    inside = current() is not None and time_limit is None and on_stage is None
    with nullcontext() if inside else run_budget(time_limit, on_stage):  # a caller's budget
        if write and file is not None:  # the command's pipeline: design.json names the file
            run = run_design(Path(file), folder, method)
            kept = spec if isinstance(spec, Spec) else load_spec_for(file, method)
            return Design(run.design, kept, run.path, run.document)
        if not isinstance(spec, Spec):
            spec = load_spec_for(spec, method)
        core = make_design(spec.problem(method))
        core.checks.extend(initial_state_checks(core))  # the spec's x₀, as `umpc design` does
        made = Design(core, spec)
        if write:
            made = replace(made, path=made.save(output_dir(folder, core.problem)))
    return made


@public
def load_controller(path: str | Path) -> ReferenceController:
    """The Python reference evaluator of an exported ``controller.json``: ``reset(x0)``,
    then ``u, region = ref.step(x)`` (region −1: the fallback law). It evaluates the
    explicit law where one was exported, else solves the exported QP exactly.

    Raises
    ------
    umpc.errors.ArtifactError
        Not a readable controller.json.
    umpc.errors.BadInputError
        A controller of gridded tables (mwcc-dp): it has no parametric law.
    """
    from umpc_cli.artifacts.atomic import read_json
    from umpc_cli.core.controllers.export import ReferenceController, from_document

    doc = validate_document("controller", read_json(path, kind="controller"), source=str(path))
    if doc.get("qp") is None:
        raise BadInputError(f"{path}: holds gridded policy tables, not a parametric law")
    return ReferenceController(*from_document(doc))
