"""Resumable Monte Carlo runs: each finished chunk is its own atomic file.

Chunks live in ``DIR/.chunks/<command>-<key>/`` where ``key`` hashes everything the
numbers depend on (spec hash, method, seed, chunk size, run count, umpc version, options),
so a changed spec or seed never mixes with old chunks. After Ctrl-C the finished chunks
stay; the same command picks them up. A chunk file that cannot be read is recomputed.
"""

from __future__ import annotations

import hashlib
import io
import json
import shutil
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.atomic import atomic_write_bytes, to_jsonable


class ChunkStore:
    """Finished chunks of one run, keyed by the run's defining metadata."""

    def __init__(self, out_dir: str | Path, command: str, meta: dict[str, Any]) -> None:
        text = json.dumps(to_jsonable(meta), sort_keys=True)
        key = hashlib.sha256(text.encode()).hexdigest()[:16]
        self.dir = Path(out_dir) / ".chunks" / f"{command}-{key}"
        self.meta = meta
        self._text = text

    def _path(self, i: int) -> Path:
        return self.dir / f"chunk-{i:06d}.npz"

    def load(self, i: int) -> dict[str, np.ndarray] | None:
        """Chunk i if it was finished before (``None`` if absent or unreadable)."""
        p = self._path(i)
        if not p.exists():
            return None
        try:
            with np.load(p) as data:
                return {k: data[k] for k in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError):
            return None

    def save(self, i: int, arrays: dict[str, np.ndarray]) -> None:
        """Write chunk i atomically (and the run manifest on first use)."""
        if not (self.dir / "manifest.json").exists():
            atomic_write_bytes(self.dir / "manifest.json", self._text.encode())
        buf = io.BytesIO()
        np.savez(buf, **arrays)
        atomic_write_bytes(self._path(i), buf.getvalue())

    def done(self) -> int:
        """Number of finished chunk files."""
        return len(list(self.dir.glob("chunk-*.npz"))) if self.dir.exists() else 0

    def clear(self) -> None:
        """Remove the chunks once the final artifact is written."""
        shutil.rmtree(self.dir, ignore_errors=True)
        parent = self.dir.parent
        if parent.exists() and not any(parent.iterdir()):
            parent.rmdir()
