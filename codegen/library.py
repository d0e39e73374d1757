"""Generate -> compile -> load: the compiled library of a spec, in its build folder.

Like acados' solver class owning its builder, codegen owns the whole way from a spec
to a loaded :class:`~.binding.Library`; validate and the application ask it for one.
A build folder (:class:`ehbfta.base.names.BuildFolder`) holds one library and the
sources it was compiled from; specs with the same structure share it (their values are
runtime parameters).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path

from ehbfta.base.files import Lock
from ehbfta.base.names import DOUBLE, BuildFolder
from ehbfta.derivation.spec import Spec, to_json

from .binding import Library
from .build import compile_command, compile_library
from .emit import generate


def structure_key(spec: Spec) -> str:
    """What the generated C depends on besides the values: specs that share it share one
    compiled library, in a build folder of this name."""
    data = to_json(spec)
    text = json.dumps({k: data[k] for k in ("plant", "strategies")}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _up_to_date(folder: BuildFolder, files: Mapping[str, str], stamp: str) -> bool:
    """The folder holds exactly these sources and a library compiled from them by this
    compiler command."""
    try:
        return (folder.stamp.read_text() == stamp and folder.library.is_file()
                and sorted(p.name for p in folder.sources.iterdir()) == sorted(files)
                and all((folder.sources / n).read_text() == t for n, t in files.items()))
    except OSError:
        return False


def build(spec: Spec, path: str | Path) -> Library:
    """Generate and compile the C for ``spec`` in the build folder ``path``; load the
    double build.

    The folder is locked while it is written; the sources are written to a staging folder
    and the library compiled under a temporary name, both renamed into place only when the
    compile succeeds, so two processes never load a library half written or mixed from two
    models, and a failed compile leaves the last good sources and library as they were.
    A folder that already holds these sources, compiled by the same command, is loaded as
    it is.  The loaded library must say it holds ``spec``'s model (its embedded digest).
    """
    folder = BuildFolder(Path(path))
    folder.path.mkdir(parents=True, exist_ok=True)
    files = generate(spec)
    stamp = " ".join(compile_command(Path(folder.sources.name), Path(folder.library.name)))
    with Lock(folder.path / "library", wait=True):
        if not _up_to_date(folder, files, stamp):
            staging = folder.path / f".{folder.sources.name}.{os.getpid()}"
            shutil.rmtree(staging, ignore_errors=True)
            try:
                staging.mkdir()
                for name, text in files.items():
                    (staging / name).write_text(text)
                # no stamp while library and sources may disagree (a crash in between
                # leaves a folder that is compiled again, never one that looks current)
                folder.stamp.unlink(missing_ok=True)
                compile_library(staging, folder.path)
                shutil.rmtree(folder.sources, ignore_errors=True)
                os.replace(staging, folder.sources)
                folder.stamp.write_text(stamp)
            finally:
                shutil.rmtree(staging, ignore_errors=True)
        return Library(folder.library, DOUBLE.name, digest=spec.model_digest)
