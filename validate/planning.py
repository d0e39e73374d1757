"""The planned strategy on the experiments: sampled-data runs at its controller period.

The planner (derivation/planner.py) is generated for one sample period, so the
planned strategy runs only as the firmware would: the plant integrated at the model's
dt, the controller every period with its torque held (zero-order hold), through the
generated ``ehb_pl_sampled``.  It is scored as the causal bound scores the others: max
|e1| after the transient on the experiment's reference and on its continuation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from ehbfta.base.errors import UserError
from ehbfta.base.names import PLANNED, TRANSIENT_S
from ehbfta.codegen.binding import Library
from ehbfta.codegen.planner import spec_settings
from ehbfta.derivation.spec import Spec

from .experiments import Experiment
from .runner import parameter_vectors


@dataclass(frozen=True)
class PlannedScore:
    """max |e1| for t >= TRANSIENT_S on an experiment and on its continuation (rad; inf:
    the run blew up or lost the reference), the peak torque over both (N m) and the
    sample period (s)."""

    own: float
    continued: float
    peak_u: float
    period: float

    @property
    def both(self) -> float:
        """The larger of the two errors: what the causal bound is compared with."""
        return max(self.own, self.continued)


def unsteppable(spec: Spec, values: Mapping[str, float] | None = None) -> str | None:
    """Why the planner's period cannot step these gains' controller states, or None: each
    sample takes one explicit Euler step of δ̄_i (rate −δ̄_i/ε_i) and of ξ_i (rate
    −k_i ξ_i), stable only for T < 2 ε_i and T < 2 / k_i (necessary, not sufficient: the
    loop couples them)."""
    values = spec.values if values is None else values
    period, dt = spec_settings(spec).period, spec.values["dt"]
    if not math.isclose(round(period / dt) * dt, period, rel_tol=1e-9):
        return (f"planner.period = {period:g} s: the planned strategy's planner runs every "
                f"period; allowed a whole multiple of simulation.dt = {dt:g} s")
    for i in range(1, len(spec.plant.states) + 1):
        if values[f"k{i}"] * period >= 2:
            return (f"controller.k{i} = {values[f'k{i}']:g}: the planned strategy steps ξ{i} "
                    f"once per {period * 1e3:g} ms sample; allowed k{i} < 2 / T = "
                    f"{2 / period:g} /s")
        if i > 1 and values[f"eps{i}"] <= period / 2:
            return (f"controller.eps{i} = {values[f'eps{i}']:g}: the planned strategy steps "
                    f"its filter once per {period * 1e3:g} ms sample; allowed eps{i} > T / 2 "
                    f"= {period / 2:g} s")
    return None


def sampled(lib: Library, spec: Spec, experiment: Experiment, single: bool = False,
            values: Mapping[str, float] | None = None,
            plant_values: Mapping[str, float] | None = None,
            sensors: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 1)
            ) -> tuple[float, float]:
    """One run of the planned strategy from rest: (max |e1| after the transient, peak |u|);
    (inf, inf) when the state became non-finite or the run lost the reference (somewhere
    |e1| > twice the reference's range, as :attr:`~.runner.Result.lost`).  ``values``,
    ``plant_values``: as :func:`~.runner.parameter_vectors` takes them (the planner keeps
    the model's);
    ``sensors``: the angle quantum (rad), the speed and torque noise σ and the noise seed
    of the C's sampled loop (default: exact)."""
    reason = unsteppable(spec, values)
    if reason is not None:
        raise UserError(reason)
    dt, period = spec.values["dt"], spec_settings(spec).period
    every = round(period / dt)
    t = experiment.times(dt)
    y_r, yd_r = experiment.reference(t)
    p_c, p_p = parameter_vectors(spec, values, plant_values)
    summary, _, _ = lib.sampled(PLANNED, single, p_c, p_p, y_r, yd_r, dt,
                                np.array([every, *sensors], dtype=float),
                                int(np.searchsorted(t, TRANSIENT_S - dt / 2)))
    if summary[5] or summary[4] > 2 * np.ptp(y_r):
        return math.inf, math.inf
    return float(summary[0]), float(summary[2])


def score(lib: Library, spec: Spec, experiment: Experiment) -> PlannedScore:
    """The planned strategy on ``experiment`` and on its continuation."""
    assert experiment.continued is not None
    own, peak = sampled(lib, spec, experiment)
    continued, peak_c = sampled(lib, spec, replace(experiment, reference=experiment.continued))
    return PlannedScore(own, continued, max(peak, peak_c), spec_settings(spec).period)
