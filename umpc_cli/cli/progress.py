"""Stage progress of a command on stderr: the ``on_stage`` callback a command hands to its
``umpc.*`` call (docs/api.md, "Long calls").

A stage is shown once it has run for a second, then every 10 s with its latest detail
(never with ``--json`` or ``--quiet``).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from umpc_cli.cli.signals import check

SHOW_AFTER_S = 1.0
REPEAT_S = 10.0


class StageLines:
    """Rate-limited stage lines: shown after ``SHOW_AFTER_S``, repeated every ``REPEAT_S``."""

    def __init__(self, console) -> None:  # noqa: ANN001 - rich Console
        self.console = console
        self.lock = threading.Lock()
        self.stage, self.detail, self.since, self.shown = "", None, time.monotonic(), 0.0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    def __call__(self, stage: str, detail: str | None) -> None:
        check()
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


def _check_only(stage: str, detail: str | None) -> None:
    check()


@contextmanager
def stage_lines(output) -> Iterator[Callable[[str, str | None], None]]:  # noqa: ANN001 - cli.console.Output
    """The ``on_stage`` of one command: lines on ``output``'s stderr console (none with
    ``--json`` or ``--quiet``); stopped when the command's call returns. Either way it
    raises a received interrupt again (:func:`umpc_cli.cli.signals.check`)."""
    reporter = StageLines(output.err) if output.show else None
    try:
        yield reporter if reporter is not None else _check_only
    finally:
        if reporter is not None:
            reporter.close()

