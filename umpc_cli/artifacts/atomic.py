"""Atomic writes: temporary file in the target's folder, fsync, then ``os.replace``.

An artifact is written whole or not at all (the contract); an interrupted write leaves
the previous file intact and no temporary file behind.
"""

from __future__ import annotations

import io
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any, BinaryIO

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
    """A ``.npz`` in memory, as ``np.savez_compressed`` writes it but for arrays that do not
    compress: simulated states and disturbances shrink by ~8 % at 0.1 s per 4 MB, so an
    array whose first 64 kB deflate to more than 90 % is stored as it is (``np.load``
    reads both; DC-DC's 10⁴ × 25 trajectories: 10.3 MB in 0.05 s, not 9.5 MB in 1.2 s)."""
    import time
    import zipfile
    import zlib

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for name, a in arrays.items():
            a = np.asanyarray(a)
            head = np.ascontiguousarray(a).reshape(-1).view(np.uint8)[:1 << 16].tobytes()
            info = zipfile.ZipInfo(name + ".npy", date_time=time.localtime(time.time())[:6])
            info.compress_type = zipfile.ZIP_DEFLATED
            if len(head) >= 1 << 12 and len(zlib.compress(head, 1)) > 0.9 * len(head):
                info.compress_type = zipfile.ZIP_STORED
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, a, allow_pickle=False)
    return buf.getvalue()


def write_npz(path: str | Path, **arrays: np.ndarray) -> Path:
    """Atomic compressed ``.npz``."""
    return atomic_write_bytes(path, npz_bytes(**arrays))


MAX_JSON_BYTES = 256 << 20
"""Largest JSON artifact read (256 MiB; a design's DP tables are the largest umpc writes)."""


def open_artifact(path: str | Path, limit: int | None = None) -> BinaryIO:
    """Open a file of an artifact folder for reading: a regular file, not a symlink (a
    committed symlink could name any file of the machine), not a FIFO or device (which
    would block or never end), at most ``limit`` bytes.

    Raises
    ------
    FileNotFoundError
        Absent.
    ArtifactError
        Anything else above (the message names the file, never its content).
    """
    path = Path(path)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise ArtifactError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if stat.S_ISLNK(st.st_mode):
        raise ArtifactError(f"{path}: is a symlink; an artifact folder holds its own files "
                            "only")
    if not stat.S_ISREG(st.st_mode):
        raise ArtifactError(f"{path}: not a regular file (a FIFO, device or folder)")
    if limit is not None and st.st_size > limit:
        raise ArtifactError(f"{path}: too large ({st.st_size} bytes; the limit is {limit})")
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError as exc:
        raise ArtifactError(f"{path}: cannot read ({exc.strerror or exc})") from None
    fh = os.fdopen(fd, "rb")
    if not stat.S_ISREG(os.fstat(fd).st_mode):  # swapped between lstat and open
        fh.close()
        raise ArtifactError(f"{path}: not a regular file")
    return fh


def read_artifact_bytes(path: str | Path, limit: int = MAX_JSON_BYTES) -> bytes:
    """The bytes of an artifact file checked by :func:`open_artifact` (read at most
    ``limit`` + 1 bytes, whatever the file claims)."""
    with open_artifact(path, limit) as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:
        raise ArtifactError(f"{path}: too large (the limit is {limit} bytes)")
    return data


def read_json(path: str | Path, kind: str | None = None) -> dict[str, Any]:
    """Read an artifact; ``kind`` must match when given.

    Raises
    ------
    ArtifactError
        Unreadable file, a symlink, not a regular file, over :data:`MAX_JSON_BYTES`,
        invalid JSON, or the wrong ``kind`` (message names the file).
    """
    path = Path(path)
    try:
        doc = json.loads(read_artifact_bytes(path).decode("utf-8"))
    except FileNotFoundError:
        raise ArtifactError(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ArtifactError(f"{path}: cannot read ({exc})") from None
    except RecursionError:
        raise ArtifactError(f"{path}: corrupted artifact, nested too deeply") from None
    except json.JSONDecodeError as exc:
        raise ArtifactError(f"{path}: corrupted artifact, invalid JSON at line {exc.lineno}, "
                            f"column {exc.colno}: {exc.msg}") from None
    if not isinstance(doc, dict):
        raise ArtifactError(f"{path}: corrupted artifact, expected a JSON object")
    if kind is not None and doc.get("kind") != kind:
        raise ArtifactError(f"{path}: expected an artifact of kind {kind!r}, "
                            f"found {doc.get('kind')!r}")
    return doc
