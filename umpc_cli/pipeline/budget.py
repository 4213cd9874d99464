"""``--time-limit`` and stage progress of one run (the edge of :mod:`core.budget`).

One :class:`~umpc_cli.core.budget.Budget` per run: design stages and long loops enter it
from the core; its reports go to the ``report(stage, detail)`` callback the caller passes
(the command line's is :class:`umpc_cli.cli.progress.StageLines`: lines on stderr). The
time limit is checked cooperatively by the core and, as a backstop for stages that do not
tick, by ``SIGALRM`` (main thread, POSIX): either way the run stops with exit 3 naming the
stage. Running out of memory is reported the same way.
"""

from __future__ import annotations

import contextvars
import math
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, contextmanager

from umpc_cli.core.budget import Budget
from umpc_cli.errors import BadInputError, TimeLimitError

_current: contextvars.ContextVar[Budget | None] = contextvars.ContextVar("budget", default=None)

MAX_ALARM_S = 1e9
"""Longest SIGALRM backstop armed (seconds); longer limits rely on the core's checks."""


def current() -> Budget | None:
    """The budget of the running command, if any."""
    return _current.get()


def enter(stage: str, *, has_bar: bool = False) -> None:
    """Mark the start of an edge-side stage (e.g. a Monte Carlo loop); ``has_bar``: it
    shows its own progress bar, so no stage lines for it."""
    b = _current.get()
    if b is not None:
        b.enter(stage)
        silence = getattr(b.report, "silence", None)  # a reporter that can stay quiet
        if has_bar and silence is not None:
            silence(stage)


def _importing(frame) -> bool:  # noqa: ANN001 - a frame object
    """Whether the interrupted code is inside an ``import`` (importlib's frames)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


@contextmanager
def run_budget(time_limit: float | None,
               report: Callable[[str, str | None], None] | None = None) -> Iterator[Budget]:
    """The budget of one run: ``--time-limit`` (``None`` for none) and progress reported to
    ``report(stage, detail)`` (``None``: not reported)."""
    if time_limit is not None and not 0 < time_limit < math.inf:
        raise BadInputError("--time-limit: expected a positive, finite number of seconds, "
                            f"got {time_limit}")
    budget = Budget(time_limit, report)
    token = _current.set(budget)
    alarm = time_limit is not None and hasattr(signal, "setitimer") and \
        threading.current_thread() is threading.main_thread()
    armed = [True]  # cleared first thing on the way out: a late alarm is then ignored
    if alarm:
        def _expired(signum, frame) -> None:  # noqa: ANN001
            if not armed[0]:
                return
            if _importing(frame):  # never break a module half-imported: retry shortly
                signal.setitimer(signal.ITIMER_REAL, 0.05)
                return
            raise TimeLimitError(
                f"time limit of {time_limit:g} s spent in stage '{budget.stage}'; raise "
                "--time-limit or shrink the problem", stage=budget.stage, seconds=time_limit)

        previous = signal.signal(signal.SIGALRM, _expired)
        # the backstop only: setitimer overflows past the platform's time_t (~1e11 s)
        signal.setitimer(signal.ITIMER_REAL, min(float(time_limit), MAX_ALARM_S) + 0.05)
    try:
        yield budget
    except MemoryError:
        raise TimeLimitError(
            f"out of memory in stage '{budget.stage}' (the machine's memory is the budget); "
            "shrink the problem (horizon, facet budget, grid, runs)", stage=budget.stage
        ) from None
    finally:
        armed[0] = False
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        _current.reset(token)


Advance = Callable[..., None]
Progress = Callable[[str, int], AbstractContextManager[Advance]]
"""``progress(description, total)``: a context manager yielding ``advance(n=1)``, called
once per finished run (the command line's draws a bar on stderr)."""


def stage_progress(progress: Progress | None) -> Progress:
    """``progress`` with each loop entered as a stage of the run's budget first (the stage
    a ``--time-limit`` names); ``None``: no progress shown, the stage still entered."""

    @contextmanager
    def loop(description: str, total: int) -> Iterator[Advance]:
        enter(description, has_bar=progress is not None)
        if progress is None:
            yield lambda n=1: None
            return
        with progress(description, total) as advance:
            yield advance

    return loop
