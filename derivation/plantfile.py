"""The plant tables of a model file, read into a :class:`~.plant.PlantModel`.

Two layouts.  **Equations** (any strict-feedback plant; the presets use it)::

    [states]          # in chain order; x_1 is the output the references apply to
    x1 = "load angle, rad"
    ...
    [input]
    u = "motor torque, N m"
    limit = 60.0      # optional: the plant receives u clipped to ±limit (u_max)
    [parameters]      # value, unit and the admissible range, lo <= value <= hi
    J_l = { value = 0.5, unit = "kg m^2", range = [0.05, 5.0] }
    [elements]        # nonsmooth elements, split into a known part and a bound
    D = { dead_zone = "x3 - N0*x1", slope = "h", gap = [0, "alpha"] }
    F = { coulomb = "x2", level = "F_c" }
    [disturbances]    # other uncertain terms: what the simulation applies, and a bound
    w = { value = "0.1*sin(3*x1)", bound = "0.1" }
    [equations]       # one rate per state, in the symbols above
    x1 = "x2"
    x2 = "(N0*D - C_l*x2)/J_l"

**The paper's tables** (the gear train of eq. 1 with the dead zone of eq. 2, the numbers
only): ``[plant]`` J_l J_m C_l C_m N0 h (> 0) and u_max (optional), ``[dead_zone]``
model = "unilateral" with alpha, or "asymmetric" with alpha_l, alpha_r.  They mean the
equations :func:`~.plant.gear_train` writes, with every range 1e-12..1e12.

Both are checked here, down to the derivation (:func:`~.plant.build_plant`): what is
refused is refused at load, in one line naming the field.
"""

from __future__ import annotations

import keyword
import math
import re

from .equations import CONSTANTS, FUNCTIONS
from .plant import (
    DEAD_ZONE_GAPS,
    ELEMENT_KINDS,
    MAX_STATES,
    TABLE_1,
    Disturbance,
    Element,
    Parameter,
    PlantModel,
    build_plant,
    gear_train,
)
from .reading import MAGNITUDE, ModelError, Reader

EQUATION_TABLES = ("states", "input", "parameters", "elements", "disturbances", "equations")
PAPER_TABLES = ("plant", "dead_zone")

RESERVED = re.compile(r"^(t|u_c|u_max|y_r|yd_r|theta|d|d_\w+|(k|l|s|c|eps|lambda|abar|xi|"
                      r"Dhat|D|Delta|alpha|chi|z|S|Dt)\d+|r|gamma|dt|q_c|q_p|p_c|p_p)$")
"""Names the derivation and the generated C use themselves (gains, design signals)."""

OPTIONAL_PLANT_FIELDS = {"u_max"}


def read_plant(data: dict, reader: Reader) -> PlantModel:
    """The plant of a model file in either layout, checked through the derivation."""
    equations = [t for t in EQUATION_TABLES if t in data]
    paper = [t for t in PAPER_TABLES if t in data]
    if equations and paper:
        raise ModelError(f"{reader.source}: tables [{paper[0]}] and [{equations[0]}] mix the "
                         "paper's layout with the equations layout; allowed: one of them")
    plant = _equations(data, reader) if equations else _paper(data, reader)
    try:
        build_plant(plant)
    except ModelError as err:
        raise ModelError(f"{reader.source}: {err}") from None
    return plant


def _paper(data: dict, reader: Reader) -> PlantModel:
    plant_t = reader.section(data, "plant")
    fields = {name for name, _, _ in TABLE_1} | OPTIONAL_PLANT_FIELDS
    reader.keys("plant", plant_t, fields)
    values = {name: reader.positive(plant_t, "plant", name) for name, _, _ in TABLE_1}
    u_max = reader.positive(plant_t, "plant", "u_max") if "u_max" in plant_t else math.inf
    dz_t = reader.section(data, "dead_zone")
    kind = dz_t.get("model", "unilateral")
    if not isinstance(kind, str) or kind not in DEAD_ZONE_GAPS:
        raise reader.error("dead_zone.model", kind, '"unilateral" or "asymmetric"')
    gap_params = DEAD_ZONE_GAPS[kind][1]
    reader.keys("dead_zone", dz_t, {"model", *gap_params})
    values |= {name: reader.positive(dz_t, "dead_zone", name) for name in gap_params}
    return gear_train(kind, values, dict.fromkeys(values, MAGNITUDE), u_max)


