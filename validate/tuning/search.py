"""The gain search of ``ehbfta tune``: CMA-ES over the design constants, on the true C.

Each candidate is simulated by the compiled generated controller at the model's
step (no surrogate), on a Dask cluster (a LocalCluster of ``workers`` processes, or a
running scheduler's, as ``ehbfta sweep`` uses): each generation's candidates are one
task each, and every worker builds the model's C once, in a private folder of its own
machine; the objective is one of :mod:`.objectives`.  CMA-ES (the ``cma`` package,
seeded) is used because the objectives are non-smooth (maxima over windows, claim
counts, sign terms) and the dimension is small (21 constants); the search starts at the
model's gains.
The same seed, model and budget give the same result.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ehbfta.base.progress import Say, counter
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec
from ehbfta.validate.experiments import experiments_of
from ehbfta.validate.montecarlo import dask_client, model_text, worker_library, worker_model

from . import objectives
from .space import Space, space


@dataclass(frozen=True)
class Setup:
    """What the search optimises and with which budget."""

    objective: str = "tracking"
    strategy: str = "saturated"  # tracking: the strategy tuned
    evaluations: int = 400
    seed: int = 1
    sigma0: float = 0.5  # initial step in log coordinates (a factor e^0.5 = 1.6)
    workers: int = 2  # of a LocalCluster (without a scheduler)
    scheduler: str | None = None  # a running Dask scheduler's address, or None
    benchmarks: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    plants: tuple[Mapping[str, float], ...] = ()  # robust: mismatched plants (true/nominal)
    sensors: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 1)  # robust: quantum, noise


@dataclass(frozen=True)
class SearchResult:
    values: dict[str, float]  # every model value, the tuned constants included
    start: objectives.Score
    best: objectives.Score
    evaluations: int
    seconds: float
    history: list[float]  # best score after each generation


SHARES = 8
"""Tasks per worker a generation is split into (see ``search``)."""


def _evaluate(model_text: str, builds: str, setup: Setup, values: dict[str, float]
              ) -> objectives.Score:
    spec, lib = worker_library(model_text, builds)
    if setup.objective == "claims":
        return objectives.claims(lib, spec, values)
    if setup.objective == "robust":
        return objectives.robust(lib, spec, values, setup.benchmarks, setup.plants,
                                 setup.sensors)
    if setup.objective == "own":
        return objectives.own(lib, spec, values, setup.strategy, experiments_of(
            worker_model(model_text), bool(spec.plant.gear_train)))
    return objectives.tracking(lib, spec, values, setup.strategy, setup.benchmarks,
                               continued=setup.objective == "causal")


def _evaluate_all(model_text: str, builds: str, setup: Setup,
                  candidates: list[dict[str, float]]) -> list[objectives.Score]:
    """One task: a share of a generation, in order."""
    return [_evaluate(model_text, builds, setup, values) for values in candidates]


def search_space(spec: Spec, gain_names: tuple[str, ...]) -> Space:
    """The space over the named gains the tuner varies: every one but δ, the width of the
    smooth power term, which is a design choice the model file keeps."""
    return space(tuple(p.name for p in spec.controller_params
                       if p.name in gain_names and p.name != "delta"), spec.values["dt"])


def search(spec: Spec, model: Model, gain_names: tuple[str, ...], setup: Setup, say: Say,
           client: object | None = None) -> SearchResult:
    """Minimise the objective from the model's gains; returns the best point found
    (``client``: a Dask client to use instead of the one ``setup`` names)."""
    import cma  # here, not at the top: a refused tune is one line without importing scipy

    begin = time.perf_counter()
    text = model_text(model)
    sp = search_space(spec, gain_names)
    base = dict(spec.values)
    x0 = sp.encode(base)
    es = cma.CMAEvolutionStrategy(x0, setup.sigma0, {
        "seed": setup.seed, "bounds": [sp.lower.tolist(), sp.upper.tolist()],
        "maxfevals": setup.evaluations, "verbose": -9, "CMA_stds": np.maximum(
            (sp.upper - sp.lower) / 8, 0.05) / setup.sigma0})
    history: list[float] = []
    with tempfile.TemporaryDirectory(prefix="ehbfta-tune-") as builds, \
            dask_client(setup.scheduler, setup.workers, client) as dask:
        shared = dask.scatter([text, setup], broadcast=True, hash=False)  # once, not per task
        workers = max(1, len(dask.scheduler_info()["workers"]))

        def evaluate(candidates: list[dict[str, float]]) -> list[objectives.Score]:
            """A generation in up to SHARES tasks per worker: few enough that scheduling
            costs little beside a fast objective, enough that a slow candidate does not
            hold its worker's whole share back."""
            from dask.distributed import as_completed

            tasks = min(SHARES * workers, len(candidates))
            shares = [candidates[k::tasks] for k in range(tasks)]
            futures = [dask.submit(_evaluate_all, shared[0], builds, shared[1], share,
                                   pure=False) for share in shares]
            done = {f.key: f.result() for f in as_completed(futures)}  # as the sweep waits
            scores: list[objectives.Score] = [None] * len(candidates)  # type: ignore[list-item]
            for k, f in enumerate(futures):
                scores[k::tasks] = done[f.key]
            return scores
        done = 1  # the start counts: the budget is every simulation the search runs
        step = counter(say, f"tune {setup.objective}",
                       -(-(setup.evaluations - 1) // es.popsize))
        start = None
        while start is None or (done < setup.evaluations and not es.stop()):
            # a generation that would overrun the budget is cut to it, and not told to
            # CMA-ES (it learns from whole generations only): the search ends with it;
            # the start is evaluated with the first generation (asking needs no score)
            zs = es.ask()[:setup.evaluations - done]
            scores = evaluate([base | sp.decode(z) for z in ([x0] if start is None else [])
                               + list(zs)])
            if start is None:
                start, scores = scores[0], scores[1:]
                best_z, best = x0, start
            done += len(zs)
            if len(zs) == es.popsize:
                es.tell(zs, [s.value if math.isfinite(s.value) else 1e9 for s in scores])
            for z, s in zip(zs, scores, strict=True):
                if s.value < best.value:
                    best_z, best = z, s
            history.append(best.value)
            step()
            say(f"tune: {done}/{setup.evaluations} evaluations, best score "
                f"{best.value:.4g} (claims reproduced {best.reproduced}, peak abs(u) "
                f"{best.peak_u:.3g} N m)" if setup.objective == "claims" else
                f"tune: {done}/{setup.evaluations} evaluations, best score "
                f"{best.value:.4g}")
    return SearchResult(values=base | sp.decode(best_z), start=start, best=best,
                  evaluations=done, seconds=time.perf_counter() - begin,
                  history=history)
