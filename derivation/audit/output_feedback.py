"""What the proof still gives when the controller runs on the observer's estimates.

Separation is not automatic for this loop: the controller is nonlinear, and with the
paper's sig^r it is not Lipschitz.  What is checked here (derivation/observer.py):

* **of-error** (exact): along the plant as the model file writes it, the estimation error
  e = x − x̂ obeys ė = (A − LC) e + E w, for every L and every parameter value, whatever
  u is: the elements drop out because their inputs are measured (observer form);
* **of-hurwitz** (exact at the model's values): A − LC is Hurwitz (Routh's array of its
  characteristic polynomial, in rationals), so |e(t)| <= κ e^{−ρt} |e(0)| + (κ/ρ)|E| sup|w|
  with ρ = min −Re λ(A − LC); sampled with y and u held, Φ = e^{(A−LC)T} has spectral
  radius e^{−ρT} < 1 at any period T (what the sample adds is y's change within it);
* **of-continuity** (structural): the law and the controller's rates are continuous in
  the plant states they read: no sign, Heaviside or Piecewise of them but sig^r (Hölder
  with exponent r: an estimation error ε moves u by O(ε^r), not O(ε)) and sat; with the
  smooth power term (δ > 0) they are Lipschitz;
* **of-theorem**: the output-feedback loop keeps the corrected Theorem 1's residual set,
  for initial estimation errors small enough: on a compact set of states
  V̇ <= −σ'V − β'V^p + b' + K_c ω(|e(t)|), ω the modulus of continuity, and e decays
  exponentially; the comparison lemma (Khalil, Nonlinear Systems, 3rd ed., Lemma 3.4)
  gives the bound with b' + K_c ω(κ|e(0)|e^{−ρt}), which tends to b'.  K_c is not
  computed here, so neither is how small |e(0)| must be (its basis says so).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp

from ..backstepping import Controller, sat
from ..observer import Observer, plant_rates
from ..plant import Plant
from .verdicts import AT_VALUES, EXACT, EXTERNAL, PROVED, REFUTED, VERIFIED, Item


def error_identity(plant: Plant, obs: Observer) -> Item:
    """ẋ − x̂' − (A − LC) e − E w = 0 at x̂ = x − e, y = C x, for symbolic L: the plant's
    rates as the model file writes them (elements as they are, the input clipped as the
    plant receives it), against the observer's A and φ."""
    n, m = obs.C.shape[1], obs.C.shape[0]
    L = sp.Matrix(n, m, lambda i, k: sp.Symbol(f"L{i + 1}_{k + 1}", real=True))
    e = sp.Matrix([sp.Symbol(f"e{i + 1}", real=True) for i in range(n)])
    x = sp.Matrix(plant.x)
    xdot = sp.Matrix(plant_rates(plant)[0])
    y, xh = obs.C * x, x - e
    observer = (obs.A * xh + sp.Matrix(obs.phi).xreplace(obs.output_map(tuple(y)))
                + L * (y - obs.C * xh))
    disturbed = obs.E * sp.Matrix(obs.disturbances) if obs.disturbances else sp.zeros(n, 1)
    residual = (xdot - observer - (obs.A - L * obs.C) * e - disturbed).applyfunc(
        lambda v: sp.simplify(sp.expand(v)))
    ok = residual == sp.zeros(n, 1)
    return Item("of-error", "output feedback, the observer", "the estimation error obeys "
                "ė = (A − LC) e + E w whatever u is", "sympy: the plant's rates as the model "
                "file writes them, minus the observer's at x̂ = x − e, minus (A − LC) e + E w, "
                "simplified (L symbolic)", VERIFIED if ok else REFUTED,
                {"residual": [str(v) for v in residual]}, basis=EXACT)


def routh(coefficients: list[sp.Rational]) -> list[sp.Rational]:
    """The first column of Routh's array of a polynomial (leading coefficient first):
    all positive iff every root lies in the open left half-plane (no zero pivots assumed;
    a zero pivot is returned as 0, which reads as not Hurwitz)."""
    rows = [list(coefficients[0::2]), list(coefficients[1::2])]
    while len(rows) < len(coefficients):
        a, b = rows[-2], rows[-1] + [sp.S.Zero]
        if b[0] == 0:
            return [r[0] for r in rows] + [sp.S.Zero]
        nxt = [(b[0] * a[j + 1] - a[0] * b[j + 1]) / b[0] if j + 1 < len(a) else sp.S.Zero
               for j in range(len(a) - 1)] or [sp.S.Zero]
        rows.append(nxt)
    return [r[0] for r in rows]


def error_hurwitz(obs: Observer, values: Mapping[str, float]) -> Item:
    """A − LC Hurwitz at the model's values: Routh's first column, exactly."""
    M = obs.error_matrix(values)
    lam = sp.Symbol("lambda")
    poly = sp.Poly(M.charpoly(lam).as_expr(), lam)
    column = routh(list(poly.all_coeffs()))
    ok = all(c > 0 for c in column)
    rate = float(-np.max(np.linalg.eigvals(np.array(M, dtype=float)).real))
    return Item("of-hurwitz", "output feedback, the observer", "A − LC is Hurwitz at the "
                "model's values: e → 0 exponentially", "Routh's array of det(λI − (A − LC)) "
                "in exact rationals (the gains L as the generated code holds them)",
                VERIFIED if ok else REFUTED,
                {"Routh first column (exact; shown rounded)": [f"{float(c):.6g}"
                                                               for c in column],
                 "decay rate ρ = min −Re λ (numerically)": rate,
                 "gains L": [list(row) for row in obs.L]},
                premises=("of-error",), basis=AT_VALUES)


