"""Size budgets checked before any work: the largest arrays a spec's sizes imply, estimated
from the sizes alone and refused (a spec error naming the field and the estimate) when
above :data:`MAX_ARRAY_BYTES`. The bounds are generous: every shipped config is far below.
"""

from __future__ import annotations

import math

from umpc_cli.spec.models import Spec

MAX_ARRAY_BYTES = 4 * 2**30
"""Largest estimated working set of one sized field (4 GiB, a sixth of the 24 GiB machine)."""
MAX_NORMALS = 100_000
"""Most template normals for smpc-ppi (each is one support-function LP per PPI step)."""
MAX_SYSTEM_ENTRY = 1e10
"""Largest |entry| of the system matrices (larger is a unit error; rescale the states)."""

Issue = tuple[str, str]
_F = 8  # bytes per float64


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def _over(path: str, what: str, need: float) -> Issue | None:
    if need <= MAX_ARRAY_BYTES:
        return None
    return (path, f"{what} needs about {_gib(need)}, above the budget of "
                  f"{_gib(MAX_ARRAY_BYTES)}; shrink it")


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
