"""What every long call of the API shares with its command: the time budget with its stage
reports, and where the Monte Carlo chunks run.

Keyword arguments of :func:`umpc.simulate`, :func:`umpc.verify_mwps`, :func:`umpc.compare`
and :func:`umpc.design` (the command line passes its own, ``docs/api.md``):

``time_limit``
    Seconds of wall time (``--time-limit``); once spent, :class:`umpc.errors.TimeLimitError`
    (exit 3) naming the stage.
``on_stage``
    ``on_stage(stage, detail)``, called as the run enters a stage and as long loops tick
    (the command line prints a line on stderr after a second); it may have a
    ``silence(stage)`` method, called for a stage that shows its own ``progress``.
``progress``
    ``progress(description, total)``: a context manager yielding ``advance(n=1)``, called
    once per finished run (the command line draws a bar).
``notice``
    ``notice(text)``: things worth telling that change no result (e.g. stored chunks that
    were rejected and recomputed).
``workers`` / ``scheduler``
    Run the chunks on a local Dask cluster of that many processes, or on a running one at
    that address (``--workers``, ``--scheduler``); the same answer as in-process.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager

from umpc_cli.distributed.chunks import Executor
from umpc_cli.distributed.cluster import cluster_options, open_executor
from umpc_cli.pipeline.budget import run_budget

OnStage = Callable[[str, str | None], None]


@contextmanager
def running(time_limit: float | None = None, on_stage: OnStage | None = None,
            workers: int | None = None, scheduler: str | None = None) -> Iterator[Executor]:
    """The budget of one call and the executor of its chunks (the cluster options are
    checked before any work; a local cluster is shut down on the way out)."""
    cluster = cluster_options(workers, scheduler)
    with run_budget(time_limit, on_stage), open_executor(cluster) as executor:
        yield executor


__all__ = ["OnStage", "running"]
