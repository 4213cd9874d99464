"""The artifacts of a report folder, read through their schema models, and the page model
(sections of tables and figures) the template renders.

A corrupt artifact is an ``ArtifactError`` naming the file.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.atomic import read_json
from umpc_cli.artifacts.publish import check_version, verify_folder
from umpc_cli.errors import ArtifactError, BadInputError
from umpc_cli.report import schemas
from umpc_cli.report.figures import Figure

DOC_KINDS = {"design": "design", "simulation": "simulation", "comparison": "comparison",
             "certificate": "mwps-certificate", "controller": "controller"}
TRAJECTORY_KEYS = ("x", "u", "z", "status", "plan_nominal", "plan_centre")
MAX_DRAWN_RUNS = 50


@dataclass(frozen=True, slots=True)
class Cell:
    """A table cell; ``cls`` is a CSS class (``pass``, ``fail``, ``mono``, ``num``)."""

    text: str
    cls: str = ""


@dataclass(frozen=True)
class Table:
    caption: str
    columns: list[str]
    rows: list[list[Cell]]
    collapsed: bool = False


@dataclass
class Section:
    """One report section: tables, figures and notes (honest remarks on what is missing)."""

    key: str
    title: str
    tables: list[Table] = field(default_factory=list)
    figures: list[Figure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    verdict: tuple[str, bool] | None = None
    paragraphs: list[str] = field(default_factory=list)  # plain prose (the summary)


@dataclass(frozen=True)
class Bundle:
    """The artifacts found in one folder (``None`` where absent)."""

    folder: Path
    design: dict[str, Any] | None
    simulation: dict[str, Any] | None
    comparison: dict[str, Any] | None
    certificate: dict[str, Any] | None
    trajectories: dict[str, np.ndarray] | None

    @property
    def n(self) -> int | None:
        """State dimension, from whichever artifact carries it."""
        if self.trajectories is not None:
            return int(self.trajectories["x"].shape[2])
        for doc in (self.simulation, self.comparison):
            if doc is not None and isinstance(doc["x0"], list):
                return len(doc["x0"])
        if self.design is not None:
            if self.design.get("K"):
                return len(self.design["K"][0])
            for S in self.design["sets"].values():
                if S["A"]:
                    return len(S["A"][0])
        return None


def dt_of(b: Bundle) -> float | None:
    """The sampling time in seconds, where the spec gave one (``system.dt``)."""
    for d in (b.design, b.simulation):
        if d and d.get("dt"):
            return float(d["dt"])
    return None


@dataclass(frozen=True)
class ReportResult:
    path: Path
    sections: list[str]


def load_document(folder: Path, name: str) -> dict[str, Any] | None:
    """``folder``'s document ``name`` (``design``, ``simulation``, …) as ``report`` and
    ``export`` read it: the right kind, not from a newer umpc, valid against its schema and
    against itself (:mod:`umpc_cli.report.consistency`); ``None`` if absent. The caller
    has checked the folder against its manifest (:func:`verify_folder`)."""
    path = folder / schemas.FILES[name]
    if not path.exists():
        return None
    doc = read_json(path, kind=DOC_KINDS[name])
    check_version(doc.get("umpc_version"), str(path))
    return schemas.validate_document(name, doc, source=str(path))


def _load_trajectories(folder: Path, sim: dict[str, Any] | None) -> dict[str, np.ndarray] | None:
    path = folder / "trajectories.npz"
    if sim is None or not path.exists():
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            out = {k: np.asarray(data[k]) for k in TRAJECTORY_KEYS if k in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ArtifactError(f"{path}: corrupted artifact ({exc})") from None
    x = out.get("x")
    if x is None or x.ndim != 3 or x.shape[1] != sim["steps"] + 1:
        raise ArtifactError(f"{path}: corrupted artifact: x must be runs × (steps+1) × n with "
                            f"steps = {sim['steps']} (simulation.json), got "
                            f"{None if x is None else x.shape}")
    from umpc_cli.report.consistency import check_trajectories

    check_trajectories(out, sim, str(path))
    z = out.get("z")
    if z is not None and z.ndim == 3 and z.shape[2] > x.shape[2]:  # nominal ξ = (z_x, z_u)
        z = out["z"] = z[..., :x.shape[2]]  # of a rate-augmented design: its x-block
    if z is not None and (z.shape[:2] != (x.shape[0], x.shape[1] - 1) or np.isnan(z).all()):
        out.pop("z")
    return out


def load_bundle(folder: str | Path) -> Bundle:
    """Read and validate every artifact in ``folder``.

    Raises
    ------
    BadInputError
        ``folder`` is missing or holds no artifact.
    ArtifactError
        An artifact is unreadable, of the wrong kind, fails its schema, comes from a newer
        umpc, or is not part of a complete artifact set of ``manifest.json`` (names the file).
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise BadInputError(f"{folder}: no such directory (give the output folder of "
                            "umpc design/simulate/compare/verify-mwps)")
    verify_folder(folder)
    docs = {name: load_document(folder, name) for name in schemas.FILES}
    if all(d is None for d in docs.values()):
        raise BadInputError(f"{folder}: no artifact to report: expected one of "
                            f"{', '.join(schemas.FILES.values())}")
    return Bundle(folder, docs["design"], docs["simulation"], docs["comparison"],
                  docs["certificate"], _load_trajectories(folder, docs["simulation"]))
