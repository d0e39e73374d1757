"""The paper's simulation experiments: reference trajectories y_r(t), ẏ_r(t).

Section 4 (Figures 6-8), all three 5 s long.  Exp. 3's length: the set-up
paragraph says 15 s, the experiment's own description (Remark 4) says it
"ends after 5 s", as the other two do; 5 s is used.

The HIL experiments of Section 5 (Figures 10-11) ran on the paper's rig
(master cylinder, push rod): their claims are listed in :mod:`.paper` as
hardware results, not simulated here, because the Table 1 model is not a
model of that rig.

ẏ_r is the right derivative wherever the reference has a corner: the
controller samples ẏ_r at t_k and holds what follows over [t_k, t_k+1), so
the right derivative is the one its filters should start from.  At t = 0 the
abs. sine starts with ẏ_r(0) = +5 rad/s while the plant is at rest.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ehbfta.derivation.model import Model, ModelError, Reference

Signal = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def ramp(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Slope 1 rad/s, held at 1 rad after 1 s (Exp. 1, eq. 61)."""
    return np.minimum(t, 1.0), np.where(t < 1.0, 1.0, 0.0)


def abs_sine(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|2 sin 2.5t| (Exp. 2, eq. 62): 2 sin φ with φ = 2.5t mod π, so ẏ_r = 5 cos φ is
    the right derivative at the corners φ = 0 (+5 rad/s, also at t = 0)."""
    phase = np.mod(2.5 * t, np.pi)
    return 2 * np.sin(phase), 5 * np.cos(phase)


def ramp_continued(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exp. 1's ramp without its corner: slope 1 rad/s throughout."""
    return np.array(t, dtype=float), np.ones_like(t, dtype=float)


def sine(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2 sin 2.5t: Exp. 2's reference without its corners (below zero after t = 0.4π)."""
    return 2 * np.sin(2.5 * t), 5 * np.cos(2.5 * t)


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
    shape: str = ""  # the reference's shape (model files' names: ramp, abs_sine, steps, ...)
    continued: Signal | None = None  # the same without its first corner (the causal bound's)
    definition: str = ""  # a model file's: its entry as canonical JSON (the paper's: "")

    @property
    def key(self) -> str:
        """What names the reference in cache keys: the paper's name, or a model file's with
        the digest of its definition (two files may give one name different references)."""
        if not self.definition:
            return self.name
        return f"{self.name}-{hashlib.sha256(self.definition.encode()).hexdigest()[:16]}"

    def times(self, dt: float) -> np.ndarray:
        """t_k = k dt for k = 0..N (N dt = the duration)."""
        return np.arange(round(self.duration / dt) + 1) * dt

    def samples(self, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """t_k = k dt for k = 0..N, and y_r, ẏ_r at t_0..t_{N-1} (what the controller sees)."""
        t = self.times(dt)
        y, yd = self.reference(t[:-1])
        return t, y, yd


EXPERIMENTS = (
    Experiment("exp1", "Exp. 1: ramp to 1 rad in 1 s, held", "6", ramp, 5.0, "ramp",
               ramp_continued),
    Experiment("exp2", "Exp. 2: |2 sin 2.5t|", "7", abs_sine, 5.0, "abs_sine", sine),
    Experiment("exp3", "Exp. 3: steps 0 / 0.2 / 0.1 rad, period 1.5 s", "8", step_train, 5.0,
               "steps"),
)
BY_NAME = {e.name: e for e in EXPERIMENTS}
ALTERNATIVES: dict[str, Signal] = {e.name: e.continued for e in EXPERIMENTS if e.continued}
"""Experiment -> a reference that y_r(t), ẏ_r(t) cannot tell from the experiment's until
its first corner (1 s; 0.4π s), smooth after it: the second scenario of the causal bound
(:func:`ehbfta.validate.optimal.causal_bound`)."""
PAPER_EXP1 = Reference("exp1", "ramp", (("slope", 1.0), ("hold", 1.0)), 5.0)
"""Exp. 1 (eq. 61) as a model file writes it (what the firmware harness writes in C)."""
CONTINUED = {"ramp": "ramp_continued", "abs_sine": "sine"}
"""A model file's shape with a corner -> the shape that goes on smoothly past it."""


def signal(reference: Reference) -> Signal:
    """y_r(t), ẏ_r(t) of a model file's reference (shapes: :class:`~ehbfta.derivation.model.
    Reference`); ẏ_r is the right derivative at corners, as for the paper's."""
    f = dict(reference.fields)
    if reference.shape == "ramp":
        slope, hold = f["slope"], f["hold"]
        return lambda t: (slope * np.minimum(t, hold), np.where(t < hold, slope, 0.0))
    if reference.shape == "ramp_continued":
        slope = f["slope"]
        return lambda t: (slope * np.asarray(t, dtype=float), np.full_like(t, slope, float))
    if reference.shape in ("sine", "abs_sine"):
        a, w = f["amplitude"], f["frequency"]
        if reference.shape == "sine":
            return lambda t: (a * np.sin(w * t), a * w * np.cos(w * t))
        return lambda t: (abs(a) * np.sin(np.mod(w * t, np.pi)),
                          abs(a) * w * np.cos(np.mod(w * t, np.pi)))
    levels, hold = np.asarray(f["levels"], dtype=float), f["hold"]

    def steps(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        index = np.floor_divide(np.asarray(t, dtype=float), hold).astype(int) % len(levels)
        return levels[index], np.zeros_like(t, dtype=float)
    return steps


def experiments_of(model: Model, gear_train: bool) -> tuple[Experiment, ...]:
    """The experiments a model runs: its file's references, else (the paper's gear train
    only) the paper's three, :data:`EXPERIMENTS`."""
    if not model.experiments:
        if not gear_train:
            raise ModelError(f"{model.source}: no [experiments]; a plant other than the "
                             "paper's gear train needs its references (e.g. exp1 = { shape "
                             '= "ramp", slope = 1.0, hold = 1.0, duration = 5.0 })')
        return EXPERIMENTS
    return tuple(Experiment(r.name, f"{r.name}: {r.shape} "
                            + ", ".join(f"{k} = {v if isinstance(v, float) else list(v)}"
                                        for k, v in r.fields), "", signal(r), r.duration,
                            r.shape, _continued(r), json.dumps(
                                [r.shape, r.fields, r.duration], sort_keys=True))
                 for r in model.experiments)


def _continued(reference: Reference) -> Signal | None:
    """The reference without its first corner (a ramp's hold, |sin|'s fold), else None."""
    shape = CONTINUED.get(reference.shape)
    if shape is None:
        return None
    fields = tuple((k, abs(v) if k == "amplitude" else v)  # |a sin| continues as |a| sin
                   for k, v in reference.fields if k != "hold")
    return signal(Reference(reference.name, shape, fields, reference.duration))


def experiments_by_name(model: Model) -> dict[str, Experiment]:
    """:func:`experiments_of` by name, the gear train recognised by its equations."""
    from ehbfta.derivation.plant import build_plant, gear_train_kind

    gear_train = bool(gear_train_kind(build_plant(model.plant)))
    return {e.name: e for e in experiments_of(model, gear_train)}


def first_experiment(model: Model) -> tuple[Experiment, Reference]:
    """The model's first experiment, and its reference as a model file writes it (the
    gear train without ``[experiments]``: Exp. 1, :data:`PAPER_EXP1`)."""
    first = next(iter(experiments_by_name(model).values()))
    return first, model.experiments[0] if model.experiments else PAPER_EXP1
