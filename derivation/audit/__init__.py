"""Audit of the paper's stability proof (Section 3.2): which steps hold, which need a
correction, which fail, with evidence that can be re-run.

:func:`run_audit` checks every step; :mod:`.report` writes ``audit.md`` and
``audit.json``.  Arguments let a deliberately wrong κ, σ or controller be
audited instead of the paper's, which must turn the verdicts.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..backstepping import Controller
from ..derive import Derivation
from . import steps
from .constants import KAPPA_PRINTED, constants, with_kappa
from .trajectory import Along, along_run, v4dot_function
from .verdicts import CORRECTED, NOT_CHECKABLE, REFUTED, VERIFIED, Item

__all__ = ["CORRECTED", "NOT_CHECKABLE", "REFUTED", "VERIFIED", "Audit", "Item", "run_audit"]


@dataclass(frozen=True)
class Audit:
    items: list[Item]
    along: Along | None

    def count(self, verdict: str) -> int:
        return sum(i.verdict == verdict for i in self.items)

    @property
    def unproven(self) -> bool:
        """Anything refuted or not checkable (what ``--strict`` fails on)."""
        return any(i.verdict in (REFUTED, NOT_CHECKABLE) for i in self.items)


def run_audit(deriv: Derivation, reference: tuple[np.ndarray, np.ndarray, np.ndarray] | None,
              kappa: Fraction = KAPPA_PRINTED, controller: Controller | None = None,
              sigma: float | None = None, search_samples: int = 100000) -> Audit:
    """Audit every step; ``reference`` = (t, y_r, ẏ_r) of the run to check along (or None)."""
    ctrl = controller or deriv.controllers["finite_time"]
    c = with_kappa(constants(deriv), kappa)
    values = deriv.model.plant_values() | deriv.model.gain_values()
    items = steps.step_identities(ctrl, kappa)
    items.append(steps.adaptive_identity(ctrl))
    items.append(steps.tanh_inequality(kappa))
    items += [steps.young(c), steps.completion(c)]
    parts = [i for i in items if i.eq in ("(31)", "(50)-(51), (54)", "(55)", "(57)")]
    bound = steps.bound_56(c, parts, sigma)
    items += bound
    items.append(steps.vdot_search(c, v4dot_function(deriv, values), samples=search_samples))
    lemma = steps.lemma1(c)
    items += lemma
    items += steps.xi_subsystem(ctrl, c)
    along = None
    if reference is not None:
        along = along_run(deriv, c, *reference)
        items.append(steps.filter_assumption(along.filter_error, c.l, c.a3))
        items.append(_along_item(along))
    corrected = _corrected(bound[-1])
    items.append(corrected)
    items += steps.theorem1(corrected, lemma[0])
    return Audit(items, along)


def _corrected(printed_56: Item) -> Item:
    """The corrected (56) as its own item: verified when its obligations all hold."""
    ok = printed_56.evidence.get("corrected obligations hold", False)
    return Item("(56) corrected", printed_56.correction, "term by term: exact coefficient "
                "signs, sympy (concavity of x^p), arb bisection (subadditivity)",
                VERIFIED if ok else REFUTED,
                {k: v for k, v in printed_56.evidence.items()
                 if k.startswith(("corrected", "AM-GM", "lambda", "subadditivity"))})


def _along_item(along: Along) -> Item:
    printed, corrected = along.violation_printed, along.violation_corrected
    return Item("(56) along the ramp run", "V̇4(t) <= −σ V4(t) − β V4(t)^p + b at every sample",
                f"derivation's numeric evaluation of Exp. 1 without torque limit, "
                f"{len(along.t)} samples; exact (54) with the dead zone's Δd1, Δd2",
                REFUTED if printed > 0 else VERIFIED if corrected <= 0 else CORRECTED,
                {"max violation, printed constants": printed,
                 "max violation, corrected constants": corrected,
                 "max V4": float(np.max(along.V4))})
