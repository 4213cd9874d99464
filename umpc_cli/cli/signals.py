"""SIGTERM and SIGHUP are handled like Ctrl-C (the contract, 1.2): each raises
:class:`Terminated`, a ``KeyboardInterrupt``, wherever the main thread is, so the same
paths run — finished chunks kept, nothing half-published — and the exit code is
128 + the signal's number (143 for SIGTERM, 129 for SIGHUP; 130 for Ctrl-C). CI runners
send SIGTERM on cancel; a closed terminal sends SIGHUP. Standard library only: installed
before anything heavy is imported.
"""

from __future__ import annotations

import signal
from types import FrameType

HANDLED = (signal.SIGTERM, signal.SIGHUP)
received: list[int] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread like Ctrl-C's KeyboardInterrupt."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise(signum: int, frame: FrameType | None) -> None:
    if received:  # a second signal while the first unwinds: let the cleanup finish
        return
    received.append(signum)
    raise Terminated(signum)


def install() -> None:
    """Handle SIGTERM and SIGHUP like SIGINT (main thread of the ``umpc`` process only)."""
    for sig in HANDLED:
        signal.signal(sig, _raise)


def quiet() -> None:
    """Ignore every further interrupt (the process is exiting with its one message)."""
    for sig in (signal.SIGINT, *HANDLED):
        signal.signal(sig, signal.SIG_IGN)


def exit_code(code: int) -> int:
    """130 (interrupted) becomes 128 + signal number when SIGTERM/SIGHUP caused it."""
    return 128 + received[0] if code == 130 and received else code


def name() -> str:
    """``SIGTERM`` / ``SIGHUP`` / ``SIGINT``: what interrupted the run."""
    return signal.Signals(received[0]).name if received else "SIGINT"