def _c_name(reader: Reader, where: str, name: str) -> str:
    """A parameter's name, which becomes a C field and an ``EHB_PC_<NAME>`` macro: taken
    also when it differs from a derivation's name only in case (K1 and k1)."""
    _name(reader, where, name)
    if RESERVED.match(name.lower()) or RESERVED.match(name):
        raise ModelError(f"{reader.source}: {where}.{name}: the name is taken in the generated "
                         "C (EHB_PC_ macros are upper case, and a gain or design symbol has "
                         "this name in another case); allowed: another name")
    return name


def _name(reader: Reader, where: str, name: str) -> str:
    if not name.isidentifier() or keyword.iskeyword(name) or not name.isascii():
        raise ModelError(f"{reader.source}: {where}.{name}: not a name; allowed: letters, "
                         "digits and _, not starting with a digit")
    if name in FUNCTIONS or name in CONSTANTS or RESERVED.match(name):
        raise ModelError(f"{reader.source}: {where}.{name}: the name is taken (a function, "
                         "a constant or a symbol of the derivation); allowed: another name")
    return name


def _text(reader: Reader, where: str, value: object) -> str:
    if isinstance(value, bool) or not isinstance(value, str | int | float):
        raise reader.error(where, value, "an expression (text) or a number")
    if isinstance(value, float) and not math.isfinite(value):
        raise reader.error(where, value, "a finite number")
    return value if isinstance(value, str) else repr(value)


def _table(data: dict, name: str, reader: Reader, required: bool = True) -> dict:
    if name not in data and not required:
        return {}
    table = reader.section(data, name)
    for key in table:
        _name(reader, name, key)
    return table


def _equations(data: dict, reader: Reader) -> PlantModel:
    src = reader.source
    reader.keys("", {k: v for k, v in data.items() if k in EQUATION_TABLES},
                set(EQUATION_TABLES))
    states_t = _table(data, "states", reader)
    if not 2 <= len(states_t) <= MAX_STATES:
        raise ModelError(f"{src}: [states] has {len(states_t)} states; allowed 2 to "
                         f"{MAX_STATES} (more is not measured to work)")
    states = tuple((k, _description(reader, f"states.{k}", v)) for k, v in states_t.items())

    input_t = reader.section(data, "input")
    names = [k for k in input_t if k != "limit"]
    if len(names) != 1:
        raise ModelError(f"{src}: [input] must name one input (e.g. u = \"motor torque, "
                         f"N m\") and may give its limit; found {len(names)} names")
    u = (_name(reader, "input", names[0]), _description(reader, f"input.{names[0]}",
                                                        input_t[names[0]]))
    u_max = reader.positive(input_t, "input", "limit") if "limit" in input_t else math.inf

    params_t = _table(data, "parameters", reader)
    parameters = tuple(_parameter(reader, _c_name(reader, "parameters", k), v)
                       for k, v in params_t.items())

    elements = tuple(_element(reader, k, v)
                     for k, v in _table(data, "elements", reader, required=False).items())
    disturbances = []
    for k, v in _table(data, "disturbances", reader, required=False).items():
        if not isinstance(v, dict) or set(v) != {"value", "bound"}:
            raise reader.error(f"disturbances.{k}", v, '{ value = "expression", bound = '
                               '"expression in the parameters" } (a bound is required)')
        disturbances.append(Disturbance(k, _text(reader, f"disturbances.{k}.value", v["value"]),
                                        _text(reader, f"disturbances.{k}.bound", v["bound"])))

    declared = [s for s, _ in states] + [u[0]] + [p.name for p in parameters] + [
        e.name for e in elements] + [d.name for d in disturbances]
    c_names = [s for s, _ in states] + [u[0]] + [p.name for p in parameters]  # C fields
    folded = [n.lower() for n in c_names]
    twice = sorted({n for n in declared if declared.count(n) > 1} |
                   {n for n in c_names if folded.count(n.lower()) > 1})
    if twice:
        raise ModelError(f"{src}: {twice[0]!r} is declared twice (names that differ only in "
                         "case are one C name); allowed: one meaning per name")

    eq_t = reader.section(data, "equations")
    order = [s for s, _ in states]
    if list(eq_t) != order:
        missing = [s for s in order if s not in eq_t]
        extra = [k for k in eq_t if k not in order]
        what = (f"no equation for {missing[0]}" if missing else
                f"equations.{extra[0]} is not a state" if extra else
                "the equations are not in the order of [states]")
        raise ModelError(f"{src}: [equations]: {what}; allowed: one rate per state of "
                         f"[states], in its order ({', '.join(order)})")
    equations = tuple(_text(reader, f"equations.{k}", eq_t[k]) for k in order)
    return PlantModel(states, u, parameters, elements, tuple(disturbances), equations, u_max)


