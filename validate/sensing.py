"""Output feedback against full-state feedback, as a brake unit would run them.

For a model with ``[sensors]``: every experiment with the controller sampled at
:data:`PERIOD` (zero-order hold; the plant at the model's dt), the default sweep's sensor
model (a 4096-count encoder on each angle, speed noise on each speed, torque noise on the
applied u), once with every state given to the controller (the speeds noisy, as the sweep
runs it) and once with only the measured states and the observer for the rest
(``*_of_sampled`` of the generated C).  Each of :data:`SEEDS` noise seeds runs both, so
the ratio compares the same noise; the table gives the medians and the worst ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ehbfta.base.names import AFTER_TRANSIENT, TRANSIENT_S
from ehbfta.codegen.binding import SUMMARY, Library
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec

from .experiments import Experiment
from .montecarlo import Sweep, load_sweep, sensor_config
from .output.recording import LABELS
from .runner import observer_vector, parameter_vectors

PERIOD = 1e-3
"""s: the controller's and the observer's sample period (1 kHz)."""
SEEDS = 5


@dataclass(frozen=True)
class OutputFeedback:
    """One experiment and strategy, full state against output feedback."""

    experiment: str
    strategy: str
    period: float  # s, the sample period actually run (a whole number of plant steps)
    full_state: float  # max |e1| for t >= TRANSIENT_S, median over the seeds
    output_feedback: float  # the same with the observer
    worst_ratio: float  # max over the seeds both loops keep of output feedback / full state
    lost: tuple[int, int]  # seeds whose run blew up or lost the reference: full state, OF


def compare(lib: Library, spec: Spec, experiment: Experiment, strategy: str, sweep: Sweep
            ) -> OutputFeedback:
    """Both loops on the nominal plant, :data:`SEEDS` seeds each, the sensor model of
    ``sweep`` (the default plan's: :func:`~.montecarlo.load_sweep` of None)."""
    dt = spec.values["dt"]
    every = max(1, round(PERIOD / dt))
    t = experiment.times(dt)
    y, yd = experiment.reference(t)
    p_c, p_p = parameter_vectors(spec)
    cfg = np.array([sensor_config(sweep, every, seed) for seed in range(1, SEEDS + 1)])
    window = round(TRANSIENT_S / dt)
    rows = (np.tile(p_c, (SEEDS, 1)), np.tile(p_p, (SEEDS, 1)))
    full = lib.sampled_batch(strategy, False, *rows, y, yd, dt, cfg, window)
    of = lib.sampled_batch(strategy, False, *rows, y, yd, dt, cfg, window,
                           p_o=np.tile(observer_vector(spec), (SEEDS, 1)))
    after, status, worst = (SUMMARY.index(k) for k in ("max_e1_after", "status", "max_e1"))
    span = float(np.ptp(y)) or 1.0
    lost = [(r[:, status] != 0) | (r[:, worst] > 2 * span) for r in (full, of)]
    kept = ~lost[0]
    ratios = of[kept, after] / full[kept, after]
    worst_ratio = (math.inf if lost[1][kept].any() else float(np.max(ratios))) if kept.any() \
        else math.nan
    return OutputFeedback(experiment.name, strategy, every * dt,
                          float(np.median(full[:, after])), float(np.median(of[:, after])),
                          worst_ratio, (int(lost[0].sum()), int(lost[1].sum())))


def section(lib: Library, spec: Spec, model: Model, experiments: list[Experiment],
            strategies: tuple[str, ...]) -> list[str]:
    """The report's lines for a model with [sensors] (none without): every experiment and
    strategy compared, under the default sweep plan's sensor model."""
    if spec.observer is None:
        return []
    sweep = load_sweep(None, model)
    return lines(spec, [compare(lib, spec, e, s, sweep) for e in experiments
                        for s in strategies], sweep)


def lines(spec: Spec, rows: list[OutputFeedback], sweep: Sweep) -> list[str]:
    """The report's table, after a sentence saying what ran."""
    o = spec.observer
    assert o is not None
    sensors = ", ".join(spec.plant.states[i].name for i in o.measured)
    period = rows[0].period if rows else PERIOD
    head = [f"The controller every {period * 1e3:g} ms with zero-order hold on the sensors "
            f"{sensors} and the observer (bandwidth {o.bandwidth:g} rad/s) for the rest, "
            f"against the same controller given every state; the default sweep's sensor "
            f"model ({sweep.encoder_counts}-count encoder, speed noise σ = "
            f"{sweep.speed_noise:g}, torque noise σ = {sweep.torque_noise:g}), {SEEDS} noise "
            "seeds, the nominal plant.  max abs(e1), " + AFTER_TRANSIENT + ", median over "
            "the seeds; the ratio is the worst seed's.", "",
            "| experiment | strategy | full state | output feedback | ratio (worst seed) | "
            "seeds lost (full state / output feedback) |", "|---|---|---|---|---|---|"]
    return head + [f"| {r.experiment} | {LABELS[r.strategy]} | {r.full_state:.4g} | "
                   f"{r.output_feedback:.4g} | "
                   f"{'—' if math.isnan(r.worst_ratio) else f'{r.worst_ratio:.3g}×'} | "
                   f"{r.lost[0]} / {r.lost[1]} |" for r in rows] + [
        "", "A seed is lost when its run blows up or leaves the reference by more than twice "
        "its span; the ratio is taken over the seeds the full-state loop keeps (—: none)."]
