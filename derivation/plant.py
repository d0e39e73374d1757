"""The plant of a model file, derived: its state equations, nonsmooth elements and bounds.

A model file writes the plant as equations (see :mod:`.plantfile`): one rate per state,
in declared symbols, with the nonsmooth elements it names.  :func:`build_plant` derives
from it what the paper derives for the gear train, for any strict-feedback plant:

* each element split into a known part and a bounded disturbance, as eqs. (3)-(5) split
  D[θ] = hθ + d with |d| <= hα: a dead zone (:func:`dead_zone_segments`, eq. 2) keeps its
  contact slope, Coulomb friction F sign(v) is all disturbance, |F sign v| <= F;
* the rows in the strict-feedback form of eq. (6), ẋ_i = f_i(x_1..x_i) + g_i x_{i+1} + Δ_i
  (:func:`~.equations.strict_feedback_form`), g_i proved nonzero over the declared
  parameter ranges (:func:`~.equations.prove_nonzero`);
* the parameter-only coefficients named, as eq. (6) names a1..a3, b1..b4 (read off by
  coefficient extraction, never typed), and Δ_i with its bound D_m, eqs. (7)-(8);
* the true right-hand side the simulation integrates: the elements as they are, sat(u).

The paper's gear train is the model file :func:`gear_train` writes (eq. 1 with the
dead zone of eq. 2); :data:`X`, :data:`THETA`, :func:`motion` keep its own symbols for the
studies that exist only for it (the optimal-control benchmark, the printed proof's audit).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass

import sympy as sp

from .backstepping import U_MAX, StrictFeedback
from .equations import parse_expression, prove_nonzero, strict_feedback_form
from .reading import ModelError

POSITIVE = {"positive": True}

J_l, J_m, C_l, C_m, N0, h = sp.symbols("J_l J_m C_l C_m N0 h", **POSITIVE)
ALPHA, ALPHA_L, ALPHA_R = sp.symbols("alpha alpha_l alpha_r", **POSITIVE)
X = sp.symbols("x1:5", real=True)
U = sp.Symbol("u", real=True)
D_SIGNAL = sp.Symbol("d", real=True)  # the bounded part of D[θ], eq. (3)
THETA_S = sp.Symbol("theta", real=True)  # θ as a free variable
DELTA = sp.Symbol("delta", positive=True)  # the width over which smooth_rhs rounds a kink
DELTA_V = sp.Symbol("delta_v", positive=True)  # and a Coulomb element's sign (its own units)
THETA = X[2] - N0 * X[0]  # relative displacement θ = θ_m − N0 θ_l, eq. (1)

MAX_STATES = 8
"""Most states a model may have: the order-8 chain is what the suite derives, generates,
compiles and runs (tests/test_any_plant.py); beyond it nothing is measured."""

ELEMENT_KINDS = ("dead_zone", "coulomb")
"""The nonsmooth elements :func:`build_plant` splits into known part and bound."""


# ------------------------------------------------------------------ the declaration


@dataclass(frozen=True)
class Parameter:
    """A physical parameter: value, unit and the admissible range lo <= value <= hi."""

    name: str
    value: float
    unit: str
    lo: float
    hi: float

    @property
    def symbol(self) -> sp.Symbol:
        """Positive where the range is: what sympy may assume (|J| = J, 1/J > 0)."""
        return sp.Symbol(self.name, **(POSITIVE if self.lo > 0 else {"real": True}))


@dataclass(frozen=True)
class Element:
    """A nonsmooth element, used in the equations by its name.

    ``dead_zone``: D(θ) = slope (θ − gap_hi) above the gap, 0 inside, slope (θ − gap_lo)
    below it (eq. 2; the paper's unilateral zone has gap_lo = 0).  ``coulomb``:
    level sign(input).  Every field is an expression; ``input`` in states and parameters,
    the others in parameters.
    """

    name: str
    kind: str
    input: str
    slope: str = ""
    gap: tuple[str, str] = ("", "")
    level: str = ""


@dataclass(frozen=True)
class Disturbance:
    """An uncertain term, used in the equations by its name: what the simulation applies
    (``value``, in states and parameters) and its bound (``bound``, in parameters):
    the design needs |value| <= bound, which is declared, not proved."""

    name: str
    value: str
    bound: str


@dataclass(frozen=True)
class PlantModel:
    """The plant as a model file writes it (:mod:`.plantfile` reads and checks it)."""

    states: tuple[tuple[str, str], ...]  # (name, description), x_1 first: x_1 is the output
    input: tuple[str, str]  # (name, description)
    parameters: tuple[Parameter, ...]
    elements: tuple[Element, ...]
    disturbances: tuple[Disturbance, ...]
    equations: tuple[str, ...]  # ẋ_i, one per state
    u_max: float = math.inf  # |u| <= u_max at the plant; inf: no limit

    @property
    def limited(self) -> bool:
        return math.isfinite(self.u_max)

    @property
    def units(self) -> tuple[str, str, str]:
        """The units of the output x_1, of x_2 and of the input, as the descriptions end
        ("pendulum angle, rad" -> "rad"; "" where a description gives none)."""
        def unit(text: str) -> str:
            return text.rsplit(", ", 1)[1].strip() if ", " in text else ""
        second = self.states[1][1] if len(self.states) > 1 else ""
        return unit(self.states[0][1]), unit(second), unit(self.input[1])

    @property
    def n(self) -> int:
        return len(self.states)

    def values(self) -> dict[str, float]:
        """Parameter values by name, and u_max."""
        return {p.name: p.value for p in self.parameters} | {"u_max": self.u_max}

    def with_values(self, **changes: float) -> PlantModel:
        """The same plant with some parameter values (or u_max) replaced."""
        unknown = set(changes) - set(self.values())
        if unknown:
            raise KeyError(f"no parameter {sorted(unknown)[0]!r}")
        params = tuple(Parameter(p.name, changes.get(p.name, p.value), p.unit, p.lo, p.hi)
                       for p in self.parameters)
        return PlantModel(self.states, self.input, params, self.elements, self.disturbances,
                          self.equations, changes.get("u_max", self.u_max))

    def canonical(self) -> dict:
        """The declaration as the tables of a model file in the equations layout
        (:mod:`.plantfile`): plain data that loads as it is, and what the digest hashes."""
        elements = {}
        for e in self.elements:
            elements[e.name] = ({"coulomb": e.input, "level": e.level} if e.kind == "coulomb"
                                else {"dead_zone": e.input, "slope": e.slope,
                                      "gap": list(e.gap)})
        return {
            "states": dict(self.states),
            "input": {self.input[0]: self.input[1],
                      **({"limit": self.u_max} if self.limited else {})},
            "parameters": {p.name: {"value": p.value, "unit": p.unit, "range": [p.lo, p.hi]}
                           for p in self.parameters},
            **({"elements": elements} if elements else {}),
            **({"disturbances": {d.name: {"value": d.value, "bound": d.bound}
                                 for d in self.disturbances}} if self.disturbances else {}),
            "equations": {name: text for (name, _), text in zip(self.states, self.equations,
                                                                strict=True)},
        }


TABLE_1 = (("J_l", "kg m^2", "moment of inertia of the load end"),
           ("J_m", "kg m^2", "moment of inertia of the driving end"),
           ("C_l", "N m s/rad", "viscous friction of the load end"),
           ("C_m", "N m s/rad", "viscous friction of the driving end"),
           ("N0", "1", "transmission ratio"),
           ("h", "N m/rad", "mesh stiffness (rigidity coefficient)"))
"""The paper's physical parameters (Table 1): name, unit, meaning."""

GEAR_TRAIN_STATES = (("x1", "load angle θ_l, rad"), ("x2", "load speed θ̇_l, rad/s"),
                     ("x3", "motor angle θ_m, rad"), ("x4", "motor speed θ̇_m, rad/s"))
GEAR_TRAIN_EQUATIONS = ("x2", "(N0*D - C_l*x2)/J_l", "x4", "(u - D - C_m*x4)/J_m")
"""Eq. (1) in the states of eq. (6), D = D[θ] the dead zone of eq. (2)."""

DEAD_ZONE_GAPS = {"unilateral": (("0", "alpha"), ("alpha",)),
                  "asymmetric": (("-alpha_l", "alpha_r"), ("alpha_l", "alpha_r"))}
"""The paper's eq. (2) (``unilateral``: contact D = hθ for θ <= 0, Remark 1) and the gap
(−α_l, α_r) with contact on both flanks: its ends, and the parameters they use."""


def gear_train(kind: str, values: Mapping[str, float],
               ranges: Mapping[str, tuple[float, float]], u_max: float = math.inf
               ) -> PlantModel:
    """The paper's two-inertia gear train (eq. 1) with a dead zone of ``kind`` (eq. 2), as
    the equations a model file would write: what the ``[plant]``/``[dead_zone]`` tables of
    the paper's own layout mean."""
    gap, gap_params = DEAD_ZONE_GAPS[kind]
    units = {name: unit for name, unit, _ in TABLE_1} | dict.fromkeys(gap_params, "rad")
    params = tuple(Parameter(name, values[name], units[name], *ranges[name])
                   for name in (*(n for n, _, _ in TABLE_1), *gap_params))
    element = Element("D", "dead_zone", "x3 - N0*x1", slope="h", gap=gap)
    return PlantModel(GEAR_TRAIN_STATES, ("u", "motor torque, N m"), params, (element,), (),
                      GEAR_TRAIN_EQUATIONS, u_max)


# ----------------------------------------------------------------------- the derivation


@dataclass(frozen=True)
class Segment:
    """One branch of the dead zone: D[θ] = expr for lo < θ < hi (ends included by order)."""

    expr: sp.Expr
    lo: sp.Expr
    hi: sp.Expr


@dataclass(frozen=True)
class Split:
    """A nonsmooth element split as eqs. (3)-(5) split D[θ]: true = known + signal, with
    |signal| <= bound for every state."""

    true: sp.Expr  # the element in the states (a Piecewise for a dead zone)
    known: sp.Expr  # the part the controller models (hθ; 0 for Coulomb friction)
    signal: sp.Expr  # true − known, in the states
    bound: sp.Expr  # sup |signal|, in the parameters
    symbol: sp.Symbol  # the signal as a free symbol (d of eq. 3)
    smooth: sp.Expr  # the element rounded for optimisers: a dead zone's kinks over DELTA
    # (softplus: its slope stays within the zone's), a Coulomb sign over DELTA_V (tanh)
    segments: tuple[Segment, ...] = ()  # a dead zone's branches, in θ = THETA_S
    argument: sp.Expr = sp.S.Zero  # an element's input in the states (θ, the speed)


@dataclass(frozen=True)
class Plant:
    """The plant in the strict-feedback form (6) with its derived coefficients and bounds."""

    params: tuple[sp.Symbol, ...]  # runtime parameter order of the plant (u_max last)
    x: tuple[sp.Symbol, ...]
    u: sp.Symbol
    rhs: tuple[sp.Expr, ...]  # ẋ with the elements as they are and sat(u), eq. (1)
    coefficients: dict[str, sp.Expr]  # a1.., b1.. in the physical parameters, eq. (6)
    system: StrictFeedback  # eq. (6) in strict-feedback form, coefficients as symbols
    disturbances: dict[int, sp.Expr]  # step -> Δ_i in the signal symbols, eqs. (7)-(8)
    bounds: dict[int, sp.Expr]  # step -> D_m >= sup |Δ_i|, eqs. (7)-(8)
    signals: dict[sp.Symbol, sp.Expr]  # signal symbol -> its value in the states
    splits: dict[str, Split]  # element name -> its split
    ranges: dict[sp.Symbol, tuple[float, float]]  # the declared parameter ranges
    descriptions: dict[str, str]  # state and input name -> what it is, with its unit
    smooth_rhs: tuple[sp.Expr, ...]  # ẋ with the elements rounded (DELTA, DELTA_V), u unclipped
    rates: tuple[sp.Expr, ...]  # ẋ as the file writes it: elements and disturbances as
    parts: dict[sp.Symbol, Split]  # symbols, and what each of those is

    @property
    def dead_zone(self) -> Split:
        """The first dead zone (the gear train's D[θ] of eq. 2)."""
        found = next((s for s in self.splits.values() if s.segments), None)
        if found is None:
            raise ValueError("the plant has no dead zone")
        return found

    @property
    def D(self) -> sp.Expr:
        """The dead zone's torque D[θ] in the states, eq. (2)."""
        return self.dead_zone.true

    @property
    def d(self) -> sp.Expr:
        """d = D[θ] − hθ in the states, eq. (4)."""
        return self.dead_zone.signal

    @property
    def d_bound(self) -> sp.Expr:
        """sup |d|, eq. (5)."""
        return self.dead_zone.bound


def dead_zone_segments(model: str, theta: sp.Symbol) -> tuple[tuple[Segment, ...], tuple]:
    """Segments of D[θ] (eq. 2) and the gap parameters, for a dead-zone model
    (``unilateral`` or ``asymmetric``, see :data:`DEAD_ZONE_GAPS`)."""
    if model == "unilateral":
        return _segments(h, sp.S.Zero, ALPHA, theta), (ALPHA,)
    if model == "asymmetric":
        return _segments(h, -ALPHA_L, ALPHA_R, theta), (ALPHA_L, ALPHA_R)
    raise ValueError(f"unknown dead-zone model {model!r}")


def _segments(slope: sp.Expr, lower: sp.Expr, upper: sp.Expr, theta: sp.Symbol
              ) -> tuple[Segment, ...]:
    return (Segment(slope * (theta - upper), upper, sp.oo),
            Segment(sp.S.Zero, lower, upper),
            Segment(slope * (theta - lower), -sp.oo, lower))


def piecewise(segments: tuple[Segment, ...], theta: sp.Expr) -> sp.Piecewise:
    """D[θ] as a Piecewise: θ ≥ α_r, then the open gap, then contact below."""
    first, gap, last = segments
    return sp.Piecewise(
        (first.expr.subs(THETA_S, theta), theta >= first.lo),
        (gap.expr.subs(THETA_S, theta), theta > gap.lo),
        (last.expr.subs(THETA_S, theta), True),
    )


def sup_abs(segments: tuple[Segment, ...], theta: sp.Symbol) -> sp.Expr:
    """sup over θ of |expr| for piecewise-affine segments (eq. 5).

    An affine piece attains its sup at an end of its interval; on an unbounded
    interval it must be constant, else the disturbance is unbounded.
    """
    candidates = []
    for seg in segments:
        poly = sp.Poly(seg.expr, theta)
        if poly.degree() > 1:
            raise ValueError(f"segment {seg.expr} is not affine in theta")
        ends = [e for e in map(sp.sympify, (seg.lo, seg.hi)) if e.is_finite]
        if len(ends) < 2 and poly.degree() == 1:
            raise ValueError(f"unbounded disturbance: {seg.expr} on ({seg.lo}, {seg.hi})")
        candidates += [sp.Abs(seg.expr.subs(theta, e)) for e in ends] or [sp.Abs(seg.expr)]
    return sp.Max(*candidates)


def softplus(x: sp.Expr, delta: sp.Expr) -> sp.Expr:
    """δ log(1 + e^(x/δ)) in the overflow-free form max(x, 0) + δ log(1 + e^(−|x|/δ))."""
    return sp.Max(x, 0) + delta * sp.log(1 + sp.exp(-sp.Abs(x) / delta))


def motion(torque: sp.Expr, u: sp.Expr) -> tuple[sp.Expr, ...]:
    """Eq. (1) solved for the accelerations, x = (θ_l, θ̇_l, θ_m, θ̇_m), eq. (6)."""
    return (X[1], (N0 * torque - C_l * X[1]) / J_l, X[3], (u - torque - C_m * X[3]) / J_m)


def saturation(u: sp.Expr) -> sp.Expr:
    """The torque the motor delivers: u clipped to ±u_max (not part of the paper's model).

    A NaN torque stays NaN (every comparison with it fails), so a simulation shows
    a broken controller instead of hiding it behind the limit."""
    return sp.Piecewise((U_MAX, u > U_MAX), (-U_MAX, u < -U_MAX), (u, True))


COEFFICIENT_LETTERS = "abdfgmnpqtvw"
"""Names of the rows' coefficients, in row order (eq. 6 calls x2's a1..a3, x4's b1..b4);
letters of no gain (c, k, l, s, r, eps) and no design signal."""


class _Symbols:
    """The declared names of one plant as sympy symbols, and the parser over them."""

    def __init__(self, plant: PlantModel) -> None:
        self.x = tuple(sp.Symbol(name, real=True) for name, _ in plant.states)
        self.u = sp.Symbol(plant.input[0], real=True)
        self.params = {p.name: p.symbol for p in plant.parameters}
        self.ranges = {p.symbol: (p.lo, p.hi) for p in plant.parameters}

    def parse(self, text: str, field: str, *, states: bool, extra: Mapping = {}) -> sp.Expr:
        names = dict(self.params) | dict(extra)
        if states:
            names |= {s.name: s for s in self.x}
        return parse_expression(text, names, field)


def _split(e: Element, sym: _Symbols, signal: sp.Symbol) -> Split:
    """eqs. (3)-(5) for one element."""
    field = f"elements.{e.name}"
    arg = sym.parse(e.input, f"{field}.input", states=True)
    if e.kind == "coulomb":
        level = sym.parse(e.level, f"{field}.level", states=False)
        _positive(level, sym, f"{field}.level")
        true = level * sp.sign(arg)
        return Split(true, sp.S.Zero, true, level, signal, level * sp.tanh(arg / DELTA_V),
                     argument=arg)
    slope = sym.parse(e.slope, f"{field}.slope", states=False)
    _positive(slope, sym, f"{field}.slope")
    lo, hi = (sym.parse(g, f"{field}.gap", states=False) for g in e.gap)
    if prove_nonzero(hi - lo, sym.ranges, f"{field}.gap", label="gap_hi - gap_lo") < 0:
        raise ModelError(f"{field}.gap: the upper end lies below the lower end; allowed "
                         "[lower, upper] with lower < upper over the declared ranges")
    segments = _segments(slope, lo, hi, THETA_S)
    d_segments = tuple(Segment(sp.expand(s.expr - slope * THETA_S), s.lo, s.hi)
                       for s in segments)
    smooth = slope * (softplus(arg - segments[0].lo, DELTA)
                      - softplus(segments[-1].hi - arg, DELTA))
    return Split(piecewise(segments, arg), slope * arg, piecewise(d_segments, arg),
                 sup_abs(d_segments, THETA_S), signal, smooth, segments, arg)


def _positive(expr: sp.Expr, sym: _Symbols, field: str) -> None:
    if expr.is_Number:
        if not expr > 0:
            raise ModelError(f"{field} = {expr}: allowed > 0")
    elif prove_nonzero(expr, sym.ranges, field, label=field.rsplit(".", 1)[-1]) < 0:
        raise ModelError(f"{field} = {expr}: negative over the declared ranges; allowed > 0")


@functools.cache
def build_plant(plant: PlantModel) -> Plant:
    """Derive eqs. (3)-(8) and the strict-feedback form (6) from the model's equations.

    Raises :class:`ModelError` in one line naming the field: an equation that is not in
    strict-feedback form, a g_i not proved nonzero, a disturbance that enters a rate
    other than additively.
    """
    sym = _Symbols(plant)
    many = len(plant.elements) + len(plant.disturbances) > 1
    signals = {e.name: sp.Symbol(f"d_{e.name}" if many else "d", real=True)
               for e in (*plant.elements, *plant.disturbances)}
    splits = {e.name: _split(e, sym, signals[e.name]) for e in plant.elements}
    declared = {}
    for w in plant.disturbances:
        value = sym.parse(w.value, f"disturbances.{w.name}.value", states=True)
        bound = sym.parse(w.bound, f"disturbances.{w.name}.bound", states=False)
        _positive(bound, sym, f"disturbances.{w.name}.bound")
        declared[w.name] = Split(value, sp.S.Zero, value, bound, signals[w.name], value)
    parts = splits | declared
    names = {name: sp.Symbol(name, real=True) for name in parts}
    fields = [f"equations.{name}" for name, _ in plant.states]
    rates = [sym.parse(text, field, states=True, extra={plant.input[0]: sym.u} | names)
             for text, field in zip(plant.equations, fields, strict=True)]

    known = [r.xreplace({names[k]: p.known + p.symbol for k, p in parts.items()})
             for r in rates]
    f_all, g = strict_feedback_form(known, sym.x, sym.u, fields)
    disturbances, bounds, f = {}, {}, []
    for i, (rate, field) in enumerate(zip(f_all, fields, strict=True), start=1):
        delta, rest = sp.S.Zero, rate
        for p in parts.values():
            split = _affine_in(rest, p.symbol, field, sym)
            if split is not None:
                coeff, rest = split
                delta += coeff * p.symbol
                bounds[i] = bounds.get(i, sp.S.Zero) + sp.Abs(coeff) * p.bound
        if delta != 0:
            disturbances[i] = delta
        f.append(rest)
        if any(s in g[i - 1].free_symbols for s in signals.values()):
            raise ModelError(f"{field}: the input of the step multiplies a disturbance; "
                             f"allowed: disturbances that add to the rate")
        prove_nonzero(g[i - 1], sym.ranges, field, label=f"g{i}")

    coefficients, f_named, g_named = _name_coefficients(
        f, g, sym, {*sym.params, *names, *(s.name for s in sym.x), sym.u.name})
    system = StrictFeedback(x=sym.x, u=sym.u, f=tuple(f_named), g=tuple(g_named),
                            disturbed=tuple(disturbances))
    true = {names[k]: p.true for k, p in parts.items()}
    rhs = tuple(r.xreplace(true).xreplace({sym.u: saturation(sym.u)}) for r in rates)
    smooth = tuple(r.xreplace({names[k]: p.smooth for k, p in parts.items()}) for r in rates)
    descriptions = dict(plant.states) | {plant.input[0]: plant.input[1]}
    return Plant(params=(*sym.params.values(), U_MAX), x=sym.x, u=sym.u, rhs=rhs,
                 coefficients=coefficients, system=system, disturbances=disturbances,
                 bounds=bounds, signals={p.symbol: p.signal for p in parts.values()},
                 splits=splits, ranges=sym.ranges, descriptions=descriptions,
                 smooth_rhs=smooth, rates=tuple(rates),
                 parts={names[k]: p for k, p in parts.items()})


def _affine_in(expr: sp.Expr, signal: sp.Symbol, field: str, sym: _Symbols
               ) -> tuple[sp.Expr, sp.Expr] | None:
    """(c, rest) with expr = c·signal + rest, c in the parameters; None without signal."""
    if signal not in expr.free_symbols:
        return None
    expanded = sp.expand(expr, power_base=False, power_exp=False, log=False)
    coeff = expanded.coeff(signal)
    rest = sp.expand(expanded - coeff * signal)
    if signal in rest.free_symbols or coeff.free_symbols & {*sym.x, sym.u, signal}:
        raise ModelError(f"{field}: a disturbance or nonsmooth element enters other than "
                         "as c·term with c in the parameters (the design bounds Δ_i by "
                         "|c|·bound)")
    return coeff, rest


def _name_coefficients(f: list[sp.Expr], g: tuple[sp.Expr, ...], sym: _Symbols,
                       taken: set[str]) -> tuple[dict[str, sp.Expr], list, list]:
    """Name each parameter-only coefficient of each row (eq. 6's a1..a3, b1..b4).

    A row f_i + g_i x_{i+1} is expanded into terms; terms with the same state part are
    one coefficient; the linear terms come first in state order, then the others in
    sympy's order.  A coefficient that is a number stays in the expression.
    """
    chain = (*sym.x, sym.u)
    coefficients: dict[str, sp.Expr] = {}
    f_named, g_named, letters = [], [], iter(COEFFICIENT_LETTERS)
    for i, (fi, gi) in enumerate(zip(f, g, strict=True)):
        nxt = chain[i + 1]
        groups: dict[sp.Expr, sp.Expr] = {}
        for term in sp.Add.make_args(sp.expand(fi + gi * nxt, power_base=False,
                                               power_exp=False, log=False)):
            coeff, part = term.as_independent(*chain, as_Add=False)
            groups[part] = groups.get(part, sp.S.Zero) + coeff
        order = sorted(groups, key=lambda p: (chain.index(p) if p in chain else len(chain),
                                               sp.default_sort_key(p)))
        letter, count, row = None, 0, {}
        for part in order:
            c = groups[part]
            if c != 0 and not c.is_Number:
                letter = letter or next(letters)
                count += 1
                name = f"{letter}{count}"
                if name in taken:
                    raise ModelError(f"parameters.{name}: the name is the derivation's "
                                     f"(coefficient {count} of equations.{chain[i]}); "
                                     "allowed: another name")
                coefficients[name] = c
                c = sp.Symbol(name, real=True)
            row[part] = c
        g_named.append(row.pop(nxt, sp.S.Zero))
        f_named.append(sp.Add(*(c * part for part, c in row.items())))
    return coefficients, f_named, g_named


def gear_train_kind(plant: Plant) -> str:
    """The dead-zone kind (``unilateral``, ``asymmetric``) when ``plant`` is the paper's gear
    train, eq. (1) with the dead zone of eq. (2), in the paper's symbols; else "".

    Decided on the derived equations, not on how the file writes them: the studies that
    exist only for this plant (the printed proof's audit, the paper's claims, the
    optimal-control benchmark on the mesh model) run exactly when this is not ""."""
    if plant.x != X or plant.u != U:
        return ""
    for kind in DEAD_ZONE_GAPS:
        segments, gap = dead_zone_segments(kind, THETA_S)
        if (plant.params == (J_l, J_m, C_l, C_m, N0, h, *gap, U_MAX)
                and plant.rhs == motion(piecewise(segments, THETA), saturation(U))):
            return kind
    return ""
