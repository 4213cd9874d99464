"""Named moments where the fault-injection tests kill the process (``tests/faults/``).

``UMPC_FAULT_AT=NAME:K`` makes the K-th arrival (1-based) at :func:`fault_point` ``NAME``
send SIGKILL to this process — a crash at an exact point (between two file writes, during
the final publish) that a timed kill could not hit reliably. Unset, it does nothing.
"""

from __future__ import annotations

import os
import signal

_seen: dict[str, int] = {}


def fault_point(name: str) -> None:
    """Die here if ``UMPC_FAULT_AT`` names this point and its count is reached."""
    spec = os.environ.get("UMPC_FAULT_AT")
    if not spec:
        return
    target, _, count = spec.partition(":")
    if target != name:
        return
    _seen[name] = _seen.get(name, 0) + 1
    if _seen[name] >= int(count or 1):
        os.kill(os.getpid(), signal.SIGKILL)
