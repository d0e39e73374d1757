"""Reading a model file's TOML: one-line errors, numbers within range, the nesting limit.

What every table reader of :mod:`.model` and :mod:`.plant` shares.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass

from ehbfta.base.errors import UserError


class ModelError(UserError):
    """A model file that cannot be used; the message is one line for the user."""


MAGNITUDE = (1e-12, 1e12)
"""Every number of a model file lies in this range (or is 0, where 0 is allowed)."""


@dataclass(frozen=True)
class Range:
    """The admissible values of one parameter: lo..hi, each end closed or open, and +inf
    too where ``unlimited`` (u_max: no torque limit, the field absent from the file)."""

    lo: float
    hi: float
    lo_closed: bool = True
    hi_closed: bool = True
    unlimited: bool = False

    def admits(self, value: float) -> bool:
        if self.unlimited and value == math.inf:
            return True
        return ((value >= self.lo) if self.lo_closed else (value > self.lo)) and (
            (value <= self.hi) if self.hi_closed else (value < self.hi))

    def text(self, name: str) -> str:
        return (f"{self.lo:g} {'<=' if self.lo_closed else '<'} {name} "
                f"{'<=' if self.hi_closed else '<'} {self.hi:g}"
                + (" or inf (no limit)" if self.unlimited else ""))


MAX_DEPTH = 16
"""How deep the tables and arrays of a model file or a sweep plan may nest (they need 3):
deeper input is refused before anything recurses through it (tomllib's parser itself
recurses per level, and gives up with a RecursionError a few hundred levels down)."""


def read_toml(text: str, source: str, error: type[UserError] = ModelError) -> dict:
    """TOML text as data, or ``error`` in one line naming ``source``: malformed, or nested
    deeper than :data:`MAX_DEPTH`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: malformed TOML ({exc})") from None
    except RecursionError:
        raise error(f"{source}: tables or arrays nested too deep to read; allowed: at most "
                    f"{MAX_DEPTH} levels") from None
    stack: list[tuple[object, int]] = [(data, 1)]
    while stack:  # iterative: the check must not recurse either
        value, level = stack.pop()
        if level > MAX_DEPTH:
            raise error(f"{source}: tables or arrays nested more than {MAX_DEPTH} levels deep; "
                        f"allowed: at most {MAX_DEPTH}")
        children = value.values() if isinstance(value, dict) else value
        stack += [(c, level + 1) for c in children if isinstance(c, dict | list)]  # type: ignore[union-attr]
    return data


class Reader:
    """Field access that turns every problem into a one-line :class:`ModelError`."""

    def __init__(self, source: str) -> None:
        self.source = source

    def error(self, field: str, value: object, allowed: str) -> ModelError:
        shown = repr(value)
        shown = shown if len(shown) <= 60 else shown[:57] + "..."
        return ModelError(f"{self.source}: {field} = {shown}: allowed {allowed}")

    def keys(self, where: str, table: dict, allowed: set[str]) -> None:
        unknown = sorted(set(table) - allowed)
        if unknown:
            place = f"[{where}] " if where else ""
            raise ModelError(f"{self.source}: unknown key {place}{unknown[0]!r}; "
                             f"allowed keys: {', '.join(sorted(allowed))}")

    def section(self, data: dict, name: str) -> dict:
        table = data.get(name)
        if not isinstance(table, dict):
            raise ModelError(f"{self.source}: missing table [{name}]")
        return table

    def number(self, table: dict, where: str, key: str) -> float:
        if key not in table:
            raise ModelError(f"{self.source}: missing key {where}.{key}")
        value = table[key]
        finite = (isinstance(value, float) and math.isfinite(value)) or (
            isinstance(value, int) and not isinstance(value, bool) and abs(value) <= 1e300)
        if not finite:
            raise self.error(f"{where}.{key}", value, "a finite number")
        value = float(value)
        if value != 0 and not MAGNITUDE[0] <= abs(value) <= MAGNITUDE[1]:
            raise self.error(f"{where}.{key}", value, f"{MAGNITUDE[0]:g} <= |value| <= "
                             f"{MAGNITUDE[1]:g} (physical sizes in SI units; beyond that "
                             "the double-precision simulation has no digits left)")
        return value

    def positive(self, table: dict, where: str, key: str) -> float:
        value = self.number(table, where, key)
        if not value > 0:
            raise self.error(f"{where}.{key}", value, "> 0")
        return value

    def vector(self, table: dict, key: str, n: int) -> list[float]:
        if key not in table:
            raise ModelError(f"{self.source}: missing key controller.{key}")
        values = table[key]
        if not isinstance(values, list) or len(values) != n:
            raise self.error(f"controller.{key}", values, f"a list of {n} numbers")
        return [self.positive({f"{key}[{i}]": v}, "controller", f"{key}[{i}]")
                for i, v in enumerate(values, start=1 if key != "eps" else 2)]
