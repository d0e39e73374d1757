"""The constants of eq. (56) as formulas in the design constants: as printed, and corrected.

As printed (p = (r+1)/2, κ = 0.2785)::

    σ = min(2k_i − l_i, λ_m),  β = min_i s_i 2^p,
    b = Σ l_i/2 + κ Σ c_m D_m + Σ λ_m D_m² / (2γ)   (+ Σ s_i δ^(r+1) with the smooth
                                                      power term ψ_δ, not in the paper).

The two splits the first inequality makes are Young's inequality with weight 1; any
weights ν_i > 0 (in 55) and ω > 0 (in 57) give another valid bound,

    χ l sign(ξ) <= (ν l/2) χ² + l/(2ν),   D̃ D̂ <= −(1 − ω/2) D̃² + D²/(2ω),

so the χ rates are 2k_i − ν_i l_i, the D̃ rates λ_m (2 − ω), and b holds Σ l_i/(2ν_i)
and Σ λ_m D_m²/(2γω); the paper's are ν_i = ω = 1.

Corrected (the audit's finding on (56)): V4 also holds x_m = D̃_m²/(2γ), which
the power terms do not dominate near D̃ = 0.  For any μ > 0 (Young's inequality
in the form of the tangent of a concave power),

    x^p <= μ x + c_μ,   c_μ = (1 − p) (p/μ)^(p/(1−p)),

so each −λ_m(2 − ω) x_m splits into −(λ_m(2 − ω) − μβ) x_m − β x_m^p + β c_μ, and

    σ' = min(2k_i − ν_i l_i, λ_m(2 − ω) − μβ)  (needs λ_m(2 − ω) > μβ),
    β' = β,  b' = b(ν, ω) + M β c_μ               (M adaptive laws).

μ, ν_i and ω are free: :func:`best_split` picks the ones that make the residual set of
Lemma 1 smallest for a model's values (a small optimisation; the paper's splits with
the best μ are its start, so it never does worse).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..backstepping import Controller

KAPPA = sp.Rational("0.2785")
"""κ as (31) prints it (W(1/e) = 0.27846... is the sharp constant)."""
MU = sp.Symbol("mu", positive=True)
OMEGA = sp.Symbol("omega", positive=True)
"""The weight of the completion (57)'s Young split (the paper's: 1)."""
ETA = sp.Rational(1, 2)  # η of Lemma 1 where a number is needed


def nu(i: int) -> sp.Symbol:
    """The weight of step i's Young split in (55) (the paper's: 1)."""
    return sp.Symbol(f"nu{i}", positive=True)


def split_symbols(ctrl: Controller) -> tuple[sp.Symbol, ...]:
    """μ, ν_1..ν_n and, with adaptive laws, ω: the free constants of the corrected (56)."""
    return (MU, *(nu(i) for i in range(1, ctrl.n + 1)), *((OMEGA,) if ctrl.Dhat else ()))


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


def _parts(ctrl: Controller, kappa: sp.Expr, split: bool) -> tuple[list, list, sp.Expr, sp.Expr]:
    """χ rates, D̃ rates, β and b of the first inequality, with the split weights ν_i, ω as
    symbols (``split``) or the paper's 1."""
    G, n = ctrl.gains, ctrl.n
    steps = list(ctrl.Dhat)
    w = {i: nu(i) if split else 1 for i in range(1, n + 1)}
    omega = OMEGA if split else 1
    lams = [G[f"lambda{m}"] for m in range(1, len(steps) + 1)]
    chi_rates = [2 * G[f"k{i}"] - w[i] * G[f"l{i}"] for i in range(1, n + 1)]
    beta = _min([G[f"s{i}"] * 2 ** p_of(ctrl) for i in range(1, n + 1)])
    b = (sum(G[f"l{i}"] / (2 * w[i]) for i in range(1, n + 1))
         + kappa * sum(G[f"c{i}"] * ctrl.D[i] for i in steps)
         + sum(lam * ctrl.D[i] ** 2 for lam, i in zip(lams, steps, strict=True))
         / (2 * G["gamma"] * omega))
    return chi_rates, [lam * (2 - omega) for lam in lams], beta, b + _smooth_cost(ctrl)