def _breaks(expr: sp.Expr, moving: set[sp.Symbol], r: sp.Expr | None) -> list[str]:
    """The discontinuous atoms of ``expr`` in the symbols ``moving``: a sign, Heaviside or
    Piecewise whose argument involves them, except sig^r(a) = |a|^r sign(a) with r > 0
    (continuous: Hölder with exponent r; ``r`` is the design's exponent, 0 < r < 1) and
    the saturation sat(a) (continuous)."""
    if not expr.free_symbols & moving:
        return []
    if isinstance(expr, sp.Mul):
        powers = {f.base.args[0]: f for f in expr.args if isinstance(f, sp.Pow)
                  and isinstance(f.base, sp.Abs) and (f.exp == r or f.exp.is_positive)}
        paired = {}
        for f in expr.args:
            if isinstance(f, sp.sign):
                a = f.args[0]
                match = powers.get(a, powers.get(-a))
                if match is not None:
                    paired[f] = match
        rest = [f for f in expr.args if f not in paired and f not in paired.values()]
        return [b for f in rest for b in _breaks(f, moving, r)] + [
            b for f in paired for b in _breaks(f.args[0], moving, r)]
    if isinstance(expr, sp.Piecewise) and expr == sat(expr.args[0][0], expr.args[1][0]):
        return _breaks(expr.args[0][0], moving, r)
    if isinstance(expr, sp.sign | sp.Heaviside | sp.Piecewise):
        return [str(expr)]
    return [b for a in expr.args for b in _breaks(a, moving, r)]


def control_continuity(ctrl: Controller) -> Item:
    """u, the virtual controls and the controller's rates are continuous in the plant
    states they read (so an estimation error ε moves them by a modulus ω(ε) → 0 on
    compact sets): every discontinuous atom is refused unless it is sig^r or sat; the
    modulus is ε^r with sig^r (Hölder), Lipschitz with ψ_δ."""
    moving = set(ctrl.system.x) | set(ctrl.virtual.values()) | {ctrl.system.u}
    exprs = [*ctrl.laws.values(), *ctrl.rates.values()] + (
        [ctrl.applied] if ctrl.saturation else [])
    exprs = [sp.sympify(e) for e in exprs]
    found = sorted({b for e in exprs for b in _breaks(e, moving, ctrl.gains.get("r"))})
    powers = any(a.free_symbols & moving for e in exprs for a in e.atoms(sp.sign))
    modulus = ("Hölder with exponent r (sig^r: |sig^r(a) − sig^r(b)| <= 2^(1−r) |a − b|^r)"
               if powers else "Lipschitz (smooth in the states: no sig^r)")
    return Item("of-continuity", "output feedback, the cascade", "the control law and the "
                "controller's rates are continuous in the plant states they read",
                "structural, on the derived expressions: no sign, Heaviside or Piecewise of "
                "a plant state or a virtual control except sig^r and sat",
                REFUTED if found else VERIFIED,
                {"discontinuous terms": found, "modulus of continuity": modulus},
                premises=("psi-slope",) if ctrl.delta is not None else (), basis=PROVED)


def theorem(theorem_id: str, disturbed: bool = False) -> Item:
    """The output-feedback loop keeps the corrected theorem's ultimate bound, for small
    enough initial estimation errors (module docstring); with declared disturbances in the
    error dynamics (E ≠ 0) e tends to a ball instead of 0, and the set grows with it."""
    claim = ("with the controller on (y, x̂), the corrected Theorem 1's residual set "
             + ("enlarged by K_c ω(κ |E| sup|w| / ρ) is reached (the declared disturbances "
                "keep e from 0)" if disturbed else "is reached as e → 0")
             + ", for initial estimation errors small enough")
    return Item("of-theorem", "output feedback", claim, "cascade: on a compact set V̇ <= "
                "−σ'V − β'V^p + b' + K_c ω(|e(t)|) (ω: of-continuity's modulus), |e(t)| <= "
                "κ e^{−ρt}|e(0)| + (κ/ρ)|E| sup|w| (of-hurwitz); the comparison lemma "
                "(Khalil, Lemma 3.4).  K_c, hence how small |e(0)| must be, is not computed",
                VERIFIED, premises=(theorem_id, "of-error", "of-hurwitz", "of-continuity"),
                basis=EXTERNAL)


def items(plant: Plant, obs: Observer, ctrl: Controller, values: Mapping[str, float],
          theorem_id: str) -> list[Item]:
    """The output-feedback items in order (after the theorem ``theorem_id``'s)."""
    return [error_identity(plant, obs), error_hurwitz(obs, values),
            control_continuity(ctrl), theorem(theorem_id, bool(obs.disturbances))]
