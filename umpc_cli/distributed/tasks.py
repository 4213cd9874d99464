"""The chunks of umpc's Monte Carlo runs, as pure picklable work (see :mod:`.chunks`).

Each chunk builds its own controller from the design (for missions, one controller per
process serves every chunk where it is ``chunk_independent``, e.g. smpc-mwps): the region
cache of a parametric controller keeps critical regions across calls, and a parameter within
the 1e-9 tolerance
of two cached regions gets the optimizer of whichever region is tried first, so a
controller reused across chunks makes chunk i depend, in the last bits, on the chunks run
before it (measured: up to 1e-9 on AC9). A fresh controller costs 0.1–5 ms per chunk and
makes every chunk a function of (design, seed, chunk index, chunk size) alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from umpc_cli.core.controllers.base import Controller, build_controller
from umpc_cli.core.distributions import Distribution
from umpc_cli.core.initial_state import InitialState
from umpc_cli.core.sets.base import ConvexSet
from umpc_cli.core.simulation import missions
from umpc_cli.core.simulation.closed_loop import run_closed_loop
from umpc_cli.core.simulation.plant import UserPlant
from umpc_cli.core.synthesis.registry import Design
from umpc_cli.core.verification import mwps

STATS_PREFIX = "stats."


def _size(total: int, chunk: int, index: int) -> int:
    return min(chunk, total - index * chunk)


@dataclass(frozen=True, eq=False)
class SimulationChunks:
    """Closed-loop runs ``i·chunk …`` per chunk i: the arrays of ``trajectories.npz``, the
    fallback count and, under ``stats.*``, the controller's :meth:`chunk_stats`."""

    design: Design
    x0: np.ndarray | InitialState  # a law: run j draws its x₀ from (seed, j, 2)
    runs: int
    steps: int
    seed: int
    chunk: int
    disturbance: Distribution | None = None
    controller_stats: bool = True
    plant: UserPlant | None = None  # user code: in-process only (umpc.simulate refuses Dask)

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.runs / self.chunk)

    def size(self, index: int) -> int:
        return _size(self.runs, self.chunk, index)

    def compute(self, index: int) -> dict[str, np.ndarray]:
        ctrl = build_controller(self.design)
        res = run_closed_loop(self.design, self.x0, steps=self.steps, runs=self.size(index),
                              seed=self.seed, disturbance=self.disturbance,
                              first_run=index * self.chunk, controller=ctrl,
                              plant=self.plant)
        z = res.z if res.z is not None else np.full_like(res.x[:, :-1], np.nan)
        out = {"x": res.x, "u": res.u, "w": res.w, "z": z, "status": res.status,
               "value": res.value, "solve_time_s": res.solve_time_s,
               "fallbacks": np.array(res.fallbacks)}
        if res.xhat is not None:  # output feedback: the estimates and the noise
            out.update({"xhat": res.xhat, "v": res.v})
        if self.controller_stats:
            out.update({STATS_PREFIX + k: v for k, v in ctrl.chunk_stats().items()})
        return out


@dataclass(frozen=True, eq=False)
class MissionChunks:
    """Missions ``i·chunk …`` per chunk i (:func:`~umpc_cli.core.simulation.missions.run_chunk`):
    ``missions``, ``successes``, ``stage_safe`` (per stage), ``independent``."""

    design: Design
    x0: np.ndarray | InitialState  # a law: run j draws its x₀ from (seed, j, 2)
    missions: int
    length: int
    seed: int
    chunk: int
    safe_set: ConvexSet
    plant: UserPlant | None = None  # user code: in-process only (umpc.verify_mwps refuses Dask)

    @property
    def n_chunks(self) -> int:
        return math.ceil(self.missions / self.chunk)

    def size(self, index: int) -> int:
        return _size(self.missions, self.chunk, index)

    def compute(self, index: int) -> dict[str, np.ndarray]:
        c = missions.run_chunk(self.design, self.x0, index=index, chunk=self.chunk,
                               missions=self.missions, length=self.length, seed=self.seed,
                               safe_set=self.safe_set, controller=self._controller(),
                               plant=self.plant)
        return {"missions": np.array(c.missions), "successes": np.array(c.successes),
                "stage_safe": c.stage_safe, "independent": np.array(c.independent)}

    def _controller(self) -> Controller:
        """A fresh controller, or this process's one where reuse cannot change the numbers
        (``chunk_independent``: smpc-mwps keeps its design-seeded pools, ~30 % of a chunk)."""
        ctrl = self.__dict__.get("_ctrl")
        if ctrl is None:
            ctrl = build_controller(self.design)
            if ctrl.chunk_independent:
                object.__setattr__(self, "_ctrl", ctrl)
        ctrl.forget_stats()
        return ctrl

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_ctrl", None)  # a process builds its own
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    @staticmethod
    def counts(arrays: dict[str, np.ndarray], chunk: int) -> mwps.MissionCounts:
        """The :class:`~umpc_cli.core.verification.mwps.MissionCounts` of one chunk."""
        s = int(arrays["successes"])
        return mwps.MissionCounts(int(arrays["missions"]), s, arrays["stage_safe"], (s,),
                                  chunk, bool(arrays["independent"]))
