"""The gain search of ``ehbfta tune``: CMA-ES over the design constants, on the true C.

Each candidate is simulated by the compiled generated controller at the model's
step (no surrogate), in worker processes; the objective is one of
:mod:`.objectives`.  CMA-ES (the ``cma`` package, seeded) is used because the
objectives are non-smooth (maxima over windows, claim counts, sign terms) and
the dimension is small (21 constants); the search starts at the model's gains.
The same seed, model and budget give the same result.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import cma
import numpy as np

from ehbfta.base import processes
from ehbfta.base.progress import Say, counter
from ehbfta.codegen.binding import Library
from ehbfta.derivation.model import load_model
from ehbfta.derivation.spec import Spec, spec_of
from ehbfta.validate.experiments import experiments_of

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
    workers: int = 2
    benchmarks: Mapping[str, tuple[float, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class SearchResult:
    values: dict[str, float]  # every model value, the tuned constants included
    start: objectives.Score
    best: objectives.Score
    evaluations: int
    seconds: float
    history: list[float]  # best score after each generation


_WORKER: dict = {}


def _init(model_path: str | None, library: str) -> None:
    model = load_model(model_path)
    spec = spec_of(model)
    _WORKER.update(spec=spec, lib=Library(library),
                   experiments=experiments_of(model, bool(spec.plant.gear_train)))


def _evaluate(setup: Setup, values: dict[str, float]) -> objectives.Score:
    spec, lib = _WORKER["spec"], _WORKER["lib"]
    if setup.objective == "claims":
        return objectives.claims(lib, spec, values)
    if setup.objective == "own":
        return objectives.own(lib, spec, values, setup.strategy, _WORKER["experiments"])
    return objectives.tracking(lib, spec, values, setup.strategy, setup.benchmarks,
                               continued=setup.objective == "causal")


def search_space(spec: Spec, gain_names: tuple[str, ...]) -> Space:
    """The space over the named gains the tuner varies: every one but δ, the width of the
    smooth power term, which is a design choice the model file keeps."""
    return space(tuple(p.name for p in spec.controller_params
                       if p.name in gain_names and p.name != "delta"), spec.values["dt"])


def search(spec: Spec, model_path: str | None, library: str, gain_names: tuple[str, ...],
           setup: Setup, say: Say) -> SearchResult:
    """Minimise the objective from the model's gains; returns the best point found."""
    begin = time.perf_counter()
    sp = search_space(spec, gain_names)
    base = dict(spec.values)
    x0 = sp.encode(base)
    es = cma.CMAEvolutionStrategy(x0, setup.sigma0, {
        "seed": setup.seed, "bounds": [sp.lower.tolist(), sp.upper.tolist()],
        "maxfevals": setup.evaluations, "verbose": -9, "CMA_stds": np.maximum(
            (sp.upper - sp.lower) / 8, 0.05) / setup.sigma0})
    history: list[float] = []
    with processes.pool(setup.workers, _init, (model_path, library)) as pool:
        evaluate = functools.partial(_evaluate, setup)
        start = pool.submit(evaluate, base | sp.decode(x0)).result()
        best_z, best = x0, start
        done = 1  # the start counts: the budget is every simulation the search runs
        step = counter(say, f"tune {setup.objective}",
                       -(-(setup.evaluations - 1) // es.popsize))
        while done < setup.evaluations and not es.stop():
            # a generation that would overrun the budget is cut to it, and not told to
            # CMA-ES (it learns from whole generations only): the search ends with it
            zs = es.ask()[:setup.evaluations - done]
            scores = list(pool.map(evaluate, [base | sp.decode(z) for z in zs]))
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
