"""Lemma 1 and what the proof draws from it: (58)-(60) for χ, (61)-(64) for ξ.

Lemma 1 ([42]; the finite-time lemmas of Yu, Yu, Shirinzadeh, Man, Automatica
41(11), 2005, and Zhu, Xia, Fu, Int. J. Robust Nonlinear Control 21(6), 2011):
V̇ <= −σV − βV^p + b with b > 0 gives *practical* finite-time stability — V
enters {V^p <= b/((1 − η)β)} within T1 — not convergence to 0.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
import z3

from ..backstepping import Controller
from .formulas import ETA, Bound, residual_V
from .tools import z3_prove
from .verdicts import (
    CORRECTED,
    EXACT,
    PROVED,
    REFUTED,
    SAMPLED,
    VERIFIED,
    WITNESS,
    Item,
)


def _hitting_time(rate: sp.Expr, w: sp.Function, t: sp.Symbol, w0: sp.Expr,
                  target: sp.Expr) -> sp.Expr:
    """The time the solution of ẇ = rate(w) from w0 reaches target (sympy dsolve)."""
    solution = sp.dsolve(sp.Eq(w(t).diff(t), rate), w(t), ics={w(0): w0}).rhs
    return sp.solve(sp.Eq(solution, target), t)[0]


def settling_T1(bound: Bound) -> Item:
    """(58), (60): with W = V^(1−p), outside the set Ẇ <= −(1−p)(σW + ηβ); its solution
    from W0 reaches 0 at the printed T1 (sympy dsolve, exact in σ, β, η, p, W0)."""
    s, b_, e, p, w0, t = sp.symbols("sigma beta eta p W0 t", positive=True)
    w = sp.Function("W")
    hit = _hitting_time(-(1 - p) * (s * w(t) + e * b_), w, t, w0, 0)
    printed = sp.log((s * w0 + e * b_) / (e * b_)) / (s * (1 - p))
    difference = sp.simplify(sp.expand_log(hit - printed, force=True))
    return Item("58", "(58), (60), Lemma 1", "V^p <= b/((1−η)β) is reached within T1 <= "
                "ln((σV0^(1−p) + ηβ)/(ηβ)) / (σ(1−p))", "sympy dsolve of the comparison "
                "equation Ẇ = −(1−p)(σW + ηβ), W = V^(1−p) (outside the set bV^(−p) < "
                "(1−η)β), hitting time against the printed (60)",
                VERIFIED if difference == 0 else REFUTED,
                {"hitting time − printed T1": str(difference)}, basis=EXACT)


def lemma_conclusion(bound: Bound, printed: Bound, values: dict, p: float) -> Item:
    """Lemma 1's "converges": b > 0 for every admissible parameter (Σ l_i/2 > 0; b' > 0 too), so
    V = 0 is not invariant for V̇ = −σV − βV^p + b, whose equilibrium V* > 0 solves
    σV* + βV*^p = b."""
    b_positive = bool(printed.b.is_positive)
    sigma, beta, b = bound.at(values)
    lo, hi = 0.0, b / sigma if sigma > 0 else (b / beta) ** (1 / p)
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if sigma * mid + beta * mid ** p < b else (lo, mid)
    return Item("lemma1-conclusion", "Lemma 1 conclusion", "the system \"converges and achieves "
                "global stability within a finite time\"", "b > 0 for every admissible value "
                "(sympy sign of the formula); V̇ = −σV − βV^p + b meets the hypothesis with "
                "equality and rests at V* > 0 (bisection at the model's values)",
                REFUTED if b_positive else VERIFIED,
                {"b > 0 for all admissible values": b_positive, "V* at the model": lo},
                correction="practical finite-time stability: V enters {V^p <= b/((1−η)β)} "
                           "(and {V <= b/((1−η)σ)}) in finite time; it does not reach 0",
                basis=WITNESS)


def comparison_runs(bound: Bound, values: dict, p: float) -> Item:
    """The T1 bound of (60) on the comparison ODE at the model's constants (a sample)."""
    from scipy.integrate import solve_ivp  # here: a run whose audit is cached needs none

    sigma, beta, b = bound.at(values)
    worst, runs = -math.inf, 0
    for eta in (0.25, 0.5, 0.75):
        v_set = (b / ((1 - eta) * beta)) ** (1 / p)
        for v0 in (2 * v_set, 10 * v_set, 1000 * v_set):
            t1 = math.log((sigma * v0 ** (1 - p) + eta * beta) / (eta * beta)) / \
                (sigma * (1 - p)) if sigma > 0 else v0 ** (1 - p) / ((1 - p) * eta * beta)

            def enter(_t: float, v: np.ndarray, s: float = v_set) -> float:
                return v[0] - s
            enter.terminal = True
            sol = solve_ivp(lambda _t, v: [-sigma * v[0] - beta * max(v[0], 0) ** p + b],
                            (0, 2 * t1), [v0], events=enter, rtol=1e-10, atol=1e-12)
            t_in = sol.t_events[0][0] if len(sol.t_events[0]) else math.inf
            worst, runs = max(worst, t_in / t1), runs + 1
    return Item("58-runs", "(60) on the comparison ODE", "time to enter the set <= T1",
                "solve_ivp at the model's corrected constants, η in {1/4, 1/2, 3/4}, V0 in "
                "{2, 10, 1000} × the set", VERIFIED if worst <= 1 else REFUTED,
                {"runs": runs, "max (time to enter) / T1": worst}, premises=("58", "56c"),
                basis=SAMPLED)


