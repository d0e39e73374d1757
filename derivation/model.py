"""The model file: the plant, the controller constants, the step and the experiments.

Every command reads one TOML file.  The plant is written as equations or in the paper's
tables (:mod:`.plantfile`); the rest is::

    [controller] k l s (n values each: step i = 1..n), eps (n − 1 values: ε2..εn), r;
                 for each step i that carries a disturbance, c<i>; if there is one,
                 gamma and lambda<m> (m = 1, 2, ... by disturbed step).  The gear
                 train: k l s (4), eps (3), r, c2, c4, gamma, lambda1, lambda2.
                 r is a number (a runtime parameter) or an exact fraction "p/q",
                 q = 2, 4, 8 or 16 (fixed at generation time, see R_DENOMINATORS);
                 optional delta > 0: the smooth power term χ(χ² + δ²)^((r−1)/2) in
                 place of the paper's sig^r(χ) (C¹ at χ = 0, see derivation/backstepping.py)
    [simulation] dt
    [sensors]    optional: measured = ["x1", "x3"], the states a sensor gives, and
                 bandwidth = ω (rad/s): the output-feedback controller runs on them and
                 an observer whose error decays at about ω (derivation/observer.py)
    [planner]    optional, for a plant with a torque limit: the planned strategy's
                 planner (derivation/planner.py: PlannerConfig's keys, period, block,
                 blocks, iterations, share, position, speed, effort, lag, lag_time,
                 substeps, each within RANGES; the defaults where absent)
    [experiments] optional: references on x_1 by name (see :class:`Reference`); the
                 paper's gear train runs the paper's three when there are none
    [provenance] optional: where the values came from (strings and numbers,
                 recorded but not part of the model's digest)

Loading checks types, ranges, the plant's form and the sufficient conditions the
paper's proof states, and raises :class:`ModelError` with one line naming the field
and the allowed range.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field, fields, replace
from fractions import Fraction
from importlib import resources
from pathlib import Path

from .observer import design
from .planner import INTEGERS, RANGES, PlannerConfig
from .plant import PlantModel, build_plant
from .plantfile import EQUATION_TABLES, PAPER_TABLES, read_plant
from .reading import MAGNITUDE, MAX_DEPTH, ModelError, Range, Reader, read_toml

__all__ = [
    "DT_RANGE",
    "MAGNITUDE",
    "MAX_DEPTH",
    "R_DENOMINATORS",
    "Gains",
    "Model",
    "ModelError",
    "Range",
    "Reference",
    "Sensors",
    "load_model",
    "parse_model",
    "preset_path",
    "read_toml",
]

DT_RANGE = (1e-7, 1e-2)
"""simulation.dt: below 1e-7 s a 5-s run is over 5e7 steps; above 1e-2 no filter is stable."""
R_DENOMINATORS = (2, 4, 8, 16)
"""controller.r written as a fraction "p/q" with one of these q is a generation-time
constant, not a runtime parameter: |χ|^r is then a product of nested square roots (a few
instructions where exp(r log|χ|) costs two libm calls); see codegen/sx.py."""
VECTORS = ("k", "l", "s", "eps")


@dataclass(frozen=True)
class Gains:
    """Design constants of eqs. (13)-(51); index i of k, l, s is step i = 1..n."""

    k: tuple[float, ...]
    l: tuple[float, ...]
    s: tuple[float, ...]
    r: float | Fraction  # a Fraction is fixed at generation time (see R_DENOMINATORS)
    eps: tuple[float, ...]  # ε2..εn of the command filters (10)
    adaptive: tuple[tuple[str, float], ...] = ()  # c<i>, gamma, lambda<m>, in file order
    delta: float | None = None  # the smooth power term's width; None: sig^r (the paper's)

    def values(self) -> dict[str, float]:
        """Every constant by symbol name (k1..kn, ..., eps2..epsn, c<i>, gamma, ...,
        delta when set), in the order of the controller's runtime parameters."""
        values: dict[str, float] = {}
        for name in ("k", "l", "s"):
            values |= {f"{name}{i + 1}": v for i, v in enumerate(getattr(self, name))}
        values |= {"r": float(self.r)} | dict(self.adaptive)
        values |= {f"eps{i + 2}": v for i, v in enumerate(self.eps)}
        return values | ({"delta": self.delta} if self.delta is not None else {})


