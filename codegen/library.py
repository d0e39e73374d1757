"""Generate -> compile -> load: the compiled library of a spec, in its build folder.

Like acados' solver class owning its builder, codegen owns the whole way from a spec
to a loaded :class:`~.binding.Library`; validate and the application ask it for one.
A build folder (:class:`ehbfta.base.names.BuildFolder`) holds one library and the
sources it was compiled from; specs with the same structure share it (their values are
runtime parameters).  Its stamp records the compiler command and the sha256 of the library
it compiled; a library that is not that file (emptied, overwritten) is compiled again.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path

from ehbfta.base import processes
from ehbfta.base.errors import UserError
from ehbfta.base.files import Lock, remove_stale
from ehbfta.base.names import DOUBLE, LIBRARY, BuildFolder
from ehbfta.derivation.spec import Spec, to_json

from .binding import BindingError, Library
from .build import OBJECTS, CompilerError, compile_command, compile_library
from .emit import generate


def structure_key(spec: Spec) -> str:
    """What the generated C depends on besides the values: specs that share it share one
    compiled library, in a build folder of this name."""
    data = to_json(spec)
    text = json.dumps({k: data[k] for k in ("plant", "strategies", "observer") if k in data},
                      sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class LoadError(UserError):
    """A library just compiled that cannot be loaded (one line for the user)."""


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _stamp(command: str, library_sha256: str) -> str:
    """The stamp's text: the compiler command, and the sha256 of the library it compiled."""
    return f"{command}\nsha256 {library_sha256}\n"


def _up_to_date(folder: BuildFolder, files: Mapping[str, str], command: str) -> str | None:
    """The library's sha256 if the folder holds exactly these sources and the library this
    compiler command compiled from them (the sha256 its stamp records), else None."""
    try:
        stamp = folder.stamp.read_text()
        if not stamp.startswith(f"{command}\n"):
            return None
        sha = _sha256(folder.library)
        current = (stamp == _stamp(command, sha)
                   and sorted(p.name for p in folder.sources.iterdir()) == sorted(files)
                   and all((folder.sources / n).read_text() == t for n, t in files.items()))
    except (OSError, UnicodeDecodeError):
        return None
    return sha if current else None


def _compile(folder: BuildFolder, files: Mapping[str, str], command: str) -> str:
    """Write the sources and compile them into the folder (under its lock); the library's
    sha256, which the stamp records."""
    staging = folder.path / f".{folder.sources.name}.{os.getpid()}"
    shutil.rmtree(staging, ignore_errors=True)
    try:
        staging.mkdir()
        for name, text in files.items():
            (staging / name).write_text(text)
        # no stamp while library and sources may disagree (a crash in between
        # leaves a folder that is compiled again, never one that looks current)
        folder.stamp.unlink(missing_ok=True)
        try:
            compile_library(staging, folder.path)
        except CompilerError as exc:  # name the build folder, not the staging folder
            raise CompilerError(str(exc).replace(str(staging), str(folder.path))) from None
        shutil.rmtree(folder.sources, ignore_errors=True)
        os.replace(staging, folder.sources)
        sha = _sha256(folder.library)
        folder.stamp.write_text(_stamp(command, sha))
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return sha


_LOADED: dict[str, str] = {}
"""Library path -> the sha256 of the library this process loaded from it.  The dynamic
loader hands out the library already loaded under a path, whatever the file there is now:
a library rebuilt in place (another model in the same folder) is loaded from a copy."""
_COPIES: list[Path] = []


def _copy(library: Path, sha: str) -> Path:
    """The library as ``libehb-<sha256>.so`` in this process's private folder
    (:func:`~ehbfta.base.processes.own_folder`), copied if it has the sha256 ``sha`` (else
    a BindingError)."""
    if not _COPIES:
        _COPIES.append(Path(processes.own_folder("ehbfta-libraries-")))
    copy = _COPIES[0] / f"libehb-{sha}.so"
    if not copy.is_file():
        data = library.read_bytes()
        if hashlib.sha256(data).hexdigest() != sha:
            raise BindingError(f"{library} changed while it was loaded (its sha256)")
        partial = copy.with_suffix(f".{os.getpid()}")
        partial.write_bytes(data)
        os.replace(partial, copy)
    return copy


def _load(library: Path, sha: str, digest: str) -> Library:
    """The double build of the library of sha256 ``sha``, checked to hold model ``digest``."""
    key = str(library.resolve())
    if _LOADED.get(key, sha) == sha:
        try:
            lib = Library(library, DOUBLE.name, digest=digest)
        except BindingError:  # maybe this process loaded another library from this path
            pass
        else:
            _LOADED[key] = sha
            return lib
    return Library(_copy(library, sha), DOUBLE.name, digest=digest)


def build(spec: Spec, path: str | Path) -> Library:
    """Generate and compile the C for ``spec`` in the build folder ``path``; load the
    double build.

    The folder is locked while it is written; the sources are written to a staging folder
    and the library compiled under a temporary name, both renamed into place only when the
    compile succeeds, so two processes never load a library half written or mixed from two
    models, and a failed compile leaves the last good sources and library as they were.
    A folder that already holds these sources and the library the same command compiled
    from them (the sha256 its stamp records) is loaded as it is; a library that is not
    that file is compiled again, as is one that does not load.  The loaded library must
    say it holds ``spec``'s model (its embedded digest).  A folder last built for another
    model is built again for this one (one process may load both: the second from a copy
    of its own).  A library just compiled that does not load is a :class:`LoadError`.
    """
    folder = BuildFolder(Path(path))
    folder.path.mkdir(parents=True, exist_ok=True)
    files = generate(spec)
    command = " ".join(compile_command(Path(folder.sources.name), Path(folder.library.name)))
    with Lock(folder.path / "library", wait=True):
        # what a killed build left (its staged sources, objects, half-linked library)
        for prefix in (f".{folder.sources.name}.", OBJECTS, f".{LIBRARY}."):
            remove_stale(folder.path, prefix)
        sha = _up_to_date(folder, files, command)
        if sha is not None:
            try:
                return _load(folder.library, sha, spec.model_digest)
            except (OSError, AttributeError, TypeError, BindingError):
                pass  # not a library of these sources after all: compiled again
        sha = _compile(folder, files, command)
        try:
            return _load(folder.library, sha, spec.model_digest)
        except (OSError, AttributeError, TypeError) as exc:
            first = (str(exc).strip().splitlines() or [type(exc).__name__])[0][:200]
            raise LoadError(f"{folder.library}: compiled, but cannot be loaded ({first}); "
                            "allowed: a build folder where libraries may be loaded and run "
                            "(not on a file system mounted noexec)") from None
