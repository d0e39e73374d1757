"""The paper's experiments: reference trajectories y_r(t), ẏ_r(t) and what was reported.

Section 4 (simulation, Figures 6-8) and Section 5 (hardware in the loop,
Figures 10-11).  The HIL runs are simulated here on the model, with the one
difference the paper describes about its rig: the load angle is not measured
but computed from the motor angle through the gear ratio (``geared_sensing``).
Their lengths are not given; 5 s, as the simulations, is used.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Signal = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def ramp(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slope 1 rad/s, held at 1 rad after 1 s (Exp. 1, eq. 61; HIL 1)."""
    return np.minimum(t, 1.0), np.where(t < 1.0, 1.0, 0.0)


def abs_sine(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|2 sin 2.5t| (Exp. 2, eq. 62; HIL 2); ẏ_r is the one-sided derivative at the corners."""
    s = np.sin(2.5 * t)
    return np.abs(2 * s), 5 * np.cos(2.5 * t) * np.where(s >= 0, 1.0, -1.0)


def step_train(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """0 / 0.2 / 0.1 rad for 0.5 s each, period 1.5 s (Exp. 3); ẏ_r = 0 between the steps."""
    phase = np.mod(t, 1.5)
    return np.where(phase < 0.5, 0.0, np.where(phase < 1.0, 0.2, 0.1)), np.zeros_like(t)


@dataclass(frozen=True)
class Experiment:
    """One reference trajectory and how the paper ran it."""

    name: str
    title: str
    figure: str
    reference: Signal
    duration: float
    geared_sensing: bool = False

    def samples(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t_k = k dt for k = 0..N, and y_r, ẏ_r at t_0..t_{N-1} (what the controller sees)."""
        n = round(self.duration / dt)
        t = np.arange(n + 1) * dt
        y, yd = self.reference(t[:-1])
        return t, y, yd


EXPERIMENTS = (
    Experiment("exp1", "Exp. 1: ramp to 1 rad in 1 s, held", "6", ramp, 5.0),
    Experiment("exp2", "Exp. 2: |2 sin 2.5t|", "7", abs_sine, 5.0),
    Experiment("exp3", "Exp. 3: steps 0 / 0.2 / 0.1 rad, period 1.5 s", "8", step_train, 5.0),
    Experiment("hil1", "HIL 1: ramp to 1 rad in 1 s (load angle via gear ratio)", "10", ramp,
               5.0, geared_sensing=True),
    Experiment("hil2", "HIL 2: |2 sin 2.5t| (load angle via gear ratio)", "11", abs_sine, 5.0,
               geared_sensing=True),
)
BY_NAME = {e.name: e for e in EXPERIMENTS}
