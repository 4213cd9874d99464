"""Resumable Monte Carlo runs: each finished chunk is its own atomic, self-describing file.

Chunks live in ``DIR/.chunks/<command>-<key>/`` where ``key`` is the sha256 of everything
the numbers depend on (:func:`umpc_cli.artifacts.identity.run_identity`). Every chunk file
records, beside its arrays, the run's full key, its index and run range, the shape and
dtype of each array, a sha256 over them and an HMAC-SHA256 of the whole record under a key
that is not in the folder (:mod:`umpc_cli.artifacts.keys`). On resume a chunk is merged
only if all of these match what this run expects, its MAC verifies and its counts pass the
command's consistency check (e.g. ``0 ≤ successes ≤ missions``); anything else —
unreadable, truncated, edited, forged with a recomputed checksum, copied from another run
or another machine, without a record — is recomputed, and :attr:`ChunkStore.rejected` says
which and why. After Ctrl-C or SIGKILL the finished chunks stay; the same command resumes.
"""

from __future__ import annotations

import hashlib
import io
import json
import shutil
import zipfile
import zlib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from umpc_cli.artifacts.atomic import atomic_write_bytes, to_jsonable
from umpc_cli.artifacts.faults import fault_point
from umpc_cli.artifacts.identity import key_of
from umpc_cli.artifacts.keys import mac, verify
from umpc_cli.errors import ArtifactError, TimeLimitError

RECORD = "__chunk__"
FORMAT = 3

#: ``check(arrays, runs) -> None`` or the reason the chunk is inconsistent.
ChunkCheck = Callable[[Mapping[str, np.ndarray], int], "str | None"]


