"""Atomic writes: temporary file in the target's folder, fsync, then ``os.replace``.

An artifact is written whole or not at all (the contract); an interrupted write leaves
the previous file intact and no temporary file behind.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.faults import fault_point
from umpc_cli.errors import ArtifactError


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (creating parent folders).

    Raises
    ------
    ArtifactError
        If the folder cannot be created or the file cannot be written.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise ArtifactError(f"cannot write {path}: {exc.strerror or exc}") from exc
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; artifacts are ordinary files
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        fault_point("tmp-written")
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise ArtifactError(f"cannot write {path}: {exc.strerror or exc}") from exc
        raise
    try:
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass
    return path


def to_jsonable(obj: Any) -> Any:  # noqa: ANN401
    """numpy → plain Python (arrays as nested lists, numbers as floats/ints)."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating | float):
        return float(obj)
    return obj


def dumps(doc: dict[str, Any]) -> str:
    """JSON text with ``allow_nan=False``: a non-finite number is an error, never ``NaN``.

    Raises
    ------
    ArtifactError
        If the document holds NaN or ±inf.
    """
    try:
        return json.dumps(to_jsonable(doc), indent=2, allow_nan=False, ensure_ascii=False) + "\n"
    except ValueError as exc:
        raise ArtifactError(f"artifact holds a non-finite number: {exc}") from exc


def write_json(path: str | Path, doc: dict[str, Any]) -> Path:
    """Validate-free atomic JSON write (callers build documents with the report layer)."""
    return atomic_write_bytes(path, dumps(doc).encode("utf-8"))


def npz_bytes(**arrays: np.ndarray) -> bytes:
    """A compressed ``.npz`` in memory."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue()


def write_npz(path: str | Path, **arrays: np.ndarray) -> Path:
    """Atomic compressed ``.npz``."""
    return atomic_write_bytes(path, npz_bytes(**arrays))


def read_json(path: str | Path, kind: str | None = None) -> dict[str, Any]:
    """Read an artifact; ``kind`` must match when given.

    Raises
    ------
    ArtifactError
        Unreadable file, invalid JSON, or the wrong ``kind`` (message names the file).
    """
    path = Path(path)
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ArtifactError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArtifactError(f"{path}: cannot read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise ArtifactError(f"{path}: corrupted artifact, invalid JSON at line {exc.lineno}, "
                            f"column {exc.colno}: {exc.msg}") from None
    if not isinstance(doc, dict):
        raise ArtifactError(f"{path}: corrupted artifact, expected a JSON object")
    if kind is not None and doc.get("kind") != kind:
        raise ArtifactError(f"{path}: expected an artifact of kind {kind!r}, "
                            f"found {doc.get('kind')!r}")
    return doc
