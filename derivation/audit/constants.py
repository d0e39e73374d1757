"""The constants of eq. (56) for a model: as printed, and corrected.

As printed (p = (r+1)/2, κ = 0.2785):

    σ = min(2k_i − l_i, λ1, λ2),  β = min_i s_i 2^p,
    b = Σ l_i/2 + κ (c2 D1 + c4 D2) + (λ1 D1² + λ2 D2²)/(2γ).

Corrected (the audit's finding on (56)): V4 also holds D̃²/(2γ), which the
power terms do not dominate near D̃ = 0.  With x^p <= p x + (1 − p) (concavity),
each −λ_m x_m is split into −(λ_m − pβ) x_m − β x_m^p + (1 − p) β, so

    σ' = min(2k_i − l_i, λ_m − pβ)  (needs λ_m > pβ),  b' = b + M (1 − p) β

with M the number of adaptive laws (2).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from fractions import Fraction

import sympy as sp

from ..derive import Derivation

KAPPA_PRINTED = Fraction("0.2785")


@dataclass(frozen=True)
class Constants:
    """The model's numbers, exact (every float of the model file as the rational it is)."""

    k: tuple[Fraction, ...]
    l: tuple[Fraction, ...]
    s: tuple[Fraction, ...]
    r: Fraction
    c: tuple[Fraction, ...]  # c_i of the disturbed steps, in order
    gamma: Fraction
    lam: tuple[Fraction, ...]  # λ_m
    D: tuple[Fraction, ...]  # disturbance bounds D_m (eqs. 7-8)
    a3: Fraction
    kappa: Fraction = KAPPA_PRINTED

    @property
    def p(self) -> Fraction:
        return (self.r + 1) / 2

    @property
    def sigma(self) -> float:
        """σ as printed in (56)."""
        return float(min(*(2 * k - l for k, l in zip(self.k, self.l, strict=True)), *self.lam))

    @property
    def beta(self) -> float:
        return min(float(s) * 2 ** float(self.p) for s in self.s)

    @property
    def b(self) -> float:
        return float(sum(self.l) / 2 + self.kappa * sum(c * d for c, d in zip(self.c, self.D,
                                                                            strict=True))
                     + sum(lam * d * d for lam, d in zip(self.lam, self.D, strict=True))
                     / (2 * self.gamma))

    @property
    def sigma_corrected(self) -> float:
        p = float(self.p)
        return min(*(float(2 * k - l) for k, l in zip(self.k, self.l, strict=True)),
                   *(float(lam) - p * self.beta for lam in self.lam))

    @property
    def b_corrected(self) -> float:
        return self.b + len(self.lam) * (1 - float(self.p)) * self.beta


def constants(deriv: Derivation, values: dict[str, float] | None = None) -> Constants:
    """The constants of (56) for a derivation at the model's (or the given) values."""
    values = deriv.model.plant_values() | deriv.model.gain_values() if values is None else values
    exact = {k: Fraction(v) for k, v in values.items()}
    steps = deriv.plant.system.disturbed
    subs = {s: exact[s.name] for s in deriv.plant.params if s.name in exact}
    bounds = tuple(Fraction(str(sp.nsimplify(deriv.plant.bounds[i].subs(subs))))
                   for i in steps)
    a3 = Fraction(str(sp.nsimplify(deriv.plant.coefficients["a3"].subs(subs))))
    return Constants(
        k=tuple(exact[f"k{i}"] for i in range(1, 5)), l=tuple(exact[f"l{i}"] for i in range(1, 5)),
        s=tuple(exact[f"s{i}"] for i in range(1, 5)), r=exact["r"],
        c=tuple(exact[f"c{i}"] for i in steps), gamma=exact["gamma"],
        lam=tuple(exact[f"lambda{m}"] for m in range(1, len(steps) + 1)), D=bounds, a3=a3)


def with_kappa(c: Constants, kappa: Fraction) -> Constants:
    return replace(c, kappa=kappa)
