"""What a spec reads besides itself, in data: the files it names (with their sha256) and
the disturbance law as written, for the ``certifies`` block of certificate.json."""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

from umpc_cli.spec import LoadedSpec


def _files(node: Any) -> list[str]:  # noqa: ANN401
    """Every ``file:`` value in a spec subtree (samples files of distributions, x₀ …)."""
    if isinstance(node, dict):
        out = [node["file"]] if isinstance(node.get("file"), str) else []
        return out + [f for v in node.values() for f in _files(v)]
    if isinstance(node, list):
        return [f for v in node for f in _files(v)]
    return []


def input_hashes(loaded: LoadedSpec) -> dict[str, str]:
    """``{file as written in the spec: sha256 of its bytes}`` for every file the spec names."""
    data = loaded.doc.data
    out: dict[str, str] = {}
    for name in _files(data):
        out[name] = hashlib.sha256(Path(loaded.folder / name).read_bytes()).hexdigest()
    return out


def disturbance_law(loaded: LoadedSpec) -> dict[str, Any]:
    """The spec's ``disturbance`` block as data (set, distribution, and any input matrix)."""
    return dict(loaded.doc.data.get("disturbance") or {})


def initial_state_law(loaded: LoadedSpec) -> Any:  # noqa: ANN401
    """``simulation.x0`` as written: a point, or a distribution of initial states."""
    return (loaded.doc.data.get("simulation") or {}).get("x0")