def adaptive_names(disturbed: tuple[int, ...]) -> tuple[str, ...]:
    """The adaptive laws' constants of a plant with these disturbed steps (eqs. 50-51)."""
    if not disturbed:
        return ()
    return (*(f"c{i}" for i in disturbed), "gamma",
            *(f"lambda{m}" for m in range(1, len(disturbed) + 1)))


SHAPES = {"ramp": ("slope", "hold"), "ramp_continued": ("slope",),
          "abs_sine": ("amplitude", "frequency"), "sine": ("amplitude", "frequency"),
          "steps": ("levels", "hold")}
"""Reference shapes on x_1 and their fields (see validate/experiments.py)."""


@dataclass(frozen=True)
class Reference:
    """One experiment of a model file: y_r(t) on the output x_1 for ``duration`` s.

    ``ramp``: slope·min(t, hold); ``ramp_continued``: slope·t; ``abs_sine``:
    |amplitude·sin(frequency·t)|; ``sine``: amplitude·sin(frequency·t); ``steps``: the
    levels in turn, each held ``hold`` s, repeated."""

    name: str
    shape: str
    fields: tuple[tuple[str, float | tuple[float, ...]], ...]
    duration: float


@dataclass(frozen=True)
class Sensors:
    """``[sensors]``: the measured states (names, chain order) and the observer's ω."""

    measured: tuple[str, ...]
    bandwidth: float


