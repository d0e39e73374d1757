"""Worker processes that end with the run that started them.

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
