"""Monte Carlo robustness and sampled-data realism at scale: ``ehbfta sweep``.

A sweep plan (TOML, :func:`load_sweep`) names the cases, a full grid of experiment ×
strategy × controller precision × sample period, and the random part: ``plants`` plants
per case, each parameter of the true plant drawn uniformly in nominal × (1 ± its
mismatch) (Remark 3's ±20 % by default) within its declared range, and the measurement
and torque noise seeds.  Any strict-feedback model runs: the default plan's experiments,
bands and parameters are the gear train's; another model's are its own (every experiment
but steps, whose jumps set max |e1| whatever the controller, each with a band of
:data:`BAND_SHARE` of its peak |y_r|; every parameter), and its sample periods the
default's that are whole multiples of its dt.
Plant j has the same draw in every case (common random numbers), so cases compare on
the same plants.  Each run is a sampled-data closed loop in the generated C
(``*_sampled``): the plant at the model's dt, the controller every sample period on the
quantised angles and the noisy speeds, u held in between, the torque limit and torque
noise on the applied u.

Run i is a pure function of (model, sweep plan, seed, i): its random numbers come from
``numpy.random.default_rng([seed, j])`` and a C generator seeded from them, so the table
is the same whatever the number of workers or their order.  The runs go to Dask in chunks
of ``chunk`` rows (a LocalCluster on this machine's cores, or ``--scheduler``); each
worker generates and compiles the C once; a chunk lost with its worker is computed
again, and the table keeps exactly one row per run index.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import json
import math
import os
import stat
import sys
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ehbfta.base import processes
from ehbfta.base.errors import UserError
from ehbfta.base.names import FLOAT32, PLANNED, PRECISIONS, STRATEGIES, TRANSIENT_S
from ehbfta.codegen.binding import CONFIG, SUMMARY, Library
from ehbfta.codegen.library import build
from ehbfta.derivation.model import Model, parse_model, read_toml
from ehbfta.derivation.planner import PlannerConfig
from ehbfta.derivation.plant import build_plant, gear_train_kind
from ehbfta.derivation.spec import Spec, spec_of

from .experiments import Experiment, experiments_by_name
from .runner import observer_vector, parameter_vectors

MISMATCH = 0.2  # Remark 3's ±20 %: every plant parameter's default half-range
BANDS = {"exp1": 0.1, "exp2": 2.0, "exp3": 0.5}
"""rad: "within the band" in the findings, by default, for the paper's experiments (a few
times the actuator preset's nominal bands)."""
FULL, OBSERVER = "full", "observer"
"""The sensing of a case: every state measured, or the model's [sensors] and its observer."""
BAND_SHARE = 0.1
"""A model file's experiment: its default band is this share of the reference's peak |y_r|."""


class SweepError(UserError):
    """A malformed sweep plan: names the field and the allowed range."""


@dataclass(frozen=True)
class Sweep:
    """What a sweep plan asks for (every field has a default)."""

    plants: int = 32
    seed: int = 1
    # parameter -> relative half-range; load_sweep's default: every plant parameter ±20 %
    mismatch: dict[str, float] = field(default_factory=dict)
    # parameter -> (lowest, highest) true / nominal its declared range allows
    admissible: dict[str, tuple[float, float]] = field(default_factory=dict)
    sample_periods: tuple[float, ...] = (1e-5, 1e-4, 1e-3, 1e-2)
    precisions: tuple[str, ...] = tuple(PRECISIONS)
    experiments: tuple[str, ...] = ("exp1", "exp2")
    strategies: tuple[str, ...] = ("saturated", "finite_time")
    # FULL: every state measured (quantised angles, noisy speeds); OBSERVER: only the
    # model's [sensors], the observer for the rest (the default where there are sensors)
    sensing: tuple[str, ...] = ("full",)
    encoder_counts: int = 0  # per revolution, 0: exact angles
    speed_noise: float = 0.0  # rad/s, standard deviation
    torque_noise: float = 0.0  # N m, standard deviation
    u_max: float | None = None  # N m; None: the model's
    duration: float | None = None  # s; None: each experiment's own
    band: dict[str, float] = field(default_factory=lambda: dict(BANDS))  # of x1, per experiment
    planned_period: float = PlannerConfig().period  # s: the model's planner's, its one period
    units: tuple[str, str, str] = ("rad", "rad/s", "N m")  # of x1, x2 and u (the model's)
    chunk: int = 16  # runs per Dask task

    @property
    def cases(self) -> list[tuple[str, str, str, str, float]]:
        """(experiment, strategy, sensing, precision, sample period), in table order; the
        planned strategy only where it runs (:func:`runs_at`)."""
        return [c for c in itertools.product(self.experiments, self.strategies, self.sensing,
                                             self.precisions, self.sample_periods)
                if runs_at(c[1], c[2], c[4], self.planned_period)]

    @property
    def runs(self) -> int:
        return len(self.cases) * self.plants


