"""``ehbfta sweep``: the Monte Carlo of :mod:`ehbfta.validate.montecarlo` on Dask, and its files."""

from __future__ import annotations

import json
import tempfile
import time
from importlib import resources
from pathlib import Path

from ehbfta.base.cache import code_digest
from ehbfta.base.progress import Say, counter
from ehbfta.derivation.model import Model
from ehbfta.validate import montecarlo
from ehbfta.validate.output.figures import sweep_figures
from ehbfta.validate.output.recording import write_cases

WORST = 3
"""How many of the worst runs are replayed into ``worst.rrd``."""


def default_plan() -> Path:
    return Path(str(resources.files("ehbfta.validate") / "sweeps" / "default.toml"))


def sweep_command(model: Model, sweep: montecarlo.Sweep, scheduler: str | None, workers: int | None,
                  say: Say) -> dict[str, str | bytes]:
    """Every file ``ehbfta sweep`` writes, by name."""
    start = time.perf_counter()
    where = scheduler or f"a local Dask cluster ({workers or 'all'} workers)"
    say(f"sweep: {sweep.runs} runs in {-(-sweep.runs // sweep.chunk)} chunks on {where}")
    step = counter(say, "sweep", -(-sweep.runs // sweep.chunk))
    builds = str(Path(tempfile.gettempdir()) / f"ehbfta-sweep-{code_digest()[:12]}")
    rows = montecarlo.run_sweep(model, sweep, builds, scheduler, workers, step)
    seconds = time.perf_counter() - start
    found = montecarlo.findings(rows, sweep)
    text = Path(model.source).read_text(encoding="utf-8")
    worst = sorted(rows, key=lambda r: (r["stable"], -r["max_e1_after"]))[:WORST]
    cases = [(f"run {r['run']}: {r['experiment']} {r['strategy']} {r['precision']} "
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
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        montecarlo.write_table(rows, folder / "sweep.parquet")
        write_cases(folder / "worst.rrd", cases, info, stride=10)
        names = ["sweep.parquet", "worst.rrd", *sweep_figures(rows, sweep.band, folder)]
        files |= {n: (folder / n).read_bytes() for n in names}
    return files
