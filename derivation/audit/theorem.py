"""Theorem 1 as printed, what the proof leaves out, and the theorem the proof supports."""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from ..backstepping import Controller
from .formulas import OMEGA, nu
from .verdicts import (
    CORRECTED,
    EXACT,
    EXTERNAL,
    NOT_CHECKABLE,
    PROVED,
    REFUTED,
    SAMPLED,
    VERIFIED,
    WITNESS,
    Item,
)

CONDITIONS = (
    "2 k_i > ν_i l_i (i = 1..4) for the split weights ν_i of the corrected (56)",
    "λ_m (2 − ω) > μ β for its μ and ω (any μ > 0 and 0 < ω < 2 do; each choice trades "
    "the rates σ' against b')",
    "l1 > η1, l2 > a3 η2, l3 > η3, l4 > 0, with η_i the command-filter errors of [43]",
    "the filter lemma [43] holds: |ᾱ_{i+1} − α_{i+1}| < η_i after a finite T2 — a semi-global "
    "statement that needs the virtual controls' derivatives bounded on a compact set, i.e. the "
    "boundedness the theorem is to prove (circular unless the initial state and reference lie "
    "in that set)",
)


@dataclass(frozen=True)
class Condition:
    """One condition of the corrected Theorem 1 evaluated at the model's gains."""

    text: str  # the condition, with the model's numbers
    holds: bool | None  # None: not evaluated (no run to measure the filter errors on)
    margin: float  # left side over right side (> 1: holds); nan where not evaluated


def conditions_at(ctrl: Controller, values: dict, mu: float, beta: float,
                  eta: dict[str, float] | None) -> list[Condition]:
    """The checkable conditions of the corrected theorem (:data:`CONDITIONS`) at the model's
    gains: 2 k_i > ν_i l_i, λ_m (2 − ω) > μ β for the μ and the split weights chosen (in
    ``values``; the paper's ν_i = ω = 1 where absent), l_i > g_i η_i (i < n) with the
    filter errors η_i measured along the audit run, and l_n > 0."""
    G, n = ctrl.gains, ctrl.n
    omega = values.get(OMEGA, 1.0)

    def cond(text: str, left: float, right: float) -> Condition:
        return Condition(f"{text}: {left:.4g} > {right:.4g}", left > right,
                         left / right if right else float("inf"))
    out = []
    for i in range(1, n + 1):
        w = values.get(nu(i), 1.0)
        out.append(cond(f"2 k{i} > l{i}" if w == 1 else f"2 k{i} > nu{i} l{i}",
                        2 * values[G[f"k{i}"]], w * values[G[f"l{i}"]]))
    out += [cond(f"lambda{m} > mu beta" if omega == 1 else f"lambda{m} (2 - omega) > mu beta",
                 values[G[f"lambda{m}"]] * (2 - omega), mu * beta)
            for m in range(1, len(ctrl.Dhat) + 1)]
    for i in range(1, n):
        g = float(sp.sympify(ctrl.system.g[i - 1]).xreplace(values))
        text = f"l{i} > g{i} eta{i}" if g != 1 else f"l{i} > eta{i}"
        if eta is None:
            out.append(Condition(f"{text}: not measured (no run)", None, float("nan")))
        else:
            out.append(cond(text, values[G[f"l{i}"]], g * eta[f"eta{i}"]))
    out.append(cond(f"l{n} > 0", values[G[f"l{n}"]], 0.0))
    return out


