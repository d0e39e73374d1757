"""The constants of eq. (56) as formulas in the design constants: as printed, and corrected.

As printed (p = (r+1)/2, κ = 0.2785)::

    σ = min(2k_i − l_i, λ_m),  β = min_i s_i 2^p,
    b = Σ l_i/2 + κ Σ c_m D_m + Σ λ_m D_m² / (2γ)   (+ Σ s_i δ^(r+1) with the smooth
                                                      power term ψ_δ, not in the paper).

Corrected (the audit's finding on (56)): V4 also holds x_m = D̃_m²/(2γ), which
the power terms do not dominate near D̃ = 0.  For any μ > 0 (Young's inequality
in the form of the tangent of a concave power),

    x^p <= μ x + c_μ,   c_μ = (1 − p) (p/μ)^(p/(1−p)),

so each −λ_m x_m splits into −(λ_m − μβ) x_m − β x_m^p + β c_μ, and

    σ' = min(2k_i − l_i, λ_m − μβ)  (needs λ_m > μβ),
    β' = β,  b' = b + M β c_μ           (M adaptive laws).

μ is free: μ = p gives c_μ = 1 − p; :func:`best_mu` picks the μ that makes the
residual set of Lemma 1 smallest for a model's values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from ..backstepping import Controller

KAPPA = sp.Rational("0.2785")
"""κ as (31) prints it (W(1/e) = 0.27846... is the sharp constant)."""
MU = sp.Symbol("mu", positive=True)
ETA = sp.Rational(1, 2)  # η of Lemma 1 where a number is needed


@dataclass(frozen=True)
class Bound:
    """V̇4 <= −σ V4 − β V4^p + b, the three constants as formulas."""

    name: str
    sigma: sp.Expr
    beta: sp.Expr
    b: sp.Expr

    def at(self, values: dict[sp.Symbol, float]) -> tuple[float, float, float]:
        return tuple(float(e.xreplace(values)) for e in (self.sigma, self.beta, self.b))


def p_of(ctrl: Controller) -> sp.Expr:
    return (ctrl.gains["r"] + 1) / 2


def c_mu(p: sp.Expr, mu: sp.Expr = MU) -> sp.Expr:
    """The constant of x^p <= μ x + c_μ (the tangent at x* = (p/μ)^(1/(1−p)))."""
    return (1 - p) * (p / mu) ** (p / (1 - p))


def _parts(ctrl: Controller, kappa: sp.Expr) -> tuple[list, list, sp.Expr, sp.Expr]:
    G, n = ctrl.gains, ctrl.n
    steps = list(ctrl.Dhat)
    lams = [G[f"lambda{m}"] for m in range(1, len(steps) + 1)]
    chi_rates = [2 * G[f"k{i}"] - G[f"l{i}"] for i in range(1, n + 1)]
    beta = sp.Min(*[G[f"s{i}"] * 2 ** p_of(ctrl) for i in range(1, n + 1)])
    b = (sum(G[f"l{i}"] for i in range(1, n + 1)) / 2
         + kappa * sum(G[f"c{i}"] * ctrl.D[i] for i in steps)
         + sum(lam * ctrl.D[i] ** 2 for lam, i in zip(lams, steps, strict=True)) / (2 * G["gamma"]))
    if ctrl.delta is not None:  # what the smooth power term costs (inequalities.smooth_power_bound)
        b += sum(G[f"s{i}"] for i in range(1, n + 1)) * ctrl.delta ** (G["r"] + 1)
    return chi_rates, lams, beta, b


def printed(ctrl: Controller, kappa: sp.Expr = KAPPA) -> Bound:
    """σ, β, b as the paper prints them under (56)."""
    chi_rates, lams, beta, b = _parts(ctrl, kappa)
    return Bound("printed", sp.Min(*chi_rates, *lams), beta, b)


def corrected(ctrl: Controller, kappa: sp.Expr = KAPPA, mu: sp.Expr = MU) -> Bound:
    """σ', β', b' of the corrected (56), for the free μ (a symbol unless given)."""
    chi_rates, lams, beta, b = _parts(ctrl, kappa)
    return Bound("corrected", sp.Min(*chi_rates, *(lam - mu * beta for lam in lams)), beta,
                 b + len(lams) * beta * c_mu(p_of(ctrl), mu))


def residual_V(sigma: float, beta: float, b: float, p: float, eta: float = 0.5) -> float:
    """The smallest V-level Lemma 1 guarantees: V enters both {V^p <= b/((1−η)β)} and
    {V <= b/((1−η)σ)} (each attracts and is invariant), so the smaller of the two."""
    by_power = (b / ((1 - eta) * beta)) ** (1 / p)
    return min(by_power, b / ((1 - eta) * sigma)) if sigma > 0 else by_power


def best_mu(ctrl: Controller, values: dict[sp.Symbol, float], kappa: sp.Expr = KAPPA,
            eta: float = 0.5) -> tuple[float, float]:
    """(μ, residual V at ``eta``) minimising the residual set over 0 < μ < min λ_m / β
    (golden section on log μ; the residual is unimodal there: b' falls and σ' falls as μ
    grows)."""
    bound = corrected(ctrl, kappa)
    beta = float(bound.beta.xreplace(values))
    p = float(p_of(ctrl).xreplace(values))
    lam_min = min(values[ctrl.gains[f"lambda{m}"]] for m in range(1, len(ctrl.Dhat) + 1))
    sigma_f = sp.lambdify(MU, bound.sigma.xreplace(values))
    b_f = sp.lambdify(MU, bound.b.xreplace(values))

    def level(log_mu: float) -> float:
        mu = math.exp(log_mu)
        return residual_V(float(sigma_f(mu)), beta, float(b_f(mu)), p, eta)

    lo, hi = math.log(lam_min / beta) - 30, math.log(lam_min / beta) - 1e-9
    ratio = (math.sqrt(5) - 1) / 2
    for _ in range(200):
        a, c = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        if level(a) < level(c):
            hi = c
        else:
            lo = a
    mu = math.exp((lo + hi) / 2)
    return mu, level(math.log(mu))
