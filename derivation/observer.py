"""The observer of the output-feedback controller: the unmeasured states from the sensors.

A model file's ``[sensors] measured`` lists the states a sensor gives (y = C x); the
observer estimates the rest.  The design is the observer with linear error dynamics by
output injection (Krener & Isidori, Systems & Control Letters 3, 1983; Bestle & Zeitz,
Int. J. Control 38, 1983).  It applies to a plant in *observer form*,

    ẋ = A x + φ(y, u) + E w,        y = C x,

linear with constant coefficients in the unmeasured states, every nonlinear term (the
nonsmooth elements, the input's limit) a function of measured states and u only, w the
declared disturbances (unknown to the observer).  The observer

    x̂' = A x̂ + φ(y, u) + L (y − C x̂)

has the error e = x − x̂ with ė = (A − L C) e + E w exactly, whatever the controller does:
the dead zone drops out of it because its input is measured.  L places the eigenvalues
of A − LC at −ω·(1, 1.25, 1.5, ...) in each block of A for the model's ``bandwidth`` ω
(Ackermann's formula, or scipy's ``place_poles`` for a block with several sensors; the
gains rounded to :data:`DIGITS` significant digits, so that the generated C does not
depend on the last bit of a library's arithmetic).

Sampled every T with y and u held (zero-order hold), the update is exact for the held
input: x̂_{k+1} = Φ x̂_k + Γ (φ(y_k, u_k) + L y_k), Φ = e^{(A−LC)T}, Γ = ∫₀ᵀ e^{(A−LC)s} ds
(``codegen/functions.py`` computes both once when the parameters change).

What is refused, in one line naming the branch or the term:
* a sensor set under which some state has no path to a sensor on a branch of the plant's
  elements (structural observability: no observer of any kind sees it there; the motor's
  encoder alone, inside the backlash gap);
* a plant not in observer form for these sensors (an element whose input is unmeasured,
  a term nonlinear in an unmeasured state);
* a pair (A, C) of rank < n (exact, at the model's values).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .plant import THETA_S, Plant, Segment, saturation
from .reading import ModelError

DIGITS = 12
"""Significant digits of the observer gains L (see the module docstring)."""
POLE_STEP = 0.25
"""The observer's poles: −ω (1 + POLE_STEP·k), k = 0..n−1 (distinct, so place_poles
can place them with any number of sensors)."""


@dataclass(frozen=True)
class Branch:
    """One combination of the elements' branches: its name, ẋ on it, where it holds."""

    name: str
    rates: tuple[sp.Expr, ...]  # disturbances left out
    condition: sp.Basic


def branches(plant: Plant) -> list[Branch]:
    """Every combination of the elements' branches (a dead zone: the pieces of its
    Piecewise; Coulomb friction: the two signs of its argument), disturbances set to 0."""
    choices = []
    for symbol, part in plant.parts.items():
        arg = part.argument
        if part.segments:  # a dead zone: lo < θ < hi for each of its pieces
            pieces = [(f"{symbol}: {_range(seg, arg)}",
                       seg.expr.xreplace({THETA_S: arg}),
                       sp.And(*[c for c in (arg > seg.lo if seg.lo.is_finite is not False
                                            else sp.true,
                                            arg < seg.hi if seg.hi.is_finite is not False
                                            else sp.true)]))
                      for seg in part.segments]
        elif symbol.name in plant.splits:  # Coulomb friction: level · sign(arg)
            pieces = [(f"{symbol}: {arg} > 0", part.true.xreplace({sp.sign(arg): 1}), arg > 0),
                      (f"{symbol}: {arg} < 0", part.true.xreplace({sp.sign(arg): -1}), arg < 0)]
        else:  # a declared disturbance: unknown, left out
            pieces = [("", sp.S.Zero, sp.true)]
        choices.append([(symbol, *piece) for piece in pieces])
    out = []
    for combo in itertools.product(*choices):
        values = {symbol: expr for symbol, _name, expr, _cond in combo}
        name = ", ".join(n for _s, n, _e, _c in combo if n) or "the plant (smooth)"
        out.append(Branch(name, tuple(r.xreplace(values) for r in plant.rates),
                          sp.And(*[c for *_, c in combo])))
    return out


