"""The compile cache: what a compiler command made from C sources, kept by the sha256 of the
command and of the sources as the compiler sees them, in a private folder.

It is used where the same code is compiled again from fresh folders: the library build
(:func:`~ehbfta.codegen.build.compile_library`) and, as a compiler wrapper
(``python -m ehbfta.codegen.compile_cache CC ARGS...``), the benchmark's jit-compiled knots
(:func:`ehbfta.validate.optimal._knot`), whose every process compiles the same knots and
derivatives.  Without the folder (:data:`COMPILE_CACHE` unset, or not private) nothing is
read or written, and the wrapper is not used.  This module imports nothing heavy: the
wrapper starts in a few tens of milliseconds.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import shutil
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

from ehbfta.base.files import private_folder

COMPILE_CACHE = "EHBFTA_COMPILE_CACHE"
"""Environment variable: a private folder (0700, this user's) of what compiler commands
made, by the sha256 of the command and of its preprocessed sources; a compile of the same
code by the same command is a copy (the test suite sets it: it builds the same libraries
and knots in many fresh folders and processes, from models under many paths)."""


def entry(flags: Sequence[str], sources: Sequence[Path], suffix: str) -> Path | None:
    """Where the output of compiling ``sources`` with ``flags`` (the command without its
    sources and output) is kept, or None: no usable cache, or a source that does not
    preprocess (the compile itself reports it).

    The key is what the compiler compiles: each source preprocessed by the same flags
    (``-E -P``: its headers included, its comments and line markers gone), as ccache's
    preprocessor mode keys it.  Sources that differ only in their comments (the generated
    files' header names the model file's path) or their file names share one entry."""
    folder = private_folder(COMPILE_CACHE)
    if folder is None:
        return None
    key = hashlib.sha256(" ".join(flags).encode())
    for source in sources:
        result = subprocess.run([*flags, "-E", "-P", str(source)], capture_output=True,
                                check=False)
        if result.returncode != 0:
            return None
        key.update(b"\0" + result.stdout)
    return folder / f"{key.hexdigest()}{suffix}"


def linked(flags: Sequence[str], parts: Sequence[Path | None], suffix: str) -> Path | None:
    """Where the output of linking the objects kept at ``parts`` (their :func:`entry`) with
    ``flags`` is kept, or None: an object without an entry."""
    kept = [part for part in parts if part is not None]
    if not kept or len(kept) != len(parts):
        return None
    key = hashlib.sha256(" ".join(flags).encode())
    for part in kept:
        key.update(b"\0" + part.name.encode())
    return kept[0].parent / f"{key.hexdigest()}{suffix}"


def fetch(cached: Path | None, target: Path) -> bool:
    """Copy the cached output to ``target`` (whole, by a rename) if there is one."""
    if cached is None or not cached.is_file():
        return False
    partial = target.with_name(f".{target.name}.{os.getpid()}")
    shutil.copyfile(cached, partial)
    os.replace(partial, target)
    return True


def store(cached: Path | None, made: Path) -> None:
    """Keep what a compile made (atomically: a reader sees the whole file or none)."""
    if cached is not None:
        spare = cached.with_name(f".{cached.name}.{os.getpid()}")
        shutil.copyfile(made, spare)
        os.replace(spare, cached)


def wrapped(cc: str) -> str:
    """The compiler command ``cc`` through this wrapper where there is a cache (else ``cc``
    itself: no wrapper to start for nothing)."""
    if private_folder(COMPILE_CACHE) is None:
        return cc
    return f"{shlex.quote(sys.executable)} -m ehbfta.codegen.compile_cache {cc}"


def main(command: list[str]) -> int:
    """Run a compiler command that compiles C sources to one output (``-o``), or copy its
    output from the cache: a compiler wrapper."""
    out = command.index("-o") + 1 if "-o" in command else None
    sources = [Path(a) for a in command if a.endswith(".c")]
    if out is None or not sources:
        return subprocess.run(command, check=False).returncode
    target = Path(command[out])
    flags = [a for k, a in enumerate(command)
             if k not in (out - 1, out) and not a.endswith(".c")]
    cached = entry(flags, sources, target.suffix)
    if fetch(cached, target):
        return 0
    code = subprocess.run(command, check=False).returncode
    if code == 0 and target.is_file():
        store(cached, target)
    return code


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyboardInterrupt:  # the signal that stops the run: silently, as the compiler
        sys.exit(130)
