"""Size budgets checked before any work: the largest arrays a spec's sizes imply, estimated
from the sizes alone and refused (a spec error naming the field and the estimate) when
above :data:`MAX_ARRAY_BYTES`. The bounds are generous: every shipped config is far below.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

from pydantic import BaseModel

from umpc_cli.spec.models import SetSpec, Spec
from umpc_cli.spec.yaml_io import join_path

MAX_ARRAY_BYTES = 4 * 2**30
"""Largest estimated working set of one sized field (4 GiB, a sixth of the 24 GiB machine)."""
MAX_NORMALS = 100_000
"""Most template normals for smpc-ppi (each is one support-function LP per PPI step)."""
MAX_SYSTEM_ENTRY = 1e10
"""Largest |entry| of the system matrices (larger is a unit error; rescale the states)."""

MAX_SET_ROWS = 1000
"""Most vertices (``vertices``) or facets (``polytope``) of one set. The designs' work grows
with them — in the plane every edge of W is a facet of each term of the minimal RPI sum,
and each is a support LP — so a 20,000-vertex W would run for many minutes; refused at
once instead (docs/scaling.md)."""

Issue = tuple[str, str]
_F = 8  # bytes per float64


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def _over(path: str, what: str, need: float) -> Issue | None:
    if need <= MAX_ARRAY_BYTES:
        return None
    return (path, f"{what} needs about {_gib(need)}, above the budget of "
                  f"{_gib(MAX_ARRAY_BYTES)}; shrink it")


def _sets(node: Any, path: str = "") -> Iterator[tuple[str, SetSpec]]:  # noqa: ANN401
    """Every set of the spec, with its field path."""
    if isinstance(node, SetSpec):
        yield path, node
    elif isinstance(node, BaseModel):
        for name in type(node).model_fields:
            yield from _sets(getattr(node, name), join_path(path, name))
    elif isinstance(node, list | tuple) and node and isinstance(node[0], BaseModel):
        for i, v in enumerate(node):
            yield from _sets(v, join_path(path, i))
    elif isinstance(node, dict):
        for k, v in node.items():
            yield from _sets(v, join_path(path, str(k)))


def set_issues(spec: Spec) -> list[Issue]:
    """Sets with more than :data:`MAX_SET_ROWS` vertices or facets."""
    found = []
    for path, S in _sets(spec):
        if S.kind not in ("vertices", "polytope"):
            continue
        rows = len(S.value) if S.kind == "vertices" else len(S.value.b)
        if rows > MAX_SET_ROWS:
            what = "vertices" if S.kind == "vertices" else "facets (rows of A, b)"
            found.append((join_path(path, S.kind),
                          f"{rows} {what}; at most {MAX_SET_ROWS} are allowed (the design's "
                          "work grows with each: see docs/scaling.md); give a box, a ball or "
                          "a smaller polytope that contains the set"))
    return found


def size_issues(spec: Spec, n: int, m: int) -> list[Issue]:
    """Every size above its budget, as ``(path, message)`` (n states, m inputs)."""
    c = spec.controller
    N = spec.horizon
    found: list[Issue | None] = [
        # the condensed prediction matrix (N n × N m), built by the QP-based methods
        _over("horizon", f"a horizon of {N} (prediction matrix {N * n}×{N * m})",
              float(N * n) * float(N * m) * _F),
    ]
    if c.method == "mwcc-dp" and c.grid is not None:
        s = c.grid.states if isinstance(c.grid.states, list) else [c.grid.states] * n
        u = c.grid.inputs if isinstance(c.grid.inputs, list) else [c.grid.inputs] * m
        G, U = math.prod(s), math.prod(u)
        L = c.mission.length if c.mission is not None else N
        found.append(_over("controller.grid.states",
                           f"a grid of {G:.3g} states × {U} inputs (cost table and {L} "
                           "value/policy layers)", float(G) * (U + 2 * L) * _F))
    if c.method == "smpc-ppi" and c.normals is not None and c.normals > MAX_NORMALS:
        found.append(("controller.normals",
                      f"{c.normals} normals need about {_gib(float(c.normals) * n * N * _F)} "
                      f"and one LP each per step; at most {MAX_NORMALS} are allowed"))
    x0 = spec.simulation.x0
    if isinstance(x0, list | tuple) and any(abs(float(v)) > MAX_SYSTEM_ENTRY for v in x0):
        found.append(("simulation.x0", f"entries must be at most {MAX_SYSTEM_ENTRY:g} in "
                      "magnitude (a larger state is a unit error; rescale the states)"))
    ms = c.mission
    if ms is not None:
        for key in ("estimate_samples", "max_samples", "pool_batch"):
            k = getattr(ms, key)
            if k is not None:  # rollouts of n states over the mission
                found.append(_over(f"controller.mission.{key}",
                                   f"{key} = {k} rollouts of {ms.length} steps",
                                   float(k) * ms.length * (n + m) * _F))
    return [f for f in found if f is not None]