def arrays_sha256(arrays: Mapping[str, np.ndarray]) -> str:
    """sha256 over every array's name, dtype, shape and bytes (in name order)."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _signed(rec: Mapping[str, Any]) -> bytes:
    """The bytes a chunk record's MAC covers: the record but its ``mac``, canonical JSON
    (the arrays enter through their sha256)."""
    return json.dumps({k: v for k, v in rec.items() if k != "mac"}, sort_keys=True).encode()


class ChunkStore:
    """Finished chunks of one run, keyed by the run's defining metadata.

    ``runs`` (total) and ``chunk`` (size) fix each chunk's run range
    ``[i·chunk, min(runs, (i+1)·chunk))``; ``check`` tests a chunk's counts and shapes.
    """

    def __init__(self, out_dir: str | Path, command: str, meta: dict[str, Any], *,
                 runs: int | None = None, chunk: int | None = None,
                 check: ChunkCheck | None = None) -> None:
        self.meta = to_jsonable(meta)
        self.key = key_of({"command": command, **self.meta, "runs_total": runs,
                           "chunk_size": chunk})
        self.root = Path(out_dir) / ".chunks"
        self.command = command
        self.dir = self.root / f"{command}-{self.key[:16]}"
        self.runs, self.chunk, self.check = runs, chunk, check
        self.rejected: dict[int, str] = {}
        #: What the artifact records of where its runs came from (set by the command).
        self.provenance: dict[str, int] = {}

    def _path(self, i: int) -> Path:
        return self.dir / f"chunk-{i:06d}.npz"

    def span(self, i: int) -> tuple[int, int] | None:
        """(first run, runs) of chunk ``i``, when the store knows the sizes."""
        if self.runs is None or self.chunk is None:
            return None
        first = i * self.chunk
        return first, max(0, min(self.chunk, self.runs - first))

    def load(self, i: int) -> dict[str, np.ndarray] | None:
        """Chunk ``i`` if it was finished before by this very run and checks out;
        ``None`` if absent or rejected (the reason goes to :attr:`rejected`)."""
        p = self._path(i)
        if not p.exists():
            return None
        if (self.root.is_symlink() or self.dir.is_symlink() or p.is_symlink()
                or not p.is_file()):
            self.rejected[i] = "not a regular file in a real chunk folder"
            return None
        arrays, reason = self._read(p, i)
        if reason is not None:
            self.rejected[i] = reason
            return None
        return arrays

    def _read(self, p: Path, i: int) -> tuple[dict[str, np.ndarray], str | None]:
        try:
            with np.load(p, allow_pickle=False) as data:
                arrays = {k: np.asarray(data[k]) for k in data.files}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, zlib.error) as exc:
            return {}, f"unreadable ({type(exc).__name__})"
        raw = arrays.pop(RECORD, None)
        if raw is None or raw.ndim != 0 or raw.dtype.kind != "U":
            return {}, "no chunk record (written by an older umpc or edited)"
        try:
            rec = json.loads(str(raw))
            if not isinstance(rec, dict):
                raise ValueError
        except ValueError:
            return {}, "chunk record is not valid JSON"
        span = self.span(i)
        expected = {"format": FORMAT, "key": self.key, "index": i}
        if span is not None:
            expected.update(first=span[0], runs=span[1])
        for name, want in expected.items():
            if rec.get(name) != want:
                what = "another run's chunk (key)" if name == "key" else f"wrong {name}"
                return {}, f"{what}: recorded {rec.get(name)!r}, expected {want!r}"
        shapes = {k: [list(a.shape), a.dtype.str] for k, a in arrays.items()}
        if rec.get("arrays") != shapes:
            return {}, "arrays or shapes differ from the chunk record"
        if rec.get("sha256") != arrays_sha256(arrays):
            return {}, "checksum mismatch"
        if not verify(_signed(rec), rec.get("mac")):
            return {}, ("not authenticated (MAC under this machine's umpc key fails: forged, "
                        "edited, or written elsewhere)")
        if self.check is not None:
            problem = self.check(arrays, rec["runs"] if span is None else span[1])
            if problem is not None:
                return {}, f"inconsistent counts: {problem}"
        return arrays, None

    def _own_folders(self) -> None:
        """``.chunks`` and the run's folder must be real folders, not symlinks into
        somewhere else (a committed ``.chunks`` symlink would write and delete there)."""
        for d in (self.root, self.dir):
            if d.is_symlink():
                raise ArtifactError(f"{d}: is a symlink; umpc keeps chunks only in a real "
                                    "folder of the output folder (remove it)")

    def save(self, i: int, arrays: Mapping[str, np.ndarray]) -> None:
        """Write chunk ``i`` atomically with its record (and the run's metadata on first use)."""
        self._own_folders()
        if not (self.dir / "run.json").exists():
            atomic_write_bytes(self.dir / "run.json", json.dumps(
                {"key": self.key, "command": self.command, **self.meta},
                sort_keys=True, indent=1, default=str).encode())
        arrays = {k: np.asarray(v) for k, v in arrays.items()}
        span = self.span(i)
        rec = {"format": FORMAT, "key": self.key, "index": i,
               "arrays": {k: [list(a.shape), a.dtype.str] for k, a in arrays.items()},
               "sha256": arrays_sha256(arrays)}
        if span is not None:
            rec.update(first=span[0], runs=span[1])
        rec["mac"] = mac(_signed(rec))
        buf = io.BytesIO()
        np.savez(buf, **arrays, **{RECORD: np.array(json.dumps(rec, sort_keys=True))})
        atomic_write_bytes(self._path(i), buf.getvalue())
        fault_point("chunk-saved")

    def done(self) -> int:
        """Number of chunk files present (checked or not)."""
        return len(list(self.dir.glob("chunk-*.npz"))) if self.dir.exists() else 0

    def rejected_summary(self) -> str | None:
        """One line for the console: how many stored chunks were recomputed, and why."""
        if not self.rejected:
            return None
        reasons = sorted(set(self.rejected.values()))
        return (f"recomputed {len(self.rejected)} stored chunk(s) that did not check out: "
                + "; ".join(reasons[:3]) + (" …" if len(reasons) > 3 else ""))

    def clear(self) -> None:
        """Remove this run's chunks and every superseded chunk folder of the same command
        (called once the final artifacts are published)."""
        if self.root.is_symlink():
            return
        for d in [self.dir, *self.root.glob(f"{self.command}-*")]:
            if not d.is_symlink():
                shutil.rmtree(d, ignore_errors=True)
        if self.root.exists() and not any(self.root.iterdir()):
            self.root.rmdir()


def mission_check(length: int) -> ChunkCheck:
    """Counts of a chunk of missions: ``missions = runs``, ``0 ≤ successes ≤ missions``,
    ``stage_safe`` of one count per stage with ``successes ≤ stage_safe_t ≤ missions``."""

    def check(a: Mapping[str, np.ndarray], runs: int) -> str | None:
        try:
            n, s, st = int(a["missions"]), int(a["successes"]), np.asarray(a["stage_safe"])
        except (KeyError, TypeError, ValueError) as exc:
            return f"missing or malformed count ({exc})"
        if n != runs:
            return f"missions = {n}, expected {runs}"
        if not 0 <= s <= n:
            return f"successes = {s} outside [0, {n}]"
        if st.shape != (length,) or not np.all((st >= s) & (st <= n)):
            return f"stage_safe must be {length} counts in [{s}, {n}]"
        return None

    return check


def simulation_check(steps: int, n: int, m: int) -> ChunkCheck:
    """Shapes of a chunk of closed-loop runs: ``x`` runs × (steps+1) × n, ``u`` runs ×
    steps × m, ``w``/``z`` runs × steps × n, per-step arrays runs × steps; finite states."""
    want = {"x": (steps + 1, n), "u": (steps, m), "w": (steps, n), "z": (steps, n),
            "status": (steps,), "value": (steps,), "solve_time_s": (steps,)}

    def check(a: Mapping[str, np.ndarray], runs: int) -> str | None:
        for name, tail in want.items():
            if name not in a:
                return f"{name} missing"
            if a[name].shape != (runs, *tail):
                return f"{name} has shape {a[name].shape}, expected {(runs, *tail)}"
        if "fallbacks" in a and not 0 <= int(a["fallbacks"]) <= runs * steps:
            return f"fallbacks = {int(a['fallbacks'])} outside [0, {runs * steps}]"
        return None

    return check


MEMORY_BUDGET_BYTES = 4 << 30
"""Largest set of run arrays a command holds in memory at once (4 GiB of the machine's 24)."""


def check_run_size(command: str, runs: int, steps: int, n: int, m: int,
                   fix: str = "lower --runs or --steps") -> None:
    """Refuse, before any work, runs whose arrays (x, u, w, z, status, value, solve times:
    ``runs · steps · (3n + m + 3)`` numbers) exceed :data:`MEMORY_BUDGET_BYTES`.

    Raises
    ------
    TimeLimitError
        Over the budget (exit 3, naming it and the sizes).
    """
    need = 8 * runs * (steps + 1) * (3 * n + m + 3)
    if need > MEMORY_BUDGET_BYTES:
        raise TimeLimitError(
            f"{command}: {runs} runs × {steps} steps need {need / 2**30:.3g} GiB of run "
            f"arrays, over the memory budget of {MEMORY_BUDGET_BYTES / 2**30:.0f} GiB; {fix}")
