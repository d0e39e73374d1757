"""The audit for a model other than the paper's gear train: the generic theorem at its gains.

The paper's printed equations (20)-(64) belong to the paper's plant; their step-by-step
audit (:func:`~ehbfta.derivation.audit.run_audit`) runs only there.  For any other
strict-feedback model this answers the user's question, "does the proof cover my
controller?", in two parts:

1. **The Lyapunov identities, re-derived for this system**: V̇_i along the closed loop
   equals the canonical right-hand side of (20)/(30)/(41)/(53)-(54) written for order n
   (:func:`~ehbfta.derivation.lyapunov.identity_residual`, exact: sympy expands the
   difference to 0, or the residual is shown).
2. **The corrected theorem's conditions and constants at the model's gains**
   (:func:`~.theorem.conditions_at`): 2k_i > l_i, λ_m > μβ', l_i > g_i η_i with the
   command-filter errors η_i measured along a run, l_n > 0; σ', β', b' of the corrected
   (56) (:func:`~.formulas.corrected`, μ and the splits by :func:`~.formulas.best_split`), the
   residual set V̄ of Lemma 1 and |χ_i| <= √(2V̄), and the settling-time bound T1 of (60)
   from the run's V(0).  A failing condition is named with its margin.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp

from ..backstepping import Controller
from ..derive import Derivation
from ..lyapunov import identity_residual
from ..numeric import Trajectory
from . import inequalities, output_feedback
from .formulas import ETA, KAPPA, MU, b_floor, best_split, corrected, first, p_of, printed
from .theorem import Condition, conditions_at, filter_assumption
from .trajectory import filter_errors
from .verdicts import EXACT, REFUTED, RESTS, VERIFIED, Item, resolve


@dataclass(frozen=True)
class GeneralAudit:
    """What :func:`audit_model` found for one model."""

    identities: dict[str, str]  # strategy -> "0" (verified) or the residual
    conditions: list[Condition]
    constants: dict[str, float]  # σ', β', b', p, μ, V̄, |χ| bound, V(0), T1
    items: list[Item]  # the corrected theorem's proof for this model, resolved

    @property
    def failures(self) -> list[str]:
        """The conditions that fail at the gains, any identity that is not 0, and any step
        of the proof that is refuted or rests on a refuted one."""
        bad = [f"identity of the {s} design: residual {r}" for s, r in self.identities.items()
               if r != "0"]
        bad += [f"proof step {i.id} ({i.eq}): {i.verdict}" for i in self.items
                if i.verdict in (REFUTED, RESTS)]
        return bad + [c.text for c in self.conditions if c.holds is False]

    def markdown(self, run_name: str) -> list[str]:
        lines = ["The paper's printed proof is the paper's plant's; for this model the audit "
                 "re-derives the Lyapunov identities and checks the corrected Theorem 1 "
                 "(docs/findings.md) at the model's gains.", "",
                 "| design | V̇ identity (sympy, exact) |", "|---|---|"]
        lines += [f"| {s} | {'verified: V̇ − RHS = 0' if r == '0' else 'REFUTED: ' + r} |"
                  for s, r in self.identities.items()]
        lines += ["", "The corrected theorem's proof for this model, step by step (each "
                  "verdict computed by its check, then carried down the premises):", "",
                  "| step | claim | method | verdict | rests on |", "|---|---|---|---|---|"]
        lines += [f"| {i.id} ({i.eq}) | {i.claim} | {i.method} | {i.verdict}"
                  + (f" ({', '.join(i.chain)})" if i.chain else "") + " | "
                  + (", ".join(i.premises) or "—") + " |" for i in self.items]
        lines += ["", f"Conditions at the gains (η_i measured along {run_name}, t ≥ 0.5 s):",
                  "", "| condition | holds | margin (left/right) |", "|---|---|---|"]
        lines += [f"| {c.text} | {'yes' if c.holds else 'no' if c.holds is False else '—'} "
                  f"| {c.margin:.4g} |" for c in self.conditions]
        k = self.constants
        failures = self.failures
        lines += ["", "Constants of the corrected (56) at the gains: "
                  f"σ' = {k['sigma']:.4g}, β' = {k['beta']:.4g}, b' = {k['b']:.4g}, "
                  f"p = {k['p']:.4g}, μ = {k['mu']:.4g} (μ and the splits of (55), (57) "
                  "chosen to make the residual set smallest).  The design itself puts a "
                  "floor under b': its (55) term Σ l_i/(2ν_i) needs ν_i < 2k_i/l_i for "
                  f"σ' > 0, so b' > Σ l_i²/(4k_i) + κ Σ c_m D_m = {k['b floor']:.4g}, and "
                  "the conditions "
                  "need l_i > g_i η_i, so the residual set cannot be made smaller than the "
                  "filter errors allow.", ""]
        if failures:
            lines.append("Where a condition fails the theorem does not apply, so no residual "
                         "set or settling time is quoted.")
        else:
            observed = k["observed max |chi_1| after T"]
            ratio = (f"{k['chi_bound'] / observed:.3g}× the observed worst |χ_1| = "
                     f"{observed:.4g}" if observed == observed and observed > 0 else
                     "no sample of the run lies after T to compare with")
            t1p = k["T1'"]
            lines.append(f"Residual set V̄ = {k['residual']:.4g}: |χ_i| ≤ {k['chi_bound']:.4g} "
                         f"(certified) once it is reached, {ratio}.  From V(0) = "
                         f"{k['V0']:.4g}: the power set by T1 ≤ {k['T1']:.4g} s (60), the "
                         f"linear set by T1' ≤ {t1p:.4g} s, both by T = {k['T']:.4g} s.")
        lines.append("")
        lines.append("**Verdict: the corrected theorem covers this controller at these "
                     "gains** (its remaining premise is the command-filter lemma, an external "
                     "result)." if not failures else
                     f"**Verdict: the theorem does not cover these gains**: {len(failures)} "
                     f"condition(s) fail: {'; '.join(failures)}.")
        return lines

    def to_json(self) -> dict:
        """Plain data; a number that is not finite (a margin against 0, a time never
        reached) is null, which JSON has, where NaN and Infinity it has not."""
        def number(v: float) -> float | None:
            return float(v) if math.isfinite(v) else None
        return {"identities": self.identities,
                "items": [{"id": i.id, "eq": i.eq, "claim": i.claim, "method": i.method,
                           "verdict": i.verdict, "basis": i.basis, "premises": list(i.premises),
                           "chain": list(i.chain),
                           "evidence": json.loads(json.dumps(i.evidence, default=str))}
                          for i in self.items],
                "constants": {k: number(v) for k, v in self.constants.items()},
                "conditions": [{"condition": c.text, "holds": c.holds,
                                "margin": number(c.margin)} for c in self.conditions],
                "failures": self.failures}

    def json_text(self) -> str:
        """:meth:`to_json` as the text of an ``audit.json``."""
        return json.dumps(self.to_json(), indent=1, sort_keys=True, allow_nan=False) + "\n"


def model_symbols(deriv: Derivation, ctrl: Controller) -> dict[sp.Symbol, float]:
    """Every symbol the formulas use at the model's values: gains, plant parameters, the
    named coefficients and the bounds D_m."""
    plant = deriv.model.plant_values()
    values = {g: deriv.model.gain_values()[name] for name, g in ctrl.gains.items()}
    subs = {p: plant[p.name] for p in deriv.plant.params if math.isfinite(plant[p.name])}
    values |= {ctrl.D[i]: float(deriv.plant.bounds[i].subs(subs)) for i in ctrl.Dhat}
    values |= dict(subs)
    return values | {sp.Symbol(k, real=True): float(v.subs(subs))
                     for k, v in deriv.plant.coefficients.items()}


def audit_model(deriv: Derivation, run: Trajectory, y_r: np.ndarray) -> GeneralAudit:
    """The audit of any model (module docstring) along ``run`` of its finite-time design,
    whose reference is ``y_r`` (at every sample of ``run.t``)."""
    residuals = {name: identity_residual(c) for name, c in deriv.controllers.items()}
    identities = {name: str(r) for name, r in residuals.items()}
    ctrl = deriv.controllers["finite_time"]
    base = model_symbols(deriv, ctrl)
    split, residual = best_split(ctrl, base)
    values = base | split
    mu = split[MU]
    sigma, beta, b = corrected(ctrl, KAPPA).at(values)
    p = float(p_of(ctrl).xreplace(values))
    eta = filter_errors(run, ctrl.n)
    items = proof_items(deriv, ctrl, values, eta, identity=residuals["finite_time"])
    conditions = conditions_at(ctrl, values, mu, beta, eta)
    n = ctrl.n  # χ_1 = x_1 − y_r, χ_i = x_i − ᾱ_i (ξ(0) = 0, D̂(0) = 0); c = (ᾱ_2.., ξ.., D̂..)
    chi0 = [run.x[0, 0] - y_r[0]] + [run.x[0, i] - run.c[0, i - 1] for i in range(1, n)]
    v0 = sum(c ** 2 for c in chi0) / 2 + (sum(values[ctrl.D[i]] ** 2 for i in ctrl.Dhat) / (
        2 * values[ctrl.gains["gamma"]]) if ctrl.Dhat else 0.0)
    eta_l = float(ETA)
    # Lemma 1: the power set within T1 of (60), the linear set within T1' (outside it
    # V̇ <= −ησ'V); both invariant, so their intersection by the later of the two
    t_power = (math.log((sigma * v0 ** (1 - p) + eta_l * beta) / (eta_l * beta))
               / (sigma * (1 - p)) if sigma > 0 else math.inf)
    level = b / ((1 - eta_l) * sigma) if sigma > 0 else math.inf
    t_linear = math.log(v0 / level) / (eta_l * sigma) if v0 > level else 0.0
    floor = float(b_floor(ctrl).xreplace(values))
    xi1 = run.c[:, list(ctrl.states).index(ctrl.xi[1])]
    chi1 = np.abs(run.x[:, 0] - y_r - xi1)
    after = run.t >= max(t_power, t_linear)
    observed = float(chi1[after].max()) if after.any() else math.nan
    constants = {"sigma": sigma, "beta": beta, "b": b, "p": p, "mu": mu, "residual": residual,
                 "chi_bound": float(np.sqrt(2 * residual)), "V0": v0, "T1": t_power,
                 "T1'": t_linear, "T": max(t_power, t_linear), "b floor": floor,
                 "observed max |chi_1| after T": observed}
    return GeneralAudit(identities, conditions, constants, items)


def proof_items(deriv: Derivation, ctrl: Controller, values: dict[sp.Symbol, float],
                eta: dict[str, float] | None, kappa: sp.Rational = KAPPA,
                identity: sp.Expr | None = None) -> list[Item]:
    """The corrected Theorem 1 for this model as a graph of checked steps (the same checks
    as the paper's audit, on this model's design): its V̇ identity, |Δ_m| <= D_m from its
    elements, (31), the Young splits, the first inequality for any split, the power steps,
    σ', β', b' and the corrected (56), the filter lemma [43] (external), and the theorem,
    whose verdict follows from theirs (:func:`~.verdicts.resolve`).  ``identity``: V̇ − RHS
    of ``ctrl`` if the caller has it (:func:`~..lyapunov.identity_residual`)."""
    identity = identity_residual(ctrl) if identity is None else identity
    cb = corrected(ctrl, kappa)
    items = [
        Item("54", "(53)-(54), this model", "V̇_n along the closed loop = the canonical "
             "right-hand side (adaptive laws substituted)", "sympy: the difference, expanded",
             VERIFIED if identity == 0 else REFUTED, {"V̇ − RHS": str(identity)}, basis=EXACT),
        inequalities.element_bounds(deriv.plant),
        inequalities.tanh_inequality(Fraction(int(kappa.p), int(kappa.q))),
        inequalities.young(), inequalities.completion(),
        *((inequalities.smooth_power_bound(ctrl, values),
           inequalities.smooth_power_slope(ctrl, values)) if ctrl.delta else ()),
        inequalities.first_inequality(ctrl, first(ctrl, kappa), kappa, split=True),
        inequalities.power_identity(ctrl),
        inequalities.corrected_sigma(ctrl, cb),
        inequalities.corrected_beta(ctrl, cb, printed(ctrl, kappa)),
        inequalities.corrected_b(ctrl, cb, first(ctrl, kappa), values),
        inequalities.subadditivity(ctrl), inequalities.corrected_56(ctrl, cb, values),
        filter_assumption(eta, values, ctrl),
        Item("theorem-corrected", "Theorem 1, corrected, this model", "practical finite-time "
             "stability: V_n enters Lemma 1's residual set in finite time, |χ_i| <= √(2V̄) "
             "there, under the conditions evaluated below", "composed from the steps it "
             "rests on", VERIFIED, premises=("56c", "filter")),
    ]
    if deriv.observer is not None:
        items += output_feedback.items(deriv.plant, deriv.observer, ctrl,
                                       deriv.model.plant_values(), "theorem-corrected")
    return resolve(items)


__all__ = ["GeneralAudit", "audit_model"]
