"""glibc's allocator thresholds for the processes that run Monte Carlo chunks.

A chunk allocates and frees many arrays of a few hundred kB (runs × states × stages). With
glibc's defaults those come from the heap once its dynamic thresholds have adapted; but a
Dask nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536``, which freezes the mmap
threshold at 128 kB: every such array is then a fresh ``mmap`` and its pages are faulted in
and unmapped again. Measured on §7.6 missions (40 000, chunks of 2000): system time 1.5 s
against 0.35 s without the variable, ≈ 25 % of a chunk.

:func:`keep_freed_memory` fixes both thresholds at glibc's own dynamic ceilings (mmap
32 MiB, trim 64 MiB), which removes that cost (system time 0.05 s). The process then keeps
up to 64 MiB of freed memory for reuse instead of returning it at once. It changes no
number: only where memory comes from.
"""

from __future__ import annotations

import ctypes
import sys

M_TRIM_THRESHOLD = -1
M_MMAP_THRESHOLD = -3
MMAP_THRESHOLD_B = 32 * 2**20
TRIM_THRESHOLD_B = 64 * 2**20

_applied: list[bool] = []


def keep_freed_memory() -> bool:
    """Set glibc's mmap/trim thresholds for this process (once; Linux with glibc only).

    Returns whether they are set; on another platform or C library nothing is done.
    """
    if _applied:
        return _applied[0]
    ok = False
    if sys.platform.startswith("linux"):
        try:
            mallopt = ctypes.CDLL("libc.so.6").mallopt
        except (OSError, AttributeError):
            mallopt = None
        if mallopt is not None:
            mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
            mallopt.restype = ctypes.c_int
            ok = (mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD_B) == 1
                  and mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD_B) == 1)
    _applied.append(ok)
    return ok