def _number(data: dict, key: str, low: float, high: float, kind: type = float,
            label: str | None = None) -> object:
    """data[key] if it is a number of ``kind`` in [low, high]; ``label`` names it."""
    value, label = data[key], label or key
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (
            kind is int and not isinstance(value, int)):
        what = "an integer" if kind is int else "a number"
        raise SweepError(f"{label} = {value!r}: allowed {what} in [{low:g}, {high:g}]")
    if not (low <= value <= high) or not math.isfinite(value):
        raise SweepError(f"{label} = {value!r}: allowed {low:g} <= {label} <= {high:g}")
    return kind(value)


def _shown(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 80 else f"{text[:77]}..."


def _choices(data: dict, key: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    value = data[key]
    if not isinstance(value, list) or not value or any(v not in allowed for v in value):
        raise SweepError(f"{key} = {_shown(value)}: allowed a non-empty list of "
                         f"{', '.join(allowed)}")
    _unique(key, value)
    return tuple(value)


def _unique(key: str, values: list) -> None:
    """A case twice would run (and count) twice: refused."""
    twice = next((v for i, v in enumerate(values) if v in values[:i]), None)
    if twice is not None:
        raise SweepError(f"{key}: {twice!r} is listed twice; allowed: each value once")


MAX_RUNS = 1_000_000
"""The most runs one sweep may ask for (about 14 CPU hours at the default plan's cost)."""
MAX_CHUNKS = 20_000
"""The most Dask tasks one sweep may make (runs / chunk): the scheduler's overhead per
task would outweigh the work of smaller chunks."""


def _check_size(sweep: Sweep) -> None:
    """Refuse a sweep beyond :data:`MAX_RUNS` or :data:`MAX_CHUNKS`, naming the fields."""
    if sweep.runs > MAX_RUNS:
        raise SweepError(
            f"plants × experiments × strategies × sensing × precisions × sample_periods = "
            f"{sweep.plants} × {len(sweep.experiments)} × {len(sweep.strategies)} × "
            f"{len(sweep.sensing)} × {len(sweep.precisions)} × {len(sweep.sample_periods)} "
            f"= {sweep.runs} runs; "
            f"allowed at most {MAX_RUNS} runs")
    tasks = -(-sweep.runs // sweep.chunk)
    if tasks > MAX_CHUNKS:
        raise SweepError(f"{sweep.runs} runs / chunk = {sweep.chunk} gives {tasks} tasks; "
                         f"allowed at most {MAX_CHUNKS} (chunk >= "
                         f"{-(-sweep.runs // MAX_CHUNKS)})")


def mismatchable_parameters(model: Model) -> tuple[str, ...]:
    """The plant's parameters a sweep may draw (the torque limit is the sweep's own)."""
    return tuple(k for k in model.plant_values() if k != "u_max")


def default_band(experiment: Experiment, dt: float) -> float:
    """:data:`BAND_SHARE` of the reference's peak |y_r| over the run (rad)."""
    return BAND_SHARE * float(np.abs(experiment.reference(experiment.times(dt))[0]).max())


def admissible(model: Model, mismatch: dict[str, float]) -> dict[str, tuple[float, float]]:
    """Per drawn parameter, the factors true / nominal its declared range admits: the draw
    of a true plant stays where the model's proofs (g_i ≠ 0) and the C's checks hold."""
    values, ranges = model.plant_values(), model.ranges()
    out = {}
    for k in mismatch:
        nominal, r = values[k], ranges[k]
        if nominal == 0:
            out[k] = (1.0, 1.0)  # a relative mismatch of zero is zero
            continue
        ends = sorted((r.lo / nominal, r.hi / nominal))
        out[k] = (ends[0], ends[1])
    return out


PAPER_KEYS = ("experiments", "band", "mismatch")
"""The default plan's keys that name the paper's model: its experiments and parameters."""


def runs_at(strategy: str, sensing: str, period: float, planned_period: float) -> bool:
    """Whether a case exists: the planned strategy runs on every state at its planner's
    period only (its generated loop has no observer, its planner one period)."""
    return strategy != PLANNED or (sensing == FULL and math.isclose(period, planned_period))


def default_plan() -> Path:
    """The package's default plan (written for the gear train's presets)."""
    return Path(str(resources.files("ehbfta.validate") / "sweeps" / "default.toml"))


def _default_data(model: Model) -> dict:
    """The default plan for ``model``: for a plant other than the gear train without
    :data:`PAPER_KEYS` (its own experiments, their bands and every parameter's mismatch
    instead) and without the sample periods below the model's dt."""
    data = read_toml(default_plan().read_text(encoding="utf-8"), "default plan", SweepError)
    if not model.plant.limited:  # the planned strategy plans within a limit
        data["strategies"] = [s for s in data["strategies"] if s != PLANNED]
    elif not any(math.isclose(p, model.planner_config.period) for p in data["sample_periods"]):
        data["sample_periods"].append(model.planner_config.period)  # its one period
    if not gear_train_kind(build_plant(model.plant)):
        data = {k: v for k, v in data.items() if k not in PAPER_KEYS}
        data["sample_periods"] = [p for p in data["sample_periods"] if p >= model.dt
                                  and abs(p / model.dt - round(p / model.dt)) <= 1e-6
                                  ] or [model.dt]  # none fits: the model's own step
    return data


def load_sweep(path: Path | None, model: Model) -> Sweep:
    """Read and check a sweep plan (None: :func:`_default_data`); every error names the
    field and its allowed range."""
    if path is None:
        data = _default_data(model)
        path = default_plan()
    else:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise SweepError(f"--plan {path}: {str(exc)[:200]}") from None
        data = read_toml(text, f"--plan {path}", SweepError)
    fields = set(Sweep.__dataclass_fields__)
    unknown = sorted(set(data) - fields)
    if unknown:
        raise SweepError(f"{path}: unknown key {unknown[0]!r}; allowed {', '.join(sorted(fields))}")
    kw: dict = {}
    limits = {"plants": (1, 100000, int), "seed": (0, 2 ** 32 - 1, int),
              "encoder_counts": (0, 2 ** 24, int), "speed_noise": (0, 1e3, float),
              "torque_noise": (0, 1e3, float), "u_max": (1e-3, 1e12, float),
              "duration": (0.6, 60.0, float), "chunk": (1, 10000, int)}
    for key, (low, high, kind) in limits.items():
        if key in data:
            kw[key] = _number(data, key, low, high, kind)
    mismatchable = mismatchable_parameters(model)
    kw["mismatch"] = dict.fromkeys(mismatchable, MISMATCH)
    if "mismatch" in data:
        table = data["mismatch"]
        allowed = f"{', '.join(mismatchable)} = relative half-range in [0, 0.9]"
        if not isinstance(table, dict):
            raise SweepError(f"mismatch = {table!r}: allowed a table of {allowed}")
        bad = sorted(set(table) - set(mismatchable))
        if bad:
            raise SweepError(f"mismatch.{bad[0]}: allowed {allowed}")
        kw["mismatch"] = {k: float(_number(table, k, 0.0, 0.9, label=f"mismatch.{k}"))  # type: ignore[arg-type]
                          for k in table}
    kw["admissible"] = admissible(model, kw["mismatch"])
    kw["units"] = model.plant.units
    kw["planned_period"] = model.planner_config.period
    experiments = experiments_by_name(model)
    if model.experiments:  # a model file's references, each with its band
        smooth = tuple(e.name for e in model.experiments if e.shape != "steps")
        kw["experiments"] = smooth or tuple(experiments)
        kw["band"] = {name: default_band(e, model.dt) for name, e in experiments.items()}
    if "band" in data:
        table = data["band"]
        if not isinstance(table, dict) or any(k not in experiments for k in table):
            raise SweepError(f"band = {_shown(table)}: allowed a table of "
                             f"{', '.join(experiments)} = rad in [1e-9, 1e3]")
        kw["band"] = kw.get("band", BANDS) | {
            k: float(_number(table, k, 1e-9, 1e3, label=f"band.{k}"))  # type: ignore[arg-type]
            for k in table}
    if "sample_periods" in data:
        periods = data["sample_periods"]
        dt = model.dt
        if not isinstance(periods, list) or not periods or any(
                isinstance(p, bool) or not isinstance(p, (int, float)) or not math.isfinite(p)
                or p < dt or p > 0.1 or abs(p / dt - round(p / dt)) > 1e-6 for p in periods):
            raise SweepError(f"sample_periods = {_shown(periods)}: allowed a non-empty list of "
                             f"whole multiples of the model's dt = {dt:g} s, up to 0.1 s")
        steps = [round(p / dt) for p in periods]  # the same period, however written
        _unique("sample_periods", [periods[steps.index(k)] for k in steps])
        kw["sample_periods"] = tuple(float(p) for p in periods)
    sensing = (FULL, OBSERVER) if model.sensors is not None else (FULL,)
    kw["sensing"] = sensing
    if model.sensors is None and OBSERVER in (data.get("sensing") or ()):
        raise SweepError(f"sensing = {_shown(data['sensing'])}: allowed [\"{FULL}\"] only: "
                         f"{shown(model.source)} declares no [sensors], which the observer "
                         "needs")
    strategies = (*STRATEGIES, PLANNED) if model.plant.limited else STRATEGIES
    for key, allowed in (("precisions", tuple(PRECISIONS)), ("experiments", tuple(experiments)),
                         ("strategies", strategies), ("sensing", sensing)):
        if key in data:
            kw[key] = _choices(data, key, allowed)
    sweep = Sweep(**kw)
    if PLANNED in sweep.strategies and not any(
            math.isclose(p, sweep.planned_period) for p in sweep.sample_periods):
        raise SweepError(f"sample_periods = {_shown(list(sweep.sample_periods))}: allowed a "
                         f"list holding the planner's period, {sweep.planned_period:g} s "
                         "(planner.period), where strategies holds planned")
    _check_size(sweep)
    return sweep


@dataclass(frozen=True)
class DrawnPlant:
    """One random plant and its noise seed (the same in every case)."""

    factors: dict[str, float]  # parameter -> true / nominal
    seed: int

    @property
    def mismatch(self) -> float:
        """The largest relative deviation of any parameter (0: the nominal plant)."""
        return max((abs(f - 1) for f in self.factors.values()), default=0.0)

    @property
    def mismatch_rms(self) -> float:
        """The RMS of the parameters' relative deviations (the stability map's axis)."""
        deviations = [(f - 1) ** 2 for f in self.factors.values()]
        return math.sqrt(sum(deviations) / len(deviations)) if deviations else 0.0


def plant(sweep: Sweep, j: int) -> DrawnPlant:
    """Plant j of the sweep: a pure function of (seed, j); plant 0 is the nominal one."""
    rng = np.random.default_rng([sweep.seed, j])
    draws = {}
    for k, m in sorted(sweep.mismatch.items()):
        low, high = sweep.admissible.get(k, (-math.inf, math.inf))
        draws[k] = float(rng.uniform(max(1 - m, low), min(1 + m, high)))
    seed = int(rng.integers(1, 2 ** 52))
    return DrawnPlant(dict.fromkeys(draws, 1.0) if j == 0 else draws, seed)


def run_row(sweep: Sweep, i: int) -> dict:
    """What row i is (its case and its plant), before it runs."""
    e, s, sensing, precision, period = sweep.cases[i // sweep.plants]
    j = i % sweep.plants
    p = plant(sweep, j)
    return {"run": i, "experiment": e, "strategy": s, "sensing": sensing,
            "precision": precision,
            "sample_period": period, "plant": j, "mismatch": p.mismatch,
            "mismatch_rms": p.mismatch_rms,
            **{f"factor_{k}": v for k, v in p.factors.items()}}


# --- the work, on a worker -------------------------------------------------------------

_BUILT: dict[str, tuple[Spec, Library]] = {}


def private_folder(path: str | Path) -> Path:
    """``path``, a folder only this user can use: created (mode 0700) if there is none,
    else checked to be a folder (not a symbolic link) owned by this user that no one else
    may read, write or enter.  Anything else is a UserError: a library in a folder another
    local user can write could be theirs, and loading it would run their code here."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.mkdir(mode=0o700)
    except FileExistsError:
        pass
    except OSError as exc:
        raise UserError(f"{path}: cannot create the sweep's build folder ({exc.strerror})"
                        ) from None
    info = os.lstat(path)
    if (not stat.S_ISDIR(info.st_mode) or info.st_uid != os.getuid()
            or stat.S_IMODE(info.st_mode) & 0o077):
        raise UserError(f"{path}: not a private build folder (owner uid {info.st_uid}, mode "
                        f"{stat.filemode(info.st_mode)}); allowed: a folder of this user "
                        f"(uid {os.getuid()}) that only they can use (mode 0700), or none "
                        "(it is created)")
    return path


def model_text(model: Model) -> str:
    """What a worker is sent of a model: its canonical form as JSON (what
    :func:`~ehbfta.derivation.model.parse_model` loads as it is)."""
    return json.dumps(model.canonical())  # in file order: the parameters keep their order


@functools.cache
def worker_model(text: str) -> Model:
    """The model of :func:`model_text`, once per worker process."""
    return parse_model(json.loads(text), "<worker>")


def worker_library(text: str, builds: str) -> tuple[Spec, Library]:
    """The model's spec and compiled library, once per worker process, from its build
    folder under ``builds`` (the private folder, :func:`private_folder`, on the worker's
    machine: created there if need be, refused if another user could write it): loaded
    when a worker before it built the same sources there by the same command, else
    built there (:func:`ehbfta.codegen.library.build` checks the sources and the
    library's sha256).  ``ehbfta sweep`` and ``ehbfta tune`` run on it."""
    if text not in _BUILT:
        spec = spec_of(worker_model(text))
        folder = private_folder(builds) / spec.model_digest[:16]
        _BUILT[text] = (spec, build(spec, folder))
    return _BUILT[text]


def _values(spec: Spec, sweep: Sweep) -> dict[str, float]:
    return dict(spec.values) | ({} if sweep.u_max is None else {"u_max": sweep.u_max})


def _case_inputs(spec: Spec, sweep: Sweep, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Run i's true-plant parameters p_p and its C configuration cfg."""
    values = _values(spec, sweep)
    *_, period = sweep.cases[i // sweep.plants]
    pl = plant(sweep, i % sweep.plants)
    _, p_p = parameter_vectors(spec, values, values | {
        k: values[k] * f for k, f in pl.factors.items()})
    return p_p, sensor_config(sweep, round(period / spec.values["dt"]), pl.seed)


def sensor_config(sweep: Sweep, every: int, seed: int) -> np.ndarray:
    """The C's cfg of a sampled run (:data:`CONFIG`): the controller every ``every`` plant
    steps, the sweep's encoder quantum, speed and torque noise, the noise seed."""
    quantum = 2 * math.pi / sweep.encoder_counts if sweep.encoder_counts else 0.0
    return np.array([every, quantum, sweep.speed_noise, sweep.torque_noise, seed],
                    dtype=float)


def _runs(text: str) -> dict[str, Experiment]:
    return experiments_by_name(worker_model(text))


def _reference(model_text: str, spec: Spec, sweep: Sweep, experiment: str
               ) -> tuple[np.ndarray, np.ndarray]:
    """y_r, ẏ_r at t_k = k dt, k = 0..N (N + 1 values: the sampled runs' convention)."""
    exp = _runs(model_text)[experiment]
    dt = spec.values["dt"]
    t = np.arange(round((sweep.duration or exp.duration) / dt) + 1) * dt
    return exp.reference(t)


def _observer(spec: Spec, sensing: str) -> np.ndarray | None:
    """p_o of an OBSERVER case (the nominal plant's values and the gains L), else None."""
    return observer_vector(spec) if sensing == OBSERVER else None


def run_chunk(model_text: str, sweep: Sweep, rows: list[int], builds: str) -> list[dict]:
    """Rows of the table for the given run indices (what one Dask task computes)."""
    spec, lib = worker_library(model_text, builds)
    p_c, _ = parameter_vectors(spec, _values(spec, sweep))
    dt = spec.values["dt"]
    out = []
    by_case: dict[tuple, list[int]] = {}
    for i in rows:
        by_case.setdefault(sweep.cases[i // sweep.plants], []).append(i)
    for (e, s, sensing, precision, _), indices in by_case.items():
        y, yd = _reference(model_text, spec, sweep, e)
        inputs = [_case_inputs(spec, sweep, i) for i in indices]
        p_o = _observer(spec, sensing)
        summary = lib.sampled_batch(s, precision == FLOAT32.name, np.tile(p_c, (len(indices), 1)),
                                    np.array([p for p, _ in inputs]), y, yd, dt,
                                    np.array([c for _, c in inputs]), round(TRANSIENT_S / dt),
                                    p_o=None if p_o is None else np.tile(p_o, (len(indices), 1)))
        span = float(np.ptp(y))
        for i, values in zip(indices, summary, strict=True):
            row = run_row(sweep, i) | dict(zip(SUMMARY, values.tolist(), strict=True))
            row["status"] = int(row["status"])
            row["stable"] = row["status"] == 0 and row["max_e1"] <= 2 * span
            out.append(row)
    return out


def replay(model_text: str, sweep: Sweep, i: int, builds: str
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run i again with its trajectories: (t, y_r, x (N+1, 4), u (N,)); a run that blew up
    stops where it did (its later samples are NaN)."""
    spec, lib = worker_library(model_text, builds)
    e, s, sensing, precision, _ = sweep.cases[i // sweep.plants]
    p_c, _ = parameter_vectors(spec, _values(spec, sweep))
    p_p, cfg = _case_inputs(spec, sweep, i)
    y, yd = _reference(model_text, spec, sweep, e)
    dt = spec.values["dt"]
    summary, x, u = lib.sampled(s, precision == FLOAT32.name, p_c, p_p, y, yd, dt, cfg,
                                round(TRANSIENT_S / dt), p_o=_observer(spec, sensing))
    if summary[5]:  # step summary[5] - 1 made the state non-finite: nothing after it
        x[int(summary[5]):] = np.nan
        u[int(summary[5]) - 1:] = np.nan
    return np.arange(len(y)) * dt, y, x, u


def chunks(sweep: Sweep) -> Iterator[list[int]]:
    for start in range(0, sweep.runs, sweep.chunk):
        yield list(range(start, min(start + sweep.chunk, sweep.runs)))


def run_sweep(model: Model, sweep: Sweep, builds: str, scheduler: str | None = None,
              workers: int | None = None, step: Callable[[], None] | None = None,
              client: object | None = None) -> list[dict]:
    """Every row, in run order, computed on Dask (a LocalCluster unless ``scheduler`` or
    ``client`` is given); ``builds``: where each worker keeps its build of the model (a
    private folder, :func:`private_folder`: the workers' machines must be able to create
    it, and a folder there that another user could write is refused);
    ``step`` is called once per finished chunk."""
    from dask.distributed import as_completed

    text = model_text(model)
    with dask_client(scheduler, workers, client) as dask:
        futures = [dask.submit(run_chunk, text, sweep, rows, builds, pure=False,
                               retries=3, key=f"ehbfta-sweep-{k}-{rows[0]}")
                   for k, rows in enumerate(chunks(sweep))]
        table: dict[int, dict] = {}
        for future in as_completed(futures):
            for row in future.result():
                table[row["run"]] = row  # a chunk computed twice gives the same rows
            if step is not None:
                step()
    missing = sorted(set(range(sweep.runs)) - set(table))
    if missing:
        raise RuntimeError(f"sweep: {len(missing)} runs missing (first {missing[0]})")
    return [table[i] for i in range(sweep.runs)]


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None,
                client: object | None = None) -> Iterator[Any]:
    """A Dask client: ``client`` as it is, else one of ``scheduler``'s, else of a new
    :func:`local_cluster` of ``workers`` processes, closed at the end (but on an interrupt).
    Used by ``ehbfta sweep`` and ``ehbfta tune``."""
    from dask.distributed import Client

    if client is not None:
        yield client
        return
    with contextlib.ExitStack() as stack:
        if scheduler:
            try:  # (the commands have tried the address already: this is for the API)
                own = Client(scheduler, timeout="5s")
            except (OSError, TimeoutError) as exc:
                raise UserError(f"--scheduler {scheduler}: unreachable ({str(exc)[:120]}); "
                                "allowed: the address of a running Dask scheduler") from None
        else:
            own = Client(stack.enter_context(local_cluster(workers)))
        try:
            yield own
        finally:
            if not _interrupted():
                own.close()


def _interrupted() -> bool:
    """This process is being interrupted (a signal, or a KeyboardInterrupt propagating)."""
    return processes.interrupted() or isinstance(sys.exc_info()[1], KeyboardInterrupt)


WORKER_MODULES = ("distributed", "ehbfta.validate.montecarlo", "ehbfta.validate.tuning.search")
"""What every worker of :func:`local_cluster` imports before its first task: its
forkserver imports them once (about 1 s of CPU), not each worker on its own."""


@contextlib.contextmanager
def local_cluster(workers: int | None) -> Iterator[Any]:
    """A LocalCluster of ``workers`` processes (one thread each; None: one per core),
    closed at the end; on an interrupt its processes are killed instead (a graceful close
    waits seconds for every worker).

    Its workers are forked from one forkserver that has imported :data:`WORKER_MODULES`,
    not spawned: a spawned worker imports distributed (0.6 s of CPU) and the sweep's
    modules (numpy, casadi, sympy: 0.6 s more) itself, and Dask's own forkserver preloads
    only distributed and its dependencies.  tests/test_sweep.py, every process sampled:
    25.0-30.1 s of CPU spawned, 20.4-24.8 s forked (three runs each)."""
    import multiprocessing
    import multiprocessing.forkserver

    import dask
    from dask.distributed import LocalCluster

    # a server already running keeps its modules: Dask's list, set when a nanny starts a
    # worker, applies only to a server that is not running yet
    multiprocessing.set_forkserver_preload(list(WORKER_MODULES))
    multiprocessing.forkserver.ensure_running()
    with dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=50)
        try:
            yield cluster
        finally:
            if _interrupted():
                processes.kill_tree([p.pid for p in _cluster_processes(cluster)])
            else:
                cluster.close()


def _cluster_processes(cluster: object) -> list:
    """The worker processes (nannies) of a LocalCluster, as far as they are known."""
    found = []
    for worker in getattr(cluster, "workers", {}).values():
        process = getattr(getattr(worker, "process", None), "process", None)
        if process is not None and getattr(process, "pid", None):
            found.append(process)
    return found


def write_table(rows: list[dict], path: Path) -> None:
    """The rows as a Parquet table (pyarrow)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.Table.from_pylist(rows), path)


def as_json(sweep: Sweep) -> dict:
    return asdict(sweep) | {"cases": len(sweep.cases), "runs": sweep.runs,
                            "config": list(CONFIG)}


# --- what the table says -----------------------------------------------------------------

def _group(rows: list[dict], *keys: str) -> dict[tuple, list[dict]]:
    out: dict[tuple, list[dict]] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def _worst(rows: list[dict]) -> float:
    return max((r["max_e1_after"] if r["stable"] else math.inf) for r in rows)


def _median_stable(rows: list[dict]) -> float | None:
    """The median band of the stable runs (None: no run is stable; an unstable run has no
    band, and counting it as 0 would read as perfect tracking)."""
    stable = [r["max_e1_after"] for r in rows if r["stable"]]
    return float(np.median(stable)) if stable else None


def label(strategy: str, sensing: str) -> str:
    """A strategy as the findings name it: with "+observer" on the measured states only."""
    return strategy if sensing == FULL else f"{strategy}+{OBSERVER}"


def findings(rows: list[dict], sweep: Sweep) -> dict:
    """Per experiment, strategy and precision: the largest sample period up to which every
    run is stable and within the experiment's band; per experiment and strategy: how many
    mismatched plants stay stable at the finest sample period (in double), and their
    worst band."""
    out: dict = {"band": sweep.band, "largest_period": {}, "mismatch": {}, "cases": []}
    rows = [r | {"strategy": label(r["strategy"], r.get("sensing", FULL))} for r in rows]
    for (e, s, precision, period), group in _group(
            rows, "experiment", "strategy", "precision", "sample_period").items():
        out["cases"].append({"experiment": e, "strategy": s, "precision": precision,
                             "sample_period": period, "runs": len(group),
                             "stable": sum(r["stable"] for r in group), "worst": _worst(group),
                             "median": _median_stable(group)})
    for (e, s, precision), group in _group(rows, "experiment", "strategy", "precision").items():
        largest = None  # "stays within" up to a period: every period up to it passes
        for p in sorted({r["sample_period"] for r in group}):  # the periods it runs at
            if _worst([r for r in group if r["sample_period"] == p]) > sweep.band[e]:
                break
            largest = p
        out["largest_period"][f"{e} {s} {precision}"] = largest
    precision = "double" if "double" in sweep.precisions else sweep.precisions[0]
    for (e, s), group in _group([r for r in rows if r["precision"] == precision],
                                "experiment", "strategy").items():
        finest = min(r["sample_period"] for r in group)  # the strategy's own finest
        at = [r for r in group if r["sample_period"] == finest]
        mismatched, nominal = [r for r in at if r["plant"] > 0], [r for r in at if not r["plant"]]
        if not mismatched:
            continue
        out["mismatch"][f"{e} {s}"] = {"plants": len(mismatched),
                                       "stable": sum(r["stable"] for r in mismatched),
                                       "worst": _worst(mismatched), "precision": precision,
                                       "sample_period": finest,
                                       "nominal": _worst(nominal) if nominal else None}
    return out


def shown(path: str) -> str:
    """A path as written in a file that may be checked in: relative to the working
    folder where it lies below it."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd()))
    except ValueError:
        return path


def finding_lines(found: dict, sweep: Sweep) -> list[str]:
    """The findings as markdown bullets (the summary's and the report's)."""
    lines, y = [], sweep.units[0]
    for key, period in found["largest_period"].items():
        e, s, precision = key.split()
        periods = sorted({c[4] for c in sweep.cases if c[0] == e and label(c[1], c[2]) == s})
        if len(periods) == 1:  # the planned strategy: its one period
            lines.append(f"- {e}, {s}, {precision}: " + (
                "every run stable and within" if period else "not every run stable and within")
                + f" {sweep.band[e]:g} {y} at its sample period of {periods[0] * 1e3:g} ms")
            continue
        lines.append(f"- {e}, {s}, {precision}: " + (
            f"every run stable and within {sweep.band[e]:g} {y} up to a sample period of "
            f"**{period * 1e3:g} ms**" if period else
            f"not within {sweep.band[e]:g} {y} even at {periods[0] * 1e3:g} ms")
            + ("" if period is None or period == periods[-1] else
               f" (not at {min(p for p in periods if p > period) * 1e3:g} ms)"))
    for key, m in found["mismatch"].items():
        e, s = key.split()
        nominal = m.get("nominal")
        against = (f" ({m['worst'] / nominal:.2g}× the nominal plant's {nominal:.3g})"
                   if nominal and math.isfinite(m["worst"]) else "")
        lines.append(f"- {e}, {s}: {m['stable']} of {m['plants']} mismatched plants stable "
                     f"({m['precision']}, {m['sample_period'] * 1e3:g} ms); worst band "
                     f"{m['worst']:.3g} {y}{against}")
    return lines


def markdown(found: dict, sweep: Sweep, model: Model, seconds: float, workers: str) -> str:
    """The sweep's summary (``sweep.md``)."""
    def drawn(k: str, m: float) -> str:
        low, high = sweep.admissible.get(k, (-math.inf, math.inf))
        if low <= 1 - m and 1 + m <= high:
            return f"{k} ±{m:.0%}"
        return (f"{k} ±{m:.0%} within its declared range ({max(1 - m, low) - 1:+.1%}.."
                f"{min(1 + m, high) - 1:+.1%})")
    mm = ", ".join(drawn(k, v) for k, v in sorted(sweep.mismatch.items())) or "none"
    y, speed, u = sweep.units
    noise = (f"encoder {sweep.encoder_counts} counts/rev" if sweep.encoder_counts else
             "exact angles") + (f", speed noise σ = {sweep.speed_noise:g} {speed}, torque "
                                f"noise σ = {sweep.torque_noise:g} {u}")
    lines = [
        "# Sweep: mismatch, sample period, precision", "",
        f"Model `{shown(model.source)}` (sha256 `{model.digest()[:12]}`), input limit "
        f"±{sweep.u_max or model.plant.u_max:g} {u}; {sweep.runs} runs = "
        f"{len(sweep.cases)} cases × {sweep.plants} plants (plant 0 nominal), seed "
        f"{sweep.seed}; mismatch {mm}; {noise}.  {seconds:.0f} s on {workers}.", "",
        f"A run is **stable** when it stays finite and |e1| ≤ 2 × the reference's range; its "
        f"band is max abs(e1) for t ≥ {TRANSIENT_S} s.  Within the band: ≤ "
        + ", ".join(f"{sweep.band[e]:g} {y} ({e})" for e in sweep.experiments) + ".", "",
        "## Findings", "", *finding_lines(found, sweep)]
    lines += ["", "## Every case", "",
              "| experiment | strategy | precision | sample period | stable | median band "
              "(stable runs) | worst band |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {c['experiment']} | {c['strategy']} | {c['precision']} | "
              f"{c['sample_period'] * 1e3:g} ms | {c['stable']}/{c['runs']} | "
              f"{'—' if c['median'] is None else format(c['median'], '.3g')} | "
              f"{c['worst']:.3g} |" for c in found["cases"]]
    return "\n".join(lines) + "\n"


RESULTS = "results/sweep.json"


def load_results() -> dict | None:
    """The checked-in default sweep's summary (``ehbfta sweep``), or None."""
    from importlib import resources

    path = Path(str(resources.files("ehbfta.validate").joinpath(RESULTS)))
    return json.loads(path.read_text()) if path.exists() else None