@dataclass(frozen=True)
class Model:
    """A validated model file."""

    plant: PlantModel
    gains: Gains
    dt: float
    source: str
    provenance: dict = field(default_factory=dict)
    experiments: tuple[Reference, ...] = ()
    sensors: Sensors | None = None
    planner: PlannerConfig | None = None  # [planner]; None: the defaults

    @property
    def planner_config(self) -> PlannerConfig:
        """The planned strategy's planner settings: the model file's, else the defaults."""
        return self.planner or PlannerConfig()

    @property
    def name(self) -> str:
        """The model file's stem (``paper`` for the paper preset)."""
        return Path(self.source).stem

    def canonical(self) -> dict:
        """The model as plain data, independent of comments and formatting: a model file in
        the equations layout (:func:`parse_model` loads it as it is)."""
        g = self.gains
        data = {
            **self.plant.canonical(),
            "controller": {
                "k": list(g.k), "l": list(g.l), "s": list(g.s),
                "r": str(g.r) if isinstance(g.r, Fraction) else g.r,
                **dict(g.adaptive), "eps": list(g.eps),
                **({"delta": g.delta} if g.delta is not None else {}),
            },
            "simulation": {"dt": self.dt},
        }
        if self.experiments:
            data["experiments"] = {e.name: {"shape": e.shape, **{k: list(v) if isinstance(
                v, tuple) else v for k, v in e.fields}, "duration": e.duration}
                for e in self.experiments}
        if self.sensors is not None:
            data["sensors"] = {"measured": list(self.sensors.measured),
                               "bandwidth": self.sensors.bandwidth}
        if self.planner is not None:
            data["planner"] = asdict(self.planner)
        return data

    def digest(self) -> str:
        """SHA-256 of the canonical values (what generated headers cite)."""
        return _sha256(self.canonical())

    def plant_digest(self) -> str:
        """SHA-256 of what the plant's response to a torque depends on: the plant without
        its limit and the step (not the controller)."""
        data = self.canonical()
        data["input"].pop("limit", None)
        return _sha256({k: v for k, v in data.items()
                        if k not in ("controller", "experiments", "sensors", "planner")})

    def plant_values(self) -> dict[str, float]:
        """Plant parameter values by symbol name, and u_max."""
        return self.plant.values()

    def with_plant(self, **values: float) -> Model:
        """The same model with some plant parameters (or u_max) changed."""
        return replace(self, plant=self.plant.with_values(**values))

    def tuned_for(self) -> str:
        """The plant and step as ``[provenance] tuned_for`` records them: what the gains of
        a tuned model file were found for (``name = value`` pairs)."""
        values = self.plant_values() | {"dt": self.dt}
        return ", ".join(f"{k} = {v!r}" for k, v in values.items())

    def retuning_needed(self) -> list[str]:
        """Where the plant differs from the one ``[provenance] tuned_for`` says the gains
        were tuned for (``name tuned -> now``); empty when it is the same or not recorded."""
        recorded = self.provenance.get("tuned_for")
        if not isinstance(recorded, str):
            return []
        then = dict(pair.split(" = ", 1) for pair in recorded.split(", ") if " = " in pair)
        now = self.plant_values() | {"dt": self.dt}
        return [f"{k} {then.get(k, 'absent')} -> {v!r}" for k, v in now.items()
                if then.get(k) != repr(v)] + [f"{k} {then[k]} -> absent" for k in then
                                              if k not in now]

    def gain_values(self) -> dict[str, float]:
        """Controller constants by symbol name (k1..kn, ..., eps2..epsn)."""
        return self.gains.values()

    def ranges(self) -> dict[str, Range]:
        """The admissible range of every number of the model, by symbol name: the plant's
        declared ranges, the gains' and the step's (what the generated C's
        ``ehb_prepare`` checks, see codegen/api.py).  Beyond the ranges the loader also
        demands l_i < 2 k_i and dt < min eps."""
        positive = Range(*MAGNITUDE)
        ranges = {p.name: Range(p.lo, p.hi) for p in self.plant.parameters}
        ranges["u_max"] = Range(*MAGNITUDE, unlimited=True)
        ranges |= dict.fromkeys(self.gains.values(), positive)
        ranges["r"] = Range(MAGNITUDE[0], 1.0, hi_closed=False)  # 0 < r < 1, and MAGNITUDE
        return ranges | {"dt": Range(*DT_RANGE)}


def _sha256(data: dict) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def preset_path(name: str = "paper") -> Path:
    """Path of a model preset shipped with the package."""
    return Path(str(resources.files("ehbfta.derivation.presets").joinpath(f"{name}.toml")))


def load_model(path: str | Path | None = None) -> Model:
    """Read and validate a model file (default: the paper preset)."""
    path = Path(path) if path is not None else preset_path()
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise ModelError(f"{path}: cannot read model file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise ModelError(f"{path}: not UTF-8 text (byte {exc.start}); allowed: a TOML "
                         "file") from None
    return parse_model(read_toml(text, str(path)), source=str(path))


