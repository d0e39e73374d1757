"""The contract between the derivation and the later stages (``derivation.json``).

A :class:`Spec` is what is needed to evaluate or generate code for the closed
loop, and nothing else: ordered assignments for the controller (coefficients,
α_2..α_n, u), the controller-state rates, the initialisation ᾱ_i(0) = α_i(0),
and the plant's equations of motion with the dead zone.  Expressions are
stored as ``sympy.srepr`` strings, which round-trip exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import sympy as sp

from .backstepping import Controller
from .derive import Derivation, derive
from .model import Model, Range
from .observer import Observer
from .plant import gear_train_kind
from .reading import MAGNITUDE

FORMAT = "ehbfta-derivation/2"


@dataclass(frozen=True)
class StrategySpec:
    """One controller strategy as straight-line assignments."""

    name: str
    inputs: tuple[sp.Symbol, ...]  # x1..xn, y_r, yd_r
    states: tuple[sp.Symbol, ...]  # ᾱ_2..ᾱ_n, ξ_1..ξ_n, D̂ by step
    params: tuple[sp.Symbol, ...]  # the controller's parameter vector
    assignments: tuple[tuple[sp.Symbol, sp.Expr], ...]  # evaluated in order
    output: sp.Symbol  # u
    virtual: tuple[sp.Symbol, ...]  # α_2..α_n (assigned above)
    rates: tuple[sp.Expr, ...]  # d/dt of each state, in the assigned symbols
    init: tuple[tuple[sp.Symbol, sp.Symbol], ...]  # (ᾱ_i, α_i): ᾱ_i(0) = α_i(0), in order

    @property
    def power_exponents(self) -> set[sp.Expr]:
        """The exponents of the power terms |χ_i|^r: r, or the fraction a model fixes it
        to; empty for a strategy without them ("*")."""
        return {p.exp for _, e in self.assignments for p in e.atoms(sp.Pow)
                if p.exp.is_integer is not True}


@dataclass(frozen=True)
class PlannedSpec:
    """The planned design (derivation/backstepping.py, derivation/planner.py): the law,
    whose inputs are x1..xn, the plan m1..mn and its torque v, and the plan's rates
    without their remainder (the planner's linear model), in the same symbols."""

    law: StrategySpec
    nominal: tuple[sp.Expr, ...]  # f_i(m) + g_i m_{i+1}, in m, v and p_c


@dataclass(frozen=True)
class PlantSpec:
    """ẋ = rhs(x, u; params): eq. (1) with the dead zone (2) for the gear train, the model
    file's equations with their elements as they are for any plant."""

    states: tuple[sp.Symbol, ...]
    input: sp.Symbol
    params: tuple[sp.Symbol, ...]
    rhs: tuple[sp.Expr, ...]
    gear_train: str  # the dead-zone kind if this is the paper's gear train, else ""
    descriptions: dict[str, str]  # state and input name -> what it is, with its unit
    smooth_rhs: tuple[sp.Expr, ...]  # rhs with every kink rounded over DELTA, u unclipped

    @property
    def summary(self) -> str:
        """One phrase for comments and reports: the gear train's dead zone, or the order."""
        if self.gear_train:
            return f"dead zone: {self.gear_train}"
        return f"{len(self.states)} states, from the model file's equations"


@dataclass(frozen=True)
class ObserverSpec:
    """The observer of the output-feedback case (derivation/observer.py):
    x̂' = M x̂ + v(y, u), M = A − L C, v = φ(y, u) + L y."""

    measured: tuple[int, ...]  # indices of the measured states, y = (x_i, i in measured)
    estimate: tuple[sp.Symbol, ...]  # x̂_1..x̂_n
    output: tuple[sp.Symbol, ...]  # y_1..y_p
    params: tuple[sp.Symbol, ...]  # p_o: the plant's parameters (as the observer knows
    # them), then the gains L_i_k by row
    matrix: tuple[tuple[sp.Expr, ...], ...]  # M, n × n, in p_o
    input: tuple[sp.Expr, ...]  # v, in y, u and p_o
    bandwidth: float


@dataclass(frozen=True)
class Spec:
    """The derivation's output for one model."""

    model_digest: str
    model_source: str  # the model file, relative to the project (else absolute)
    model_values: dict  # the model file's canonical values
    values: dict[str, float]  # every parameter by symbol name, and "dt"
    ranges: dict[str, Range]  # the admissible range of every value, by name
    plant: PlantSpec
    strategies: dict[str, StrategySpec]
    observer: ObserverSpec | None = None
    planned: PlannedSpec | None = None

    @property
    def controller_params(self) -> tuple[sp.Symbol, ...]:
        """The controller's parameter vector p_c, shared by every strategy."""
        return next(iter(self.strategies.values())).params

    def vector(self, symbols: tuple[sp.Symbol, ...]) -> list[float]:
        """The model's values of a parameter vector, in the given order."""
        return [self.values[s.name] for s in symbols]


def build_spec(deriv: Derivation) -> Spec:
    """Collect the closed loop of every strategy as a :class:`Spec`.

    A model whose r is a fraction (see ``derivation.model.R_DENOMINATORS``) has it
    substituted into every expression: r is then part of the code, not of p_c.
    """
    coefficients = tuple((sp.Symbol(k, real=True), v)
                         for k, v in deriv.plant.coefficients.items())
    r, fixed = deriv.controllers["finite_time"].gains["r"], deriv.model.gains.r
    exact = {r: sp.Rational(fixed.numerator, fixed.denominator)} if isinstance(
        fixed, Fraction) else {}
    params = tuple(p for p in deriv.controller_params if p not in exact)

    def strategy(name: str, ctrl: Controller) -> StrategySpec:
        n = ctrl.n
        laws = tuple((ctrl.virtual[i], ctrl.laws[i]) for i in range(2, n + 2))
        if ctrl.saturation:  # the command u_c, then the input the plant receives
            laws += ((ctrl.system.u, ctrl.applied),)
        reference = tuple(ctrl.plan.values()) if ctrl.planned else (ctrl.y_r, ctrl.yd_r)
        return StrategySpec(
            name=name,
            inputs=(*ctrl.system.x, *reference),
            states=ctrl.states,
            params=params,
            assignments=tuple((t, e.xreplace(exact)) for t, e in coefficients + laws),
            output=ctrl.system.u,
            virtual=tuple(ctrl.virtual[i] for i in range(2, n + 1)),
            rates=tuple(ctrl.rates[q].xreplace(exact) for q in ctrl.states),
            init=() if ctrl.planned else tuple((ctrl.abar[i], ctrl.virtual[i])
                                               for i in ctrl.abar),
        )

    strategies = {name: strategy(name, ctrl) for name, ctrl in deriv.controllers.items()}
    planned = None
    if deriv.planned is not None:
        named = {sp.Symbol(k, real=True): v for k, v in deriv.plant.coefficients.items()}
        planned = PlannedSpec(law=strategy("planned", deriv.planned), nominal=tuple(
            r.xreplace(named) for r in deriv.planned.plan_rates().values()))
    p = deriv.plant
    plant = PlantSpec(states=p.x, input=p.u, params=p.params, rhs=p.rhs,
                      gear_train=gear_train_kind(p), descriptions=p.descriptions,
                      smooth_rhs=p.smooth_rhs)
    model = deriv.model
    values = model.plant_values() | model.gain_values() | {"dt": model.dt}
    observer, ranges = None, model.ranges()
    if deriv.observer is not None:
        observer, gains = _observer_spec(deriv.observer, p.params)
        values |= gains
        ranges |= dict.fromkeys(gains, Range(-MAGNITUDE[1], MAGNITUDE[1]))
    return Spec(model_digest=model.digest(), model_source=project_path(model.source),
                model_values=model.canonical(), values=values, ranges=ranges,
                plant=plant, strategies=strategies, observer=observer, planned=planned)


def _observer_spec(obs: Observer, params: tuple[sp.Symbol, ...]
                   ) -> tuple[ObserverSpec, dict[str, float]]:
    """The observer as M and v in symbols, and the values of its gains L_i_k."""
    n, m = obs.C.shape[1], obs.C.shape[0]
    gains = {f"L{i + 1}_{k + 1}": obs.L[i][k] for i in range(n) for k in range(m)}
    L = sp.Matrix(n, m, [sp.Symbol(name, real=True) for name in gains])
    estimate = tuple(sp.Symbol(f"xh{i + 1}", real=True) for i in range(n))
    output = tuple(sp.Symbol(f"y{k + 1}", real=True) for k in range(m))
    M = obs.A - L * obs.C
    v = sp.Matrix(obs.phi).xreplace(obs.output_map(output)) + L * sp.Matrix(output)
    spec = ObserverSpec(measured=obs.measured, estimate=estimate, output=output,
                        params=(*params, *L), matrix=tuple(tuple(M.row(i)) for i in range(n)),
                        input=tuple(v), bandwidth=obs.bandwidth)
    return spec, gains


PROJECT = Path(__file__).resolve().parent.parent
"""The folder holding derivation/ (the project's root in a checkout)."""


def spec_of(model: Model) -> Spec:
    """The spec of a model: :func:`~.derive.derive`, then :func:`build_spec`."""
    return build_spec(derive(model))


def project_path(source: str) -> str:
    """A model file's path relative to the project, or its absolute path when it lies
    elsewhere: the same text from any working directory (generated banners stay
    reproducible), and one that finds the file (the banner's regenerate command works)."""
    path = Path(source).resolve()
    try:
        return path.relative_to(PROJECT).as_posix()
    except ValueError:
        return path.as_posix()


def _sreprs(symbols: tuple[sp.Symbol, ...]) -> list[str]:
    return [sp.srepr(s) for s in symbols]


def to_json(spec: Spec) -> dict:
    """Plain-data form of a spec (what ``derivation.json`` holds under ``spec``)."""
    return {
        "format": FORMAT,
        "model_digest": spec.model_digest,
        "model_source": spec.model_source,
        "model": spec.model_values,
        "values": spec.values,
        "plant": {
            "states": _sreprs(spec.plant.states), "input": sp.srepr(spec.plant.input),
            "params": _sreprs(spec.plant.params), "rhs": [sp.srepr(e) for e in spec.plant.rhs],
            "gear_train": spec.plant.gear_train, "descriptions": spec.plant.descriptions,
            "smooth_rhs": [sp.srepr(e) for e in spec.plant.smooth_rhs],
        },
        "ranges": {k: [r.lo, r.hi, r.lo_closed, r.hi_closed, r.unlimited]
                   for k, r in spec.ranges.items()},
        "strategies": {name: _strategy_json(s) for name, s in spec.strategies.items()},
        **({"observer": _observer_json(spec.observer)} if spec.observer else {}),
        **({"planned": {"law": _strategy_json(spec.planned.law),
                        "nominal": [sp.srepr(e) for e in spec.planned.nominal]}}
           if spec.planned else {}),
    }


def _strategy_json(s: StrategySpec) -> dict:
    return {"inputs": _sreprs(s.inputs), "states": _sreprs(s.states),
            "params": _sreprs(s.params),
            "assignments": [[sp.srepr(t), sp.srepr(e)] for t, e in s.assignments],
            "output": sp.srepr(s.output), "virtual": _sreprs(s.virtual),
            "rates": [sp.srepr(e) for e in s.rates],
            "init": [[sp.srepr(a), sp.srepr(b)] for a, b in s.init]}


def _strategy_from(name: str, s: dict) -> StrategySpec:
    return StrategySpec(
        name=name, inputs=_exprs(s["inputs"]), states=_exprs(s["states"]),
        params=_exprs(s["params"]),
        assignments=tuple((_parse(t), _parse(e)) for t, e in s["assignments"]),
        output=_parse(s["output"]), virtual=_exprs(s["virtual"]), rates=_exprs(s["rates"]),
        init=tuple((_parse(a), _parse(b)) for a, b in s["init"]))


def _observer_json(o: ObserverSpec) -> dict:
    return {"measured": list(o.measured), "estimate": _sreprs(o.estimate),
            "output": _sreprs(o.output), "params": _sreprs(o.params),
            "matrix": [[sp.srepr(e) for e in row] for row in o.matrix],
            "input": [sp.srepr(e) for e in o.input], "bandwidth": o.bandwidth}


def _parse(text: str) -> sp.Expr:
    return sp.sympify(text)


def _exprs(items: list[str]) -> tuple[sp.Expr, ...]:
    return tuple(_parse(e) for e in items)


def from_json(data: dict) -> Spec:
    """Rebuild a :class:`Spec` from :func:`to_json` output."""
    if data.get("format") != FORMAT:
        raise ValueError(f"not a {FORMAT} document")
    p = data["plant"]
    plant = PlantSpec(states=_exprs(p["states"]), input=_parse(p["input"]),
                      params=_exprs(p["params"]), rhs=_exprs(p["rhs"]),
                      gear_train=p["gear_train"], descriptions=p["descriptions"],
                      smooth_rhs=_exprs(p["smooth_rhs"]))
    strategies = {name: _strategy_from(name, s) for name, s in data["strategies"].items()}
    pl = data.get("planned")
    planned = None if pl is None else PlannedSpec(law=_strategy_from("planned", pl["law"]),
                                                  nominal=_exprs(pl["nominal"]))
    o = data.get("observer")
    observer = None if o is None else ObserverSpec(
        measured=tuple(o["measured"]), estimate=_exprs(o["estimate"]),
        output=_exprs(o["output"]), params=_exprs(o["params"]),
        matrix=tuple(_exprs(row) for row in o["matrix"]), input=_exprs(o["input"]),
        bandwidth=o["bandwidth"])
    return Spec(model_digest=data["model_digest"], model_source=data["model_source"],
                model_values=data["model"],
                values=data["values"],
                ranges={k: Range(*v) for k, v in data["ranges"].items()}, plant=plant,
                strategies=strategies, observer=observer, planned=planned)
