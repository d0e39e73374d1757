"""The model file: plant (Table 1), dead zone, controller constants and step.

Every command reads one TOML file with this layout (see ``presets/paper.toml``)::

    [plant]      J_l J_m C_l C_m N0 h (all > 0), u_max (> 0, optional:
                 absent means no torque limit, as in the paper)
    [dead_zone]  model = "unilateral", alpha               (alpha > 0)
                 model = "asymmetric", alpha_l, alpha_r    (both > 0)
    [controller] k l s (4 values each), r, c2, c4, gamma,
                 lambda1, lambda2, eps (3 values: eps2..eps4); r is a number
                 (a runtime parameter) or an exact fraction "p/q", q = 2, 4, 8
                 or 16 (fixed at generation time, see :data:`R_DENOMINATORS`)
    [simulation] dt
    [provenance] optional: where the values came from (strings and numbers,
                 recorded but not part of the model's digest)

Loading checks types, ranges and the sufficient conditions the paper's proof
states, and raises :class:`ModelError` with one line naming the field and the
allowed range.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from importlib import resources
from pathlib import Path

from ehbfta.base.errors import UserError

ORDER = 4
"""Order of the gear-train model (states x1..x4, eq. 6)."""


class ModelError(UserError):
    """A model file that cannot be used; the message is one line for the user."""


@dataclass(frozen=True)
class PlantParameters:
    """Physical parameters of eq. (1), Table 1."""

    J_l: float
    J_m: float
    C_l: float
    C_m: float
    N0: float
    h: float
    u_max: float = math.inf  # the actuator's torque limit; inf: none (the paper's set-up)

    @property
    def limited(self) -> bool:
        return math.isfinite(self.u_max)


@dataclass(frozen=True)
class DeadZone:
    """Backlash gap: D[θ] = 0 for −alpha_l < θ < alpha_r (eq. 2 has alpha_l = 0).

    ``unilateral`` is the paper's eq. (2) closed by contact at the starting
    flank, D = hθ for θ ≤ 0 (the paper leaves θ ≤ 0 undefined, Remark 1).
    """

    model: str
    alpha_l: float
    alpha_r: float


@dataclass(frozen=True)
class Gains:
    """Design constants of eqs. (13)-(51); index i of k, l, s is step i = 1..4."""

    k: tuple[float, ...]
    l: tuple[float, ...]
    s: tuple[float, ...]
    r: float | Fraction  # a Fraction is fixed at generation time (see R_DENOMINATORS)
    c2: float
    c4: float
    gamma: float
    lambda1: float
    lambda2: float
    eps: tuple[float, ...]  # ε2, ε3, ε4 of the command filters (10)


@dataclass(frozen=True)
class Model:
    """A validated model file."""

    plant: PlantParameters
    dead_zone: DeadZone
    gains: Gains
    dt: float
    source: str
    provenance: dict = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The model file's stem (``paper`` for the paper preset)."""
        return Path(self.source).stem

    def canonical(self) -> dict:
        """The values as plain data, independent of comments and formatting."""
        dz = {"model": self.dead_zone.model}
        if self.dead_zone.model == "unilateral":
            dz["alpha"] = self.dead_zone.alpha_r
        else:
            dz |= {"alpha_l": self.dead_zone.alpha_l, "alpha_r": self.dead_zone.alpha_r}
        g = self.gains
        plant = {k: v for k, v in vars(self.plant).items() if math.isfinite(v)}
        return {
            "plant": plant,
            "dead_zone": dz,
            "controller": {
                "k": list(g.k), "l": list(g.l), "s": list(g.s),
                "r": str(g.r) if isinstance(g.r, Fraction) else g.r,
                "c2": g.c2, "c4": g.c4, "gamma": g.gamma,
                "lambda1": g.lambda1, "lambda2": g.lambda2, "eps": list(g.eps),
            },
            "simulation": {"dt": self.dt},
        }

    def digest(self) -> str:
        """SHA-256 of the canonical values (what generated headers cite)."""
        return _sha256(self.canonical())

    def plant_digest(self) -> str:
        """SHA-256 of what the plant's response to a torque depends on: the plant without
        its limit, the dead zone and the step (not the controller)."""
        data = self.canonical()
        data["plant"].pop("u_max", None)
        return _sha256({k: data[k] for k in ("plant", "dead_zone", "simulation")})

    def plant_values(self) -> dict[str, float]:
        """Plant parameter values by symbol name, including the gap."""
        values = vars(self.plant).copy()
        if self.dead_zone.model == "unilateral":
            values["alpha"] = self.dead_zone.alpha_r
        else:
            values |= {"alpha_l": self.dead_zone.alpha_l, "alpha_r": self.dead_zone.alpha_r}
        return values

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
        """Controller constants by symbol name (k1..k4, ..., eps2..eps4)."""
        g = self.gains
        values: dict[str, float] = {}
        for name in ("k", "l", "s"):
            values |= {f"{name}{i + 1}": v for i, v in enumerate(getattr(g, name))}
        values |= {"r": float(g.r), "c2": g.c2, "c4": g.c4, "gamma": g.gamma,
                   "lambda1": g.lambda1, "lambda2": g.lambda2}
        values |= {f"eps{i + 2}": v for i, v in enumerate(g.eps)}
        return values


