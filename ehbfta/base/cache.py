"""A content-addressed cache for results that are pure functions of their inputs.

A result (the physical benchmark, a reference recomputation, the robustness
study, ...) is stored under the SHA-256 of what it depends on: the model's
digest and options given by the caller, and the code itself — every source and
template file of the installed ``ehbfta`` packages, and the casadi and sympy
versions.  Changing the model, an option or any source file gives a new key,
so nothing stale is ever read; old entries are simply not found again.
Entries are JSON files written atomically (a crash leaves no partial entry).

Each kind of entry has a schema (:func:`register`, next to the job that computes it): the
shape of the JSON the job returns.  An entry is checked against it when read, so a
truncated, edited or wrong-shaped file is not believed but computed again and replaced;
a job whose result does not have its kind's shape is a bug, refused when stored.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import os
import tempfile
import types
import typing
from collections.abc import Callable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import casadi as ca
import sympy as sp

from ehbfta.base.files import private_folder

SHARED = "EHBFTA_RESULT_CACHE"
"""Environment variable: a private folder (0700, this user's) that every cache also reads
from and writes to, under the same keys.  The test suite sets it for the commands it
starts: their results are pure functions of the code and the inputs, and many tests
compute the same ones from fresh build folders.  A folder that is not private is ignored."""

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


# --- schemas: the shape of each kind's entries ----------------------------------------

Schema = Any
"""The shape of a JSON value, written with Python values:

* ``str``, ``int``, ``float`` (an int is a float too), ``bool``; ``None`` (null);
* ``[S]``: a list whose items are each ``S``; :class:`Items` to bound their number;
* ``{"key": S, ...}``: an object with exactly these keys, each value of its shape;
* ``{str: S}``: an object with any string keys, each value ``S``;
* ``(S1, S2, ...)``: any one of the shapes;
* ``frozenset({...})``: one of these values (strings, numbers).
"""


@dataclasses.dataclass(frozen=True)
class Items:
    """A list of between ``least`` and ``most`` (None: any number of) items of ``schema``."""

    schema: Schema
    least: int = 1
    most: int | None = None


class ShapeError(ValueError):
    """A value that does not have the shape of its kind's schema; names where it differs."""


SCHEMAS: dict[str, Schema] = {}
"""Cache kind -> the schema of its entries (:func:`register`)."""

_SCALARS = (str, int, float, bool, type(None))


def register(kind: str, schema: Schema) -> None:
    """Declare the shape of one kind's entries (where the job computing them is defined).

    A kind has one schema: registering another one for it is a bug (a ValueError)."""
    check_schema(schema)
    if SCHEMAS.setdefault(kind, schema) != schema:
        raise ValueError(f"cache kind {kind!r} has another schema already")


def check_schema(schema: Schema) -> None:
    """Raise TypeError unless ``schema`` is written as :data:`Schema` describes."""
    if schema is None or schema in (str, int, float, bool):
        inner: list = []
    elif isinstance(schema, frozenset) and all(isinstance(v, _SCALARS) for v in schema):
        inner = []
    elif isinstance(schema, list) and len(schema) == 1:
        inner = schema
    elif isinstance(schema, Items):
        inner = [schema.schema]
    elif isinstance(schema, tuple) and schema:
        inner = list(schema)
    elif isinstance(schema, dict) and (set(schema) == {str} or all(
            isinstance(k, str) for k in schema)):
        inner = list(schema.values())
    else:
        raise TypeError(f"not a cache schema: {schema!r}")
    for s in inner:
        check_schema(s)


def _shape(schema: Schema) -> str:
    """A schema in a few words (for the message of a :class:`ShapeError`)."""
    if isinstance(schema, type):
        return schema.__name__
    if schema is None:
        return "null"
    if isinstance(schema, frozenset):
        return "one of " + ", ".join(sorted(map(repr, schema)))
    if isinstance(schema, list):
        return f"a list of {_shape(schema[0])}"
    if isinstance(schema, Items):
        most = "any number" if schema.most is None else schema.most
        return f"a list of {schema.least} to {most} of {_shape(schema.schema)}"
    if isinstance(schema, tuple):
        return " or ".join(map(_shape, schema))
    if set(schema) == {str}:
        return f"an object of {_shape(schema[str])}"
    return "an object with the keys " + ", ".join(sorted(schema))


def check(value: Any, schema: Schema, where: str = "the value") -> None:
    """Raise :class:`ShapeError` unless ``value`` has the shape ``schema``
    (:data:`Schema`), naming the first place where it has not."""
    if isinstance(schema, tuple):
        for option in schema:
            try:
                return check(value, option, where)
            except ShapeError:
                pass
        ok = False
    elif schema is None:
        ok = value is None
    elif schema is float:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
    elif schema is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif isinstance(schema, type):
        ok = isinstance(value, schema)
    elif isinstance(schema, frozenset):
        ok = isinstance(value, _SCALARS) and any(
            value == v and type(value) is type(v) for v in schema)
    elif isinstance(schema, list | Items):
        item_schema = schema[0] if isinstance(schema, list) else schema.schema
        ok = isinstance(value, list) and (isinstance(schema, list) or (
            schema.least <= len(value) and (schema.most is None or len(value) <= schema.most)))
        for i, item in enumerate(value if ok else ()):
            check(item, item_schema, f"{where}[{i}]")
    elif set(schema) == {str}:
        ok = isinstance(value, dict) and all(isinstance(k, str) for k in value)
        for key, item in (value.items() if ok else ()):
            check(item, schema[str], f"{where}[{key!r}]")
    else:
        ok = isinstance(value, dict) and set(value) == set(schema)
        for key, item in (value.items() if ok else ()):
            check(item, schema[key], f"{where}[{key!r}]")
    if not ok:
        raise ShapeError(f"{where} is {_shown(value)}, not {_shape(schema)}")


def _shown(value: Any) -> str:
    if isinstance(value, dict):
        return "an object with the keys " + (", ".join(sorted(map(str, value))) or "(none)")
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else f"{text[:57]}..."


def dataclass_schema(cls: type, **fields: Schema) -> Schema:
    """The schema of ``dataclasses.asdict`` of a ``cls`` as JSON, from its annotations:
    str, int, float, bool, None, ``X | Y``, ``tuple[X, ...]``, ``list[X]``,
    ``dict[str, X]`` and nested dataclasses; ``fields`` gives the schema of the fields
    of other types (a TypeError names a field it does not give)."""
    hints = typing.get_type_hints(cls)
    out = {}
    for f in dataclasses.fields(cls):
        out[f.name] = fields[f.name] if f.name in fields else _of_type(hints[f.name], cls, f.name)
    if unknown := set(fields) - set(out):
        raise TypeError(f"{cls.__name__} has no field {', '.join(sorted(unknown))}")
    return out


def _of_type(t: Any, cls: type, name: str) -> Schema:
    origin, args = typing.get_origin(t), typing.get_args(t)
    if t in (str, int, float, bool):
        return t
    if t is type(None):
        return None
    if origin in (typing.Union, types.UnionType):
        return tuple(_of_type(a, cls, name) for a in args)
    if origin is list or (origin is tuple and len(args) == 2 and args[1] is Ellipsis):
        return [_of_type(args[0], cls, name)]
    if origin is dict and args[0] is str:
        return {str: _of_type(args[1], cls, name)}
    if dataclasses.is_dataclass(t):
        return dataclass_schema(t)  # type: ignore[arg-type]
    raise TypeError(f"{cls.__name__}.{name}: no schema for {t!r} (give it as a keyword)")


class Cache:
    """JSON results under ``folder/<kind>/<key>.json``, each checked against its kind's
    schema in ``schemas`` (default :data:`SCHEMAS`) when read and when stored; a kind
    without a schema is read as any JSON (:class:`~ehbfta.jobs.Jobs` refuses one)."""

    def __init__(self, folder: str | Path, schemas: Mapping[str, Schema] | None = None
                 ) -> None:
        self.folder = Path(folder)
        self.schemas = SCHEMAS if schemas is None else schemas

    def schema(self, kind: str) -> Schema:
        """The schema of ``kind``'s entries; a LookupError if it has none."""
        try:
            return self.schemas[kind]
        except KeyError:
            raise LookupError(f"cache kind {kind!r} has no registered schema") from None

    def _check(self, value: Any, kind: str, where: str) -> None:
        if kind in self.schemas:
            check(value, self.schemas[kind], where)

    @staticmethod
    def key(*parts: object) -> str:
        text = json.dumps([code_digest(), *parts], sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()

    def path(self, kind: str, *parts: object) -> Path:
        return self.folder / kind / f"{self.key(kind, *parts)}.json"

    def _shared(self, path: Path) -> Path | None:
        """Where the entry at ``path`` lives in the shared cache (:data:`SHARED`), if any."""
        shared = private_folder(SHARED)
        return None if shared is None else shared / path.relative_to(self.folder)

    def _read(self, path: Path, kind: str) -> Any | None:
        try:
            value = json.loads(path.read_text())
            self._check(value, kind, f"the cached {kind} result")
        except (OSError, ValueError, RecursionError):  # ShapeError, JSONDecodeError and
            return None  # UnicodeDecodeError are ValueErrors; RecursionError: nested too deep
        return value

    def load(self, kind: str, *parts: object) -> Any | None:
        """The stored result, or None: none stored, or not JSON of the kind's schema (not
        to be believed: computed again and replaced by :meth:`get`).  A result found only
        in the shared cache is copied here."""
        path = self.path(kind, *parts)
        value = self._read(path, kind)
        shared = self._shared(path)
        if value is None and shared is not None:
            value = self._read(shared, kind)
            if value is not None:
                with contextlib.suppress(OSError):  # a copy to save time, nothing more
                    _write(path, json.dumps(value))
        return value

    def store(self, value: Any, kind: str, *parts: object) -> None:
        """Store ``value`` (checked: as JSON it must have the kind's schema, else a
        :class:`ShapeError`: the job is wrong), in the shared cache too if there is one."""
        text = json.dumps(value)
        self._check(json.loads(text), kind, f"the {kind} result")
        path = self.path(kind, *parts)
        _write(path, text)
        if (shared := self._shared(path)) is not None:
            _write(shared, text)

    def get(self, compute: Callable[[], Any], kind: str, *parts: object) -> Any:
        """The stored result, else ``compute()`` stored and returned."""
        value = self.load(kind, *parts)
        if value is None:
            value = compute()
            self.store(value, kind, *parts)
        return value


def _write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a full disk or an interrupt leaves no partial
    entry behind."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
