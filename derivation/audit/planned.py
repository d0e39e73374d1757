"""The planned strategy (not in the paper): what the proof still gives with a planner.

The planner's model state m gives the law its reference (ᾱ_1 = m_1 for y_r) and
feedforward (ᾱ_i = m_i + δ̄_i, the filters on the corrections only), so
x1 − y_r = χ_1 + ξ_1 + (m_1 − y_r):

* the χ dynamics, hence (53)-(54) and the χ part of the proof, are those of the
  saturation-aware design with Δ_i replaced by Δ_i(x) − Δ̂_i(m), the remainder's variation
  between plant and plan (for the gear train's dead zone d in [−hα, 0], again within
  hα): checked as an exact identity;
* on the model (x = m, δ̄ = ξ = D̂ = 0) the law is the plan, α_{i+1} = m_{i+1} and
  u_c = v: the filter errors η_i of the ξ bound (the saturation-aware input-to-state item)
  are then 0, and with |v| <= share·u_max the limit is not reached: ξ stays 0;
* the plan's own error m_1 − y_r comes from no proof: it is what the planner trades
  against the limit, measured on the references (the report's causal table).
"""

from __future__ import annotations

import sympy as sp

from ..backstepping import Controller
from ..lyapunov import identity_residual
from .verdicts import EXACT, REFUTED, VERIFIED, Item


def identity(ctrl: Controller) -> Item:
    """(53)-(54) along the planned loop: V̇ against the exact (54) with Δ_i − Δ̂_i."""
    residual = identity_residual(ctrl, adaptive_law=True)
    return Item("plan-54", "(53)-(54), planned", "V̇4 is that of the saturation-aware design "
                "with Δ_i − Δ̂_i in place of Δ_i, whatever the plan", "chain rule along the "
                "closed loop with ᾱ_i = m_i + δ̄_i, the planner's model m' = f(m) + g m_next "
                "+ Δ̂ and the filters on the corrections δ̄_i, sympy expand against the exact "
                "(54)",
                VERIFIED if residual == 0 else REFUTED, {"residual": str(residual)},
                correction="D_m must bound |Δ_i(x) − Δ̂_i(m)|, not |Δ_i|",
                premises=("sat-54",), basis=EXACT)


def on_model(ctrl: Controller) -> Item:
    """The law on the model: α_{i+1} − m_{i+1} and u_c − v with x = m, δ̄ = ξ = D̂ = 0."""
    sys = ctrl.system
    rest = {x: ctrl.plan[i] for i, x in enumerate(sys.x, start=1)}
    rest |= dict.fromkeys((*ctrl.abar.values(), *ctrl.xi.values(), *ctrl.Dhat.values()), 0)
    gaps = {}
    for i in range(2, ctrl.n + 2):
        law = ctrl.laws[i]
        for j in range(i - 1, 1, -1):  # the law in the states: lower virtual controls in
            law = law.xreplace({ctrl.virtual[j]: ctrl.laws[j]})
        name = f"α{i} − m{i}" if i <= ctrl.n else "u_c − v"
        gaps[name] = sp.simplify(law.xreplace(rest) - ctrl.plan[i])
    exact = all(g == 0 for g in gaps.values())
    return Item("plan-model", "the planned law on the model", "with x = m, δ̄ = ξ = D̂ = 0 "
                "the law is the plan: α_{i+1} = m_{i+1}, u_c = v", "each law with the lower ones "
                "substituted, at x = m, δ̄ = ξ = D̂ = 0, sympy simplify",
                VERIFIED if exact else REFUTED, {k: str(v) for k, v in gaps.items()},
                correction="x1 − y_r = χ_1 + ξ_1 + (m_1 − y_r): on the model ξ is not "
                           "driven (the sat-iss bound with η_i = 0) and the last term, the "
                           "planner's own error, is measured, not proved", basis=EXACT)


def items(ctrl: Controller) -> list[Item]:
    """The planned strategy's items, in the audit's order."""
    return [identity(ctrl), on_model(ctrl)]
