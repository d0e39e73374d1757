"""The paper's reported results (../shared/paper/equations.md) and the rules that judge them.

:data:`CLAIMS` holds each result as a :class:`Claim`: an error band for one strategy, a
reduction of the finite-time error range against the "*" one, or "faster" (Exp. 3), with
its primary window and the others the paper's words allow (keys of :data:`WINDOWS`).
:func:`judge` measures a claim on an experiment's runs and returns a :class:`Verdict`: a
band within a factor of 2 of the paper's, a reduction R >= X − 0.10 (or only R > 0: direction
only), a shorter finite-time settling time; a diverged run reproduces nothing, and the HIL
claims are marked as hardware and left out of :func:`count`.  report.md states these rules
in :data:`ehbfta.validate.report.CLAIMS_INTRO`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from ehbfta.base.names import AFTER_TRANSIENT_ASCII, PAPER_STRATEGIES, TRANSIENT_S
from ehbfta.codegen.binding import Library
from ehbfta.derivation.spec import Spec

from .experiments import EXPERIMENTS
from .metrics import window_band
from .runner import Result, run_each

Window = Callable[[np.ndarray, np.ndarray], np.ndarray]  # (t, y_r) -> samples in it

"""The two strategies the paper compares: its controller and the "*" one of Remark 4."""

REPRODUCED = "reproduced"
DIRECTION = "direction only"
NOT_REPRODUCED = "not reproduced"
DIVERGED = "not reproduced (run diverged)"
HARDWARE = "hardware, not checkable in simulation"


def _after(t0: float) -> Window:
    return lambda t, _y_r: t >= t0


def _near_zero(share: float) -> Window:
    """Exp. 2's "when the rotation angle of the load end is 0": y_r <= share of its peak."""
    return lambda t, y_r: (t >= TRANSIENT_S) & (y_r <= share * np.max(y_r))


WINDOWS: dict[str, tuple[str, Window]] = {
    "all": ("t >= 0", _after(0.0)),
    "after0.2": ("t >= 0.2 s", _after(0.2)),
    "after": (AFTER_TRANSIENT_ASCII, _after(TRANSIENT_S)),
    "near0_5": (f"{AFTER_TRANSIENT_ASCII} where y_r <= 5 % of its peak", _near_zero(0.05)),
    "near0": (f"{AFTER_TRANSIENT_ASCII} where y_r <= 10 % of its peak", _near_zero(0.10)),
    "near0_20": (f"{AFTER_TRANSIENT_ASCII} where y_r <= 20 % of its peak", _near_zero(0.20)),
}


@dataclass(frozen=True)
class Claim:
    """One reported result: a band for a strategy, a reduction, or "faster"."""

    experiment: str
    kind: str  # "band", "reduction", "faster"
    window: str  # key of WINDOWS: the primary window
    text: str  # the claim as the paper words it
    strategy: str = "finite_time"
    band: tuple[float, float] | None = None  # reported (min, max) error, rad
    reduction: float | None = None  # reported 1 − width_ft / width_star
    alternatives: tuple[str, ...] = ()  # other windows the paper's words allow
    hardware: bool = False  # measured on the paper's rig (Section 5)

    @property
    def key(self) -> str:
        """A short unique name: experiment, kind and (for bands) strategy."""
        return f"{self.experiment} {self.kind}" + (f" {self.strategy}" if self.kind == "band"
                                                   else "")

    @property
    def windows(self) -> tuple[str, ...]:
        return (self.window, *self.alternatives)


_EXP1 = ("all", "after0.2")
_EXP2 = ("near0_5", "near0_20")

CLAIMS = (
    Claim("exp1", "band", "after", "x1 error about −0.002 … 0.002 rad", band=(-0.002, 0.002),
          alternatives=_EXP1),
    Claim("exp1", "reduction", "after", "error \"roughly 2/3 smaller\" than *", reduction=2 / 3,
          alternatives=_EXP1),
    Claim("exp2", "band", "near0", "x1 error −0.018 … 0 rad near x1 = 0", band=(-0.018, 0.0),
          alternatives=_EXP2),
    Claim("exp2", "band", "near0", "* error −0.063 … 0.025 rad near x1 = 0", strategy="star",
          band=(-0.063, 0.025), alternatives=_EXP2),
    Claim("exp2", "reduction", "near0", "error range \"reduced by approximately 4/5\"",
          reduction=4 / 5, alternatives=_EXP2),
    Claim("exp3", "faster", "after", "finite-time \"better with a faster response\""),
    Claim("hil1", "band", "all", "x1 error 0 … 0.16 rad in 0-1 s", band=(0.0, 0.16),
          hardware=True),
    Claim("hil1", "band", "all", "* error 0 … 0.8 rad in 0-1 s", strategy="star",
          band=(0.0, 0.8), hardware=True),
    Claim("hil2", "band", "all", "x1 error −0.06 … 0.102 rad", band=(-0.06, 0.102),
          hardware=True),
    Claim("hil2", "band", "all", "* error −0.2 … 0.225 rad", strategy="star",
          band=(-0.2, 0.225), hardware=True),
    Claim("hil2", "reduction", "all", "error range \"about 3/5 smaller\"", reduction=3 / 5,
          hardware=True),
)
SIMULATION_CLAIMS = tuple(c for c in CLAIMS if not c.hardware)


