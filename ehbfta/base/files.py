"""Writing a command's outputs all at once, or not at all, and never over someone else's files.

Every command writes only what it owns.  ehbfta keeps a *record* of what it writes into
a folder, in the folder's ``.ehbfta-output``: each file's relative path, its sha256 and
the command that wrote it.  A file listed there whose content still matches is
ehbfta's own and may be replaced; anything else (a user's file, or an ehbfta file
edited since) is never replaced or deleted.

Rules every command follows, checked before any work is done (:func:`check_output`,
given the names the command will write) and again, under the folder's lock, when the
files are moved into place:

* the output is a folder; a symbolic link to one is followed (the link stays a link,
  its target receives the files); a file, a dangling link or the root is refused;
* a name the command writes that holds anything but ehbfta's own unchanged file is
  refused in one line naming it; files at other names are never touched, except that
  a command replacing a whole run (``StagedFolder(..., replace=True)``: pipeline,
  validate) removes its own earlier files, unchanged since, that the new run does not
  write;
* everything is written to a staging folder inside the output folder and moved into
  place file by file once all of it is written (each move atomic, interrupts held
  back meanwhile, the record naming each file's old and new digest until the last
  move), so a failure leaves the folder as it was and nothing is half written; the
  output folder itself is never replaced, so it may be the working directory (or one
  of its ancestors); new folders get the umask's mode;
* the folder (or where it will be made) must be writable — tried, not guessed,
  so an immutable folder is found before the work, not after;
* one run at a time per folder: a second run into it fails at once with the
  lock's name; a command's final write instead waits for the lock (it holds it only
  while its files move), so one that finishes while another works in the same folder
  loses nothing;
* staging folders left by runs that were killed are removed (only ehbfta's own,
  only when the process that made them is gone).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import glob
import hashlib
import json
import os
import secrets
import shutil
import signal
import stat
import threading
from collections.abc import Callable, Collection, Iterable, Iterator, Mapping
from pathlib import Path, PurePosixPath

from ehbfta.base.errors import UserError

MARKER = ".ehbfta-output"
"""The record of what ehbfta wrote in a folder (JSON; see the module docstring)."""

RECORD_FORMAT = "ehbfta-output/2"
LEGACY_MARKERS = ("", "written by ehbfta; safe to replace\n")
"""What the marker held before it was a record, when a run replaced its folder whole: every
file of such a folder at a name a command writes was written by ehbfta."""
BANNER = b"GENERATED FILE - DO NOT EDIT"
"""In the first lines of every file ``ehbfta codegen`` writes: such a file, in a folder
whose record does not list it (written before records were kept, e.g. the checked-in
``generated/``), is taken as ehbfta's."""
RESERVED = ".ehbfta-"
"""Names starting so are ehbfta's own (its record, staging folders, probes): no command
writes an output under such a name."""
STAGING = f"{RESERVED}new-"


class OutputError(UserError):
    """An output folder that cannot be used; the message names it and what is allowed."""


def _probe(folder: Path) -> None:
    """Create and delete a file in ``folder``: the only sure test of writability."""
    try:
        with _made_new(folder, f"{RESERVED}probe-",
                       lambda p: os.close(os.open(p, os.O_CREAT | os.O_EXCL | os.O_WRONLY,
                                                  0o600)),
                       lambda p: p.unlink(missing_ok=True)):
            pass
    except OSError as exc:
        raise OutputError(f"{folder}: cannot write there ({exc.strerror}); allowed: a "
                          "writable folder") from None


@contextlib.contextmanager
def _made_new(folder: Path, prefix: str, make: Callable[[Path], None],
              remove: Callable[[Path], None]) -> Iterator[Path]:
    """``folder``/``prefix``+random, made by ``make`` (which must fail with FileExistsError
    where the name is taken: another's, tried again), removed by ``remove`` on the way out
    however the block ends.  The name is chosen before the making, so that an interrupt
    right after it still removes what was made (mkdtemp and mkstemp give the name only
    after making it: an interrupt in between left it, seen once in a loaded suite)."""
    made = None
    try:
        while made is None:
            made = folder / f"{prefix}{secrets.token_hex(4)}"
            try:
                make(made)
            except FileExistsError:  # another's: not this block's to remove
                made = None
        yield made
    finally:
        if made is not None:
            remove(made)


def private_folder(variable: str) -> Path | None:
    """The folder the environment variable ``variable`` names if it is a private folder
    (a directory of this user's, mode 0700 or stricter), else None: then nothing is to be
    read or written there (another user could have planted or read its files)."""
    folder = os.environ.get(variable)
    if not folder:
        return None
    try:
        info = os.stat(folder)
    except OSError:
        return None
    if not stat.S_ISDIR(info.st_mode) or info.st_uid != os.getuid() or info.st_mode & 0o077:
        return None
    return Path(folder)