def parse_model(data: dict, source: str = "<model>") -> Model:
    """Validate parsed TOML data and build a :class:`Model`."""
    reader = Reader(source)
    reader.keys("", data, {*EQUATION_TABLES, *PAPER_TABLES, "controller", "simulation",
                           "experiments", "provenance", "sensors", "planner"})
    plant = read_plant(data, reader)
    system = build_plant(plant).system
    n = system.n

    ctl = reader.section(data, "controller")
    adaptive = adaptive_names(system.disturbed)
    reader.keys("controller", ctl, {*VECTORS, "r", *adaptive, "delta"})
    vectors = {key: tuple(reader.vector(ctl, key, n - 1 if key == "eps" else n))
               for key in VECTORS}
    gains = Gains(**vectors, r=_exponent(reader, ctl),
                  adaptive=tuple((key, reader.positive(ctl, "controller", key))
                                 for key in adaptive),
                  delta=reader.positive(ctl, "controller", "delta") if "delta" in ctl else None)
    for i, (k, l) in enumerate(zip(gains.k, gains.l, strict=True), start=1):
        if not 2 * k > l:
            raise reader.error(f"controller.l[{i}]", l,
                               f"l_{i} < 2 k_{i} = {2 * k:g} (sigma > 0 in eq. 56)")

    sim = reader.section(data, "simulation")
    reader.keys("simulation", sim, {"dt"})
    dt = reader.positive(sim, "simulation", "dt")
    if not DT_RANGE[0] <= dt <= DT_RANGE[1]:
        raise reader.error("simulation.dt", dt, f"{DT_RANGE[0]:g} <= dt <= {DT_RANGE[1]:g} s")
    if not dt < min(gains.eps):
        raise reader.error("simulation.dt", dt,
                           f"0 < dt < min(eps) = {min(gains.eps):g} (filter step)")
    provenance = data.get("provenance", {})
    if not isinstance(provenance, dict):
        raise reader.error("provenance", provenance, "a table of strings and numbers")
    for key, v in provenance.items():  # the key that is wrong, not the whole table
        if not isinstance(v, str | int | float) or isinstance(v, bool):
            raise reader.error(f"provenance.{key}", v, "a string or a number")
    experiments = _experiments(reader, data.get("experiments"), plant, dt)
    sensors = _sensors(reader, data.get("sensors"), plant)
    planner = _planner(reader, data.get("planner"), plant, dt)
    model = Model(plant, gains, dt, source, dict(provenance), experiments, sensors, planner)
    # implied by the checks above (which word the message per field); checked here so that
    # every model the loader accepts is one the generated ehb_prepare accepts too
    ranges = model.ranges()
    for name, value in (model.plant_values() | model.gain_values() | {"dt": dt}).items():
        if not ranges[name].admits(value):
            raise reader.error(name, value, ranges[name].text(name))
    return model


def _experiments(reader: Reader, table: object, plant: PlantModel, dt: float
                 ) -> tuple[Reference, ...]:
    """[experiments]: name = { shape = "...", <its fields>, duration = s [, output = x1] }."""
    if table is None:
        return ()
    if not isinstance(table, dict) or not table:
        raise reader.error("experiments", table, "a table of references by name")
    out, first = [], plant.states[0][0]
    for name, e in table.items():
        where = f"experiments.{name}"
        if not isinstance(e, dict) or e.get("shape") not in SHAPES:
            raise reader.error(f"{where}.shape", e.get("shape") if isinstance(e, dict) else e,
                               " or ".join(f'"{s}"' for s in SHAPES))
        output = e.get("output", first)
        if output != first:
            raise reader.error(f"{where}.output", output,
                               f'"{first}" (the references apply to the output x_1 of the '
                               "strict-feedback chain; another state has no reference the "
                               "design can follow)")
        shape = e["shape"]
        reader.keys(where, e, {"shape", "duration", "output", *SHAPES[shape]})
        fields = []
        for key in SHAPES[shape]:
            if key == "levels":
                levels = e.get("levels")
                if not isinstance(levels, list) or not levels:
                    raise reader.error(f"{where}.levels", levels, "a list of numbers")
                fields.append((key, tuple(reader.number({"levels": v}, where, "levels")
                                          for v in levels)))
            elif key in ("hold", "frequency"):
                fields.append((key, reader.positive(e, where, key)))
            else:
                fields.append((key, reader.number(e, where, key)))
        duration = reader.positive(e, where, "duration")
        if not 10 * dt <= duration <= 1e3:
            raise reader.error(f"{where}.duration", duration, f"{10 * dt:g} <= duration "
                               "<= 1000 s")
        out.append(Reference(name, shape, tuple(fields), duration))
    return tuple(out)