def narrowest_band(experiment: str) -> float:
    """Width of the narrowest error band the paper reports for an experiment (inf if none)."""
    widths = [c.band[1] - c.band[0] for c in SIMULATION_CLAIMS
              if c.experiment == experiment and c.band]
    return min(widths, default=float("inf"))


@dataclass(frozen=True)
class Verdict:
    claim: Claim
    measured: str
    verdict: str
    value: float = float("nan")  # the judged number: max |e| ratio, R, or settling time ratio
    by_window: tuple[tuple[str, str, str], ...] = ()  # (window, measured, verdict)

    @property
    def reproduced(self) -> bool:
        return self.verdict == REPRODUCED


def _measure(claim: Claim, runs: Mapping[str, Result], window: str
             ) -> tuple[str, str, float]:
    mask = WINDOWS[window][1]
    if claim.kind == "band":
        r = runs[claim.strategy]
        lo, hi = window_band(r, mask(r.t, r.y_r))
        ratio = max(abs(lo), abs(hi)) / max(abs(v) for v in claim.band)
        verdict = REPRODUCED if 0.5 <= ratio <= 2 else NOT_REPRODUCED
        return f"{lo:+.4f} … {hi:+.4f} rad (max abs(e) {ratio:.3g}× the paper's)", verdict, ratio
    if claim.kind == "reduction":
        widths = {}
        for strategy in PAPER_STRATEGIES:
            r = runs[strategy]
            lo, hi = window_band(r, mask(r.t, r.y_r))
            widths[strategy] = hi - lo
        reduction = 1 - widths["finite_time"] / widths["star"]
        verdict = (REPRODUCED if reduction >= claim.reduction - 0.10 else
                   DIRECTION if reduction > 0 else NOT_REPRODUCED)
        return (f"R = {reduction:+.2f} (widths {widths['finite_time']:.4f} vs "
                f"{widths['star']:.4f} rad)", verdict, reduction)
    settle = {s: runs[s].metrics.settling for s in PAPER_STRATEGIES}
    verdict = REPRODUCED if settle["finite_time"] < settle["star"] else NOT_REPRODUCED
    return (f"2 % settling time after the steps: {settle['finite_time']:.3g} s vs "
            f"{settle['star']:.3g} s", verdict, settle["finite_time"] / settle["star"])


def judge(claim: Claim, runs: Mapping[str, Result | None]) -> Verdict:
    """Apply the module's rules to one claim; ``runs`` maps strategy -> result (None: blew up)."""
    if claim.hardware:
        return Verdict(claim, "—", HARDWARE)
    needed = (claim.strategy,) if claim.kind == "band" else PAPER_STRATEGIES
    bad = [s for s in needed if runs.get(s) is None or runs[s].lost]
    if bad:
        return Verdict(claim, f"{', '.join(bad)} run diverged", DIVERGED)
    measured, verdict, value = _measure(claim, runs, claim.window)
    others = tuple((w, *_measure(claim, runs, w)[:2]) for w in claim.alternatives)
    return Verdict(claim, measured, verdict, value, others)


def count(verdicts: list[Verdict]) -> int:
    """How many simulation claims reproduce."""
    return sum(v.reproduced for v in verdicts if not v.claim.hardware)


STEP_FACTORS = (0.5, 0.25)
"""The claims are judged again at these fractions (1/n) of the model's dt: a verdict the step
changes is not a finding about the controller."""


def claims_at(lib: Library, spec: Spec, factor: float) -> dict[str, str]:
    """Verdict of every simulation claim at dt · factor (claim key -> verdict), measured on
    the model's own sample grid (every 1/factor-th step)."""
    dt, stride = spec.values["dt"] * factor, round(1 / factor)
    out = {}
    for exp in EXPERIMENTS:
        runs = run_each(lib, spec, exp, PAPER_STRATEGIES, dt=dt, stride=stride)
        out |= {c.key: judge(c, runs).verdict for c in SIMULATION_CLAIMS
                if c.experiment == exp.name}
    return out
