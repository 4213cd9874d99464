"""Artifact sets that commit atomically, and the manifest that says which sets are complete.

A command's files (``simulate``: ``simulation.json`` and ``trajectories.npz``) are written,
fsynced, into a staging folder beside the target (``DIR/.staging-<set>-<pid>-<rand>/``),
together with the next ``manifest.json``. Publishing is renames only — each file into
``DIR``, then ``manifest.json`` last — so a full disk fails while staging and leaves the
previous complete set untouched. ``manifest.json`` holds, per set, each file's sha256,
the spec hash, the runs and the seed. A reader trusts a file only if the manifest lists it
with that hash (:func:`verify_folder`): a crash in the middle of publishing leaves files
whose hashes do not match the manifest, and that folder is refused, naming the file.
"""

from __future__ import annotations

import hashlib
import json
import os
import secrets
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import umpc_cli
from umpc_cli.artifacts.atomic import (
    atomic_write_bytes,
    dumps,
    npz_bytes,
    open_artifact,
    read_artifact_bytes,
)
from umpc_cli.artifacts.faults import fault_point
from umpc_cli.errors import ArtifactError

MANIFEST = "manifest.json"
FORMAT = 1
#: Files umpc publishes; any of them in a folder must belong to a complete set.
ARTIFACT_FILES = ("design.json", "simulation.json", "trajectories.npz", "comparison.json",
                  "certificate.json", "controller.json", "umpc_controller.h", "umpc_controller.c",
                  # the implicit law's solver (DAQP, copied beside the C controller)
                  "daqp.c", "auxiliary.c", "factorization.c", "daqp.h", "auxiliary.h",
                  "factorization.h", "types.h", "constants.h", "LICENSE-DAQP")


MAX_FILE_BYTES = 16 << 30
"""Largest artifact file hashed (16 GiB: trajectories of the 4 GiB run budget, compressed)."""
MAX_MANIFEST_BYTES = 1 << 20


def file_sha256(path: Path) -> str:
    """sha256 of an artifact file (a regular file, no symlink: :func:`open_artifact`)."""
    h = hashlib.sha256()
    with open_artifact(path, MAX_FILE_BYTES) as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def read_manifest(folder: Path) -> dict[str, Any] | None:
    """``DIR/manifest.json`` (``None`` if absent).

    Raises
    ------
    ArtifactError
        Unreadable or malformed, or written by a newer umpc.
    """
    path = folder / MANIFEST
    if not os.path.lexists(path):
        return None
    try:
        doc = json.loads(read_artifact_bytes(path, MAX_MANIFEST_BYTES).decode("utf-8"))
    except RecursionError:
        raise ArtifactError(f"{path}: corrupted manifest (nested too deeply)") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise ArtifactError(f"{path}: corrupted manifest ({exc})") from None
    if (not isinstance(doc, dict) or doc.get("format") != FORMAT
            or not isinstance(doc.get("sets"), dict)):
        raise ArtifactError(f"{path}: corrupted manifest (expected format {FORMAT} with 'sets')")
    check_version(doc.get("umpc_version"), str(path))
    for name, s in doc["sets"].items():
        if not (isinstance(s, dict) and isinstance(s.get("files"), dict)
                and all(isinstance(v, str) for v in s["files"].values())):
            raise ArtifactError(f"{path}: corrupted manifest (set {name!r} has no file hashes)")
        strange = sorted(f for f in s["files"] if f not in ARTIFACT_FILES)
        if strange:  # a manifest names umpc's own files only: never ../../etc/passwd
            raise ArtifactError(f"{path}: corrupted manifest (set {name!r} lists "
                                f"{len(strange)} file(s) umpc does not publish; expected "
                                f"only {', '.join(ARTIFACT_FILES)})")
    return doc


def _version_tuple(text: str) -> tuple[int, ...] | None:
    try:
        return tuple(int(p) for p in text.split("+")[0].split(".")[:3])
    except (AttributeError, ValueError):
        return None


def check_version(version: Any, source: str) -> None:  # noqa: ANN401
    """Refuse what a newer umpc wrote (its fields may mean something this one cannot read).

    Raises
    ------
    ArtifactError
        ``version`` is not a version string, or is newer than this umpc.
    """
    mine = _version_tuple(umpc_cli.__version__)
    theirs = _version_tuple(version) if isinstance(version, str) else None
    if theirs is None:
        raise ArtifactError(f"{source}: umpc_version {version!r} is not a version number")
    if mine is not None and theirs[:2] > mine[:2]:
        raise ArtifactError(f"{source}: written by umpc {version}, newer than this umpc "
                            f"{umpc_cli.__version__}; upgrade umpc to read it")


