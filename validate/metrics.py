"""Per-run metrics: error bands, RMS, torque, settling after every reference corner."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ehbfta.base.names import TRANSIENT_S

if TYPE_CHECKING:
    from .runner import Result

SETTLE_SHARE = 0.02
"""Settling band: ±2 % of the reference's range (the usual 2 % settling time)."""


@dataclass(frozen=True)
class Metrics:
    """What the report tabulates for one run (angles in rad, torques in N m)."""

    e1_min: float  # band of the x1 error after the transient
    e1_max: float
    e1_peak: float  # max |e1| over the whole run
    e1_rms: float
    e2_peak: float  # max |x2 − ẏ_r| after the transient, rad/s
    e2_rms: float
    u_peak: float
    u_rms: float
    effort: float  # ∫ u² dt, N² m² s
    saturated: float  # share of the samples with |u| >= u_max
    settling: float  # max over reference corners of the time to stay within the 2 % band

    @property
    def band(self) -> float:
        """Width of the error band after the transient."""
        return self.e1_max - self.e1_min

    @property
    def max_after(self) -> float:
        """Largest |e1| after the transient (what the physical benchmark minimises)."""
        return max(-self.e1_min, self.e1_max)


def corners(t: np.ndarray, y_r: np.ndarray, yd_r: np.ndarray) -> np.ndarray:
    """Times where y_r or ẏ_r jumps (steps and corners of the reference), and t = 0."""
    dt = t[1] - t[0]
    jump_y = np.abs(np.diff(y_r)) > 10 * dt * (np.abs(yd_r[:-1]) + 1)
    jump_yd = np.abs(np.diff(yd_r)) > 0.5 * (np.max(np.abs(yd_r)) or 1)
    return np.concatenate([[0.0], t[1:][jump_y | jump_yd]])


def settling_time(t: np.ndarray, e: np.ndarray, starts: np.ndarray, band: float) -> float:
    """Worst time from a corner until |e| stays within ±band up to the next corner."""
    worst = 0.0
    # a corner at the last sample (Exp. 3 at 5 s: 5.0 mod 1.5 = 0.5) only closes the window
    # before it: the controller never saw the reference after it
    edges = [*starts] if starts[-1] >= t[-1] else [*starts, t[-1] + (t[1] - t[0])]
    for start, end in itertools.pairwise(edges):
        window = (t >= start) & (t < end)
        outside = np.flatnonzero(np.abs(e[window]) > band)
        if outside.size == 0:
            continue
        if outside[-1] == window.sum() - 1:
            return float("inf")
        worst = max(worst, float(t[window][outside[-1] + 1] - start))
    return worst


def tail_error(r: Result, share: float = 0.2) -> float:
    """Largest |e1| over the last ``share`` of each stretch between reference corners:
    how far from settled a run is where :func:`settling_time` says ∞."""
    edges = [*corners(r.t, r.y_r, r.yd_r), r.t[-1]]
    worst = 0.0
    for start, end in itertools.pairwise(edges):
        window = (r.t >= end - share * (end - start)) & (r.t < end)
        if window.any():
            worst = max(worst, float(np.abs(r.e1[window]).max()))
    return worst


def metrics(r: Result) -> Metrics:
    e1, after = r.e1, r.t >= TRANSIENT_S
    e2 = r.x[:, 1] - r.yd_r
    return Metrics(
        e1_min=float(e1[after].min()), e1_max=float(e1[after].max()),
        e1_peak=float(np.abs(e1).max()), e1_rms=float(np.sqrt(np.mean(e1 ** 2))),
        e2_peak=float(np.abs(e2[after]).max()), e2_rms=float(np.sqrt(np.mean(e2 ** 2))),
        u_peak=float(np.abs(r.u).max()), u_rms=float(np.sqrt(np.mean(r.u ** 2))),
        effort=float(np.sum(r.u ** 2) * r.dt),
        saturated=float(np.mean(np.abs(r.u) >= r.u_max)),
        settling=settling_time(r.t, e1, corners(r.t, r.y_r, r.yd_r),
                               SETTLE_SHARE * float(np.ptp(r.y_r))),
    )


def window_band(r: Result, mask: np.ndarray) -> tuple[float, float]:
    """(min, max) of the x1 error over the samples in ``mask``."""
    return float(r.e1[mask].min()), float(r.e1[mask].max())