def pid_alive(pid: int) -> bool:
    """Whether the process ``pid`` exists (another user's counts)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def output_folder(target: str | Path, option: str = "--out") -> Path:
    """The folder ``target`` names, every symbolic link on the way followed (the links
    stay); one line (:class:`OutputError`) if it cannot be a folder: a file, a dangling or
    looping link, the root, a path through a file or one that cannot be looked at."""
    target = Path(target)
    try:
        for path in (target, *target.parents):
            if path.is_symlink() and not path.exists():
                raise OutputError(f"{option} {target}: {path} is a symbolic link to "
                                  f"{os.readlink(path)}, which does not exist; allowed: a "
                                  "folder, or a link to one")
        folder = target.resolve()
        existing = folder
        while not existing.exists():
            existing = existing.parent
        is_dir = existing.is_dir()
    except (OSError, RuntimeError) as exc:  # RuntimeError: a symbolic link loop
        raise OutputError(f"{option} {target}: cannot be used "
                          f"({getattr(exc, 'strerror', None) or exc}); allowed: a folder "
                          "this user may write") from None
    if folder.parent == folder:
        raise OutputError(f"{option} {target}: is the file system's root; allowed: a folder "
                          "below it")
    if not is_dir:
        where = "is a file" if existing == folder else f"lies in {existing}, a file"
        raise OutputError(f"{option} {target}: {where}; allowed: a folder (new, or one that "
                          "exists)")
    return folder


def check_folder(target: str | Path, option: str = "--build") -> Path:
    """Refuse a folder a command cannot write (:func:`output_folder`, and tried: it, or
    where it will be made, must be writable); returns it, links followed."""
    folder = output_folder(target, option)
    existing = folder
    while not existing.exists():
        existing = existing.parent
    _probe(existing)
    return folder


def _digest(path: Path) -> str:
    sha = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def _has_banner(path: Path) -> bool:
    """The file starts as every file ``ehbfta codegen`` writes (:data:`BANNER`)."""
    with path.open("rb") as f:
        head = f.read(1024)
    return BANNER in head and b"ehbfta" in head


def _plain(rel: str) -> bool:
    """``rel`` names a file inside a folder: relative, normalised, no part ``..`` or one of
    ehbfta's own names (:data:`RESERVED`)."""
    path = PurePosixPath(rel)
    return (bool(rel) and not path.is_absolute() and path.as_posix() == rel
            and all(part != ".." and not part.startswith(RESERVED) for part in path.parts))


