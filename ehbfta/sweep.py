"""``ehbfta sweep``: the Monte Carlo of :mod:`ehbfta.validate.montecarlo` on Dask, and its files."""

from __future__ import annotations

import json
import os
import socket
import tempfile
import time
from pathlib import Path
from urllib.parse import urlsplit

from ehbfta.base.errors import UserError
from ehbfta.base.names import PLANNED
from ehbfta.base.progress import Say, counter
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import spec_of
from ehbfta.validate import montecarlo, planning
from ehbfta.validate.experiments import experiments_by_name

WORST = 3
"""How many of the worst runs are replayed into ``worst.rrd``."""
CONNECT_TIMEOUT = 5.0
"""Seconds to reach a --scheduler before it is called unreachable."""
STEP_SECONDS = 1e-7
"""Assumed cost of one simulated step (the plant at the model's dt) of a sweep run on one
worker: about what the default plan measures (5e5 steps a run, 25-60 ms)."""


def check_scheduler(address: str) -> None:
    """Refuse, before any work, a ``--scheduler`` that nothing listens at (Dask's own
    client would retry for its whole timeout, then fail with a traceback's worth)."""
    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port or 8786  # Dask's default port
    except ValueError as exc:
        raise UserError(f"--scheduler {address}: {exc}; allowed: tcp://HOST:PORT") from None
    if not host:
        raise UserError(f"--scheduler {address}: no host; allowed: tcp://HOST:PORT")
    try:
        with socket.create_connection((host, port), timeout=CONNECT_TIMEOUT):
            pass
    except OSError as exc:
        raise UserError(f"--scheduler {address}: unreachable ({exc.strerror or exc}); "
                        "allowed: the address of a running Dask scheduler") from None


def estimate(model: Model, sweep: montecarlo.Sweep, workers: int | None,
             scheduler: bool = False) -> str:
    """How long the sweep should take, from :data:`STEP_SECONDS` (said before it starts;
    ``workers`` None: one per core, or with a ``scheduler`` its own, unknown here)."""
    def shown(seconds: float) -> str:
        return (f"{seconds / 3600:.1f} h" if seconds >= 3600 else
                f"{seconds / 60:.1f} min" if seconds >= 60 else f"{seconds:.0f} s")

    runs = experiments_by_name(model)
    steps = sum((sweep.duration or runs[e].duration) / model.dt
                for e in sweep.experiments) / len(sweep.experiments)
    work = sweep.runs * steps * STEP_SECONDS
    if scheduler:
        return f"about {shown(work)} of work for one worker (the scheduler's workers share it)"
    count = workers or os.cpu_count() or 1
    return f"about {shown(work / count)} on {count} workers (estimated)"


def sweep_command(model: Model, sweep: montecarlo.Sweep, scheduler: str | None, workers: int | None,
                  say: Say) -> dict[str, str | bytes]:
    """Every file ``ehbfta sweep`` writes, by name."""
    start = time.perf_counter()
    spec = spec_of(model)
    if PLANNED in sweep.strategies:  # refused before the work, as every bad input
        reason = planning.unsteppable(spec)
        if reason is not None:
            raise UserError(f"strategies: planned: {reason}")
    where = scheduler or f"a local Dask cluster ({workers or 'all'} workers)"
    say(f"sweep: {sweep.runs} runs in {-(-sweep.runs // sweep.chunk)} chunks on {where}: "
        + estimate(model, sweep, workers, scheduler=scheduler is not None))
    step = counter(say, "sweep", -(-sweep.runs // sweep.chunk))
    # the builds go into a new private folder (0700, this user's) made for this sweep and
    # removed after it: no library is loaded but the ones its workers built (a remote
    # worker creates the folder on its machine, checked the same way: private_folder)
    with tempfile.TemporaryDirectory(prefix="ehbfta-sweep-") as builds:
        rows = montecarlo.run_sweep(model, sweep, builds, scheduler, workers, step)
        seconds = time.perf_counter() - start
        found = montecarlo.findings(rows, sweep)
        text = montecarlo.model_text(model)
        worst = sorted(rows, key=lambda r: (r["stable"], -r["max_e1_after"]))[:WORST]
        cases = [(f"run {r['run']}: {r['experiment']} "
                  f"{montecarlo.label(r['strategy'], r['sensing'])} {r['precision']} "
                  f"{r['sample_period'] * 1e3:g} ms, mismatch {r['mismatch']:.0%}",
                  *montecarlo.replay(text, sweep, r["run"], builds)) for r in worst]
    info = "# The worst runs of the sweep\n\n" + "\n".join(f"- {c[0]}" for c in cases)
    files: dict[str, str | bytes] = {
        "sweep.md": montecarlo.markdown(found, sweep, model, seconds, where),
        "sweep.json": json.dumps({
            "model": montecarlo.shown(model.source), "digest": model.digest(),
            "sweep": montecarlo.as_json(sweep),
            "findings": found, "summary": montecarlo.finding_lines(found, sweep),
            "worst": [r["run"] for r in worst]}, indent=1, default=str) + "\n"}
    # the plotting and recording libraries only now: a refused plan is one line at once
    from ehbfta.validate.output.figures import sweep_figures
    from ehbfta.validate.output.recording import write_cases

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        montecarlo.write_table(rows, folder / "sweep.parquet")
        write_cases(folder / "worst.rrd", cases, info, stride=10, plant=spec.plant)
        names = ["sweep.parquet", "worst.rrd", *sweep_figures(
            [r | {"strategy": montecarlo.label(r["strategy"], r["sensing"])} for r in rows],
            sweep.band, folder)]
        files |= {n: (folder / n).read_bytes() for n in names}
    return files
