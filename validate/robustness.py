"""Robustness to plant mismatch (the paper's Remark 3): the controller's model fixed,
the true plant's J_l, J_m, C_l, C_m, h and α each off by up to ±20 %.

The plants are every corner of the ±20 % box (2^6 = 64) and a seeded uniform
sample inside it; each runs the experiment from rest with the controller's
nominal parameters.  A plant is unstable when its run blows up or loses the
reference (:attr:`~.runner.Result.lost`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from ehbfta.codegen.binding import Library
from ehbfta.derivation.spec import Spec

from .experiments import Experiment
from .runner import SimulationError, run

MISMATCHED = ("J_l", "J_m", "C_l", "C_m", "h", "alpha")
MISMATCH = 0.2
RANDOM_SAMPLES = 16
SEED = 0


def mismatched_plants(values: dict[str, float], seed: int = SEED,
                      samples: int = RANDOM_SAMPLES) -> list[dict[str, float]]:
    """Plant values at every ±20 % corner of MISMATCHED, then a seeded random sample."""
    names = [n for n in MISMATCHED if n in values]
    plants = [values | {n: values[n] * (1 + MISMATCH * s) for n, s in zip(names, signs,
                                                                           strict=True)}
              for signs in itertools.product((-1, 1), repeat=len(names))]
    rng = np.random.default_rng(seed)
    plants += [values | {n: values[n] * rng.uniform(1 - MISMATCH, 1 + MISMATCH) for n in names}
               for _ in range(samples)]
    return plants


@dataclass(frozen=True)
class Robustness:
    experiment: str
    strategy: str
    plants: int
    unstable: int
    worst_max_e1: float  # max |e1| for t >= 0.5 s, worst over the stable plants
    worst_rms_e1: float
    nominal_max_e1: float

    @property
    def ok(self) -> bool:
        return self.unstable == 0


def robustness(lib: Library, spec: Spec, experiment: Experiment, strategy: str) -> Robustness:
    """Run the experiment on every mismatched plant with the nominal controller."""
    def bound(values: dict[str, float] | None) -> tuple[float, float]:
        try:
            r = run(lib, spec, experiment, strategy, plant_values=values)
        except SimulationError:
            return math.inf, math.inf
        if r.lost:
            return math.inf, math.inf
        return (float(np.abs(r.e1[r.t >= 0.5]).max()), float(np.sqrt(np.mean(r.e1 ** 2))))

    results = [bound(p) for p in mismatched_plants(dict(spec.values))]
    stable = [b for b in results if math.isfinite(b[0])]
    return Robustness(experiment.name, strategy, len(results), len(results) - len(stable),
                      max((b[0] for b in stable), default=math.inf),
                      max((b[1] for b in stable), default=math.inf), bound(None)[0])
