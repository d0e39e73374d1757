"""Writing a command's outputs all at once, or not at all, and never over someone else's files.

Rules every command follows (checked before any work is done):

* the output is a folder: an existing *file* there is refused, never replaced;
* a whole-run output folder (``StagedFolder(..., replace=True)``) that already
  exists must be an earlier ehbfta output (it holds the marker ``.ehbfta-output``)
  or empty: a folder of other files is refused;
* the folder (or where it will be made) must be writable — tried, not guessed,
  so an immutable folder is found before the work, not after;
* one run at a time per folder: a second run into it fails at once with the
  lock's name, instead of both reporting success for results one of them lost;
* staging folders left by runs that were killed are removed (only ehbfta's own,
  only when the process that made them is gone).
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

from ehbfta.base.errors import UserError

MARKER = ".ehbfta-output"
"""Written into every whole-run output folder: what makes it safe to replace."""


class OutputError(UserError):
    """An output folder that cannot be used; the message names it and what is allowed."""


def _probe(folder: Path) -> None:
    """Create and delete a file in ``folder``: the only sure test of writability."""
    try:
        fd, name = tempfile.mkstemp(prefix=".ehbfta-probe-", dir=folder)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise OutputError(f"{folder}: cannot write there ({exc.strerror}); allowed: a "
                          "writable folder") from None


def check_output(target: Path, replace: bool = False) -> None:
    """Refuse an unusable output folder before any work (see the module docstring)."""
    if target.exists() and not target.is_dir():
        raise OutputError(f"--out {target}: is a file; allowed: a folder (new, empty, or an "
                          "earlier ehbfta output)")
    if replace and target.is_dir() and any(target.iterdir()) and \
            not (target / MARKER).exists():
        raise OutputError(f"--out {target}: holds files ehbfta did not write; allowed: a new "
                          "or empty folder, or an earlier ehbfta output (with its .ehbfta-output)")
    parent = target if target.is_dir() else target.parent
    while not parent.exists():
        parent = parent.parent
    _probe(parent)
    if target.is_dir():
        _probe(target)
    if target.parent.exists():
        with Lock(target):  # held by a run in progress: fail now, not after the work
            pass


def _clean_stale(target: Path) -> None:
    """Remove staging folders of this target whose process is gone."""
    for stale in target.parent.glob(f".{target.name}-*-*"):
        pid_file = stale / ".pid"
        try:
            pid = int(pid_file.read_text())
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(stale, ignore_errors=True)
        except (OSError, ValueError):
            continue  # not ours, or its owner is alive (or not ours to signal)


class Lock:
    """An exclusive lock on ``.<name>.lock`` beside a folder: failing at once when another
    run holds it (an output folder), or waiting for it (``wait=True``: a build folder).

    The lock file exists only while the lock is held: it is unlinked before it is
    released, and a process that locked a file since unlinked tries again on the new one
    (so nothing is left beside the folder, and no two holders ever overlap)."""

    def __init__(self, target: Path, wait: bool = False) -> None:
        self.path = target.parent / f".{target.name}.lock"
        self.wait = wait

    def __enter__(self) -> Lock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            self.fd = os.open(self.path, os.O_CREAT | os.O_RDWR, 0o644)
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
            except OSError as exc:
                os.close(self.fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES):
                    raise OutputError(f"--out {self.path.parent / self.path.name[1:-5]}: "
                                      f"another ehbfta run is writing it (lock {self.path}); "
                                      "allowed: one run per output folder at a time") from None
                raise
            held = os.fstat(self.fd)
            try:
                now = os.stat(self.path)
            except FileNotFoundError:
                now = None
            if now is not None and (now.st_dev, now.st_ino) == (held.st_dev, held.st_ino):
                return self
            os.close(self.fd)  # the holder before us unlinked it: lock the new file

    def __exit__(self, *exc: object) -> None:
        try:
            os.unlink(self.path)
        except FileNotFoundError:
            pass
        fcntl.flock(self.fd, fcntl.LOCK_UN)
        os.close(self.fd)


def _staging(target: Path, kind: str) -> Path:
    staging = Path(tempfile.mkdtemp(prefix=f".{target.name}-{kind}-", dir=target.parent))
    (staging / ".pid").write_text(str(os.getpid()))
    return staging


def write_files(out_dir: str | Path, files: Mapping[str, str | bytes]) -> list[Path]:
    """Write ``files`` (relative name -> content) into ``out_dir`` atomically per file.

    Everything is first written to a temporary folder beside ``out_dir``; only
    when all of it is written are the files moved into place, so an error
    leaves no half-written output behind.
    """
    out = Path(out_dir)
    check_output(out, replace=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    with Lock(out):
        _clean_stale(out)
        staging = _staging(out, "new")
        try:
            for name, content in files.items():
                path = staging / name
                path.parent.mkdir(parents=True, exist_ok=True)
                if isinstance(content, bytes):
                    path.write_bytes(content)
                else:
                    path.write_text(content)
            out.mkdir(exist_ok=True)
            placed = []
            for name in files:
                target = out / name
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(staging / name, target)
                placed.append(target)
            return placed
        finally:
            shutil.rmtree(staging, ignore_errors=True)


class StagedFolder:
    """A scratch folder whose files reach ``target`` only if the block filling it succeeds.

    ``replace=True`` swaps the whole folder (a complete run's outputs, marked with
    :data:`MARKER`); otherwise each file is moved into ``target``, replacing its
    namesake.  The target is checked and locked on entry (see the module docstring).

    >>> with StagedFolder("out") as staging:
    ...     (staging / "report.md").write_text("...")
    """

    def __init__(self, target: str | Path, replace: bool = False) -> None:
        self.target = Path(target)
        self.replace = replace

    def __enter__(self) -> Path:
        check_output(self.target, self.replace)
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.lock = Lock(self.target).__enter__()
        _clean_stale(self.target)
        self.staging = _staging(self.target, "new")
        if self.replace:
            (self.staging / MARKER).write_text("written by ehbfta; safe to replace\n")
        return self.staging

    def __exit__(self, kind, value, traceback) -> None:
        try:
            if kind is not None:
                shutil.rmtree(self.staging, ignore_errors=True)
                return
            (self.staging / ".pid").unlink()
            if not self.replace:
                self.target.mkdir(exist_ok=True)
                for path in sorted(self.staging.rglob("*")):
                    if path.is_file():
                        dest = self.target / path.relative_to(self.staging)
                        dest.parent.mkdir(parents=True, exist_ok=True)
                        os.replace(path, dest)
                shutil.rmtree(self.staging, ignore_errors=True)
                return
            old = None
            if self.target.exists():
                old = _staging(self.target, "old")
                os.replace(self.target, old / self.target.name)
            os.replace(self.staging, self.target)
            if old is not None:
                shutil.rmtree(old, ignore_errors=True)
        finally:
            self.lock.__exit__()
