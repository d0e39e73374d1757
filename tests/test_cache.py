"""The content-addressed cache: a changed model, option or source file gives a new key."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

from ehbfta.base.cache import SHARED, Cache, source_digest
from ehbfta.derivation.model import load_model

from .helpers import preset_with

ROOT = Path(__file__).resolve().parent.parent


def test_a_changed_source_file_changes_the_digest(tmp_path: Path) -> None:
    copy = tmp_path / "validate"
    shutil.copytree(ROOT / "validate", copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = source_digest({"ehbfta.validate": copy})
    assert source_digest({"ehbfta.validate": copy}) == before  # deterministic
    target = copy / "optimal.py"
    source = target.read_text()
    target.write_text(source.replace("KNOT_DT = 1e-2", "KNOT_DT = 5e-3"))
    assert target.read_text() != source and source_digest({"ehbfta.validate": copy}) != before
    (copy / "notes.md").write_text("not source\n")  # documentation does not count
    target.write_text(source)
    assert source_digest({"ehbfta.validate": copy}) == before


def test_a_changed_model_or_option_misses(tmp_path: Path) -> None:
    cache = Cache(tmp_path / "cache")
    model = load_model()
    other = load_model(preset_with(tmp_path, plant__C_l="0.13"))
    calls = []

    def compute() -> dict:
        calls.append(1)
        return {"value": len(calls)}

    assert cache.get(compute, "bench", model.digest(), "exp1") == {"value": 1}
    assert cache.get(compute, "bench", model.digest(), "exp1") == {"value": 1}  # a hit
    assert cache.get(compute, "bench", other.digest(), "exp1") == {"value": 2}
    assert cache.get(compute, "bench", model.digest(), "exp2") == {"value": 3}
    assert model.plant_digest() != other.plant_digest()
    assert len(calls) == 3
    assert not list((tmp_path / "cache").rglob(".tmp-*"))  # writes are atomic


def _slow(seconds: float, log: str) -> list[int]:
    import time

    time.sleep(seconds)
    with open(log, "a") as f:
        f.write(f"{seconds}\n")
    return [os.getpid()]


def test_jobs_no_worker_started_are_computed_by_the_waiting_process(tmp_path: Path) -> None:
    import time
    from concurrent.futures.process import EXTRA_QUEUED_CALLS

    from ehbfta.base import processes
    from ehbfta.pipeline import Jobs

    log = str(tmp_path / "log")
    pool = processes.pool(1)
    try:
        jobs = Jobs(Cache(tmp_path, schemas={"t": [int]}), pool)
        slow = jobs.submit("t", ("slow",), _slow, 2.0, log)
        while not jobs.pending[slow][0].running():
            time.sleep(0.01)
        quick = [jobs.submit("t", (f"quick{i}",), _slow, 0.01 * i, log) for i in range(4)]
        # while the one worker runs the slow job, this process takes the queued ones, the
        # last first: all but those the pool has already moved to its call queue (at most
        # EXTRA_QUEUED_CALLS + 1 for one worker), which can no longer be cancelled
        assert jobs.result(slow) != [os.getpid()]
        here = [jobs.result(h) == [os.getpid()] for h in quick]
        assert here[EXTRA_QUEUED_CALLS + 1:] == [True] * (3 - EXTRA_QUEUED_CALLS)
        # each job ran once: a job taken from the queue is not also left to the worker
        assert sorted(Path(log).read_text().split()) == sorted(
            ["2.0", "0.0", "0.01", "0.02", "0.03"])
    finally:
        pool.shutdown()


def test_a_failed_write_leaves_no_partial_entry(tmp_path, monkeypatch) -> None:
    """A full disk while an entry is written: the error goes up, no .tmp-* file stays."""
    import errno
    import os

    from ehbfta.base.cache import Cache

    cache = Cache(tmp_path)

    def full(*_args: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")
    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OSError):
        cache.store({"a": 1}, "anything", "key")
    assert not [p for p in tmp_path.rglob("*") if p.is_file()]


def test_the_shared_cache_is_read_only_from_a_private_folder(tmp_path: Path,
                                                             monkeypatch) -> None:
    """A result one build folder's cache stored is found by another's through the shared
    cache (SHARED), and copied there; a shared folder others can write to is ignored, and a
    wrong-shaped shared entry is not believed."""
    shared = tmp_path / "shared"
    shared.mkdir(mode=0o700)
    monkeypatch.setenv(SHARED, str(shared))
    kind, value = "convergence-test", {"x": 1.0}
    schemas = {kind: {"x": float}}
    first, second = (Cache(tmp_path / name, schemas) for name in ("a", "b"))
    first.store(value, kind, "digest")
    calls = []
    assert second.get(lambda: calls.append(1) or value, kind, "digest") == value
    assert calls == [] and second.path(kind, "digest").is_file()  # found, and copied

    entry = shared / first.path(kind, "digest").relative_to(first.folder)
    entry.write_text('{"x": "not a number"}')
    third = Cache(tmp_path / "c", schemas)
    assert third.load(kind, "digest") is None  # not believed

    first.store(value, kind, "digest")
    shared.chmod(0o777)  # another user could have planted it
    fourth = Cache(tmp_path / "d", schemas)
    assert fourth.load(kind, "digest") is None
    fourth.store(value, kind, "other")
    assert not (shared / fourth.path(kind, "other").relative_to(fourth.folder)).exists()
