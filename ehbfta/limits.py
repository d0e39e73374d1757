"""``ehbfta limits``: the torque-limit sweep of :mod:`ehbfta.validate.torque_limits`, with the
benchmarks computed in worker processes (and cached); written into ``--out``, or with
``--results`` into the package's checked-in results, which the pipeline's report quotes."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

from ehbfta.base import processes
from ehbfta.base.cache import Cache
from ehbfta.base.files import write_files
from ehbfta.base.names import AFTER_TRANSIENT_ASCII, benchmark_key, cache_folder
from ehbfta.base.progress import Say
from ehbfta.validate import optimal, torque_limits
from ehbfta.validate.experiments import experiments_of

from .jobs import Jobs, benchmark_job, distinct, labels, library_of, library_refs
from .options import Checked, Options


def results_folder() -> Path:
    """Where the checked-in results live (the package's validate/results)."""
    return Path(str(resources.files("ehbfta.validate").joinpath(torque_limits.RESULTS))).parent


def limits_command(options: Options, checked: list[Checked], say: Say, results: bool = False
                   ) -> list[Path]:
    """Run the sweep for every checked model; write ``limits.json`` and ``limits.md`` into
    ``options.out``, or with ``results`` into the checked-in :func:`results_folder`."""
    checked = distinct(checked, say)  # a model is its content: the same one is swept once
    models = [c.model for c in checked]
    names = labels(models)  # where different models share a file stem: <stem>-<digest>
    out = results_folder() if results else options.out
    with processes.pool(max(1, options.jobs)) as pool:
        jobs = Jobs(Cache(cache_folder(options.build)), pool)
        specs = {c.model.digest(): c.spec for c in checked}
        refs = library_refs(models, specs, options.build)
        grids = {m.digest(): torque_limits.grid_of(m, specs[m.digest()],
                                                   library_of(refs[m.digest()]))
                 for m in models}
        handles = {}
        for m in models:  # a plant's benchmarks once, whatever its controllers
            grid, up_to = grids[m.digest()]
            for e in experiments_of(m, bool(specs[m.digest()].plant.gear_train)):
                for u in (u for u in grid if u <= up_to):
                    handles.setdefault((m.plant_digest(), e.name, u), jobs.submit(
                        *benchmark_key(m.plant_digest(), e.key, u), benchmark_job, m.source,
                        refs[m.digest()], e.name, u))
        sweeps = [torque_limits.sweep_model(m, specs[m.digest()], library_of(refs[m.digest()]),
                                            grids[m.digest()][0], say)
                  | {"model": names[m.digest()]} for m in models]
        bench: dict[str, dict[str, float]] = {m.plant_digest(): {} for m in models}
        for (digest, e, u), handle in handles.items():
            b = optimal.Benchmark.from_json(jobs.result(handle))
            bench[digest][f"{e} {u:g}"] = value = b.max_e1 if b.window else b.rms_e1
            say(f"limits: benchmark {e} at ±{u:g}: {value:.3g}")
    data = {"models": sweeps, "benchmarks": bench,
            "benchmark_note": f"max abs(e1) for {AFTER_TRANSIENT_ASCII} (exp1, exp2, and every "
                              "experiment but steps); RMS e1 (exp3, steps)"}
    return write_files(out, {"limits.json": json.dumps(data, indent=1) + "\n",
                             "limits.md": torque_limits.markdown(data)})
