"""Designs kept for the next command in the same folder, authenticated (issue 26.5).

``design.json`` holds what the contract names, not everything a controller is built from
(the method's internal rows, the mwcc-dp tables). So a command that designs also keeps the
whole design in ``DIR/.designs/<method>-<key>.pkl``: one line of JSON — the record: format,
:func:`~umpc_cli.artifacts.identity.design_key`, method, spec sha256, umpc version, the
payload's sha256 and an HMAC-SHA256 of all of these under umpc's key
(:mod:`umpc_cli.artifacts.keys`, the key the resumable chunks use) — then the pickled design.

A later command loads it only if the file is a regular file in a real ``.designs`` folder,
its record names this very key, format and umpc version, the payload has the recorded
sha256 and the MAC verifies. The payload is unpickled only after all of that holds, so a
file written by anyone without the key (committed by a pull request, edited, copied from
another machine) is never unpickled: the design is recomputed and :attr:`Rejected.reason`
says why.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import umpc_cli
from umpc_cli.artifacts.atomic import atomic_write_bytes, open_artifact
from umpc_cli.artifacts.keys import mac, verify
from umpc_cli.errors import ArtifactError

FOLDER = ".designs"
FORMAT = 1
KEEP = 8
MAX_BYTES = 1 << 30  # mwcc-dp's tables of 2001 cells pickle to ~1 MB


@dataclass(frozen=True)
class Rejected:
    """A stored design that was not loaded, and why (for the console)."""

    path: Path
    reason: str


def design_path(folder: str | Path, method: str, key: str) -> Path:
    """Where the design of ``method`` under ``key`` is kept in ``folder``."""
    return Path(folder) / FOLDER / f"{method}-{key[:32]}.pkl"


def _record_bytes(rec: dict[str, Any]) -> bytes:
    return json.dumps({k: v for k, v in rec.items() if k != "mac"}, sort_keys=True).encode()


def save_design(folder: str | Path, design: Any, key: str, *,  # noqa: ANN401 - a core Design
                method: str, spec_sha256: str) -> Path | None:
    """Keep ``design`` for reuse (and the :data:`KEEP` newest before it); ``None`` when it
    cannot be kept (a design that does not pickle, a ``.designs`` that is no real folder,
    a read-only folder): reuse is an optimization, never a reason to fail."""
    root = Path(folder) / FOLDER
    try:
        payload = pickle.dumps(design, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError):
        return None
    rec = {"format": FORMAT, "key": key, "method": method, "spec_sha256": spec_sha256,
           "umpc_version": umpc_cli.__version__,
           "payload_sha256": hashlib.sha256(payload).hexdigest()}
    rec["mac"] = mac(_record_bytes(rec))
    path = design_path(folder, method, key)
    try:
        if root.is_symlink() or (root.exists() and not root.is_dir()):
            return None
        root.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(path, json.dumps(rec, sort_keys=True).encode() + b"\n" + payload)
        kept = sorted((p for p in root.glob("*.pkl") if not p.is_symlink()),
                      key=lambda p: p.stat().st_mtime_ns, reverse=True)
        for old in kept[KEEP:]:  # the newest KEEP designs stay (a few methods, seeds, laws)
            old.unlink(missing_ok=True)
    except (OSError, ArtifactError):
        return None
    return path


def load_design(folder: str | Path, method: str, key: str) -> Any | Rejected | None:  # noqa: ANN401
    """The design kept under ``key`` in ``folder``: the design, ``None`` if there is none,
    or :class:`Rejected` naming why the stored file is not trusted."""
    path = design_path(folder, method, key)
    root = path.parent
    if not os.path.lexists(path):
        return None
    if root.is_symlink() or not root.is_dir():
        return Rejected(path, f"{FOLDER} is not a real folder")
    try:
        with open_artifact(path, MAX_BYTES) as fh:
            head = fh.readline(1 << 16)
            payload = fh.read()
    except (OSError, ArtifactError) as exc:
        return Rejected(path, str(exc))
    try:
        rec = json.loads(head)
        if not isinstance(rec, dict):
            raise ValueError
    except ValueError:
        return Rejected(path, "no valid record")
    expected = {"format": FORMAT, "key": key, "method": method,
                "umpc_version": umpc_cli.__version__}
    for name, want in expected.items():
        if rec.get(name) != want:
            return Rejected(path, f"its {name} is {rec.get(name)!r}, this run needs {want!r}")
    if rec.get("payload_sha256") != hashlib.sha256(payload).hexdigest():
        return Rejected(path, "checksum mismatch")
    if not verify(_record_bytes(rec), rec.get("mac")):
        return Rejected(path, "not authenticated (MAC under this machine's umpc key fails: "
                              "forged, edited, or written elsewhere)")
    try:
        return pickle.loads(payload)  # noqa: S301 - authenticated above, written by umpc
    except Exception as exc:  # noqa: BLE001 - e.g. a class renamed since: design again
        return Rejected(path, f"unreadable ({type(exc).__name__})")