def chi_bound(bound: Bound, values: dict, p: float) -> Item:
    """(59): V4 >= χ_i²/2 and (58) give |χ_i| <= (2 (b/((1−η)β))^(1/p))^(1/2).

    The extracted text reads "χ_i ≤ 2 (b/(1−λ)β)^(1/p)": the extraction drops every √,
    so whether the root is a misprint depends on the reading; λ for η is one either way.
    """
    chi, B, q = sp.symbols("chi B q", positive=True)
    derived = sp.solve(sp.Eq(chi ** 2 / 2, B ** (1 / q)), chi)[0]
    sigma, beta, b = bound.at(values)
    level = float(ETA)
    now = float(derived.subs({B: b / (level * beta), q: p}))
    return Item("59", "(59)", "χ_i bounded by 2 (b/((1−λ)β))^(1/p) (as extracted)",
                "solved from V4 >= χ_i²/2 and (58) with sympy; evaluated at η = 1/2 with the "
                "corrected constants", CORRECTED,
                {"derived": str(derived), "derived bound at the model": now,
                 "residual V (both sets of Lemma 1, η = 1/2)":
                     residual_V(sigma, beta, b, p, level)},
                correction="|χ_i| <= (2 (b'/((1−η)β'))^(1/p))^(1/2), η of (58) (λ there is a "
                           "misprint for η)", premises=("58", "56c"), basis=EXACT,
                readings=(("√ lost in extraction: √(2 (b/((1−λ)β))^(1/p))", CORRECTED),
                          ("as extracted, no root", CORRECTED)))


