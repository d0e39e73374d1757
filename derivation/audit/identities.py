"""The proof's equalities, checked as exact identities in every symbol (sympy).

(20), (30), (41), (53): V̇_i along the closed loop; (54): with the adaptive laws;
(61)-(63): V̇5 of the compensation signals.  The paper prints the disturbance
terms of (30), (41), (53) and (54) as 0.2785 c D inside an equality; the exact
term is χΔ − χ tanh(χ/c) D, which (31) only bounds, so those "=" read "≤".
"""

from __future__ import annotations

import sympy as sp

from ..backstepping import Controller
from ..lyapunov import canonical_rate, identity_residual, lyapunov_rate
from .formulas import KAPPA
from .verdicts import CORRECTED, EXACT, REFUTED, VERIFIED, WITNESS, Item

STEP = {1: ("20", "(17)-(20)"), 2: ("30", "(27)-(30)"), 3: ("41", "(38)-(41)"),
        4: ("53", "(47)-(48), (53)")}
LESS_EQUAL = ("'=' must read '≤': the exact identity has χ_i Δ_m − χ_i tanh(χ_i/c_i) D_m "
              "(residual 0), which (31) and |Δ_m| <= D_m bound by 0.2785 c_i D_m")


def _printed_gap(ctrl: Controller, step: int, adaptive_law: bool) -> sp.Expr:
    """Printed right-hand side minus the true V̇, at χ = 0 (0 iff the '=' is exact)."""
    chi = ctrl.chi_symbols
    disturbed = [i for i in ctrl.Dhat if i <= step]
    exact = sum(chi[i] * ctrl.Delta[i] - chi[i] * sp.tanh(chi[i] / ctrl.gains[f"c{i}"])
                * ctrl.D[i] for i in disturbed)
    printed = sum(KAPPA * ctrl.gains[f"c{i}"] * ctrl.D[i] for i in disturbed)
    rhs = canonical_rate(ctrl, adaptive_law, step) - exact + printed
    gap = sp.expand(rhs - lyapunov_rate(ctrl, adaptive_law, step))
    return gap.xreplace({c: 0 for c in chi.values()})


def _equality(ctrl: Controller, step: int, adaptive_law: bool, key: str, eq: str,
              claim: str, premises: tuple[str, ...]) -> Item:
    residual = identity_residual(ctrl, adaptive_law=adaptive_law, step=step)
    evidence = {"V̇ minus the exact form": str(residual)}
    if residual != 0:
        return Item(key, eq, claim, "chain rule along the closed loop, sympy expand",
                    REFUTED, evidence, premises=premises, basis=WITNESS)
    if not any(i <= step for i in ctrl.Dhat):
        return Item(key, eq, claim, "chain rule along the closed loop in χ coordinates, "
                    "sympy expand: residual 0", VERIFIED, evidence, premises=premises,
                    basis=EXACT)
    gap = _printed_gap(ctrl, step, adaptive_law)
    evidence["printed right-hand side minus V̇ at χ = 0"] = str(gap)
    return Item(key, eq, claim, "chain rule along the closed loop, sympy expand; the printed "
                "equality's residual at χ = 0", CORRECTED if gap != 0 else VERIFIED, evidence,
                correction=LESS_EQUAL, premises=premises, basis=EXACT,
                readings=(("as printed, '='", REFUTED if gap != 0 else VERIFIED),
                          ("'=' read as '≤' (lost in extraction or a misprint)", VERIFIED)))


def lyapunov_steps(ctrl: Controller) -> list[Item]:
    """(20), (30), (41), (53) and (54)."""
    items = []
    previous: tuple[str, ...] = ()
    for step in range(1, ctrl.n + 1):
        key, eq = STEP[step]
        items.append(_equality(ctrl, step, False, key, eq,
                               f"V̇{step} after substituting the virtual controls"
                               + (" (with 0.2785 c D, printed '=')"
                                  if any(i <= step for i in ctrl.Dhat) else ""), previous))
        previous = (key,)
    items.append(_equality(ctrl, ctrl.n, True, "54", "(50)-(51), (54)",
                           "V̇4 with the adaptive laws: … + 0.2785 c D + (λ_m/γ) D̃_m D̂_m "
                           "(printed '=')", ("53",)))
    return items


def xi_rate(ctrl: Controller) -> Item:
    """(61)-(63): V̇5 = Σ ξ_i ξ̇_i, against the printed sum."""
    xi, abar, virtual, G, g = ctrl.xi, ctrl.abar, ctrl.virtual, ctrl.gains, ctrl.system.g
    V5 = sum(q ** 2 for q in xi.values()) / 2
    rate = sp.expand(sum(sp.diff(V5, q) * ctrl.rates[q] for q in xi.values()))
    filt = sum(g[i - 1] * xi[i] * (abar[i + 1] - virtual[i + 1]) for i in range(1, ctrl.n))
    exact = filt + sum(-G[f"k{i}"] * q ** 2 - G[f"l{i}"] * q * sp.sign(q) for i, q in xi.items())
    printed = exact + G[f"l{ctrl.n}"] * xi[ctrl.n] * sp.sign(xi[ctrl.n])  # Σ l_i|ξ_i| to 3
    ok, printed_ok = sp.expand(rate - exact) == 0, sp.expand(rate - printed) == 0
    return Item("61-63", "(61)-(63)", "V̇5 = −Σ k_i ξ_i² − Σ_{i=1}^{3} l_i |ξ_i| + ξ1(ᾱ2 − α2) "
                "+ a3 ξ2(ᾱ3 − α3) + ξ3(ᾱ4 − α4)", "sympy expand of Σ ξ_i ξ̇_i with (13), (23), "
                "(34), (44)", (VERIFIED if printed_ok else CORRECTED) if ok else REFUTED,
                {"residual, exact form": str(sp.expand(rate - exact)),
                 "residual, printed form": str(sp.expand(rate - printed))},
                correction="the switching sum runs to 4: −Σ_{i=1}^{4} l_i |ξ_i| (the middle "
                           "line of (64) has the l4 term)", basis=EXACT)