def _planner(reader: Reader, table: object, plant: PlantModel, dt: float
             ) -> PlannerConfig | None:
    """[planner]: PlannerConfig's keys, each within RANGES (whole numbers where the setting
    counts), the period a whole multiple of dt and at most one block; only with a limit."""
    if table is None:
        return None
    names = [f.name for f in fields(PlannerConfig)]
    if not isinstance(table, dict):
        raise reader.error("planner", table, f"a table of {', '.join(names)}")
    reader.keys("planner", table, set(names))
    if not plant.limited:
        raise ModelError(f"{reader.source}: [planner] needs a torque limit (input.limit): "
                         "the planned strategy plans within it")
    given: dict[str, float | int] = {}
    for key in table:
        low, high = RANGES[key]
        value = table[key]
        whole = isinstance(value, int) and not isinstance(value, bool)
        if key in INTEGERS:
            if not whole or not low <= value <= high:
                raise reader.error(f"planner.{key}", value, f"a whole number in "
                                   f"[{low:g}, {high:g}]")
            given[key] = value
            continue
        number = reader.number(table, "planner", key)
        if not low <= number <= high:
            raise reader.error(f"planner.{key}", value, f"{low:g} <= {key} <= {high:g}")
        given[key] = number
    config = PlannerConfig(**given)  # type: ignore[arg-type]
    steps = config.period / dt
    if abs(steps - round(steps)) > 1e-6 * steps or config.period > config.block:
        raise reader.error("planner.period", config.period,
                           f"a whole multiple of simulation.dt = {dt:g} s, at most "
                           f"planner.block = {config.block:g} s")
    return config


def _sensors(reader: Reader, table: object, plant: PlantModel) -> Sensors | None:
    """[sensors]: measured = [state names], bandwidth = ω > 0; checked through the
    observer's design (derivation/observer.py): one line for a set it cannot work with."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise reader.error("sensors", table, "a table with measured and bandwidth")
    reader.keys("sensors", table, {"measured", "bandwidth"})
    names = [s for s, _ in plant.states]
    measured = table.get("measured")
    allowed = (f"a list of distinct state names from {names}, fewer than all of them (with "
               "every state measured the full-state controller runs)")
    if (not isinstance(measured, list) or not measured or len(measured) >= len(names)
            or len(set(measured)) < len(measured) or not set(measured) <= set(names)):
        raise reader.error("sensors.measured", measured, allowed)
    if "bandwidth" not in table:
        raise ModelError(f"{reader.source}: missing key sensors.bandwidth; allowed: a number "
                         "> 0 (rad/s): the observer's poles are -bandwidth (1, 1.25, ...)")
    bandwidth = reader.positive(table, "sensors", "bandwidth")
    ordered = tuple(s for s in names if s in measured)
    try:
        design(build_plant(plant), ordered, bandwidth, plant.values())
    except ModelError as err:
        raise ModelError(f"{reader.source}: {err}") from None
    return Sensors(ordered, bandwidth)


def _exponent(reader: Reader, ctl: dict) -> float | Fraction:
    """controller.r: a number in (0, 1), or a fraction "p/q" in (0, 1) with q in
    R_DENOMINATORS (fixed at generation time)."""
    allowed = ('0 < r < 1 (finite-time power): a number, or an exact fraction "p/q" with '
               f"q in {{{', '.join(map(str, R_DENOMINATORS))}}} (fixed at generation time)")
    value = ctl.get("r")
    if isinstance(value, str):
        try:
            r = Fraction(value.replace(" ", ""))
        except (ValueError, ZeroDivisionError):
            raise reader.error("controller.r", value, allowed) from None
        if "/" not in value or r.denominator not in R_DENOMINATORS or not 0 < r < 1:
            raise reader.error("controller.r", value, allowed)
        return r
    number = reader.number(ctl, "controller", "r")
    if not 0 < number < 1:
        raise reader.error("controller.r", number, allowed)
    return number


