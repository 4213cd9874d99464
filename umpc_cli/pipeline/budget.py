"""``--time-limit`` and stage progress for the commands (the edge of :mod:`core.budget`).

One :class:`~umpc_cli.core.budget.Budget` per command run: design stages and long loops
enter it from the core; here its reports become lines on stderr — a stage is shown once it
has run for a second, then every 10 s with its latest detail (never with ``--json`` or
``--quiet``). The time limit is checked cooperatively by the core and, as a backstop for
stages that do not tick, by ``SIGALRM`` (main thread, POSIX): either way the command stops
with exit 3 naming the stage. Running out of memory is reported the same way.
"""

from __future__ import annotations

import contextvars
import math
import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager

from umpc_cli.core.budget import Budget
from umpc_cli.errors import BadInputError, TimeLimitError

_current: contextvars.ContextVar[Budget | None] = contextvars.ContextVar("budget", default=None)

SHOW_AFTER_S = 1.0
REPEAT_S = 10.0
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
        if has_bar and isinstance(b.report, _Reporter):
            b.report.silence(stage)


class _Reporter:
    """Rate-limited stage lines: shown after ``SHOW_AFTER_S``, repeated every ``REPEAT_S``."""

    def __init__(self, console) -> None:  # noqa: ANN001 - rich Console
        self.console = console
        self.lock = threading.Lock()
        self.stage, self.detail, self.since, self.shown = "", None, time.monotonic(), 0.0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def __call__(self, stage: str, detail: str | None) -> None:
        with self.lock:
            if stage != self.stage:
                self.stage, self.since, self.shown = stage, time.monotonic(), 0.0
            self.detail = detail

    def silence(self, stage: str) -> None:
        with self.lock:
            if stage == self.stage:
                self.stage = ""

    def _loop(self) -> None:
        while not self.stop.wait(0.25):
            with self.lock:
                now = time.monotonic()
                age = now - self.since
                due = (self.shown == 0.0 and age >= SHOW_AFTER_S) or (
                    self.shown and now - self.shown >= REPEAT_S)
                if not due or not self.stage:
                    continue
                self.shown = now
                line = f"… {self.stage} ({age:.0f} s)" + (f": {self.detail}" if self.detail
                                                         else "")
            self.console.print(line, markup=False, highlight=False)

    def close(self) -> None:
        self.stop.set()
        self.thread.join(timeout=1.0)


def _importing(frame) -> bool:  # noqa: ANN001 - a frame object
    """Whether the interrupted code is inside an ``import`` (importlib's frames)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


@contextmanager
def run_budget(output, time_limit: float | None) -> Iterator[Budget]:  # noqa: ANN001
    """The budget of one command: progress on ``output``'s stderr console (when shown) and
    ``--time-limit`` (``None`` for none)."""
    if time_limit is not None and not 0 < time_limit < math.inf:
        raise BadInputError("--time-limit: expected a positive, finite number of seconds, "
                            f"got {time_limit}")
    reporter = _Reporter(output.err) if output.show else None
    budget = Budget(time_limit, reporter)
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
        if reporter is not None:
            reporter.close()
        _current.reset(token)
