"""Compiling the generated sources into a shared library (what Python loads)."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path

from ehbfta.base.errors import UserError
from ehbfta.base.names import LIBRARY

from . import compile_cache
from .emit import CFLAGS, FAST_FLAGS

OBJECTS = ".objects."
"""Prefix of the folder, ``<prefix><pid>``, where a build compiles its objects."""
SOURCES = ("ehb_controller.c", "ehb_controller_f32.c", "ehb_api.c", "ehb_api_f32.c",
           "ehb_digest.c", "ehb_simulate.c")


class CompilerError(UserError):
    """No usable C compiler, or the generated code does not compile."""


def _words(command: str) -> list[str]:
    """A compiler command ($CC: a compiler and maybe its own words, ``ccache gcc``) split as
    the shell would; one clear error if it is not a command line (an unbalanced quote)."""
    try:
        return shlex.split(command)
    except ValueError as exc:
        raise CompilerError(f"CC = {command!r}: not a command line ({exc}); allowed: a C99 "
                            "compiler command, e.g. gcc or 'ccache gcc'") from None


def compiler() -> str:
    """The C compiler: $CC, else gcc, else cc; one clear error if there is none."""
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["gcc", "cc"]
    for name in candidates:
        words = _words(name)
        path = shutil.which(words[0]) if words and words[0] else None
        if path:
            return name
    raise CompilerError(f"no C compiler found (tried {', '.join(candidates)}): "
                        "install gcc or set CC to a C99 compiler")


def compile_command(source_dir: Path, target: Path, cflags: str = f"{CFLAGS} {FAST_FLAGS}",
                    sources: tuple[str, ...] = SOURCES) -> list[str]:
    """The compiler's command line that builds ``target`` from the sources: the build of
    :func:`compile_library` as one command (what a build stamp records)."""
    return [*_words(compiler()), *shlex.split(cflags), "-fPIC", "-shared",
            "-o", str(target), *(str(source_dir / s) for s in sources), "-lm"]


def compile_library(source_dir: str | Path, build_dir: str | Path | None = None,
                    cflags: str = f"{CFLAGS} {FAST_FLAGS}",
                    sources: tuple[str, ...] = SOURCES) -> Path:
    """Compile the generated sources in ``source_dir`` to ``build_dir/libehb.so``: each
    source to an object, all at once, then one link (the build of :func:`compile_command`).

    With a compile cache each object, and the library, is a copy of what the same command
    made from the same code: a model that changes one source (its digest, in
    ehb_digest.c) compiles that source alone.  The objects are made in this process's
    ``build_dir/.objects.<pid>`` (:data:`OBJECTS`), removed however the build ends."""
    source_dir = Path(source_dir)
    build_dir = Path(build_dir) if build_dir is not None else source_dir
    build_dir.mkdir(parents=True, exist_ok=True)
    target = build_dir / LIBRARY
    flags = [*_words(compiler()), *shlex.split(cflags), "-fPIC"]
    cached = [compile_cache.entry([*flags, "-c"], [source_dir / s], ".o") for s in sources]
    linked = compile_cache.linked([*flags, "-shared"], cached, ".so")
    if compile_cache.fetch(linked, target):
        return target
    scratch = build_dir / f"{OBJECTS}{os.getpid()}"
    objects = [scratch / f"{Path(s).stem}.o" for s in sources]
    partial = build_dir / f".{LIBRARY}.{os.getpid()}"  # renamed into place when complete
    running: list[tuple[Path, Path | None, subprocess.Popen]] = []
    try:
        scratch.mkdir(exist_ok=True)
        for source, obj, entry in zip(sources, objects, cached, strict=True):
            if not compile_cache.fetch(entry, obj):
                running.append((obj, entry, subprocess.Popen(
                    [*flags, "-c", str(source_dir / source), "-o", str(obj)],
                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)))
        for obj, entry, process in running:
            _, stderr = process.communicate()
            _check(process.returncode, stderr, obj, source_dir)
            compile_cache.store(entry, obj)
        result = subprocess.run([*flags, "-shared", "-o", str(partial),
                                 *(str(o) for o in objects), "-lm"],
                                capture_output=True, text=True, check=False)
        _check(result.returncode, result.stderr, partial, source_dir)
        compile_cache.store(linked, partial)
        os.replace(partial, target)
    finally:
        for _, _, process in running:
            if process.poll() is None:
                process.kill()
                process.wait()
        shutil.rmtree(scratch, ignore_errors=True)
        partial.unlink(missing_ok=True)
    return target


def _check(returncode: int, stderr: str, made: Path, source_dir: Path) -> None:
    """One clear error for a compile or link that failed or made nothing."""
    if returncode != 0 or not made.is_file():
        first = (stderr.strip().splitlines() or ["(no output, no library)"])[0]
        raise CompilerError(f"compiling {source_dir} failed: {first}")
