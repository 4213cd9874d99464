"""SIGTERM and SIGHUP are handled like Ctrl-C (the contract, 1.2): each raises
:class:`Terminated`, a ``KeyboardInterrupt``, wherever the main thread is, so the same
paths run — finished chunks kept, nothing half-published — and the exit code is
128 + the signal's number (143 for SIGTERM, 129 for SIGHUP; 130 for Ctrl-C). CI runners
send SIGTERM on cancel; a closed terminal sends SIGHUP. Standard library only: installed
before anything heavy is imported.

A signal, once received, is never forgotten: if the exception it raised is swallowed on the
way (a library's bare ``except:``, a finalizer, where CPython only prints "Exception
ignored"), the run would go on to its end. So the callbacks a command hands to the library
(its progress ``advance`` and its ``on_stage``, called all through a design and a Monte
Carlo run) call :func:`check`, which raises it again, as does ``python -m umpc_cli`` once
its imports are done; where CPython would print the lost exception's traceback ("Exception
ignored in: …", seen in importlib's module-lock callback), nothing is printed.

A signal ignored when umpc started (``nohup``, a background job of a script) stays ignored.
A second signal while the first unwinds is ignored (the cleanup finishes); a third ends the
process at once.
"""

from __future__ import annotations

import os
import signal
import sys
from types import FrameType
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from sys import UnraisableHookArgs

HANDLED = (signal.SIGTERM, signal.SIGHUP)
FORCE_AFTER = 3
"""The third signal ends the process at once (exit 128 + the first's number)."""
received: list[int] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised in the main thread like Ctrl-C's KeyboardInterrupt."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _interrupt(signum: int) -> KeyboardInterrupt:
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated(signum)


def _raise(signum: int, frame: FrameType | None) -> None:
    received.append(signum)
    if len(received) == 1:
        raise _interrupt(signum)
    if len(received) >= FORCE_AFTER:  # the user insists: the cleanup itself must be stuck
        os.write(2, f"error (Interrupted): {signal.Signals(received[0]).name} received "
                 f"{len(received)} times; stopped at once, without cleanup\n".encode())
        os._exit(128 + received[0])
    # a second signal while the first unwinds: let the cleanup finish


def _unraisable(args: UnraisableHookArgs) -> None:
    """CPython's hook for an exception it cannot raise (a finalizer, importlib's module-lock
    callback): our interrupt is not printed there (no traceback), since :func:`check`
    raises it again where it can stop the run; anything else is printed as usual."""
    if isinstance(args.exc_value, KeyboardInterrupt) and received:
        return
    sys.__unraisablehook__(args)


def install() -> None:
    """Handle SIGINT, SIGTERM and SIGHUP (main thread of the ``umpc`` process only); one
    ignored at start-up stays ignored."""
    for sig in (signal.SIGINT, *HANDLED):
        if signal.getsignal(sig) not in (signal.SIG_IGN, None):
            signal.signal(sig, _raise)
    sys.unraisablehook = _unraisable


def check() -> None:
    """Raise the interrupt again if a signal was received but the run goes on (its first
    exception was swallowed before it could stop the run)."""
    if received:
        raise _interrupt(received[0])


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