@dataclass
class StagedSet:
    """The files of one command's artifact set, staged beside ``folder``."""

    folder: Path
    name: str
    meta: dict[str, Any]
    staging: Path
    files: dict[str, str] = field(default_factory=dict)

    def write_bytes(self, filename: str, data: bytes) -> Path:
        atomic_write_bytes(self.staging / filename, data)
        self.files[filename] = hashlib.sha256(data).hexdigest()
        return self.folder / filename

    def write_json(self, filename: str, doc: dict[str, Any]) -> Path:
        return self.write_bytes(filename, dumps(doc).encode("utf-8"))

    def write_npz(self, filename: str, **arrays: Any) -> Path:  # noqa: ANN401
        return self.write_bytes(filename, npz_bytes(**arrays))

    def publish(self) -> None:
        """Stage the next manifest, then rename every file into place, the manifest last."""
        try:
            current = read_manifest(self.folder)
        except ArtifactError:
            current = None  # a corrupt manifest vouches for nothing; it is replaced
        sets = dict(current["sets"]) if current else {}
        stale: set[str] = set()
        for other in [k for k, s in sets.items() if set(s["files"]) & set(self.files)]:
            # a set whose files this one replaces is superseded; its other files (the C pair
            # of an earlier `export --format c` beside a new controller.json) go with it
            stale |= set(sets.pop(other)["files"]) - set(self.files)
        sets[self.name] = {"files": dict(self.files), **self.meta,
                           "created": datetime.now(UTC).isoformat(timespec="seconds")}
        manifest = {"format": FORMAT, "umpc_version": umpc_cli.__version__, "sets": sets}
        atomic_write_bytes(self.staging / MANIFEST,
                           json.dumps(manifest, indent=2, sort_keys=True).encode())
        fault_point("staged")
        try:
            for filename in self.files:
                os.replace(self.staging / filename, self.folder / filename)
                fault_point("published-file")
            for filename in sorted(stale):  # before the manifest: none left unlisted by it
                (self.folder / filename).unlink(missing_ok=True)
            _fsync_dir(self.folder)
            os.replace(self.staging / MANIFEST, self.folder / MANIFEST)
        except OSError as exc:
            raise ArtifactError(f"cannot publish into {self.folder}: {exc.strerror or exc}"
                                ) from exc
        _fsync_dir(self.folder)


@contextmanager
def artifact_set(folder: str | Path, name: str, **meta: Any) -> Iterator[StagedSet]:  # noqa: ANN401
    """Stage the files written in the block; publish them when it ends without error.
    On any error (a full disk, Ctrl-C) the staging folder is removed and ``folder`` keeps
    its previous complete set."""
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        staging = folder / f".staging-{name}-{os.getpid()}-{secrets.token_hex(4)}"
        staging.mkdir()
    except OSError as exc:
        raise ArtifactError(f"cannot write into {folder}: {exc.strerror or exc}") from exc
    staged = StagedSet(folder, name, dict(meta), staging)
    try:
        yield staged
        staged.publish()
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def verify_folder(folder: Path) -> dict[str, dict[str, Any]]:
    """The complete, consistent artifact sets of ``folder`` (set name → manifest entry).

    A set none of whose files is present was removed and is skipped.

    Raises
    ------
    ArtifactError
        An artifact file that no manifest entry vouches for, a set with a file missing or
        whose hash differs (the folder mixes runs), sets from different specs.
    """
    manifest = read_manifest(folder)
    sets = manifest["sets"] if manifest else {}
    listed: dict[str, str] = {}
    present: dict[str, dict[str, Any]] = {}
    for name, s in sets.items():
        here = [f for f in s["files"] if os.path.lexists(folder / f)]
        if not here:
            continue
        for f, digest in s["files"].items():
            if not os.path.lexists(folder / f):
                raise ArtifactError(f"{folder / f}: missing from the '{name}' artifact set "
                                    f"(manifest.json lists it); re-run the command")
            if file_sha256(folder / f) != digest:
                raise ArtifactError(
                    f"{folder / f}: does not match manifest.json (set '{name}'): the folder "
                    "mixes files of different runs (an interrupted publish or an edit); "
                    "re-run the command")
            listed[f] = name
        present[name] = s
    for f in ARTIFACT_FILES:
        if os.path.lexists(folder / f) and f not in listed:
            raise ArtifactError(
                f"{folder / f}: not part of a complete artifact set (no entry in "
                f"{folder / MANIFEST}): written by an interrupted run, an older umpc, or by "
                "hand; re-run the command that writes it")
    specs = {s.get("spec_sha256") for s in present.values() if s.get("spec_sha256")}
    if len(specs) > 1:
        by = ", ".join(f"{n}: {str(s.get('spec_sha256'))[:12]}" for n, s in present.items())
        raise ArtifactError(f"{folder}: artifact sets come from different specs ({by}); "
                            "use one output folder per spec")
    return present