def _range(seg: Segment, arg: sp.Expr) -> str:
    """lo < arg < hi as text, an infinite end left out."""
    lo = "" if seg.lo.is_finite is False else f"{seg.lo} < "
    hi = "" if seg.hi.is_finite is False else f" < {seg.hi}"
    return f"{lo}{arg}{hi}"


def unseen(plant: Plant, measured: tuple[str, ...], branch: Branch) -> list[str]:
    """The states with no path to a sensor on ``branch``: x_j reaches x_i when ẋ_i depends
    on x_j there (a necessary condition for observability, exact and symbolic: Lin,
    IEEE TAC 1974, in its dual form)."""
    reach = {s.name for s in plant.x if s.name in measured}
    grew = True
    while grew:
        grew = False
        for i, rate in enumerate(branch.rates):
            if plant.x[i].name not in reach:
                continue
            for s in rate.free_symbols & set(plant.x):
                if s.name not in reach and sp.diff(rate, s) != 0:
                    reach.add(s.name)
                    grew = True
    return [s.name for s in plant.x if s.name not in reach]


@dataclass(frozen=True)
class Observer:
    """The observer of one sensor set: ẋ = A x + φ(y, u) + E w, y = C x."""

    states: tuple[sp.Symbol, ...]  # the plant's x
    measured: tuple[int, ...]  # indices of the measured states (y = C x)
    A: sp.Matrix  # n × n, in the plant's parameters; the measured columns are 0
    C: sp.Matrix  # len(measured) × n
    E: sp.Matrix  # n × len(w): how the declared disturbances enter
    phi: tuple[sp.Expr, ...]  # φ(y, u): in the measured states, u and the parameters
    disturbances: tuple[sp.Symbol, ...]  # w, the declared disturbances' symbols
    bandwidth: float  # ω, rad/s (per the model's time unit)
    L: tuple[tuple[float, ...], ...]  # n × len(measured), rounded to DIGITS

    @property
    def L_matrix(self) -> sp.Matrix:
        """L as exact rationals (the rounded floats, exactly)."""
        return sp.Matrix([[sp.Rational(v) for v in row] for row in self.L])

    def error_matrix(self, values: Mapping[str, float]) -> sp.Matrix:
        """A − L C at the parameter ``values``, exactly (the floats as rationals)."""
        subs = {s: sp.Rational(values[s.name]) for s in self.A.free_symbols}
        return self.A.xreplace(subs) - self.L_matrix * self.C

    def output_map(self, y: tuple[sp.Expr, ...]) -> dict[sp.Symbol, sp.Expr]:
        """Each measured state -> its measurement in ``y``."""
        return {self.states[i]: y[k] for k, i in enumerate(self.measured)}


def plant_rates(plant: Plant) -> tuple[list[sp.Expr], tuple[sp.Symbol, ...]]:
    """ẋ as the model file writes it: every element as it is, each declared disturbance
    as its symbol w, the input clipped as the plant receives it; and the symbols w."""
    known = {s: p.true for s, p in plant.parts.items() if s.name in plant.splits}
    declared = {s: p.symbol for s, p in plant.parts.items() if s.name not in plant.splits}
    rates = [r.xreplace(known).xreplace(declared).xreplace({plant.u: saturation(plant.u)})
             for r in plant.rates]
    return rates, tuple(declared.values())


