"""The paper's reported results (../shared/paper/equations.md) and the rules that judge them.

Rules, stated once and applied to every claim:

* **Band** (an error range the paper reports for one strategy): reproduced when
  the largest |error| we measure over the same window is within a factor of 2
  of the paper's (the paper's gains are unknown, so only the order of
  magnitude can be expected to carry over).
* **Reduction** (the finite-time strategy's error range is "X smaller" than the
  "*" strategy's): with R = 1 − width_ft / width_star measured over the same
  window, reproduced when R ≥ X − 0.10; "direction only" when 0 < R < X − 0.10;
  not reproduced when R ≤ 0.
* **Faster** (Exp. 3, qualitative): reproduced when the finite-time settling
  time is shorter than the "*" one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .metrics import TRANSIENT_S, metrics, window_band
from .runner import Result

Window = Callable[[Result], np.ndarray]


def after_transient(r: Result) -> np.ndarray:
    return r.t >= TRANSIENT_S


def near_zero(r: Result) -> np.ndarray:
    """Exp. 2's "when the rotation angle of the load end is 0": y_r <= 10 % of its peak."""
    return (r.t >= TRANSIENT_S) & (r.y_r <= 0.1 * np.max(r.y_r))


def first_second(r: Result) -> np.ndarray:
    return r.t <= 1.0


WINDOWS: dict[str, tuple[str, Window]] = {
    "after": (f"t >= {TRANSIENT_S} s", after_transient),
    "near0": (f"t >= {TRANSIENT_S} s where y_r <= 10 % of its peak", near_zero),
    "0-1s": ("0 <= t <= 1 s", first_second),
}


@dataclass(frozen=True)
class Claim:
    """One reported result: a band for a strategy, a reduction, or "faster"."""

    experiment: str
    kind: str  # "band", "reduction", "faster"
    window: str  # key of WINDOWS
    text: str  # the claim as the paper words it
    strategy: str = "finite_time"
    band: tuple[float, float] | None = None  # reported (min, max) error, rad
    reduction: float | None = None  # reported 1 − width_ft / width_star


CLAIMS = (
    Claim("exp1", "band", "after", "x1 error about −0.002 … 0.002 rad", band=(-0.002, 0.002)),
    Claim("exp1", "reduction", "after", "error \"roughly 2/3 smaller\" than *", reduction=2 / 3),
    Claim("exp2", "band", "near0", "x1 error −0.018 … 0 rad near x1 = 0", band=(-0.018, 0.0)),
    Claim("exp2", "band", "near0", "* error −0.063 … 0.025 rad near x1 = 0", strategy="star",
          band=(-0.063, 0.025)),
    Claim("exp2", "reduction", "near0", "error range \"reduced by approximately 4/5\"",
          reduction=4 / 5),
    Claim("exp3", "faster", "after", "finite-time \"better with a faster response\""),
    Claim("hil1", "band", "0-1s", "x1 error 0 … 0.16 rad in 0-1 s", band=(0.0, 0.16)),
    Claim("hil1", "band", "0-1s", "* error 0 … 0.8 rad in 0-1 s", strategy="star",
          band=(0.0, 0.8)),
    Claim("hil1", "reduction", "0-1s", "implied by the two bands: 1 − 0.16/0.8",
          reduction=0.8),
    Claim("hil2", "band", "after", "x1 error −0.06 … 0.102 rad", band=(-0.06, 0.102)),
    Claim("hil2", "band", "after", "* error −0.2 … 0.225 rad", strategy="star",
          band=(-0.2, 0.225)),
    Claim("hil2", "reduction", "after", "error range \"about 3/5 smaller\"", reduction=3 / 5),
)


def narrowest_band(experiment: str) -> float:
    """Width of the narrowest error band the paper reports for an experiment (inf if none)."""
    widths = [c.band[1] - c.band[0] for c in CLAIMS if c.experiment == experiment and c.band]
    return min(widths, default=float("inf"))


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    measured: str
    verdict: str  # "reproduced", "direction only", "not reproduced"


def judge(claim: Claim, runs: dict[str, Result]) -> Verdict:
    """Apply the module's rules to one claim; ``runs`` maps strategy -> result."""
    mask = WINDOWS[claim.window][1]
    if claim.kind == "band":
        lo, hi = window_band(runs[claim.strategy], mask(runs[claim.strategy]))
        ours, theirs = max(abs(lo), abs(hi)), max(abs(v) for v in claim.band)
        ratio = ours / theirs
        verdict = "reproduced" if 0.5 <= ratio <= 2 else "not reproduced"
        return Verdict(claim, f"{lo:+.4f} … {hi:+.4f} rad (max |e| {ratio:.2g}× the paper's)",
                       verdict)
    if claim.kind == "reduction":
        widths = {}
        for strategy in ("finite_time", "star"):
            lo, hi = window_band(runs[strategy], mask(runs[strategy]))
            widths[strategy] = hi - lo
        reduction = 1 - widths["finite_time"] / widths["star"]
        verdict = ("reproduced" if reduction >= claim.reduction - 0.10 else
                   "direction only" if reduction > 0 else "not reproduced")
        return Verdict(claim, f"R = {reduction:+.2f} (widths {widths['finite_time']:.4f} vs "
                              f"{widths['star']:.4f} rad)", verdict)
    settle = {s: metrics(runs[s]).settling for s in ("finite_time", "star")}
    verdict = "reproduced" if settle["finite_time"] < settle["star"] else "not reproduced"
    return Verdict(claim, f"2 % settling time after the steps: {settle['finite_time']:.3g} s "
                          f"vs {settle['star']:.3g} s", verdict)
