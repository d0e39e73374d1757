"""Audit of the paper's stability proof (Section 3.2): which steps hold, which need a
correction, which fail, as a graph of steps whose verdicts propagate.

:func:`run_audit` checks every step (on formulas, for every admissible value of
the design constants, wherever the step allows it), then resolves the graph:
a refuted step marks everything resting on it.  :mod:`.report` writes
``audit.md``, ``audit.json`` and ``errata.md``.  Arguments let a deliberately
wrong controller or wrong constants be audited instead of the paper's, which
must turn the verdicts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy as sp

from ehbfta.base import processes
from ehbfta.base.progress import Say, counter, quiet

from ..backstepping import Controller
from ..derive import Derivation
from ..numeric import Trajectory
from . import identities, inequalities, lemma, output_feedback, planned, saturation, theorem
from .formulas import (
    KAPPA,
    MU,
    Bound,
    SplitSearch,
    corrected,
    first,
    floor_level,
    p_of,
    printed,
)
from .trajectory import Along, along_run, filter_errors, v4dot_function
from .verdicts import (
    CONDITIONAL,
    CORRECTED,
    NOT_CHECKABLE,
    REFUTED,
    RESTS,
    SAMPLED,
    VERIFIED,
    Item,
    resolve,
)

__all__ = ["CONDITIONAL", "CORRECTED", "NOT_CHECKABLE", "REFUTED", "RESTS", "VERIFIED", "Audit",
           "Item", "run_audit"]

REFERENCE_GAINS = {"k1": 4.0, "k2": 4.0, "k3": 40.0, "k4": 40.0, "l1": 0.05, "l2": 0.05,
                   "l3": 0.05, "l4": 0.05, "s1": 0.4, "s2": 0.4, "s3": 4.0, "s4": 4.0, "r": 0.5,
                   "c2": 0.01, "c4": 0.01, "gamma": 1.0, "lambda1": 1.0, "lambda2": 1.0,
                   "eps2": 0.02, "eps3": 0.008, "eps4": 0.008}
"""A second admissible point (moderate gains) where the reachable-set search also looks:
a counterexample at any admissible point refutes a claim made for all of them."""


@dataclass(frozen=True)
class LimitedRun:
    """A run of the saturation-aware strategy under a torque limit, and its gains."""

    trajectory: Trajectory
    u_max: float
    gains: dict[str, float]
    experiment: str  # its title in the report


@dataclass(frozen=True)
class Audit:
    items: list[Item]
    along: Along | None
    mu: float
    printed: Bound
    corrected: Bound
    conditions: list[theorem.Condition]  # of the corrected Theorem 1, at the model's gains

    def count(self, verdict: str) -> int:
        return sum(i.verdict == verdict for i in self.items)

    def item(self, key: str) -> Item:
        return next(i for i in self.items if i.id == key)

    @property
    def gate_failures(self) -> list[str]:
        """Why the corrected theorem does not cover this design (empty: it does): each
        condition that fails at the model's gains or could not be evaluated, and a run that
        leaves the theorem's residual bound."""
        failed = [f"{c.text} fails" if c.holds is False else c.text
                  for c in self.conditions if not c.holds]
        along = next((i for i in self.items if i.id == "residual-along"), None)
        if along is not None and along.verdict in (REFUTED, RESTS):
            failed.append(f"the run leaves the residual bound ({along.verdict})")
        return failed

    @property
    def unproven(self) -> bool:
        """Anything refuted, resting on a refutation, not checkable or conditional on what
        is not (--strict fails)."""
        return any(i.verdict in (REFUTED, RESTS, NOT_CHECKABLE, CONDITIONAL)
                   for i in self.items)


def _groups(say: Say, total: int) -> Callable[[str | None], None]:
    """Announce each group of checks; the bar counts the groups finished (None: the last)."""
    step = counter(say, "audit", total)
    started = False

    def begin(name: str | None) -> None:
        nonlocal started
        if started:
            step()
        started = True
        if name is not None:
            say(f"audit: {name}")

    return begin


def model_values(deriv: Derivation, ctrl: Controller, gains: dict[str, float]
                 ) -> dict[sp.Symbol, float]:
    """Every symbol the audit's formulas use, at the model's values (D_m from eqs. 7-8)."""
    plant = deriv.model.plant_values()
    values = {g: gains[name] for name, g in ctrl.gains.items()}
    subs = {p: plant[p.name] for p in deriv.plant.params if p.name in plant}
    values |= {ctrl.D[i]: float(deriv.plant.bounds[i].subs(subs)) for i in ctrl.Dhat}
    values |= {p: v for p, v in subs.items() if np.isfinite(v)}
    values |= {sp.Symbol(k, real=True): float(v.subs(subs))
               for k, v in deriv.plant.coefficients.items()}
    return values