def _description(reader: Reader, where: str, value: object) -> str:
    if not isinstance(value, str):
        raise reader.error(where, value, "a description with its unit, as text")
    return value


def _parameter(reader: Reader, name: str, value: object) -> Parameter:
    where = f"parameters.{name}"
    if not isinstance(value, dict) or set(value) - {"value", "unit", "range"}:
        raise reader.error(where, value, '{ value = number, unit = "text", range = [lo, hi] }')
    if "range" not in value:
        raise ModelError(f"{reader.source}: {where}: no range; allowed: range = [lo, hi] "
                         "with lo <= value <= hi (the checks, the sweeps and the audit use "
                         "it)")
    number = reader.number(value, where, "value")
    unit = value.get("unit", "")
    if not isinstance(unit, str):
        raise reader.error(f"{where}.unit", unit, "text")
    span = value["range"]
    if not isinstance(span, list) or len(span) != 2:
        raise reader.error(f"{where}.range", span, "[lo, hi], two numbers")
    lo, hi = (reader.number({"range": v}, where, "range") for v in span)
    if not lo <= number <= hi:
        raise reader.error(f"{where}.value", number,
                           f"{lo:g} <= {name} <= {hi:g} (its declared range)")
    return Parameter(name, number, unit, lo, hi)


def _element(reader: Reader, name: str, value: object) -> Element:
    where = f"elements.{name}"
    kinds = [k for k in ELEMENT_KINDS if isinstance(value, dict) and k in value]
    allowed = ('{ dead_zone = "input", slope = "expr", gap = [lower, upper] } or '
               '{ coulomb = "input", level = "expr" }')
    if len(kinds) != 1:
        raise reader.error(where, value, allowed)
    kind = kinds[0]
    fields = {"dead_zone": {"dead_zone", "slope", "gap"}, "coulomb": {"coulomb", "level"}}[kind]
    if set(value) != fields:
        raise reader.error(where, value, allowed)
    arg = _text(reader, f"{where}.{kind}", value[kind])
    if kind == "coulomb":
        return Element(name, kind, arg, level=_text(reader, f"{where}.level", value["level"]))
    gap = value["gap"]
    if not isinstance(gap, list) or len(gap) != 2:
        raise reader.error(f"{where}.gap", gap, "[lower, upper]: two expressions")
    return Element(name, kind, arg, slope=_text(reader, f"{where}.slope", value["slope"]),
                   gap=tuple(_text(reader, f"{where}.gap", g) for g in gap))
