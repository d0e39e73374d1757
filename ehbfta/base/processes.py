"""Worker processes that end with the run that started them, and how a run's processes
treat freed memory.

A pool's workers get the kernel's parent-death signal (Linux ``prctl``), so a
``kill -9`` of the main process does not leave them computing for minutes.

Interrupts (:func:`handle_interrupts`, installed by the command line): SIGINT and SIGTERM
take one path, a ``KeyboardInterrupt`` in the main process, remembered by
:func:`interrupted` (a solver that turns the ``KeyboardInterrupt`` into its own error,
as casadi's IPOPT does, cannot hide it).  Workers ignore SIGINT (a Ctrl-C reaches the
whole process group) and die at SIGTERM; a pool shut down while an interrupt is on its
way up kills its workers instead of waiting for their jobs.

A process's own temporary folder (:func:`own_folder`) is removed when that process exits,
a pool's worker included.
"""

from __future__ import annotations

import ctypes
import multiprocessing.util
import os
import shutil
import signal
import sys
import tempfile
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, process
from types import FrameType

PR_SET_PDEATHSIG = 1


def _die_with_parent(initializer: Callable[..., None] | None, *args: object) -> None:
    # a worker leaves interrupts to the main process: it ignores SIGINT and dies at SIGTERM
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if initializer is not None:
        initializer(*args)


class _Wakeup(process._ThreadWakeup):  # type: ignore[name-defined]
    """The executor's wake-up pipe, whose last wake-up at interpreter exit may find the pipe
    already closed once the workers were killed (an interrupt): CPython 3.11's exit hook
    then prints "Exception ignored ... OSError: Bad file descriptor" after the one line
    the interrupt promises.  A wake-up of a closed pipe has no one left to wake."""

    def wakeup(self) -> None:
        try:
            super().wakeup()
        except OSError:
            pass


class Pool(ProcessPoolExecutor):
    """:class:`ProcessPoolExecutor` that forks a worker only when a job finds none idle
    (so never more workers than jobs: ``--jobs 40`` and one job fork one worker), and
    whose shutdown, while an interrupt is on its way up, kills the workers and returns at
    once (the executor's own shutdown waits for the running jobs, even with
    ``cancel_futures``).

    The executor forks all its workers at the first job under the "fork" start method,
    because forking while its manager thread runs is unsafe in general (a lock another
    thread holds stays held in the child: cpython gh-90622, with tcmalloc).  Here each
    fork is made by :meth:`submit` in the submitting (main) thread; the pool's own
    threads then hold only the executor's thread locks and the queues' process-shared
    semaphores, which a worker does not take or which stay usable, and glibc's malloc
    is made consistent across fork."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        wakeup = getattr(self, "_executor_manager_thread_wakeup", None)
        if type(wakeup) is process._ThreadWakeup:  # type: ignore[attr-defined]
            wakeup.__class__ = _Wakeup
        if hasattr(self, "_safe_to_dynamically_spawn_children"):  # (False under "fork")
            self._safe_to_dynamically_spawn_children = True

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if interrupted() or isinstance(sys.exc_info()[1], KeyboardInterrupt):
            self.kill()
            wait, cancel_futures = False, True
        super().shutdown(wait=wait, cancel_futures=cancel_futures)

    def kill(self) -> None:
        """Kill every worker process (and what it started) now."""
        kill_tree([p.pid for p in list((self._processes or {}).values())])  # type: ignore[attr-defined]


def pool(workers: int, initializer: Callable[..., None] | None = None,
         initargs: tuple = ()) -> Pool:
    """A process pool whose workers exit when the process that made it dies."""
    return Pool(workers, initializer=_die_with_parent, initargs=(initializer, *initargs))


# --- interrupts ------------------------------------------------------------------------

INTERRUPTED_LINE = "ehbfta: interrupted; nothing was written"
_signals: list[int] = []  # the SIGINT/SIGTERM this process has received


def interrupted() -> bool:
    """Whether this process has received SIGINT or SIGTERM (under :func:`handle_interrupts`)."""
    return bool(_signals)


def _on_signal(signum: int, frame: FrameType | None) -> None:
    _signals.append(signum)
    if len(_signals) == 1:
        raise KeyboardInterrupt
    # another signal while the first is handled (a clean-up that hangs): end now
    kill_tree(None)
    os.write(2, f"{INTERRUPTED_LINE}\n".encode())
    os._exit(130)


def handle_interrupts() -> None:
    """SIGINT and SIGTERM raise ``KeyboardInterrupt`` in the main thread (the one
    interrupted path); a second one ends the process at once (exit 130)."""
    _signals.clear()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _on_signal)


def kill_tree(pids: list[int] | None) -> None:
    """SIGKILL the processes ``pids`` and their descendants (None: every descendant of this
    process: pool workers, Dask's nannies and workers, compilers; but not multiprocessing's
    resource tracker, which ends by itself with this process: killed, it would be started
    again by the next semaphore's clean-up, and print a traceback for each)."""
    try:
        import psutil
    except ImportError:  # psutil comes with dask; without it, the given processes only
        for pid in pids or ():
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        return
    roots = []
    for pid in [os.getpid()] if pids is None else pids:
        try:
            roots.append(psutil.Process(pid))
        except psutil.Error:
            pass  # gone already
    found = [] if pids is None else list(roots)
    for root in roots:
        try:
            found += root.children(recursive=True)
        except psutil.Error:
            pass
    if pids is None:
        found = [p for p in found if not _is_tracker(p)]
    for proc in found:
        try:
            proc.kill()
        except psutil.Error:
            pass  # (not waited for: their parents reap them, multiprocessing its workers)


def _is_tracker(proc: object) -> bool:
    try:
        return "multiprocessing.resource_tracker" in " ".join(proc.cmdline())  # type: ignore[attr-defined]
    except Exception:  # gone, or not ours to read
        return False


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


def own_folder(prefix: str) -> str:
    """A new private folder (0700) in TMPDIR, removed when the process that made it exits:
    by multiprocessing's finalizers, which run in a pool's worker too (it leaves by
    ``os._exit``, without atexit); a worker forked after it was made uses it and leaves it
    to its maker."""
    folder = tempfile.mkdtemp(prefix=prefix)
    multiprocessing.util.Finalize(None, shutil.rmtree, args=(folder,),
                                  kwargs={"ignore_errors": True}, exitpriority=0)
    return folder
