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

from ehbfta.base.names import TRANSIENT_S
from ehbfta.codegen.binding import SUMMARY, Library
from ehbfta.derivation.spec import Spec

from .experiments import Experiment
from .runner import parameter_vectors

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
    """Run the experiment on the nominal plant and every mismatched one with the nominal
    controller, all in one call of the generated sampled-data loop (controller at every
    step, no noise: the same run as ``simulate``)."""
    dt = spec.values["dt"]
    t = np.arange(round(experiment.duration / dt) + 1) * dt
    y, yd = experiment.reference(t)
    values = dict(spec.values)
    p_c, _ = parameter_vectors(spec, values)
    plants = [values, *mismatched_plants(values)]
    p_p = np.array([parameter_vectors(spec, values, p)[1] for p in plants])
    cfg = np.tile([1.0, 0.0, 0.0, 0.0, 1.0], (len(plants), 1))
    summary = lib.sampled_batch(strategy, False, np.tile(p_c, (len(plants), 1)), p_p, y, yd,
                                dt, cfg, round(TRANSIENT_S / dt))
    after, rms, max_all, status = (summary[:, SUMMARY.index(k)] for k in (
        "max_e1_after", "rms_e1", "max_e1", "status"))
    stable = (status == 0) & (max_all <= 2 * float(np.ptp(y)))  # not blown up, not lost
    nominal, rest = slice(0, 1), slice(1, None)
    return Robustness(experiment.name, strategy, len(plants) - 1,
                      int((~stable[rest]).sum()),
                      float(after[rest][stable[rest]].max())
                      if stable[rest].any() else math.inf,
                      float(rms[rest][stable[rest]].max()) if stable[rest].any() else math.inf,
                      float(after[nominal][0]) if stable[0] else math.inf)
