"""The run's budget, handed to the core from the edge: a wall-clock limit and a progress
callback (the core never prints; ``report`` is whatever the command line passes in).

Design stages enter the budget through :class:`~umpc_cli.core.synthesis.common.Timer`;
long loops call :meth:`Budget.tick`. Both check the limit, so a spent budget stops the run
with :class:`~umpc_cli.errors.TimeLimitError` (exit 3) naming the stage.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from umpc_cli.errors import TimeLimitError


class Budget:
    """Wall-clock limit (``seconds``, None for none) and progress reporting.

    ``report(stage, detail)`` is called on entering a stage (detail ``None``) and on each
    :meth:`tick` with a detail; it must be cheap (the edge rate-limits what it shows).
    """

    def __init__(self, seconds: float | None = None,
                 report: Callable[[str, str | None], None] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.seconds = seconds
        self.report = report
        self.clock = clock
        self.start = clock()
        self.stage = "reading the spec"

    def __getstate__(self) -> dict:
        """Picklable (a problem sent to Dask workers): ``report`` is this process's callback
        (it holds the console and its lock) and stays behind; the limit travels."""
        state = dict(self.__dict__)
        state["report"] = None
        return state

    @property
    def elapsed(self) -> float:
        return self.clock() - self.start

    def check(self) -> None:
        """Raise if the limit is spent, naming the current stage."""
        if self.seconds is not None and self.elapsed > self.seconds:
            raise TimeLimitError(
                f"time limit of {self.seconds:g} s spent in stage '{self.stage}' (after "
                f"{self.elapsed:.1f} s); raise --time-limit or shrink the problem",
                stage=self.stage, seconds=self.seconds)

    def enter(self, stage: str) -> None:
        """A new stage begins."""
        self.stage = stage
        self.check()
        if self.report is not None:
            self.report(stage, None)

    def tick(self, detail: str | None = None) -> None:
        """Progress inside the current stage."""
        self.check()
        if self.report is not None and detail is not None:
            self.report(self.stage, detail)