def run_audit(deriv: Derivation, run: tuple[Trajectory, np.ndarray] | None = None,
              saturated_run: LimitedRun | None = None,
              kappa: sp.Rational = KAPPA, controller: Controller | None = None,
              printed_bound: Bound | None = None, corrected_bound: Bound | None = None,
              say: Say = quiet, search_samples: int = 100000) -> Audit:
    """Audit every step of the paper's proof (eqs. 20-64) for one model.

    Parameters
    ----------
    deriv : Derivation
        The model's derivation; its finite-time controller is audited.
    run : tuple[Trajectory, np.ndarray] | None, optional
        (trajectory, y_r) of a run without a torque limit, for the along-run checks
        (None: those items are left out).
    saturated_run : LimitedRun | None, optional
        The saturation-aware strategy under a limit, for the input-to-state items.
    kappa : sp.Rational, optional
        κ of (31) (default: the printed 0.2785); a mutant passes another value.
    controller : Controller | None, optional
        The controller to audit instead of the derived finite-time one (mutants).
    printed_bound, corrected_bound : Bound | None, optional
        The printed and the corrected (56) (default: as derived); mutants pass others.
    say : Say, optional
        Progress lines.
    search_samples : int, optional
        Start points of the reachable-state search for a witness against (56).

    Returns
    -------
    Audit
        Every item with its verdict, evidence and premises.
    """
    ctrl = controller or deriv.controllers["finite_time"]
    k = sp.Rational(kappa)
    base = model_values(deriv, ctrl, deriv.model.gain_values())
    pb = printed_bound or printed(ctrl, k)
    search = SplitSearch(ctrl, base, k)
    split, _ = search.best()
    values = base | split
    mu = values[MU]
    cb = corrected_bound or corrected(ctrl, k)
    p = float(p_of(ctrl).xreplace(values))
    items: list[Item] = []
    group = _groups(say, 7 if run is not None else 6)
    with processes.pool(1) as pool:  # the numeric search runs beside the symbolic checks
        reachable = pool.submit(_reachable, deriv, ctrl, k, search_samples)
        group("(20)-(54), the Lyapunov identities")
        items += identities.lyapunov_steps(ctrl)
        group("(31), (55), (57) and (56)")
        items += [inequalities.element_bounds(deriv.plant),
                  inequalities.tanh_inequality(Fraction(int(k.p), int(k.q))), inequalities.young(),
                  inequalities.completion(),
                  *((inequalities.smooth_power_bound(ctrl, values),
                     inequalities.smooth_power_slope(ctrl, values)) if ctrl.delta else ()),
                  inequalities.first_inequality(ctrl, pb, k),
                  inequalities.first_inequality(ctrl, first(ctrl, k), k, split=True),
                  inequalities.printed_56(ctrl, pb, values), inequalities.power_identity(ctrl),
                  inequalities.coefficients(ctrl, pb, "56-chi", "the printed")]
        searched_at = len(items)  # its item goes here once the search is done
        group("the corrected (56)")
        items += [inequalities.corrected_sigma(ctrl, cb), inequalities.corrected_beta(ctrl, cb, pb),
                  inequalities.corrected_b(ctrl, cb, first(ctrl, k), values),
                  inequalities.subadditivity(ctrl), inequalities.corrected_56(ctrl, cb, values)]
        group("Lemma 1, (58)-(60), (61)-(64)")
        items += [lemma.settling_T1(cb), lemma.comparison_runs(cb, values, p),
                  lemma.lemma_conclusion(cb, pb, values, p), lemma.chi_bound(cb, values, p),
                  identities.xi_rate(ctrl)]
        along = None
        if run is not None:
            group("along the ramp run")
            along = along_run(deriv, ctrl, run[0], run[1], pb, cb, values)
        items += [theorem.filter_assumption(along.filter_error if along else None, values, ctrl),
                  lemma.xi_printed(ctrl, values), lemma.xi_corrected(ctrl), lemma.settling_T3()]
        if along is not None:
            items += _along_items(along)
        chi_bound = items[[i.id for i in items].index("59")].evidence
        residual = chi_bound["residual V (both sets of Lemma 1, η = 1/2)"]
        items += [theorem.unknown_coefficients(ctrl), theorem.solutions(ctrl),
                  theorem.theorem_printed(("56c", "58", "64c", "filter")),
                  theorem.conclusion_printed(),
                  theorem.theorem_corrected(values, mu, residual, float(np.sqrt(2 * residual)),
                                            ("56c", "58", "59", "64c", "T3", "filter"),
                                            search.best(eta=0.0)[1],
                                            search.best(joint=False)[1],
                                            floor_level(ctrl, base, k)),
                  theorem.residual_along(along.max_chi_settled if along else None,
                                         float(np.sqrt(2 * residual)))]
        if deriv.observer is not None:
            items += output_feedback.items(deriv.plant, deriv.observer, ctrl,
                                           deriv.model.plant_values(), "theorem-corrected")
        group("the saturation-aware strategy")
        items += _saturation_items(deriv, saturated_run, along)
        if deriv.planned is not None:
            group("the planned strategy")
            items += planned.items(deriv.planned)
        group("(56) against V̇4 over the reachable states")
        items.insert(searched_at, reachable.result())
    group(None)
    conditions = theorem.conditions_at(ctrl, values, mu, float(cb.beta.xreplace(values)),
                                       along.filter_error if along else None)
    return Audit(resolve(items), along, mu, pb, cb, conditions)