def xi_printed(ctrl: Controller, values: dict) -> Item:
    """(64) as printed: V̇5 <= −K_m V5 − d V5^(1/2), d = 2 min(m1, m2, m3) (m_i = l_i − g_i η_i).

    Along ξ = e·e_j, the middle line of (64) is −k_j e² − m_j e; the right side is
    −min k e² − (d/√2) e.  Reading "2 min(m1..m3)": j = argmin, the difference is
    (min k − k_j) e² + (√2 − 1) m_j e > 0 for small e: refuted for every parameter.
    Reading "√2 min(m1..m3)" (a lost √): j = 4 when m4 = l4 < min(m1..m3): refuted
    on that open set of parameters (l4 = 0.01 at the shipped values is in it when the
    others exceed it)."""
    e, kj, kmin, mj, l4, m3 = sp.symbols("e k_j kmin m_j l4 mmin3", positive=True)
    # reading "2 min": along e_j, j = argmin (m_j = min), slope of lhs − rhs at e = 0
    two = sp.factor(sp.limit(((-kj * e ** 2 - mj * e)
                              - (-kmin * e ** 2 - 2 * mj / sp.sqrt(2) * e)) / e, e, 0))
    # reading "√2 min(m1..m3)": along e_4
    root = sp.limit(((-kj * e ** 2 - l4 * e) - (-kmin * e ** 2 - m3 * e)) / e, e, 0)
    G = ctrl.gains
    lower = min(values[G[f"l{i}"]] for i in range(1, ctrl.n))
    return Item("64", "(64)", "V̇5 <= −K_m V5 − d V5^(1/2), K_m = 2 min k_i, d = 2 min(l1 − η1, "
                "l2 − a3η2, l3 − η3)", "explicit witness ξ = e·e_j, e -> 0 (sympy limit): "
                "under the extracted '2', for every admissible parameter; under '√2' (a lost "
                "√), where l4 < min(l1 − η1, l2 − a3η2, l3 − η3)",
                REFUTED if two.is_positive else VERIFIED,
                {"slope at e = 0, reading 2 min, along e_j, j = argmin": str(two),
                 "slope at e = 0, reading √2 min(m1..m3), along e_4": str(root),
                 "at the model (η = 0): l4 < min(l1, l2, l3)": values[G[f"l{ctrl.n}"]] < lower},
                correction="d = √2 min(l1 − η1, l2 − a3 η2, l3 − η3, l4), needing l2 > a3 η2 "
                           "(the stated l_i > η_i is not enough for i = 2)",
                premises=("61-63",), basis=WITNESS,
                readings=(("d = 2 min(...) as extracted: for every admissible parameter",
                           REFUTED),
                          ("d = √2 min(...) with a lost √, still without l4: where l4 < "
                           "min(l1 − η1, l2 − a3η2, l3 − η3), an open set of parameters",
                           REFUTED)))


def xi_corrected(ctrl: Controller) -> Item:
    """(64) corrected: Σ m_i|ξ_i| >= min m ‖ξ‖₂ = min m √(2 V5), so d' = √2 min m (z3)."""
    n = ctrl.n
    a = z3.Reals(" ".join(f"a{i}" for i in range(1, n + 1)))
    m = z3.Reals(" ".join(f"m{i}" for i in range(1, n + 1)))
    mmin = z3.Real("mmin")
    hyps = tuple(v >= 0 for v in a) + tuple(mi >= mmin for mi in m) + (mmin > 0,)
    lhs = z3.Sum(*[mi * ai for mi, ai in zip(m, a, strict=True)])
    proof = z3_prove(lhs * lhs >= mmin * mmin * z3.Sum(*[ai * ai for ai in a]), hyps)
    return Item("64c", "(64) corrected", "V̇5 <= −K_m V5 − d' V5^(1/2), d' = √2 min(l1 − η1, "
                "l2 − a3η2, l3 − η3, l4)", "z3: (Σ m_i|ξ_i|)² >= (min m)² Σ ξ_i² for m_i >= "
                "min m > 0; −Σ k_i ξ_i² <= −K_m V5 by K_m = 2 min k_i",
                VERIFIED if proof.proved else REFUTED, {"z3": proof.status},
                premises=("61-63", "filter"), basis=PROVED)


def settling_T3() -> Item:
    """T3: with W = V5^(1/2), Ẇ <= −(K_m/2)W − d'/2 reaches 0 by (2/K_m) ln(1 + K_m W0/d')."""
    K, d, w0, t = sp.symbols("K_m d W0 t", positive=True)
    w = sp.Function("W")
    hit = _hitting_time(-(K / 2) * w(t) - d / 2, w, t, w0, 0)
    formula = 2 / K * sp.log(1 + K * w0 / d)
    difference = sp.simplify(sp.expand_log(hit - formula, force=True))
    return Item("T3", "(64), T3", "ξ reaches 0 in finite time T3 (no bound printed)",
                "sympy dsolve of Ẇ = −(K_m/2)W − d'/2, W = V5^(1/2), hitting time",
                VERIFIED if difference == 0 else REFUTED,
                {"hitting time − (2/K_m) ln(1 + K_m V5^(1/2)(T2)/d')": str(difference)},
                correction="T3 <= (2/K_m) ln(1 + K_m V5^(1/2)(T2)/d') after T2",
                premises=("64c",), basis=EXACT)
