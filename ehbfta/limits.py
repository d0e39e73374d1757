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
from ehbfta.validate.experiments import EXPERIMENTS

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
    grid = [u for u in torque_limits.GRID if u <= torque_limits.BENCHMARK_UP_TO]
    out = results_folder() if results else options.out
    with processes.pool(max(1, options.jobs)) as pool:
        jobs = Jobs(Cache(cache_folder(options.build)), pool)
        specs = {c.model.digest(): c.spec for c in checked}
        refs = library_refs(models, specs, options.build)
        plants = {m.plant_digest(): m for m in models}
        handles = {(digest, e.name, u): jobs.submit(
            *benchmark_key(digest, e.name, u), benchmark_job, m.source, refs[m.digest()],
            e.name, u)
            for digest, m in plants.items() for e in EXPERIMENTS for u in grid}
        sweeps = [torque_limits.sweep_model(m, specs[m.digest()], library_of(refs[m.digest()]),
                                            torque_limits.GRID, say)
                  | {"model": names[m.digest()]} for m in models]
        bench: dict[str, dict[str, float]] = {digest: {} for digest in plants}
        for (digest, e, u), handle in handles.items():
            b = optimal.Benchmark.from_json(jobs.result(handle))
            bench[digest][f"{e} {u:g}"] = value = b.max_e1 if b.window else b.rms_e1
            say(f"limits: benchmark {e} at ±{u:g} N m: {value:.3g} rad")
    data = {"models": sweeps, "benchmarks": bench,
            "benchmark_note": f"max abs(e1) for {AFTER_TRANSIENT_ASCII} (exp1, exp2); RMS e1 "
                              "(exp3)"}
    return write_files(out, {"limits.json": json.dumps(data, indent=1) + "\n",
                             "limits.md": torque_limits.markdown(data)})