def _sha256(data: dict) -> str:
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


PLANT_FIELDS = {
    "J_l": "moment of inertia of the load end, kg m^2",
    "J_m": "moment of inertia of the driving end, kg m^2",
    "C_l": "viscous friction of the load end, N m s/rad",
    "C_m": "viscous friction of the driving end, N m s/rad",
    "N0": "transmission ratio",
    "h": "mesh stiffness (rigidity coefficient), N m/rad",
    "u_max": "peak motor torque, N m (the plant receives u clipped to ±u_max)",
}
OPTIONAL_PLANT_FIELDS = {"u_max"}
MAGNITUDE = (1e-12, 1e12)
"""Every number of a model file lies in this range (or is 0, where 0 is allowed)."""
DT_RANGE = (1e-7, 1e-2)
"""simulation.dt: below 1e-7 s a 5-s run is over 5e7 steps; above 1e-2 no filter is stable."""
DEAD_ZONE_FIELDS = {
    "unilateral": {"alpha": "backlash width, rad"},
    "asymmetric": {"alpha_l": "gap below zero, rad", "alpha_r": "gap above zero, rad"},
}
CONTROLLER_VECTORS = {"k": ORDER, "l": ORDER, "s": ORDER, "eps": ORDER - 1}
CONTROLLER_SCALARS = ("r", "c2", "c4", "gamma", "lambda1", "lambda2")
R_DENOMINATORS = (2, 4, 8, 16)
"""controller.r written as a fraction "p/q" with one of these q is a generation-time
constant, not a runtime parameter: |χ|^r is then a product of nested square roots (a few
instructions where exp(r log|χ|) costs two libm calls); see codegen/sx.py."""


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


_POSITIVE = Range(*MAGNITUDE)  # what _Reader.positive admits
PARAMETER_RANGES: dict[str, Range] = {
    **dict.fromkeys(("J_l", "J_m", "C_l", "C_m", "N0", "h"), _POSITIVE),
    "u_max": Range(*MAGNITUDE, unlimited=True),
    **dict.fromkeys(("alpha", "alpha_l", "alpha_r"), _POSITIVE),
    **{f"{key}{i}": _POSITIVE for key, n in CONTROLLER_VECTORS.items()
       for i in range(2 if key == "eps" else 1, n + (2 if key == "eps" else 1))},
    "r": Range(MAGNITUDE[0], 1.0, hi_closed=False),  # _exponent: 0 < r < 1, and MAGNITUDE
    **dict.fromkeys(("c2", "c4", "gamma", "lambda1", "lambda2"), _POSITIVE),
    "dt": Range(*DT_RANGE),
}
"""The admissible range of every number of a model file, by symbol name: what the loader's
field checks admit (the generated C's ``ehb_prepare`` checks the same table, see
codegen/api.py).  Beyond the ranges the loader also demands l_i < 2 k_i and dt < min eps."""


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


def parse_model(data: dict, source: str = "<model>") -> Model:
    """Validate parsed TOML data and build a :class:`Model`."""
    reader = _Reader(source)
    reader.keys("", data, {"plant", "dead_zone", "controller", "simulation", "provenance"})
    plant_t = reader.section(data, "plant")
    reader.keys("plant", plant_t, set(PLANT_FIELDS))
    plant = PlantParameters(**{key: reader.positive(plant_t, "plant", key) for key in PLANT_FIELDS
                     if key in plant_t or key not in OPTIONAL_PLANT_FIELDS})

    dz_t = reader.section(data, "dead_zone")
    kind = dz_t.get("model", "unilateral")
    if not isinstance(kind, str) or kind not in DEAD_ZONE_FIELDS:
        raise reader.error("dead_zone.model", kind, '"unilateral" or "asymmetric"')
    reader.keys("dead_zone", dz_t, {"model", *DEAD_ZONE_FIELDS[kind]})
    if kind == "unilateral":
        dead_zone = DeadZone(kind, 0.0, reader.positive(dz_t, "dead_zone", "alpha"))
    else:
        dead_zone = DeadZone(kind, reader.positive(dz_t, "dead_zone", "alpha_l"),
                             reader.positive(dz_t, "dead_zone", "alpha_r"))

    ctl = reader.section(data, "controller")
    reader.keys("controller", ctl, set(CONTROLLER_VECTORS) | set(CONTROLLER_SCALARS))
    vectors = {key: reader.vector(ctl, key, n) for key, n in CONTROLLER_VECTORS.items()}
    r = _exponent(reader, ctl)
    scalars = {key: reader.positive(ctl, "controller", key) for key in CONTROLLER_SCALARS
               if key != "r"}
    gains = Gains(**{key: tuple(v) for key, v in vectors.items()}, r=r, **scalars)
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
    model = Model(plant, dead_zone, gains, dt, source, dict(provenance))
    # implied by the checks above (which word the message per field); checked here so that
    # every model the loader accepts is one the generated ehb_prepare accepts too
    for name, value in (model.plant_values() | model.gain_values() | {"dt": dt}).items():
        if not PARAMETER_RANGES[name].admits(value):
            raise reader.error(name, value, PARAMETER_RANGES[name].text(name))
    return model


def _exponent(reader: _Reader, ctl: dict) -> float | Fraction:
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


class _Reader:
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
