"""The search space of the gain search: which constants, their bounds, their coordinates.

Every design constant of the model file is searched (k_i, l_i, s_i, r, c_i, γ,
λ_m, ε_i).  r is kept at 1/2 or above: near χ = 0 the power term s|χ|^r turns a
rounding difference ε into s ε^r, and below r = 1/2 the closed loop amplifies that
until two correct implementations of the same controller part by O(1) over a run
(seen at r = 0.15, s = 20: the C and the sympy reference 0.48 apart, each state in
units of its peak): such gains give results no independent check can confirm.

Coordinates are logarithms (r is searched linearly), with one
change: l_i is searched as q_i = l_i / (2 k_i), so that every point satisfies
2k_i > l_i (σ > 0 in eq. 56), the condition the model file enforces.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

BOUNDS: dict[str, tuple[float, float]] = {
    "k": (0.1, 500.0),
    "q": (1e-5, 0.9),  # l_i / (2 k_i)
    "s": (1e-3, 500.0),
    "r": (0.5, 0.9),  # below 1/2 the loop amplifies rounding (see the docstring)
    "c": (1e-4, 1.0),
    "gamma": (1e-2, 100.0),
    "lambda": (1e-3, 100.0),
    "eps": (1e-4, 0.5),
}
"""Bounds by kind; ε_i is further kept >= ``EPS_STEPS`` · dt (see :func:`space`)."""

EPS_STEPS = 20.0
LINEAR = {"r"}


def _kind(name: str) -> str:
    return re.sub(r"\d+$", "", name)


@dataclass(frozen=True)
class Space:
    """Coordinates <-> model values for the named constants."""

    names: tuple[str, ...]  # model constants, in the spec's parameter order
    lower: np.ndarray  # coordinate bounds
    upper: np.ndarray

    def _coordinate(self, name: str) -> str:
        return "q" + name[1:] if _kind(name) == "l" else name

    def encode(self, values: dict[str, float]) -> np.ndarray:
        """Coordinates of a model's constants (clipped into the bounds)."""
        out = []
        for name in self.names:
            v = values[name] / (2 * values["k" + name[1:]]) if _kind(name) == "l" else values[name]
            out.append(v if _kind(name) in LINEAR else math.log(v))
        return np.clip(np.array(out), self.lower, self.upper)

    def decode(self, z: np.ndarray) -> dict[str, float]:
        """The constants at coordinates z."""
        raw = {n: float(v if _kind(n) in LINEAR else math.exp(v))
               for n, v in zip(self.names, np.clip(z, self.lower, self.upper), strict=True)}
        return {n: raw[n] * 2 * raw["k" + n[1:]] if _kind(n) == "l" else raw[n]
                for n in self.names}


def space(names: tuple[str, ...], dt: float) -> Space:
    """The search space over ``names`` (the model's gain names) for a simulation step dt."""
    lower, upper = [], []
    for name in names:
        kind = "q" if _kind(name) == "l" else _kind(name)
        lo, hi = BOUNDS[kind]
        if kind == "eps":
            lo = max(lo, EPS_STEPS * dt)
        lower.append(lo if kind in LINEAR else math.log(lo))
        upper.append(hi if kind in LINEAR else math.log(hi))
    return Space(names, np.array(lower), np.array(upper))