def design(plant: Plant, measured: tuple[str, ...], bandwidth: float,
           values: Mapping[str, float], field: str = "sensors.measured") -> Observer:
    """The observer for the states ``measured`` (names), or :class:`ModelError` in one
    line: a state no sensor sees on some branch, a plant not in observer form, or (A, C)
    of rank < n; ``values``: the model's parameters (for the rank and the gains)."""
    names = [s.name for s in plant.x]
    n = len(names)
    shown = "[" + ", ".join(f'"{m}"' for m in measured) + "]"
    for b in branches(plant):
        lost = unseen(plant, measured, b)
        if lost:
            where = "" if b.name == "the plant (smooth)" else f" on the branch {b.name}"
            raise ModelError(f"{field} = {shown}: {', '.join(lost)} cannot be observed"
                             f"{where}: no rate links {'them' if len(lost) > 1 else 'it'} "
                             f"to a measured state there (rank of the Lie-derivative map "
                             f"< {n}); allowed: sensors that see every state on every "
                             "branch")
    index = tuple(names.index(m) for m in measured)
    unmeasured = [plant.x[i] for i in range(n) if i not in index]
    for part in plant.parts.values():  # every element's input must be measured
        hidden = [s.name for s in unmeasured if s in part.argument.free_symbols]
        if hidden:
            raise ModelError(f"{field} = {shown}: the element input {part.argument} "
                             f"involves {', '.join(hidden)}, which is not measured; "
                             "allowed: sensors that give every nonsmooth element's input "
                             "(the observer form of Krener and Isidori)")
    rates, w = plant_rates(plant)
    moving = set(plant.x) | {plant.u} | set(w)
    A = sp.zeros(n, n)
    for i, rate in enumerate(rates):
        for s in unmeasured:
            coeff = sp.diff(rate, s)
            if coeff.free_symbols & moving:
                raise ModelError(f"{field} = {shown}: equations.{names[i]} is not linear in "
                                 f"{s.name} (d/d{s.name} = {coeff}), which is not measured; "
                                 "allowed: sensors under which the plant is linear in the "
                                 "unmeasured states (the observer form)")
            A[i, names.index(s.name)] = coeff
    # affine in the unmeasured states with constant slopes: the rest is the rate at z = 0
    phi = tuple(sp.sympify(r).xreplace(dict.fromkeys((*unmeasured, *w), 0)) for r in rates)
    C = sp.zeros(len(index), n)
    for k, i in enumerate(index):
        C[k, i] = 1
    E = sp.Matrix([[sp.diff(r, s) for s in w] for r in rates]) if w else sp.zeros(n, 0)
    An = A.xreplace({s: sp.Rational(values[s.name]) for s in A.free_symbols})
    rank = sp.Matrix.vstack(*[C * An**k for k in range(n)]).rank()
    if rank < n:
        raise ModelError(f"{field} = {shown}: (A, C) has rank {rank} < {n} at the model's "
                         "values; allowed: sensors that make the unmeasured states "
                         "observable")
    gains = _place(np.array(An, dtype=float), np.array(C, dtype=float), bandwidth)
    return Observer(plant.x, index, A, C, E, phi, w, bandwidth, gains)


def _place(A: np.ndarray, C: np.ndarray, bandwidth: float) -> tuple[tuple[float, ...], ...]:
    """L with the eigenvalues of A − LC at −ω(1 + POLE_STEP k), k = 0, 1, ... within each
    block of A (its connected states, with their sensors: the gear train's load and motor
    each get their own, and L no cross-coupling), rounded to DIGITS.  A block with one
    sensor takes Ackermann's formula; one with more, scipy's place_poles
    (Kautz–Nichols–Van Dooren)."""
    n = A.shape[0]
    linked = (A != 0) | (A.T != 0)
    L, seen = np.zeros((n, C.shape[0])), set()
    for start in range(n):
        if start in seen:
            continue
        block, todo = set(), [start]
        while todo:  # the connected component of start
            i = todo.pop()
            if i not in block:
                block.add(i)
                todo += [j for j in range(n) if linked[i, j]]
        seen |= block
        rows = sorted(block)
        cols = [k for k in range(C.shape[0]) if C[k, rows].any()]
        poles = -bandwidth * (1 + POLE_STEP * np.arange(len(rows)))
        a, c = A[np.ix_(rows, rows)], C[np.ix_(cols, rows)]
        L[np.ix_(rows, cols)] = _ackermann(a, c, poles) if len(cols) == 1 else _kautz(
            a, c, poles)
    return tuple(tuple(float(f"{v:.{DIGITS}g}") + 0.0 for v in row) for row in L)


def _ackermann(A: np.ndarray, C: np.ndarray, poles: np.ndarray) -> np.ndarray:
    """L = p(A) O⁻¹ e_m for one sensor: O = (C; CA; ...; CA^{m−1}), p the polynomial with
    the given roots (Ackermann's formula for the dual pair (Aᵀ, Cᵀ))."""
    m = A.shape[0]
    O = np.vstack([C @ np.linalg.matrix_power(A, k) for k in range(m)])
    coeffs = np.poly(poles)
    p = sum(c * np.linalg.matrix_power(A, m - k) for k, c in enumerate(coeffs))
    return p @ np.linalg.solve(O, np.eye(m)[:, [-1]])


def _kautz(A: np.ndarray, C: np.ndarray, poles: np.ndarray) -> np.ndarray:
    from scipy.signal import place_poles  # a slow import: only where a block needs it

    return place_poles(A.T, C.T, poles).gain_matrix.T
