"""``ehbfta tune``: search the gains, write them as a model file with their provenance.

Objectives (:mod:`ehbfta.validate.tuning.objectives`):

* ``claims``: the paper's own conditions — how many of its simulation claims
  reproduce, then the least peak torque (this is how the paper preset's gains
  were found);
* ``tracking``: under the model's torque limit, the error after the transient
  in units of the physical benchmark (how the actuator preset's were found);
* ``causal``: the same against the causal bound, on both references;
* ``robust``: the planned strategy against the causal bound, and its worst mismatched
  plant against the nominal one.

The search (:mod:`ehbfta.validate.tuning.search`) runs the compiled controller.
The written file is the source model with its ``[controller]`` table replaced
and a ``[provenance]`` table added: the command, the seed, the code's date and
the objective reached.
"""

from __future__ import annotations

import shlex
import subprocess
import sys
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path

from ehbfta.base.cache import Cache
from ehbfta.base.errors import UserError
from ehbfta.base.names import PLANNED, benchmark_key, cache_folder, causal_key
from ehbfta.base.progress import Say
from ehbfta.codegen.binding import Library
from ehbfta.codegen.library import build
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec
from ehbfta.validate import montecarlo, optimal
from ehbfta.validate.experiments import ALTERNATIVES, BY_NAME
from ehbfta.validate.tuning import modelfile
from ehbfta.validate.tuning.report import search_report
from ehbfta.validate.tuning.search import Setup, search

ROBUST_PLANTS = 8
"""The robust objective's mismatched plants: the default sweep's plants 1..8 (±20 %), on
its sensors."""


def code_date() -> str:
    """The date of the code that ran: the last commit's, where this is a git checkout."""
    try:
        out = subprocess.run(["git", "log", "-1", "--format=%cs %h"], capture_output=True,
                             text=True, cwd=Path(__file__).parent, timeout=10, check=True)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown (not a git checkout)"


def _cached(model: Model, cache: Cache, say: Say, key: Callable[[str, str, float], tuple],
            names: Iterable[str], compute: Callable[[str], dict]) -> dict[str, dict]:
    """One optimal-control result per experiment at the model's limit, cached under
    ``key(plant digest, experiment, limit)`` (a key of :mod:`ehbfta.base.names`)."""
    found = {}
    for name in names:
        kind, parts = key(model.plant_digest(), name, model.plant.u_max)

        def job(name: str = name, kind: str = kind) -> dict:
            say(f"{kind}: {name} at ±{model.plant.u_max:g} N m (optimal control)")
            return compute(name)
        found[name] = cache.get(job, kind, *parts)
    return found


def benchmarks(lib: Library, spec: Spec, model: Model, cache: Cache, say: Say
               ) -> dict[str, optimal.Benchmark]:
    """The physical benchmark of every experiment at the model's limit (cached)."""
    found = _cached(model, cache, say, benchmark_key, BY_NAME, lambda n: optimal.benchmark(
        lib, spec, BY_NAME[n], model.plant.u_max).to_json())
    return {n: optimal.Benchmark.from_json(d) for n, d in found.items()}


def causal_bounds(lib: Library, spec: Spec, model: Model, cache: Cache, say: Say
                  ) -> dict[str, optimal.CausalBound]:
    """The causal bound of Exp. 1 and 2 at the model's limit (cached)."""
    found = _cached(model, cache, say, causal_key, ALTERNATIVES, lambda n: optimal.causal_bound(
        lib, spec, BY_NAME[n], model.plant.u_max).to_json())
    return {n: optimal.CausalBound.from_json(d) for n, d in found.items()}


def tune_command(model: Model, spec: Spec, setup: Setup, build_dir: Path, out: Path,
                 say: Say) -> dict[str, str]:
    """Everything ``ehbfta tune`` writes, by file name (relative to out's folder)."""
    if not spec.plant.gear_train and setup.objective != "own":
        raise UserError(f"--objective {setup.objective}: {model.source} is not the paper's gear "
                        "train, whose claims and optimal-control benchmark that objective "
                        "uses; allowed: --objective own (the model's experiments)")
    if setup.objective in ("tracking", "causal", "robust") and not model.plant.limited:
        raise UserError(f"{model.source}: plant.u_max is absent: the {setup.objective} "
                        "objective needs a torque limit (allowed: u_max > 0 N m)")
    if setup.objective == "own" and setup.strategy == "saturated" and not model.plant.limited:
        raise UserError(f"--strategy {setup.strategy}: {model.source} has no torque limit, "
                        "so the saturation-aware strategy is the finite-time one; allowed: "
                        "finite_time or star")
    lib = build(spec, build_dir)
    if setup.objective in ("tracking", "causal"):
        cache = Cache(cache_folder(build_dir))
        bench = {n: (b.max_e1, b.rms_e1)
                 for n, b in benchmarks(lib, spec, model, cache, say).items()}
        if setup.objective == "causal":
            bench |= {n: (c.max_e1, bench[n][1])
                      for n, c in causal_bounds(lib, spec, model, cache, say).items()}
        setup = replace(setup, benchmarks=bench)
    if setup.objective == "robust":  # the planned strategy: causal bounds, mismatched plants
        cache = Cache(cache_folder(build_dir))
        sweep = montecarlo.load_sweep(None, model)
        setup = replace(setup, strategy=PLANNED, benchmarks={
            n: (c.max_e1, c.max_e1) for n, c in causal_bounds(lib, spec, model, cache,
                                                               say).items()},
            plants=tuple(montecarlo.plant(sweep, j).factors
                         for j in range(1, ROBUST_PLANTS + 1)),
            sensors=tuple(montecarlo.sensor_config(sweep, 1, sweep.seed)[1:]))
    result = search(spec, model, tuple(model.gain_values()), setup, say)
    provenance = {
        "command": shlex.join(["ehbfta", *sys.argv[1:]]) if sys.argv[0].endswith(
            ("ehbfta", "__main__.py")) else "ehbfta tune",
        "objective": setup.objective, "seed": setup.seed, "evaluations": result.evaluations,
        "score": result.best.value, "code": code_date(),
        "started_from": f"{model.name} (sha256 {model.digest()[:12]})",
        "tuned_for": model.tuned_for(),
    }
    if setup.objective == "claims":
        provenance |= {"claims_reproduced": result.best.reproduced,
                       "peak_u": result.best.peak_u}
    else:
        provenance["strategy"] = setup.strategy
    comment = (f"Found by `{provenance['command']}` (objective {setup.objective}, seed "
               f"{setup.seed}); see [provenance] at the end.")
    text = modelfile.rewrite(Path(model.source).read_text(), result.values, comment,
                             provenance, name=str(out))
    return {out.name: text,
            f"{out.stem}_report.md": search_report(model, setup, result, provenance)}
