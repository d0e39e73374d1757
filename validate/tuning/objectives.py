"""What the gain search minimises, evaluated on the true compiled controller.

* ``claims`` — the paper's conditions (the model's torque limit, none for the
  paper preset): first the number of the paper's simulation claims that do not
  reproduce by the rules of :mod:`ehbfta.validate.paper`, then the peak |u|
  they need.  Score = Σ over failing claims of (10 + 5 · shortfall), shortfall
  in [0, 1] (how far the claim is from its rule), + 0.1 · log10(peak |u|): a
  claim gained always outweighs any torque saved.
* ``tracking`` — a real actuator: the error after the transient, each
  experiment in units of its physical benchmark (the best open-loop
  trajectory with full preview under the same limit, :mod:`..optimal`):
  Σ_{Exp. 1, 2} max |e1|(t >= 0.5 s) / benchmark + 0.2 Σ_{Exp. 1-3} RMS e1 /
  benchmark RMS, for one strategy, + 10 Σ_{Exp. 1-3} (share of the samples at
  ±u_max).  The last term keeps the search away from gains that track by
  chattering between the limits (a limit cycle of the mesh that no drive's
  current loop follows and no motor stands for long): 10 % of the time at the
  limit costs as much as a bound one benchmark wide.
* ``causal`` — as ``tracking``, but Exp. 1 and 2 are each scored on two
  references, the experiment's and its smooth continuation past the first
  corner (:data:`..experiments.ALTERNATIVES`), by the larger bound, in units of
  the causal bound (the best any controller without preview can reach on both,
  :func:`..optimal.causal_bound`): gains that exploit one reference's corner at
  the other's expense gain nothing.

* ``own`` — any model (the only one for a plant other than the paper's gear train):
  the model file's own experiments, each error in units of its reference's range
  (span = max y_r − min y_r): Σ max |e1|(t >= 0.5 s) / span + 0.2 Σ RMS e1 / span,
  + 10 Σ (share of the samples at ±u_max) where there is a limit.

* ``robust`` — the planned strategy, sampled at its planner's period: Exp. 1 and 2
  each on both references in units of the causal bound (the larger error, as
  ``causal``), + for each the worst of a fixed draw of mismatched plants (the default
  sweep's first ones, ±20 %) in units of the nominal plant's error, every run on the
  default sweep's sensors (encoder quantum, speed and torque noise).  On the model the
  planned law is the plan whatever its gains, so the first term holds the planner to
  its numbers and the second is what the gains buy.

A run that blows up or loses the reference scores as the worst case.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from ehbfta.base.names import PAPER_STRATEGIES, TRANSIENT_S
from ehbfta.codegen.binding import Library
from ehbfta.derivation.spec import Spec

from .. import optimal, paper, planning
from ..experiments import ALTERNATIVES, BY_NAME, EXPERIMENTS, Experiment
from ..metrics import SETTLE_SHARE, tail_error
from ..runner import Result, run_each

CLAIM_WEIGHT = 10.0
RMS_WEIGHT = 0.2
SATURATION_WEIGHT = 10.0
LOST = 1e3  # score of a run that blew up or lost the reference, per experiment


@dataclass(frozen=True)
class Score:
    value: float  # what the search minimises
    reproduced: int  # simulation claims reproduced (claims objective)
    peak_u: float
    detail: dict[str, float]  # per-experiment numbers behind the score


def _runs(lib: Library, spec: Spec, values: Mapping[str, float], strategies: tuple[str, ...]
          ) -> dict[str, dict[str, Result | None]]:
    return {e.name: run_each(lib, spec, e, strategies, values=values) for e in EXPERIMENTS}


def own(lib: Library, spec: Spec, values: Mapping[str, float], strategy: str,
        experiments: tuple[Experiment, ...]) -> Score:
    """The ``own`` objective (see the module docstring)."""
    value, detail, peak = 0.0, {}, 0.0
    for e in experiments:
        r = run_each(lib, spec, e, (strategy,), values=values)[strategy]
        if r is None or r.lost:
            value += LOST
            detail[e.name] = math.inf
            continue
        span = max(float(np.ptp(r.y_r)), 1e-9)
        after = float(np.abs(r.e1[r.t >= TRANSIENT_S]).max())
        rms = float(np.sqrt(np.mean(r.e1 ** 2)))
        at_limit = float(np.mean(np.abs(r.u) >= r.u_max))
        value += after / span + RMS_WEIGHT * rms / span + SATURATION_WEIGHT * at_limit
        detail |= {f"{e.name} max|e1| / span": after / span, f"{e.name} RMS / span": rms / span,
                   f"{e.name} share of time at the limit": at_limit}
        peak = max(peak, float(np.abs(r.u).max()))
    return Score(value, 0, peak, detail)


def shortfall(verdict: paper.Verdict, runs: Mapping[str, Result | None]) -> float:
    """How far a failing claim is from its rule, in [0, 1] (0 when it reproduces)."""
    c, v = verdict.claim, verdict.value
    if verdict.reproduced:
        return 0.0
    if verdict.verdict == paper.DIVERGED:
        return 1.0
    if c.kind == "faster" and not math.isfinite(v):
        # a run that never settles: how far its error stays from the settling band
        r = runs["finite_time"]
        band = SETTLE_SHARE * float(np.ptp(r.y_r))
        return 0.5 + 0.5 * min(1.0, max(0.0, math.log10(tail_error(r) / band)) / 2)
    if not math.isfinite(v):
        return 1.0
    if c.kind == "band":
        return min(1.0, max(0.0, abs(math.log2(v)) - 1) / 4)
    if c.kind == "reduction":
        return min(1.0, max(0.0, c.reduction - 0.1 - v))
    return min(1.0, max(0.0, v - 1))


def claims(lib: Library, spec: Spec, values: Mapping[str, float]) -> Score:
    """The ``claims`` objective (see the module docstring)."""
    runs = _runs(lib, spec, values, PAPER_STRATEGIES)
    verdicts = [paper.judge(c, runs[c.experiment]) for c in paper.SIMULATION_CLAIMS]
    failing = [shortfall(v, runs[v.claim.experiment]) for v in verdicts if not v.reproduced]
    peaks = [float(np.abs(r.u).max()) for e in runs.values() for r in e.values() if r]
    peak = max(peaks) if len(peaks) == len(EXPERIMENTS) * len(PAPER_STRATEGIES) else math.inf
    value = sum(CLAIM_WEIGHT + 5 * f for f in failing) + 0.1 * math.log10(min(peak, 1e30))
    return Score(value, len(verdicts) - len(failing), peak,
                 {f"{v.claim.experiment} {v.claim.kind} {v.claim.strategy}": v.value
                  for v in verdicts})


def tracking(lib: Library, spec: Spec, values: Mapping[str, float], strategy: str,
             benchmarks: Mapping[str, tuple[float, float]], continued: bool = False) -> Score:
    """The ``tracking`` objective (``continued``: the ``causal`` one); ``benchmarks``:
    experiment -> (max |e1| of the benchmark or the causal bound, RMS e1)."""
    runs = _runs(lib, spec, values, (strategy,))
    others = {name: min(optimal.on_continuation(lib, spec, BY_NAME[name], strategy, values),
                        LOST) for name in ALTERNATIVES} if continued else {}
    value, detail, peak = 0.0, {}, 0.0
    for name, by_strategy in runs.items():
        r = by_strategy[strategy]
        best_max, best_rms = benchmarks[name]
        if r is None or r.lost:
            value += LOST
            detail[name] = math.inf
            continue
        after = r.t >= TRANSIENT_S
        rms = float(np.sqrt(np.mean(r.e1 ** 2)))
        if name in ("exp1", "exp2"):
            bound = float(np.abs(r.e1[after]).max())
            if name in others:
                bound = max(bound, others[name])
            ratio = bound / best_max
            value += ratio
            detail[f"{name} max|e1| / {'causal bound' if others else 'benchmark'}"] = ratio
        value += RMS_WEIGHT * rms / best_rms
        detail[f"{name} RMS / benchmark"] = rms / best_rms
        at_limit = float(np.mean(np.abs(r.u) >= r.u_max))
        value += SATURATION_WEIGHT * at_limit
        detail[f"{name} share of time at the limit"] = at_limit
        peak = max(peak, float(np.abs(r.u).max()))
    return Score(value, 0, peak, detail)


def robust(lib: Library, spec: Spec, values: Mapping[str, float],
           bounds: Mapping[str, tuple[float, float]],
           plants: tuple[Mapping[str, float], ...],
           sensors: tuple[float, float, float, int] = (0.0, 0.0, 0.0, 1)) -> Score:
    """The ``robust`` objective (see the module docstring); ``bounds``: experiment -> (the
    causal bound, unused); ``plants``: the mismatched plants, parameter -> true / nominal;
    ``sensors``: as :func:`..planning.sampled` takes them."""
    if planning.unsteppable(spec, values) is not None:  # a candidate 1 ms cannot step
        return Score(LOST * len(ALTERNATIVES), 0, math.inf, {})
    value, detail, peak = 0.0, {}, 0.0
    for name in ALTERNATIVES:
        exp = BY_NAME[name]
        own, p_own = planning.sampled(lib, spec, exp, values=values, sensors=sensors)
        other, p_other = planning.sampled(lib, spec, replace(exp, reference=exp.continued),
                                          values=values, sensors=sensors)
        worst = max((planning.sampled(lib, spec, exp, values=values, plant_values=dict(
            values) | {k: values[k] * f for k, f in factors.items()}, sensors=sensors)[0]
            for factors in plants), default=own)
        if not all(math.isfinite(v) for v in (own, other, worst)) or own == 0:
            value += LOST
            detail[name] = math.inf
            continue
        both = max(own, other) / bounds[name][0]
        value += both + worst / own
        detail |= {f"{name} on both / causal bound": both,
                   f"{name} worst mismatched / nominal": worst / own}
        peak = max(peak, p_own, p_other)
    return Score(value, 0, peak, detail)