def _reachable(deriv: Derivation, ctrl: Controller, k: sp.Expr, samples: int) -> Item:
    evidence: dict = {"reachable set": "χ_i in [−2, 2], sign ξ_i in {−1, 0, 1}, d in [−hα, 0] "
                                       "(Δ_1 = N0 d/J_l, Δ_2 = −d/J_m), D̂_m in [0, 10 D_m]"}
    found = False
    model_gains = deriv.model.gain_values()
    reference = REFERENCE_GAINS | ({"delta": model_gains["delta"]} if ctrl.delta else {})
    for label, gains in (("model", model_gains), ("reference gains", reference)):
        at = model_values(deriv, ctrl, gains)
        v4dot = v4dot_function(deriv, ctrl, {s.name: v for s, v in at.items()})
        result = inequalities.reachable_search(ctrl, v4dot, printed(ctrl, k), at, label,
                                               samples=samples)
        evidence |= result
        found = found or result[f"{label}: counterexample"]
    evidence["reference gains"] = ", ".join(f"{n} = {v:g}" for n, v in REFERENCE_GAINS.items())
    return Item("56-V4dot", "(56) as a bound on V̇4", "V̇4 <= −σ V4 − β V4^((r+1)/2) + b with "
                "the printed constants", "seeded random search + Nelder-Mead over the states "
                "the closed loop can reach, on the exact (54), at the model's gains and at a "
                "second admissible point; the worst point re-checked at 50 digits",
                REFUTED if found else NOT_CHECKABLE, evidence, premises=("54",),
                correction="V̇4 <= −σ' V4 − β' V4^p + b' (the corrected (56)) holds instead",
                basis="counterexample, re-checked exactly" if found else SAMPLED)


def _along_items(along: Along) -> list[Item]:
    printed_v, corrected_v = along.violation_printed, along.violation_corrected
    samples = {"samples": len(along.t), "max V4": float(np.max(along.V4))}
    return [
        Item("56-along", "(56) along the ramp run", "V̇4(t) <= −σ V4(t) − β V4(t)^p + b at every "
             "sample", "the compiled C's Exp. 1 without torque limit; exact (54) with the dead "
             "zone's Δd1, Δd2", REFUTED if printed_v > 0 else VERIFIED,
             samples | {"max violation, printed constants": printed_v}, premises=("54",),
             basis=SAMPLED),
        Item("56c-along", "(56) corrected, along the ramp run", "V̇4(t) <= −σ' V4 − β' V4^p + b'",
             "the same run", REFUTED if corrected_v > 0 else VERIFIED,
             samples | {"max violation, corrected constants": corrected_v},
             premises=("56c",), basis=SAMPLED),
    ]


def _saturation_items(deriv: Derivation, saturated_run: LimitedRun | None,
                      along: Along | None) -> list[Item]:
    sat = deriv.controllers["saturated"]
    items = [saturation.identity(sat), saturation.xi_while_saturated(sat),
             saturation.iss_bound(), saturation.recovery()]
    if saturated_run is not None:
        run, u_max = saturated_run.trajectory, saturated_run.u_max
        values = model_values(deriv, sat, saturated_run.gains)
        xi = run.c[:, [i for i, q in enumerate(sat.states) if q.name.startswith("xi")]]
        g = [float(sp.sympify(v).xreplace(values)) for v in sat.system.g]
        G = {name: values[s] for name, s in sat.gains.items()}
        n, dt = sat.n, float(run.t[1] - run.t[0])
        # u − u_c from the Euler step of ξ̇_n = −k_n ξ_n − g_{n−1} ξ_{n−1} − l_n sign ξ_n
        # + g_n (u − u_c), the law the generated code integrates
        rate = np.diff(xi[:, -1]) / dt
        excess = (rate + G[f"k{n}"] * xi[:-1, -1] + g[n - 2] * xi[:-1, -2]
                  + G[f"l{n}"] * np.sign(xi[:-1, -1])) / g[-1]
        excess[np.abs(excess) < 1e-6 * (1 + np.abs(run.u))] = 0.0  # rounding, not saturation
        k_min = min(G[f"k{i}"] for i in range(1, n + 1))
        items.append(saturation.along(sat, run.t, xi, excess, filter_errors(run, n), g, k_min,
                                      u_max, saturated_run.experiment))
    return items
