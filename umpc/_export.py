"""``umpc.export``: the designed controller of a folder's ``design.json``, as ``umpc export``
writes it (``controller.json``, and with ``format="c"`` the C evaluator)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from umpc._guard import public, public_class
from umpc_cli.artifacts.atomic import to_jsonable
from umpc_cli.pipeline.export import run_export


@public_class
@dataclass(frozen=True, eq=False)
class Export:
    """What :func:`export` wrote: ``paths`` (``controller.json`` first), ``document`` (the
    ``controller.json`` document) and ``notes`` (what was left out, and why)."""

    document: dict[str, Any]
    paths: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def regions(self) -> int | None:
        """Critical regions of the explicit law, or ``None`` where it was not enumerated."""
        ex = self.document.get("explicit")
        return ex["count"] if ex else None

    def summary(self) -> dict[str, Any]:
        """What ``umpc export --json`` prints."""
        imp = self.document.get("implicit")
        return {"controller": str(self.paths[0]), "files": [str(p) for p in self.paths],
                "method": self.document["method"], "regions": self.regions,
                "law": self.document.get("evaluator"),
                "max_iterations": imp["certificate"]["iteration_limit"] if imp else None,
                "notes": list(self.notes)}


@public
def export(folder: str | Path, format: str = "json", *,  # noqa: A002 - the CLI's --format
           out: str | Path | None = None, spec: str | Path | None = None,
           max_regions: int = 5000, max_seconds: float = 120.0,
           redesign: bool = False, law: str = "auto", certify_seconds: float = 60.0
           ) -> Export:
    """Export the controller designed in ``folder`` (the output folder of ``umpc design`` or
    :meth:`Design.save`) into ``out`` (default ``folder``): its parametric QP, the explicit
    law where it is enumerated exactly within ``max_regions`` regions and ``max_seconds``,
    and with ``format="c"`` the C99 controller — of the explicit law, or (``law="implicit"``,
    or auto without an explicit law) of the QP solved by DAQP with its iteration certificate
    within ``certify_seconds`` (docs/export.md). The design is rebuilt from the spec
    ``design.json`` records (or ``spec``), whose sha256 must match — or, unless
    ``redesign``, the authenticated design an earlier command kept in ``folder`` for that
    spec (``notes`` then says "design reused from ...").

    Raises
    ------
    umpc.errors.AssumptionError
        The design's checks failed.
    umpc.errors.NegativeResultError
        ``format="c", law="explicit"`` without an explicit law to evaluate.
    umpc.errors.BadInputError
        No design in ``folder``, a method without a stationary law, a bad option.
    """
    run = run_export(Path(folder), format, None if out is None else Path(out),
                     spec=None if spec is None else Path(spec), max_regions=max_regions,
                     max_seconds=max_seconds, redesign=redesign, law=law,
                     certify_seconds=certify_seconds)
    return Export(to_jsonable(run.document), list(run.paths), list(run.notes))
