"""Writing tuned constants back into a model file, keeping everything else of it.

The ``[controller]`` table is rewritten with the new values (exactly, as the
shortest decimal that reads back as the same double; an r fixed at generation time as
its fraction) and a
``[provenance]`` table records where they came from; every other line of the
source file (the plant, the dead zone, the step and the reasons written beside
them) stays as it was.  The result must load as a model file.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from fractions import Fraction

from ehbfta.derivation.model import VECTORS, Gains, parse_model

_TABLE = re.compile(r"^\[(?P<name>[A-Za-z_]+)\][^\n]*\n(?P<body>.*?)(?=^\[|\Z)", re.M | re.S)


def _value(v: object) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(float(v)) if isinstance(v, float) else repr(v)


def _vector_names(key: str, n: int) -> list[str]:
    first = 2 if key == "eps" else 1
    return [f"{key}{i}" for i in range(first, first + n)]


def _scalar(v: float | Fraction) -> str:
    """A constant as TOML: a Fraction (an r fixed at generation time) stays "p/q"."""
    return f'"{v}"' if isinstance(v, Fraction) else repr(float(v))


def controller_table(values: Mapping[str, float | Fraction], comment: str,
                     layout: Gains) -> str:
    """The ``[controller]`` table of ``values`` with the keys of ``layout`` (the source
    model's gains: its order n and its adaptive constants)."""
    lines = ["[controller]", *(f"# {line}" for line in comment.splitlines())]
    for key in VECTORS:
        n = len(getattr(layout, key))
        vector = ", ".join(repr(float(values[name])) for name in _vector_names(key, n))
        lines.append(f"{key} = [{vector}]")
    lines += [f"{key} = {_scalar(values[key])}" for key in ("r", *dict(layout.adaptive))]
    if layout.delta is not None:  # the smooth power term, kept as the source chose it
        lines.append(f"delta = {_scalar(values['delta'])}")
    return "\n".join(lines) + "\n"


def rewrite(source: str, values: Mapping[str, float | Fraction], comment: str,
            provenance: Mapping[str, object], name: str = "tuned") -> str:
    """``source`` with a new ``[controller]`` and ``[provenance]``; checked to load.  An r
    the source fixes as a fraction (a generation-time constant, not searched) stays."""
    tables = {m.group("name"): m for m in _TABLE.finditer(source)}
    if "controller" not in tables:
        raise ValueError("the source model file has no [controller] table")
    gains = parse_model(tomllib.loads(source), source=name).gains
    r = gains.r
    new = controller_table({**values, **({"r": r} if isinstance(r, Fraction) else {})},
                           comment, gains)
    c = tables["controller"]
    text = source[:c.start()] + new + "\n" + source[c.end():].lstrip("\n")
    text = _TABLE.sub(lambda m: "" if m.group("name") == "provenance" else m.group(0), text)
    text = text.rstrip("\n") + "\n\n[provenance]\n" + "".join(
        f"{k} = {_value(v)}\n" for k, v in provenance.items())
    parse_model(tomllib.loads(text), source=name)  # the file must load as it is
    return text
