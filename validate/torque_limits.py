"""The torque-limit sweep (``ehbfta limits``): what reproduces, and what is possible,
as the motor's limit u_max grows.

For each model (the presets by default) and each u_max of its grid
(:func:`grid_of`: :data:`GRID` for the gear train, :data:`FACTORS` times its own
limit for any other plant), the model's own gains run every experiment with every
strategy, the plant and the saturation-aware controller both limited to ±u_max;
the paper's claims are judged as in the report (the gear train's), and the
largest |e1| after the transient is kept.  For the limits up to
:data:`BENCHMARK_UP_TO` (the gear train's; every limit of another plant's grid),
the physical benchmark (:mod:`.optimal`) gives the best bound any torque history
within the limit reaches.  The presets' result is checked in
(``results/limits.json``, ``limits.md``) and the report reads it: per claim, the
smallest limit at which it reproduces.
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import numpy as np

from ehbfta.base.errors import UserError
from ehbfta.base.names import AFTER_TRANSIENT_ASCII, TRANSIENT_S
from ehbfta.base.progress import Say, counter
from ehbfta.codegen.binding import Library
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec

from . import paper
from .experiments import experiments_of
from .optimal import window_of
from .runner import run_each

GRID = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8)
BENCHMARK_UP_TO = 1e3
"""The benchmark's 10 ms torque knots, not the limit, bind above this (the gear train)."""
FACTORS = (0.25, 0.5, 1.0, 2.0, 4.0)
"""Another plant's grid: these multiples of its input limit (or, with none, of the largest
input its strategies command without one)."""
RESULTS = "results/limits.json"


def grid_of(model: Model, spec: Spec, lib: Library) -> tuple[tuple[float, ...], float]:
    """The limits to sweep and the largest one benchmarked (see the module docstring)."""
    if spec.plant.gear_train:
        return GRID, BENCHMARK_UP_TO
    scale = model.plant.u_max
    if not math.isfinite(scale):
        values = dict(spec.values) | {"u_max": math.inf}
        peaks = [float(np.abs(r.u).max()) for e in experiments_of(model, False)
                 for r in run_each(lib, spec, e, spec.strategies, values=values).values()
                 if r is not None]
        if not peaks:
            raise UserError(f"{model.source}: every run diverges without an input limit, so "
                            "there is no scale for the grid; allowed: a model with [input] "
                            "limit, or one whose runs stay finite")
        scale = max(peaks)
    grid = tuple(float(f"{f * scale:.3g}") for f in FACTORS)
    return grid, grid[-1]


def sweep_model(model: Model, spec: Spec, lib: Library, grid: tuple[float, ...],
                say: Say) -> dict:
    """One model's rows of the sweep (no benchmarks)."""
    rows = []
    step = counter(say, f"limits {model.name}", len(grid))
    gear_train = bool(spec.plant.gear_train)
    experiments = experiments_of(model, gear_train)
    for u_max in grid:
        values = dict(spec.values) | {"u_max": u_max}
        verdicts, bounds, peaks = [], {}, {}
        for e in experiments:
            runs = run_each(lib, spec, e, spec.strategies, values=values)
            for s, r in runs.items():
                bounds[f"{e.name} {s}"] = (math.inf if r is None or r.lost else
                                           float(np.abs(r.e1[r.t >= TRANSIENT_S]).max()))
                peaks[f"{e.name} {s}"] = math.inf if r is None else float(np.abs(r.u).max())
            if gear_train:
                verdicts += [paper.judge(c, runs) for c in paper.SIMULATION_CLAIMS
                             if c.experiment == e.name]
        rows.append({"u_max": u_max, "claims": {v.claim.key: v.verdict for v in verdicts},
                     "max_e1": bounds, "commanded_peak_u": peaks})
        say(f"limits: {model.name} at ±{u_max:g}: " + (
            f"{paper.count(verdicts)} of {len(paper.SIMULATION_CLAIMS)} claims" if gear_train
            else "every experiment run"))
        step()
    return {"model": model.name, "digest": model.digest(), "plant": model.plant_digest(),
            "benchmarked": [e.name for e in experiments if window_of(e) is not None],
            "rows": rows}


def smallest_limit(model_sweep: dict, claim_key: str) -> float | None:
    """The smallest u_max of the sweep from which on the claim reproduces (None: never)."""
    found = None
    for row in reversed(model_sweep["rows"]):
        if row["claims"].get(claim_key) != paper.REPRODUCED:
            break
        found = row["u_max"]
    return found


def load_results() -> dict | None:
    """The checked-in torque-limit sweep (``ehbfta limits``), or None if there is none."""
    path = Path(str(resources.files("ehbfta.validate").joinpath(RESULTS)))
    return json.loads(path.read_text()) if path.exists() else None


def _fmt(v: float) -> str:
    return "diverged" if not math.isfinite(v) else f"{v:.3g}"


def markdown(sweep: dict) -> str:
    lines = ["# Torque-limit sweep", "",
             "Written by `ehbfta limits`; see `validate/torque_limits.py` for what is run.  "
             f"max abs(e1) is over {AFTER_TRANSIENT_ASCII}; the benchmark is the best "
             "open-loop torque history with full preview (`validate/optimal.py`), replayed "
             "on the true plant.",
             ""]
    for m in sweep["models"]:
        lines += [f"## {m['model']} (sha256 `{m['digest'][:12]}`)", ""]
        keys = list(m["rows"][0]["claims"])  # the paper's claims: the gear train's only
        if keys:
            lines += ["| u_max (N m) | claims reproduced | " + " | ".join(keys) + " |",
                      "|---|---|" + "---|" * len(keys)]
            for row in m["rows"]:
                n = sum(row["claims"][k] == paper.REPRODUCED for k in keys)
                lines.append(f"| {row['u_max']:g} | {n} | " + " | ".join(
                    "yes" if row["claims"][k] == paper.REPRODUCED else "no" for k in keys)
                    + " |")
            lines += ["", "Smallest limit from which on each claim reproduces: " + "; ".join(
                f"{k}: {_limit(smallest_limit(m, k), m)}" for k in keys) + ".", ""]
        strategies = sorted({k.split()[1] for k in m["rows"][0]["max_e1"]})
        lines += ["| u_max | experiment | " + " | ".join(strategies) +
                  " | benchmark |", "|---|---|" + "---|" * (len(strategies) + 1)]
        for row in m["rows"]:
            for e in m["benchmarked"]:
                bench = sweep["benchmarks"].get(m["plant"], {}).get(f"{e} {row['u_max']:g}")
                lines.append(f"| {row['u_max']:g} | {e} | " + " | ".join(
                    _fmt(row["max_e1"][f"{e} {s}"]) for s in strategies) +
                    f" | {_fmt(bench) if bench is not None else '—'} |")
        lines.append("")
    return "\n".join(lines)


def _limit(found: float | None, model_sweep: dict) -> str:
    top = model_sweep["rows"][-1]["u_max"]
    return f"not below {top:g} N m" if found is None else f"{found:g} N m"
