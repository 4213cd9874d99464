"""The chunk loop: compute the missing chunks, store each as it arrives, deliver in order.

A Monte Carlo run is cut into chunks ``0 … n−1`` (:class:`ChunkWork`); chunk i's arrays
depend only on the work and i (a fresh controller per chunk, per-run seed streams), so any
executor, any completion order and any resume give bitwise the same chunks.

:func:`run_chunks` is the only loop over chunks in umpc:

1. chunks already in the :class:`~umpc_cli.artifacts.runs.ChunkStore` are reused;
2. the missing ones go to an :class:`Executor` (:class:`InProcess`, lazily in index order,
   or :class:`~umpc_cli.distributed.cluster.DaskExecutor`, as tasks), and each result is
   written to the store by this process as soon as it arrives (so Ctrl-C → exit 130 keeps
   every finished chunk, and the same command resumes);
3. results are handed to ``on_chunk(i, arrays)`` strictly in chunk-index order (early
   arrivals wait in a buffer), and after each one ``stop(i, arrays)`` may end the run:
   what is still running or queued is cancelled. A sequential decision that looks only at
   chunks 0…i in order is therefore the same whatever order the chunks finish in.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from umpc_cli.artifacts.runs import ChunkStore
from umpc_cli.distributed.malloc import keep_freed_memory
from umpc_cli.errors import InterruptedRun

Arrays = dict[str, np.ndarray]


class ChunkWork(Protocol):
    """A run cut into chunks; must be picklable (it is sent to Dask workers once)."""

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""

    def size(self, index: int) -> int:
        """Runs (missions) in chunk ``index`` (for progress bars)."""

    def compute(self, index: int) -> Arrays:
        """Chunk ``index``: a pure function of the work and the index."""


class Executor(Protocol):
    """Computes chunks; ``workers`` is reported in the artifacts (0 = in-process)."""

    workers: int

    def stream(self, work: ChunkWork, indices: list[int]
               ) -> AbstractContextManager[Iterator[tuple[int, Arrays]]]:
        """``(index, arrays)`` of the given chunks as they finish; leaving the context
        cancels whatever has not been consumed."""


class InProcess:
    """Computes chunks one after the other in this process, only when asked for (with the
    allocator thresholds of :func:`~umpc_cli.distributed.malloc.keep_freed_memory`, as on a
    Dask worker)."""

    workers = 0

    @contextmanager
    def stream(self, work: ChunkWork, indices: list[int]
               ) -> Iterator[Iterator[tuple[int, Arrays]]]:
        keep_freed_memory()
        yield ((i, work.compute(i)) for i in indices)


@dataclass(frozen=True, slots=True)
class ChunkRun:
    """How a :func:`run_chunks` call ended: chunks delivered in order, chunks computed now
    (the rest came from the store), whether ``stop`` ended it early, and the indices of the
    chunks taken from the store (resumed, not computed in this run)."""

    delivered: int
    computed: int
    stopped: bool
    resumed: frozenset[int] = frozenset()


def run_chunks(work: ChunkWork, *, executor: Executor, store: ChunkStore | None,
               on_chunk: Callable[[int, Arrays], None],
               stop: Callable[[int, Arrays], bool] | None = None,
               what: str = "chunks") -> ChunkRun:
    """Run ``work`` to the end (or until ``stop``), delivering chunks in index order.

    ``on_chunk(i, arrays)`` receives chunk i (i = 0, 1, 2, … in order, never twice);
    ``stop(i, arrays)``, called right after it, returns True to end the run: no later chunk
    is delivered and the executor cancels its pending tasks. Chunks computed now are saved
    to ``store`` (if any) as they arrive, in completion order.

    Raises
    ------
    InterruptedRun
        On Ctrl-C (exit 130), naming how many chunks are kept for a resume.
    """
    n = work.n_chunks
    ready: dict[int, Arrays] = {}
    if store is not None:
        for i in range(n):
            cached = store.load(i)
            if cached is not None:
                ready[i] = cached
    missing = [i for i in range(n) if i not in ready]
    kept = len(ready)
    resumed = frozenset(ready)
    state = {"next": 0, "computed": 0}

    def deliver() -> bool:
        while state["next"] in ready:
            i = state["next"]
            arrays = ready.pop(i)
            state["next"] = i + 1
            on_chunk(i, arrays)
            if stop is not None and stop(i, arrays):
                return True
        return False

    try:
        if deliver():
            return ChunkRun(state["next"], 0, True, resumed)
        if missing:
            with executor.stream(work, missing) as results:
                for i, arrays in results:
                    if store is not None:
                        store.save(i, arrays)
                    state["computed"] += 1
                    ready[i] = arrays
                    if deliver():
                        return ChunkRun(state["next"], state["computed"], True, resumed)
    except KeyboardInterrupt:
        kept_msg = ("; finished chunks are kept in the output folder: run the same command "
                    "again to resume") if store is not None else ""
        raise InterruptedRun(
            f"interrupted after {kept + state['computed']} of {n} {what}{kept_msg}") from None
    return ChunkRun(state["next"], state["computed"], False, resumed)