class Record:
    """What ehbfta wrote in ``folder``: the record in its :data:`MARKER`, read when made.

    ``files`` maps each relative path to ``{"sha256", "command"}`` (and, while a run moves
    its files into place, ``"was"``: the digests the file had before, which count as
    ehbfta's too, so that a kill in between leaves every file ehbfta's)."""

    def __init__(self, folder: Path, shown: Path | None = None) -> None:
        self.folder, self.path = folder, folder / MARKER
        self.files: dict[str, dict] = {}
        self.legacy = False  # a marker of before records: the folder was one run's, whole
        if not os.path.lexists(self.path):
            return
        try:
            if self.path.is_symlink() or not self.path.is_file():
                raise ValueError("not a regular file")
            text = self.path.read_text(encoding="utf-8")
            if text in LEGACY_MARKERS:
                self.legacy = True
                return
            data = json.loads(text)
            if not (isinstance(data, dict) and data.get("format") == RECORD_FORMAT
                    and isinstance(data.get("files"), dict)):
                raise ValueError(f"not in the format {RECORD_FORMAT}")
        except (OSError, ValueError) as exc:
            raise OutputError(f"{(shown or folder) / MARKER}: not a record ehbfta wrote "
                              f"({getattr(exc, 'strerror', None) or exc}); allowed: the record "
                              "ehbfta keeps there, or none (move the file away)") from None
        for rel, entry in data["files"].items():
            if _plain(rel) and isinstance(entry, dict) and isinstance(entry.get("sha256"), str):
                self.files[rel] = {"sha256": entry["sha256"],
                                   "command": str(entry.get("command", ""))}
                if isinstance(entry.get("was"), list):
                    self.files[rel]["was"] = [w for w in entry["was"] if isinstance(w, str)]

    def why_not_ours(self, rel: str) -> str | None:
        """None if the file ``rel`` may be replaced: nothing is there, or ehbfta's own file,
        unchanged since (with no record of it: a file of a folder from before records, or
        one with the codegen banner); else why not (the end of a sentence naming it)."""
        path = self.folder / rel
        if not os.path.lexists(path):
            return None
        if path.is_symlink():
            return "is a symbolic link (ehbfta writes none)"
        if path.is_dir():
            return "is a folder"
        if not path.is_file():
            return "is not a regular file"
        entry = self.files.get(rel)
        if entry is not None:
            if _digest(path) in (entry["sha256"], *entry.get("was", ())):
                return None
            return "was edited since ehbfta wrote it"
        if self.legacy or _has_banner(path):
            return None
        return f"was not written by ehbfta (no record of it in {MARKER})"

    def conflict(self, rel: str) -> tuple[str, str] | None:
        """(the path, relative to the folder, that stops ``rel`` being written; why), or None.
        A name that is no plain file name is a bug of the caller (ValueError)."""
        if not _plain(rel):
            raise ValueError(f"{rel!r}: not a file name ehbfta may write in a folder")
        parts = PurePosixPath(rel).parts
        for n in range(1, len(parts)):
            up = self.folder.joinpath(*parts[:n])
            if os.path.lexists(up) and not up.is_dir():
                return "/".join(parts[:n]), "is a file where ehbfta writes a folder"
        why = self.why_not_ours(rel)
        return None if why is None else (rel, why)

    def _adopt(self) -> None:
        """A folder from before records: every file in it (outside folders with a record of
        their own) was ehbfta's when it last wrote there; record them as they are now."""
        for top, dirs, names in os.walk(self.folder):
            here = Path(top)
            dirs[:] = [d for d in dirs if not d.startswith(RESERVED)
                       and not os.path.lexists(here / d / MARKER)]
            for name in names:
                path = here / name
                rel = path.relative_to(self.folder).as_posix()
                lock = name.startswith(".") and name.endswith(".lock")  # another's, held
                if _plain(rel) and rel not in self.files and not lock and path.is_file() \
                        and not path.is_symlink():
                    self.files[rel] = {"sha256": _digest(path), "command": ""}
        self.legacy = False

    def save(self, staging: Path) -> None:
        """Write the record, atomically (through ``staging``, a folder in the same one)."""
        if self.legacy:
            self._adopt()
        data = {"format": RECORD_FORMAT,
                "about": "What ehbfta wrote in this folder. A file listed here whose sha256 "
                         "still matches is ehbfta's own and may be replaced by it; ehbfta "
                         "never replaces or deletes anything else.",
                "files": dict(sorted(self.files.items()))}
        part = staging / MARKER
        part.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
        os.replace(part, self.path)


def _refuse(record: Record, shown: Path, names: Iterable[str], option: str) -> None:
    """One line for the first of ``names`` that holds what is not ehbfta's own."""
    for rel in names:
        found = record.conflict(rel)
        if found is not None:
            raise OutputError(f"{option} {shown}: {shown / found[0]} {found[1]}, and ehbfta "
                              f"writes only what it owns; allowed: move it away, or another "
                              f"{option}")


def check_output(target: str | Path, writes: Iterable[str] = (), option: str = "--out"
                 ) -> Path:
    """Refuse an unusable output folder before any work, in one line (see the module
    docstring); returns the folder, links followed.

    ``writes``: the relative names (``/``-separated) the command will write there; each
    must hold nothing, or ehbfta's own file unchanged since it wrote it."""
    folder = check_folder(target, option)
    if folder.is_dir():
        _refuse(Record(folder, Path(target)), Path(target), writes, option)
    if folder.parent.exists():
        with Lock(folder):  # held by a run in progress: fail now, not after the work
            pass
    return folder


def remove_stale(folder: Path, prefix: str) -> None:
    """Remove ``folder/<prefix><pid>`` (a file or a folder) whose process ``pid`` is gone:
    what a killed process left there (a build folder's staging, a half-written library)."""
    for path in folder.glob(f"{glob.escape(prefix)}*"):
        try:
            pid = int(path.name[len(prefix):])
        except ValueError:
            continue
        if pid != os.getpid() and not pid_alive(pid):
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path, ignore_errors=True)
            else:
                path.unlink(missing_ok=True)


def _clean_stale(folder: Path) -> None:
    """Remove staging folders of this folder whose process is gone: inside it, and beside
    it (where ehbfta staged before it staged inside)."""
    for stale in [*folder.glob(f"{STAGING}*"),
                  *folder.parent.glob(f".{glob.escape(folder.name)}-*-*")]:
        try:
            pid = int((stale / ".pid").read_text())
        except (OSError, ValueError):
            continue  # not ours
        if not pid_alive(pid):
            shutil.rmtree(stale, ignore_errors=True)


