"""A content-addressed cache for results that are pure functions of their inputs.

A result (the physical benchmark, a reference recomputation, the robustness
study, ...) is stored under the SHA-256 of what it depends on: the model's
digest and options given by the caller, and the code itself — every source and
template file of the installed ``ehbfta`` packages, and the casadi and sympy
versions.  Changing the model, an option or any source file gives a new key,
so nothing stale is ever read; old entries are simply not found again.
Entries are JSON files written atomically (a crash leaves no partial entry).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any

import casadi as ca
import sympy as sp

PACKAGES = ("ehbfta", "ehbfta.derivation", "ehbfta.codegen", "ehbfta.validate")
SUFFIXES = (".py", ".in", ".toml")


def source_digest(roots: dict[str, Path]) -> str:
    """SHA-256 over every source file under the roots (name -> folder), and the generator
    versions."""
    versions = f"casadi {ca.__version__} sympy {sp.__version__}"  # type: ignore[attr-defined]
    h = hashlib.sha256(versions.encode())
    for name, root in sorted(roots.items()):
        files = sorted(p for p in root.rglob("*")
                       if p.suffix in SUFFIXES and "__pycache__" not in p.parts)
        for path in files:
            h.update(f"{name}/{path.relative_to(root)}\0".encode())
            h.update(path.read_bytes())
    return h.hexdigest()


@functools.cache
def code_digest() -> str:
    """:func:`source_digest` of the installed ehbfta packages."""
    return source_digest({p: Path(str(resources.files(p))) for p in PACKAGES})


class Cache:
    """JSON results under ``folder/<kind>/<key>.json``."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)

    @staticmethod
    def key(*parts: object) -> str:
        text = json.dumps([code_digest(), *parts], sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def path(self, kind: str, *parts: object) -> Path:
        return self.folder / kind / f"{self.key(kind, *parts)}.json"

    def load(self, kind: str, *parts: object) -> Any | None:
        """The stored result, or None."""
        try:
            return json.loads(self.path(kind, *parts).read_text())
        except (OSError, ValueError):
            return None

    def store(self, value: Any, kind: str, *parts: object) -> None:
        path = self.path(kind, *parts)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
        with os.fdopen(fd, "w") as f:
            json.dump(value, f)
        os.replace(tmp, path)

    def get(self, compute: Callable[[], Any], kind: str, *parts: object) -> Any:
        """The stored result, else ``compute()`` stored and returned."""
        value = self.load(kind, *parts)
        if value is None:
            value = compute()
            self.store(value, kind, *parts)
        return value