def filter_assumption(eta: dict[str, float] | None, values: dict, ctrl: Controller) -> Item:
    """|ᾱ_{i+1} − α_{i+1}| < η_i after T2, with l_i > g_i η_i: rests on [43], which needs
    the virtual controls' derivatives bounded.  With sig^r they are not (its slope is
    unbounded at χ = 0: the item says [43] does not cover the design); with the smooth
    power term ψ_δ they are C¹ ("psi-slope", a premise), and the lemma is what remains."""
    G, g = ctrl.gains, ctrl.system.g
    chi = sp.Symbol("chi", positive=True)
    r = sp.nsimplify(values[G["r"]]) if G["r"] in values else sp.Rational(1, 2)
    evidence: dict = {"reference": "[43] of the paper (command-filter error lemma), not "
                                   "reproduced"}
    if ctrl.delta is None:
        slope = sp.limit(sp.diff(chi ** r, chi), chi, 0, "+")  # d/dχ of sig^r at 0+
        evidence[f"d/dχ sig^r(χ) as χ -> 0+ (r = {r}), sympy"] = str(slope)
        correction = ("the standard filter lemma needs the virtual controls' derivatives "
                      "bounded; α_{i+1} holds s_i sig^r(χ_i), whose derivative r|χ_i|^(r−1) "
                      f"χ̇_i is unbounded as χ_i -> 0 (the limit is {slope} for r < 1), so "
                      "[43] as stated does not cover this design: it needs a filter lemma "
                      "for Hölder-continuous virtual controls, or a power term that is C¹ "
                      "at χ = 0 (the model file's controller.delta gives one, ψ_δ)")
        premises: tuple[str, ...] = ()
    else:
        correction = ("with the smooth power term ψ_δ the virtual controls are C¹ (slope of "
                      "ψ_δ <= δ^(r−1), item psi-slope), so their derivatives are bounded on "
                      "every compact set, as [43] needs; the lemma itself is not reproduced")
        premises = ("psi-slope",)
    for i in range(1, ctrl.n):
        if eta is not None:
            gi = float(sp.sympify(g[i - 1]).xreplace(values))
            evidence[f"eta{i}"] = eta[f"eta{i}"]
            text = f"l{i} > eta{i}" if gi == 1 else f"l{i} > g{i} eta{i}"
            evidence[text] = values[G[f"l{i}"]] > gi * eta[f"eta{i}"]
    return Item("filter", "(63)-(64), assumption", "|ᾱ_{i+1} − α_{i+1}| < η_i in finite time "
                "T2, with l_i > g_i η_i", "external lemma; the η_i measured along the audit "
                "run (max over t >= 0.5 s)", NOT_CHECKABLE, evidence, basis=EXTERNAL,
                correction=correction, premises=premises)


def unknown_coefficients(ctrl: Controller) -> Item:
    """Section 2 calls a1..a3, b1..b4 (and J, C, h, α) unknown; α3 and u use them."""
    used = sorted({s.name for i in (3, ctrl.n + 1) for s in ctrl.laws[i].free_symbols
                   if s.name[0] in "ab" and s.name[1:].isdigit()})
    return Item("known-coefficients", "(6), (29), (49)", "a1..a3, b1..b4 are unknown (Remarks "
                "2-3: J_l, C_l, J_m, C_m, h, α \"are considered unknown\" and vary)",
                "sympy: the free symbols of the derived α3 and u",
                REFUTED if used else VERIFIED, {"coefficients used by α3 and u": used},
                correction="the controller needs a1..a3, b1..b4 (so J_l, J_m, C_l, C_m, N0, h) "
                           "as known values; only the bounds D1, D2 are estimated",
                basis=EXACT)


def solutions(ctrl: Controller) -> Item:
    """sign(ξ) in (13)-(44), and sig^r(χ) (r < 1) unless the smooth power term replaces it,
    make the closed loop discontinuous and non-Lipschitz: V̇ along it needs Filippov
    solutions and a non-smooth Lyapunov argument."""
    rough = ({} if ctrl.delta is not None else
             {"non-Lipschitz terms": "s_i |χ_i|^r sign(χ_i)"})
    return Item("solutions", "(13)-(49)", "(implicit) the closed loop has classical solutions "
                "along which V̇ is computed", "reading of the design: l_i sign(ξ_i) is "
                "discontinuous at ξ_i = 0" + ("" if ctrl.delta is not None else
                                               " and |χ|^r (r < 1) not Lipschitz at χ = 0"),
                NOT_CHECKABLE, {"discontinuous terms": f"l_i sign(ξ_i), i = 1..{ctrl.n}",
                                **rough},
                correction="state the solution concept (Filippov) and use the set-valued "
                           "derivative of V; the bounds then hold almost everywhere",
                basis=EXTERNAL)


def theorem_printed(premises: tuple[str, ...]) -> Item:
    return Item("theorem-1", "Theorem 1 (1)-(2)", "all signals bounded; χ_i converges to a "
                "compact set", "from the corrected (56), Lemma 1's time bound, the corrected "
                "(64) and the filter assumption (their verdicts propagate here)", CORRECTED,
                correction="holds with σ', β', b' in place of σ, β, b, under the conditions "
                           "listed with the corrected theorem", premises=premises)