def _min(args: list[sp.Expr]) -> sp.Expr:
    """Min of symbolic terms, unevaluated: sympy's own Min compares every pair of them
    symbolically (seconds for an order-8 plant); substituting numbers evaluates it."""
    return sp.Min(*args, evaluate=False) if len(args) > 1 else args[0]


def _smooth_cost(ctrl: Controller) -> sp.Expr:
    """Σ s_i δ^(r+1): what the smooth power term adds to b (inequalities.smooth_power_bound);
    0 for sig^r."""
    G = ctrl.gains
    return sp.S.Zero if ctrl.delta is None else sum(
        G[f"s{i}"] for i in range(1, ctrl.n + 1)) * ctrl.delta ** (G["r"] + 1)


def printed(ctrl: Controller, kappa: sp.Expr = KAPPA) -> Bound:
    """σ, β, b as the paper prints them under (56) (the splits' weights 1)."""
    chi_rates, lams, beta, b = _parts(ctrl, kappa, split=False)
    return Bound("printed", _min([*chi_rates, *lams]), beta, b)


def first(ctrl: Controller, kappa: sp.Expr = KAPPA) -> Bound:
    """σ, β, b of (56)'s first inequality for any split weights ν_i, ω (symbols): the
    printed ones at ν_i = ω = 1."""
    chi_rates, lams, beta, b = _parts(ctrl, kappa, split=True)
    return Bound("first", _min([*chi_rates, *lams]), beta, b)


def corrected(ctrl: Controller, kappa: sp.Expr = KAPPA, mu: sp.Expr = MU) -> Bound:
    """σ', β', b' of the corrected (56), for the free μ (a symbol unless given) and the
    split weights ν_i, ω (symbols)."""
    chi_rates, lams, beta, b = _parts(ctrl, kappa, split=True)
    return Bound("corrected", _min([*chi_rates, *(lam - mu * beta for lam in lams)]), beta,
                 b + len(lams) * beta * c_mu(p_of(ctrl), mu))


def residual_V(sigma: float, beta: float, b: float, p: float, eta: float = 0.5) -> float:
    """The smallest V-level Lemma 1 guarantees: V enters both {V^p <= b/((1−η)β)} and
    {V <= b/((1−η)σ)} (each attracts and is invariant), so the smaller of the two."""
    by_power = (b / ((1 - eta) * beta)) ** (1 / p)
    return min(by_power, b / ((1 - eta) * sigma)) if sigma > 0 else by_power


def b_floor(ctrl: Controller, kappa: sp.Expr = KAPPA) -> sp.Expr:
    """b_0 = Σ l_i²/(4k_i) + κ Σ c_m D_m (+ Σ s_i δ^(r+1)): b' exceeds it for every split
    with σ' > 0 (its (55) term Σ l_i/(2ν_i) needs ν_i < 2k_i/l_i)."""
    G = ctrl.gains
    return (sum(G[f"l{i}"] ** 2 / (4 * G[f"k{i}"]) for i in range(1, ctrl.n + 1))
            + kappa * sum(G[f"c{i}"] * ctrl.D[i] for i in ctrl.Dhat) + _smooth_cost(ctrl))


def floor_level(ctrl: Controller, values: dict[sp.Symbol, float], kappa: sp.Expr = KAPPA
                ) -> float:
    """A level below which no choice of μ, ν_i, ω (and η) certifies the residual set at
    these gains: b' > b_0 = Σ l_i²/(4k_i) + κ Σ c_m D_m (+ Σ s_i δ^(r+1)), since σ' > 0 needs
    ν_i < 2k_i/l_i (the other terms of b' vanish only in limits), and σ' < σ_0 =
    min(2k_i, 2λ_m); so V̄ > min((b_0/β)^(1/p), b_0/σ_0), Lemma 1's level at η -> 0."""
    G, n = ctrl.gains, ctrl.n
    sigma0 = sp.Min(*(2 * G[f"k{i}"] for i in range(1, n + 1)),
                    *(2 * G[f"lambda{m}"] for m in range(1, len(ctrl.Dhat) + 1)))
    beta = _parts(ctrl, kappa, split=False)[2]
    b0_, sigma0_, beta_, p = (float(e.xreplace(values)) for e in (
        b_floor(ctrl, kappa), sigma0, beta, p_of(ctrl)))
    return min((b0_ / beta_) ** (1 / p), b0_ / sigma0_)