class Lock:
    """An exclusive lock on ``.<name>.lock`` beside a folder: failing at once when another
    run holds it (an output folder), or waiting for it (``wait=True``: a build folder).
    Where the folder's parent cannot be written (``--out ~``), the lock is the folder's own
    ``.ehbfta-lock`` (every run sees the same parent, so all take the same lock).

    The lock file exists only while the lock is held: it is unlinked before it is
    released, and a process that locked a file since unlinked tries again on the new one
    (so nothing is left beside the folder, and no two holders ever overlap)."""

    def __init__(self, target: Path, wait: bool = False) -> None:
        self.target = target
        self.path = target.parent / f".{target.name}.lock"
        self.wait = wait

    def _open(self) -> int:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            return os.open(self.path, os.O_CREAT | os.O_RDWR, 0o644)
        except OSError as exc:
            inside = self.target / f"{RESERVED}lock"
            if exc.errno in (errno.EACCES, errno.EPERM, errno.EROFS) and self.path != inside \
                    and self.target.is_dir():
                self.path = inside  # the parent is not this user's to write
                return self._open()
            raise OutputError(f"{self.path.parent}: cannot write the lock {self.path.name} "
                              f"there ({exc.strerror}); allowed: a folder this user may "
                              "write") from None

    def __enter__(self) -> Lock:
        while True:
            self.fd = self._open()
            try:
                fcntl.flock(self.fd, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
            except OSError as exc:
                os.close(self.fd)
                if exc.errno in (errno.EAGAIN, errno.EACCES):
                    raise OutputError(f"--out {self.target}: another ehbfta run is writing it "
                                      f"(lock {self.path}); allowed: one run per output "
                                      "folder at a time") from None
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


@contextlib.contextmanager
def _interrupts_held() -> Iterator[None]:
    """SIGINT and SIGTERM held back while files move into place, then delivered to the
    handler there was (Ctrl-C's ``KeyboardInterrupt``, the command line's interrupted path):
    an interrupt never leaves an output half moved.  In the main thread only (where Python
    runs signal handlers); elsewhere a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    before = {sig: signal.signal(sig, lambda number, _frame: caught.append(number))
              for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, signal.SIG_DFL if handler is None else handler)
        for sig in caught[:1]:
            handler = before[sig]
            if callable(handler):
                handler(sig, None)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(sig)


@contextlib.contextmanager
def _made(folder: Path) -> Iterator[None]:
    """``folder``, made if need be (with its missing parents, in the umask's mode); on the
    way out, the folders made here are removed again if they are still empty (a run that
    wrote nothing leaves nothing)."""
    missing = []
    at = folder
    while not os.path.lexists(at):
        missing.append(at)
        at = at.parent
    try:  # made inside the try: an interrupt right after the making still removes it
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputError(f"{folder}: cannot make the folder ({exc.strerror}); allowed: "
                              "a folder this user may write") from None
        yield
    finally:
        for made in missing:  # the deepest first
            try:
                made.rmdir()
            except OSError:
                break


def _remove_empty(folder: Path, at: Path) -> None:
    """Remove ``at`` and its parents below ``folder`` while they are empty."""
    while at != folder and folder in at.parents:
        try:
            at.rmdir()
        except OSError:
            return
        at = at.parent


def _place(folder: Path, shown: Path, staging: Path, command: str,
           supersedes: Collection[str], option: str) -> None:
    """Move every file of ``staging`` into ``folder``, whose lock the caller holds: first
    refuse, in one line, a name that holds anything but ehbfta's own unchanged file; then
    record and move each file, and remove the earlier files of the commands
    ``supersedes`` that this run did not write again (if unchanged)."""
    pid = staging / ".pid"
    names = sorted(p.relative_to(staging).as_posix() for p in staging.rglob("*")
                   if p != pid and (p.is_symlink() or not p.is_dir()))
    record = Record(folder, shown)
    _refuse(record, shown, names, option)
    new = {rel: _digest(staging / rel) for rel in names}
    for rel in [r for r in record.files if not os.path.lexists(folder / r)]:
        del record.files[rel]  # removed since: forgotten
    old = [rel for rel, entry in record.files.items() if rel not in new
           and entry["command"] in supersedes and record.why_not_ours(rel) is None]
    for rel, digest in new.items():
        dest = folder / rel
        was = [_digest(dest)] if dest.is_file() else []
        record.files[rel] = {"sha256": digest, "command": command} | ({"was": was} if was else {})
    with _interrupts_held():
        record.save(staging)  # with the digests before: a kill while moving loses nothing
        for rel in names:
            dest = folder / rel
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(staging / rel, dest)
        for rel in old:
            (folder / rel).unlink(missing_ok=True)
            del record.files[rel]
            _remove_empty(folder, (folder / rel).parent)
        for rel, entry in record.files.items():
            was = entry.pop("was", None)
            if was and rel not in new and (folder / rel).is_file():
                now = _digest(folder / rel)  # a file an earlier, killed run did not move
                if now in was:
                    entry["sha256"] = now
        record.save(staging)


@contextlib.contextmanager
def _staged(folder: Path, shown: Path, command: str, supersedes: Collection[str],
            option: str) -> Iterator[Path]:
    """A staging folder inside ``folder`` (its lock held), whose files are placed
    (:func:`_place`) when the block succeeds; removed in any case."""
    _clean_stale(folder)
    with _scratch(folder) as staging:
        yield staging
        _place(folder, shown, staging, command, supersedes, option)


@contextlib.contextmanager
def _scratch(folder: Path) -> Iterator[Path]:
    """A new staging folder in ``folder`` (mode 0700, this process's pid in its ``.pid``),
    removed on the way out however the block ends (:func:`_made_new`)."""
    with _made_new(folder, STAGING, lambda p: p.mkdir(mode=0o700),
                   lambda p: shutil.rmtree(p, ignore_errors=True)) as staging:
        (staging / ".pid").write_text(str(os.getpid()))
        yield staging


def write_files(out_dir: str | Path, files: Mapping[str, str | bytes],
                command: str = "ehbfta") -> list[Path]:
    """Write ``files`` (relative name -> content) into the folder ``out_dir``: each file
    atomically, none unless all are written, none over anything but ehbfta's own unchanged
    file (see the module docstring: checked before anything is written, and again under
    the folder's lock, which this waits for).  ``command`` is recorded as their writer.

    Returns the paths written, under ``out_dir`` as given.
    """
    shown = Path(out_dir)
    folder = check_folder(shown, "--out")
    if folder.is_dir():
        _refuse(Record(folder, shown), shown, files, "--out")
    with _made(folder), Lock(folder, wait=True), \
            _staged(folder, shown, command, (), "--out") as staging:
        for name, content in files.items():
            path = staging / name
            path.parent.mkdir(parents=True, exist_ok=True)
            if isinstance(content, bytes):
                path.write_bytes(content)
            else:
                path.write_text(content)
    return [shown / name for name in files]


def adopt(target: str | Path, names: Iterable[str], command: str,
          option: str = "--out") -> None:
    """Record the files ``names`` of the folder ``target`` as ``command``'s, as they are
    now: files a command is asked outright to rewrite although no record lists them (the
    package's checked-in results, for ``ehbfta limits --results``).  A name that holds no
    regular file is left as it is."""
    shown = Path(target)
    folder = check_folder(shown, option)
    if not folder.is_dir():
        return
    with Lock(folder, wait=True):
        record = Record(folder, shown)
        for rel in names:
            path = folder / rel
            if record.conflict(rel) is not None and path.is_file() and not path.is_symlink():
                record.files[rel] = {"sha256": _digest(path), "command": command}
        with _scratch(folder) as staging:
            record.save(staging)


class StagedFolder:
    """A scratch folder whose files reach ``target`` only if the block filling it succeeds.

    Then each file is moved into ``target`` (see the module docstring: never over anything
    but ehbfta's own unchanged file — the block's work would be lost, so the caller checks
    the names first, with :func:`check_output`).  ``replace=True``: the block writes a
    whole run of ``command``, whose earlier files (and those of ``supersedes``) that it
    did not write again are removed.  The target is checked and locked on entry, for the
    whole block.

    >>> with StagedFolder("out") as staging:
    ...     (staging / "report.md").write_text("...")
    """

    def __init__(self, target: str | Path, replace: bool = False, command: str = "ehbfta",
                 supersedes: Collection[str] = ()) -> None:
        self.target = Path(target)
        self.command = command
        self.supersedes = {command, *supersedes} if replace else set()

    def __enter__(self) -> Path:
        folder = check_output(self.target)
        self._stack = contextlib.ExitStack()
        try:
            self._stack.enter_context(_made(folder))
            self._stack.enter_context(Lock(folder))
            return self._stack.enter_context(
                _staged(folder, self.target, self.command, self.supersedes, "--out"))
        except BaseException:
            self._stack.close()
            raise

    def __exit__(self, kind, value, traceback) -> bool | None:
        return self._stack.__exit__(kind, value, traceback)
