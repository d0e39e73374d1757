"""The spawned processes of test_robustness.py's lock test run :func:`count_under_lock`
from this module, which imports only the lock: each process imports its target's
module, and the test module's imports (sympy, casadi, the pipeline) took about 2 s of
CPU in each of the four."""

from __future__ import annotations

from pathlib import Path

from ehbfta.base.files import Lock


def count_under_lock(folder: str, times: int) -> None:
    """Add 1 to ``folder/count`` ``times`` times, each read-modify-write under the lock."""
    counter = Path(folder) / "count"
    for _ in range(times):
        with Lock(Path(folder) / "build", wait=True):
            n = int(counter.read_text()) if counter.exists() else 0
            counter.write_text(str(n + 1))
