"""Worker processes that end with the run that started them, and how a run's processes
treat freed memory.

A pool's workers get the kernel's parent-death signal (Linux ``prctl``), so a
``kill -9`` of the main process does not leave them computing for minutes.
"""

from __future__ import annotations

import ctypes
import signal
import sys
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor

PR_SET_PDEATHSIG = 1


def _die_with_parent(initializer: Callable[..., None] | None, *args: object) -> None:
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if initializer is not None:
        initializer(*args)


def pool(workers: int, initializer: Callable[..., None] | None = None,
         initargs: tuple = ()) -> ProcessPoolExecutor:
    """A process pool whose workers exit when the process that made it dies."""
    return ProcessPoolExecutor(workers, initializer=_die_with_parent,
                               initargs=(initializer, *initargs))


M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters


def keep_freed_memory(limit: int = 1 << 30) -> None:
    """Serve allocations up to ``limit`` bytes from the heap and keep what is freed there
    (glibc; a no-op elsewhere).  A run's trajectories are tens of MB each; glibc maps such
    blocks fresh and unmaps them on free, so every run pays page faults to zero new pages
    (docs/benchmarks.md: what it saves).  Processes forked afterwards inherit it."""
    if not sys.platform.startswith("linux"):
        return
    mallopt = getattr(ctypes.CDLL(None), "mallopt", None)
    if mallopt is not None:
        mallopt(M_MMAP_THRESHOLD, limit)
        mallopt(M_TRIM_THRESHOLD, limit)