RESTARTS = 20
"""Most Nelder–Mead runs of :meth:`SplitSearch.best`, each from where the last one stopped."""


class SplitSearch:
    """Lemma 1's residual level at a model's values as a function of μ, ν_i and ω (built
    once: the corrected constants as plain functions), and its minimisers."""

    def __init__(self, ctrl: Controller, values: dict[sp.Symbol, float],
                 kappa: sp.Expr = KAPPA) -> None:
        bound = corrected(ctrl, kappa)
        self.ctrl, self.names = ctrl, split_symbols(ctrl)
        self.beta = float(bound.beta.xreplace(values))
        self.p = float(p_of(ctrl).xreplace(values))
        self.sigma = sp.lambdify(self.names, bound.sigma.xreplace(values), modules="math")
        self.b = sp.lambdify(self.names, bound.b.xreplace(values), modules="math")
        self.lam_min = min((values[ctrl.gains[f"lambda{m}"]]
                            for m in range(1, len(ctrl.Dhat) + 1)), default=math.nan)

    def decode(self, z: np.ndarray) -> list[float]:
        """μ, ν_i, ω from the search's coordinates (log μ, log ν_i, logit of ω/2)."""
        n = self.ctrl.n
        return [math.exp(z[0]), *(math.exp(v) for v in z[1:n + 1]),
                *([2 / (1 + math.exp(-z[-1]))] if self.ctrl.Dhat else [])]

    def level(self, z: np.ndarray, eta: float) -> float:
        point = self.decode(z)
        sigma = float(self.sigma(*point))
        return (residual_V(sigma, self.beta, float(self.b(*point)), self.p, eta)
                if sigma > 0 else math.inf)

    def best(self, eta: float = 0.5, joint: bool = True
             ) -> tuple[dict[sp.Symbol, float], float]:
        """(μ, ν_i, ω by symbol; the residual V at ``eta``) minimising the residual set:
        first μ alone at the paper's splits (golden section on log μ over
        0 < μ < min λ_m / β, where the residual is unimodal), then all of them jointly
        from there (Nelder–Mead, restarted where it stops, deterministic); the joint result
        is kept only where it is smaller.  ``joint=False``: the first stage only (the
        paper's splits with their best μ)."""
        from scipy.optimize import minimize  # here: a run whose audit is cached needs none

        start = np.zeros(len(self.names))  # ν_i = ω = 1 (the logit of 1/2 is 0)
        if self.ctrl.Dhat:
            top = math.log(self.lam_min / self.beta)
            lo, hi = top - 30, top - 1e-9
            ratio = (math.sqrt(5) - 1) / 2
            for _ in range(200):
                a, c = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
                if self.level(np.r_[a, start[1:]], eta) < self.level(np.r_[c, start[1:]], eta):
                    hi = c
                else:
                    lo = a
            start[0] = (lo + hi) / 2
        z = start
        for _ in range(RESTARTS if joint else 0):  # σ' is a minimum: restarts leave its kinks
            found = minimize(self.level, z, args=(eta,), method="Nelder-Mead",
                             options={"maxiter": 4000 * len(self.names), "xatol": 1e-9,
                                      "fatol": 1e-12})
            if not found.fun < self.level(z, eta) * (1 - 1e-9):
                break
            z = found.x
        return dict(zip(self.names, self.decode(z), strict=True)), self.level(z, eta)


def best_split(ctrl: Controller, values: dict[sp.Symbol, float], kappa: sp.Expr = KAPPA,
               eta: float = 0.5, joint: bool = True) -> tuple[dict[sp.Symbol, float], float]:
    """:meth:`SplitSearch.best` for one question (build a :class:`SplitSearch` to ask
    several)."""
    return SplitSearch(ctrl, values, kappa).best(eta, joint)
