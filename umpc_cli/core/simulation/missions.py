"""Monte Carlo missions for the mission-wide probability of safety (MWPS, (7.4)).

``run_missions`` simulates missions in chunks (chunk i holds runs ``i·chunk …``; run j uses
the disturbance stream ``SeedSequence(seed, spawn_key=(j, 0))`` and the controller stream
``(j, 1)``, so a chunk's counts depend only on (seed, chunk index, chunk size) and a run
can be resumed chunk by chunk). The counts go to the verification primitives of
:mod:`umpc_cli.core.verification.mwps` (certificate, sequential certificate, (7.8)).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from umpc_cli.core.controllers.base import Controller, build_controller
from umpc_cli.core.initial_state import InitialState
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.simulation.plant import UserPlant
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification.mwps import MissionCounts, combine, mission_outcomes
from umpc_cli.errors import BadInputError


def run_chunk(design: Design, x0: np.ndarray | InitialState, *, index: int, chunk: int,
              missions: int, length: int, seed: int, safe_set: ConvexSet,
              controller: Controller | None = None, plant: UserPlant | None = None
              ) -> MissionCounts:
    """Missions ``index·chunk … min(missions, (index+1)·chunk) − 1`` (one chunk); for a law
    of x₀, mission j draws its own from ``SeedSequence(seed, spawn_key=(j, 2))``, so the
    MWPS is that of x₀ ~ D and the counts do not depend on the chunk size. ``plant``: the
    user's plant in place of the model (:mod:`.plant`)."""
    first = index * chunk
    runs = min(chunk, missions - first)
    if runs <= 0:
        raise BadInputError(f"chunk {index} is empty ({missions} missions, chunk {chunk})")
    res = run_closed_loop(design, x0, steps=length, runs=runs, seed=seed, first_run=first,
                          controller=controller, plant=plant)
    ok, inside = mission_outcomes(res.x, safe_set)
    return MissionCounts(runs, int(ok.sum()), inside.sum(axis=0), (int(ok.sum()),), chunk,
                         bool(design.info.get("missions_independent", True)))


def run_missions(design: Design, x0: np.ndarray, *, missions: int, length: int, seed: int,
                 chunk: int, safe_set: ConvexSet,
                 progress: Callable[[int, int], None] | None = None) -> MissionCounts:
    """All missions, chunk by chunk (one controller object reused); ``progress(done, total)``."""
    if missions < 1 or chunk < 1 or length < 1:
        raise BadInputError("missions, chunk and length must be ≥ 1")
    ctrl = build_controller(design)
    parts = []
    for i in range(math.ceil(missions / chunk)):
        parts.append(run_chunk(design, x0, index=i, chunk=chunk, missions=missions,
                               length=length, seed=seed, safe_set=safe_set, controller=ctrl))
        if progress is not None:
            progress(sum(p.missions for p in parts), missions)
    return combine(parts)
