"""Writing a command's outputs all at once, or not at all."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path


def write_files(out_dir: str | Path, files: dict[str, str | bytes]) -> list[Path]:
    """Write ``files`` (relative name -> content) into ``out_dir`` atomically per file.

    Everything is first written to a temporary folder beside ``out_dir``; only
    when all of it is written are the files moved into place, so an error
    leaves no half-written output behind.
    """
    out = Path(out_dir)
    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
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

    ``replace=True`` swaps the whole folder (a complete run's outputs);
    otherwise each file is moved into ``target``, replacing its namesake.

    >>> with StagedFolder("out") as staging:
    ...     (staging / "report.md").write_text("...")
    """

    def __init__(self, target: str | Path, replace: bool = False) -> None:
        self.target = Path(target)
        self.replace = replace

    def __enter__(self) -> Path:
        self.target.parent.mkdir(parents=True, exist_ok=True)
        self.staging = Path(tempfile.mkdtemp(prefix=f".{self.target.name}-new-",
                                             dir=self.target.parent))
        return self.staging

    def __exit__(self, kind, value, traceback) -> None:
        if kind is not None:
            shutil.rmtree(self.staging, ignore_errors=True)
            return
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
            old = Path(tempfile.mkdtemp(prefix=f".{self.target.name}-old-",
                                        dir=self.target.parent))
            os.replace(self.target, old / self.target.name)
        os.replace(self.staging, self.target)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