def conclusion_printed() -> Item:
    return Item("theorem-conclusion", "Theorem 1, conclusion", "global finite-time "
                "convergence of the tracking errors (end of Section 3.2, Conclusions)",
                "it rests on Lemma 1's \"converges\", refuted above", REFUTED,
                correction="practical finite-time stability: the errors reach a residual set "
                           "in finite time", premises=("lemma1-conclusion",), basis=WITNESS)


def theorem_corrected(values: dict, mu: float, residual: float, chi_bound: float,
                      premises: tuple[str, ...], tightest: float | None = None,
                      paper_splits: float | None = None, floor: float | None = None) -> Item:
    """The statement the proof supports, with its constants at the model's values (μ and
    the split weights ν_i, ω among them); ``tightest``: the level the sets of (ii) tend to
    as η -> 0 (both shrink as η falls, and T1, T1' grow without bound), the best residual
    the proof certifies; ``paper_splits``: the η = 1/2 level with the paper's splits;
    ``floor``: the level no split, μ or η certifies below at these gains
    (:func:`~.formulas.floor_level`)."""
    weights = sorted((s.name, v) for s, v in values.items()
                     if s.name == "omega" or (s.name[:2] == "nu" and s.name[2:].isdigit()))
    statement = (
        "Under the conditions below, for initial states and references in the set where the "
        "filter lemma holds: (i) all closed-loop signals are bounded; (ii) V4 enters "
        "{V4^p <= b'/((1−η)β')} within T1 <= ln((σ'V4(0)^(1−p) + ηβ')/(ηβ'))/(σ'(1−p)) and "
        "{V4 <= b'/((1−η)σ')} within T1' <= ln(V4(0)(1−η)σ'/b')/(ησ') (outside it V̇4 <= "
        "−ησ'V4), each set invariant, so their intersection by max(T1, T1'), where "
        "|χ_i| <= √(2 V̄) with V̄ the smaller level (practical finite-time stability, "
        "not convergence to 0); (iii) after T2 (filter lemma) ξ reaches 0 within T3 <= "
        "(2/K_m) ln(1 + K_m V5^(1/2)(T2)/d'), d' = √2 min(l1 − η1, l2 − a3η2, l3 − η3, l4); "
        "(iv) so z = χ + ξ reaches χ's residual set (not 0) by T = T1 + T2 + T3.")
    return Item("theorem-corrected", "Theorem 1, corrected", statement,
                "composed from the steps it rests on; the constants at the model's values",
                VERIFIED, {"mu (chosen to minimise the residual set)": mu,
                           "split weights (chosen with mu)": ", ".join(
                               f"{n} = {v:.4g}" for n, v in weights),
                           **({"residual V4 level with the paper's splits (ν_i = ω = 1)":
                               paper_splits} if paper_splits is not None else {}),
                           **({"floor of the level at these gains (any split, mu, eta)":
                               floor} if floor is not None else {}),
                           "residual V4 level V̄ (η = 1/2)": residual,
                           "|chi_i| bound sqrt(2 V̄)": chi_bound,
                           **({"residual V4 level as eta -> 0 (T1 -> oo)": tightest,
                               "|chi_i| bound as eta -> 0": math.sqrt(2 * tightest)}
                              if tightest is not None else {}),
                           "conditions": "; ".join(CONDITIONS)},
                premises=premises, basis=PROVED)


def residual_along(max_chi_after: float | None, chi_bound: float) -> Item:
    """The corrected residual set against the simulated run (after its transient)."""
    if max_chi_after is None:
        return Item("residual-along", "Theorem 1, corrected, along the run", "|χ_i| within "
                    "the residual bound", "no run given", NOT_CHECKABLE, basis=SAMPLED,
                    premises=("theorem-corrected",))
    return Item("residual-along", "Theorem 1, corrected, along the run", "|χ_i| <= √(2 V̄) "
                "once V4 has entered its set", "the audit run: max over i and t >= 1 s of "
                "|χ_i|", VERIFIED if max_chi_after <= chi_bound else REFUTED,
                {"max |chi_i|, t >= 1 s": max_chi_after, "bound": chi_bound},
                premises=("theorem-corrected",), basis=SAMPLED)

