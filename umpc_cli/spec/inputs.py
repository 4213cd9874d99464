"""What a spec reads besides itself, in data: the files it names (with their sha256), the
disturbance law and the initial state as written, for the ``certifies`` block of
certificate.json. ``data`` is the spec's plain mapping, ``folder`` the folder its relative
paths refer to."""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any


def _files(node: Any) -> list[str]:  # noqa: ANN401
    """Every ``file:`` value in a spec subtree (samples files of distributions, x₀ …)."""
    if isinstance(node, Mapping):
        out = [node["file"]] if isinstance(node.get("file"), str) else []
        return out + [f for v in node.values() for f in _files(v)]
    if isinstance(node, list | tuple):
        return [f for v in node for f in _files(v)]
    return []


def input_hashes(data: Mapping[str, Any], folder: Path) -> dict[str, str]:
    """``{file as written in the spec: sha256 of its bytes}`` for every file the spec names."""
    return {name: hashlib.sha256((Path(folder) / name).read_bytes()).hexdigest()
            for name in _files(data)}


def disturbance_law(data: Mapping[str, Any]) -> dict[str, Any]:
    """The spec's ``disturbance`` block as written (set, distribution, input matrix)."""
    return dict(data.get("disturbance") or {})


def initial_state_law(data: Mapping[str, Any], law: Any = None) -> Any:  # noqa: ANN401
    """``simulation.x0`` as written: a point, or a distribution of initial states, e.g.
    ``{"uniform": {"box": {...}}}``; for samples, ``{"samples": {"file": F, "rows": k}}``
    (``law``, the problem's :class:`~umpc_cli.core.initial_state.InitialState`,
    gives k; the file's sha256 is in :func:`input_hashes`)."""
    x0 = (data.get("simulation") or {}).get("x0")
    if isinstance(x0, Mapping) and isinstance(x0.get("samples"), Mapping):
        rows = getattr(getattr(law, "data", None), "shape", (None,))[0]
        x0 = {"samples": {**x0["samples"], **({"rows": int(rows)} if rows else {})}}
    return x0
