"""The proof audit: each verdict with its evidence, the proof graph, and wrong inputs (run on
copies of the design, never by patching files) that must turn the verdicts."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path

import pytest
import sympy as sp
import z3
from flint import arb

from ehbfta.derivation.audit import (
    CONDITIONAL,
    CORRECTED,
    NOT_CHECKABLE,
    REFUTED,
    RESTS,
    VERIFIED,
    inequalities,
    run_audit,
)
from ehbfta.derivation.audit.formulas import corrected, first, printed
from ehbfta.derivation.audit.report import errata
from ehbfta.derivation.audit.tools import bisect_upper, z3_prove
from ehbfta.derivation.audit.verdicts import Item, resolve
from ehbfta.derivation.derive import derive
from ehbfta.proof import audit

from .helpers import run_cli

KAPPA_TRUE = 0.2784645427610738  # W(1/e), the Omega-type constant of (31)
QUICK = 2000  # search samples for the mutants (the verdicts they turn are formula checks)


@pytest.fixture(scope="module")
def result(deriv, tmp_path_factory):
    return audit(deriv, tmp_path_factory.mktemp("audit_build"))


def mutant(deriv, **kwargs):
    return run_audit(deriv, search_samples=QUICK, **kwargs)


def swapped(result, item: Item) -> dict[str, Item]:
    """The audit's graph with one item replaced by a mutant's check of it, resolved again:
    what a whole audit of the mutant gives where the mutant changes that step alone
    (test_sigma_prime_set_back_to_sigma_is_refuted runs the whole audit to show it)."""
    return {i.id: i for i in resolve([item if i.id == item.id else i for i in result.items])}


def split_values(deriv) -> dict:
    """The model's values with the μ and the splits the audit chose."""
    from ehbfta.derivation.audit import model_values
    from ehbfta.derivation.audit.formulas import best_split

    ctrl = deriv.controllers["finite_time"]
    base = model_values(deriv, ctrl, deriv.model.gain_values())
    return base | best_split(ctrl, base)[0]


def test_identities_and_the_equalities_that_read_less_or_equal(result) -> None:
    assert result.item("20").verdict == VERIFIED  # no disturbance in step 1: exact
    c2, d1, c4, d2 = sp.symbols("c2 D1 c4 D2")
    kappa = sp.Rational("0.2785")  # the printed constant the equalities carry
    for key, gap in {"30": kappa * c2 * d1, "41": kappa * c2 * d1,
                     "53": kappa * (c2 * d1 + c4 * d2), "54": kappa * (c2 * d1 + c4 * d2)}.items():
        item = result.item(key)
        assert item.verdict == CORRECTED and item.evidence["V̇ minus the exact form"] == "0"
        assert sp.sympify(item.evidence["printed right-hand side minus V̇ at χ = 0"]) == gap
        assert dict(item.readings)["as printed, '='"] == REFUTED


def test_tanh_inequality_and_kappa(result) -> None:
    item = result.item("31")
    assert item.verdict == VERIFIED
    for key in ("kappa = W(1/e)", "kappa from kappa = exp(-(kappa+1))",
                "kappa = max |x| - x tanh x"):
        assert item.evidence[key] == f"{KAPPA_TRUE:.10f}"
    assert item.evidence["margin printed - true"] == pytest.approx(0.2785 - KAPPA_TRUE, rel=1e-6)


def test_56_printed_refuted_for_every_parameter_corrected_proved(result) -> None:
    assert result.item("56a").verdict == VERIFIED
    printed_56 = result.item("56-printed")
    assert printed_56.verdict == REFUTED
    assert printed_56.evidence["excess / x − (λ_1 − σ), simplified"] == "0"
    for key in ("56-chi", "56c-sigma", "56c-beta", "56c-b", "56c-sub", "56c"):
        assert result.item(key).verdict == VERIFIED, key
    assert result.item("56c-b").evidence["b' − (b + M β c_μ)"] == "0"


def test_reachable_counterexample_for_v4dot(result) -> None:
    item = result.item("56-V4dot")
    assert item.verdict == REFUTED
    e = item.evidence
    assert e["reference gains: counterexample"]
    assert float(e["reference gains: margin at 50 digits"]) < 0
    # reachable: D̂ >= 0 (D̃ <= D) and the one-sided dead zone's signs
    assert e["reference gains: Delta"][0] <= 0 <= e["reference gains: Delta"][1]


def test_the_chi_zero_dhat_zero_point_violates_the_printed_bound(deriv) -> None:
    """χ = 0, D̂ = 0: V̇4 = 0 and V4 = Σ D²/(2γ); at the reference gains the printed
    right-hand side is −0.300 there (computed by hand from the printed constants)."""
    gamma, s, lam, l, c, r = 1.0, 0.4, 1.0, 0.05, 0.01, 0.5
    D1, D2 = 5 * 0.2 * 0.05 / 0.5, 0.2 * 0.05 / 0.01  # N0 h α / J_l, h α / J_m
    p = (r + 1) / 2
    V = (D1 ** 2 + D2 ** 2) / (2 * gamma)
    sigma, beta = min(2 * 4.0 - l, lam), s * 2 ** p
    b = 4 * l / 2 + 0.2785 * c * (D1 + D2) + lam * (D1 ** 2 + D2 ** 2) / (2 * gamma)
    assert -sigma * V - beta * V ** p + b == pytest.approx(-0.300, abs=1e-3)


def test_lemma_and_xi_steps(result) -> None:
    assert result.item("58").verdict == VERIFIED
    assert result.item("58").evidence["hitting time − printed T1"] == "0"
    assert result.item("lemma1-conclusion").verdict == REFUTED
    assert result.item("59").verdict == CORRECTED and len(result.item("59").readings) == 2
    assert result.item("61-63").verdict == CORRECTED
    assert result.item("64").verdict == REFUTED
    assert {v for _, v in result.item("64").readings} == {REFUTED}
    # (64c) and T3 are proved, given the filter lemma [43], which is not checkable here
    assert result.item("64c").verdict == CONDITIONAL and result.item("T3").verdict == CONDITIONAL
    assert result.item("64c").chain == ("filter",) == result.item("T3").chain
    assert result.item("filter").verdict == NOT_CHECKABLE
    # why [43] as stated does not cover the design: sig^r has an unbounded derivative at 0
    assert "oo" in result.item("filter").evidence.values()
    assert "Hölder" in result.item("filter").correction


def test_theorem_and_omissions(result) -> None:
    assert result.item("theorem-1").verdict == CONDITIONAL  # corrected, given [43]
    assert result.item("theorem-conclusion").verdict == REFUTED
    assert result.item("theorem-corrected").verdict == CONDITIONAL
    assert result.item("theorem-corrected").chain == ("filter",)
    assert result.item("known-coefficients").verdict == REFUTED
    assert result.item("solutions").verdict == NOT_CHECKABLE
    assert result.item("residual-along").verdict == CONDITIONAL


def test_saturation_section(result) -> None:
    assert result.item("sat-54").verdict == VERIFIED
    assert result.item("sat-64").verdict == REFUTED  # (64) fails while the limit is active
    assert result.item("sat-iss").verdict == CONDITIONAL  # on the filter lemma [43]
    assert result.item("sat-recovery").verdict == CONDITIONAL
    assert result.item("sat-along").evidence["time saturated"] > 0  # the run does saturate


def test_resolve_makes_what_rests_on_a_not_checkable_step_conditional() -> None:
    """One rule down the graph: not checkable ⇒ conditional (naming the step), and a
    refuted premise outweighs it; an item that is itself refuted stays refuted."""
    items = [Item("lemma", "", "", "", NOT_CHECKABLE), Item("a", "", "", "", REFUTED),
             Item("b", "", "", "", VERIFIED, premises=("lemma",)),
             Item("c", "", "", "", CORRECTED, premises=("b",)),
             Item("d", "", "", "", VERIFIED, premises=("c", "a")),
             Item("e", "", "", "", REFUTED, premises=("lemma",))]
    out = {i.id: i for i in resolve(items)}
    assert out["b"].verdict == CONDITIONAL and out["b"].chain == ("lemma",)
    assert out["c"].verdict == CONDITIONAL and out["c"].chain == ("lemma",)
    assert out["d"].verdict == RESTS and out["d"].chain == ("a",)
    assert out["e"].verdict == REFUTED


def test_errata_follow_the_verdicts(result, deriv) -> None:
    """The note states the corrected theorem as supported only as its verdict allows: at
    the paper preset conditional on [43], with the conditions that fail at its gains and
    no residual set; under a refuted adaptive law (γ's sign flipped in eq. 50) not at
    all, with the steps that fall listed."""
    note = errata(result)
    assert "## Theorem 1, as the proof supports it, conditional on (63)-(64), assumption" \
        in note
    assert "the theorem does not apply at the audited model: its conditions fail (l1 > eta1" \
        in note and "no residual set or settling time is quoted" in note
    assert "residual level V̄ =" not in note
    ctrl = deriv.controllers["finite_time"]
    dhat = ctrl.Dhat[2]
    rates = dict(ctrl.rates) | {dhat: ctrl.rates[dhat].subs(ctrl.gains["gamma"],
                                                            -ctrl.gains["gamma"])}
    broken = errata(mutant(deriv, controller=dataclasses.replace(ctrl, rates=rates)))
    assert "as the proof supports it" not in broken
    assert "## Theorem 1: the proof supports no corrected statement" in broken
    assert "## Steps that fall with a refuted premise" in broken and "← 54" in broken


def test_resolve_marks_everything_downstream_with_the_chain() -> None:
    items = [Item("a", "", "", "", REFUTED), Item("b", "", "", "", VERIFIED, premises=("a",)),
             Item("c", "", "", "", CORRECTED, premises=("b",)),
             Item("d", "", "", "", VERIFIED)]
    out = {i.id: i for i in resolve(items)}
    assert out["b"].verdict == RESTS and out["b"].chain == ("a",)
    assert out["c"].verdict == RESTS and out["c"].chain == ("b", "a")
    assert out["d"].verdict == VERIFIED
    with pytest.raises(ValueError, match="premises"):
        resolve([Item("x", "", "", "", VERIFIED, premises=("y",))])


# The five edits of the issue, each on a copy of the design


def test_b_prime_set_back_to_b_is_refuted(deriv, result) -> None:
    ctrl = deriv.controllers["finite_time"]
    wrong = dataclasses.replace(corrected(ctrl), b=printed(ctrl).b)
    item = inequalities.corrected_b(ctrl, wrong, first(ctrl), split_values(deriv))
    assert item.verdict == REFUTED
    out = swapped(result, item)
    assert out["56c"].verdict == RESTS and out["theorem-corrected"].verdict == RESTS


def test_regrouped_23_is_refuted_and_reaches_the_theorem(deriv) -> None:
    """ξ̇2 with a3 on the filter error only: a3(ᾱ3 − α3) + ξ3 instead of a3(ᾱ3 − α3 + ξ3)."""
    ctrl = deriv.controllers["finite_time"]
    xi2, xi3, a3 = ctrl.xi[2], ctrl.xi[3], ctrl.system.g[1]
    rates = dict(ctrl.rates) | {xi2: ctrl.rates[xi2] - a3 * xi3 + xi3}
    out = mutant(deriv, controller=dataclasses.replace(ctrl, rates=rates))
    assert out.item("20").verdict == VERIFIED
    for key in ("30", "41", "53", "54"):
        assert out.item(key).verdict == REFUTED, key
    for key in ("56a", "56c", "theorem-1", "theorem-corrected"):
        assert out.item(key).verdict == RESTS, key
    assert "54" in out.item("56c").chain


def test_flipped_chi_term_in_50_is_refuted_downstream(deriv) -> None:
    ctrl = deriv.controllers["finite_time"]
    dhat = ctrl.Dhat[2]
    rates = dict(ctrl.rates) | {dhat: ctrl.rates[dhat].subs(ctrl.gains["gamma"],
                                                            -ctrl.gains["gamma"])}
    out = mutant(deriv, controller=dataclasses.replace(ctrl, rates=rates))
    assert out.item("53").verdict == CORRECTED  # (53) keeps D̂ rates free
    assert out.item("54").verdict == REFUTED
    assert out.item("56c").verdict == RESTS and out.item("theorem-1").verdict == RESTS


def test_sigma_without_l_terms_is_refuted_on_formulas(deriv) -> None:
    """At the shipped gains: the check is on the formula, for all admissible values."""
    ctrl, G = deriv.controllers["finite_time"], deriv.controllers["finite_time"].gains
    bad = sp.Min(*(2 * G[f"k{i}"] for i in range(1, 5)), G["lambda1"], G["lambda2"])
    item = inequalities.coefficients(ctrl, dataclasses.replace(printed(ctrl), sigma=bad),
                                     "56-chi", "the printed")
    assert item.verdict == REFUTED and item.evidence["z3"] == "counterexample"


def test_small_l4_still_gets_the_counterexample_along_e4(deriv) -> None:
    """The issue's l4 = 0.01 at the old gains: l4 below l1..l3 (here a tenth of their least)."""
    model = deriv.model
    gains = dataclasses.replace(model.gains, l=(*model.gains.l[:3], min(model.gains.l[:3]) / 10))
    d = derive(dataclasses.replace(model, gains=gains))
    item = mutant(d).item("64")
    assert item.verdict == REFUTED
    assert item.evidence["at the model (η = 0): l4 < min(l1, l2, l3)"]
    assert item.evidence["slope at e = 0, reading √2 min(m1..m3), along e_4"] == "-l4 + mmin3"


def test_sigma_prime_set_back_to_sigma_is_refuted(deriv) -> None:
    ctrl = deriv.controllers["finite_time"]
    out = mutant(deriv, corrected_bound=dataclasses.replace(corrected(ctrl),
                                                            sigma=printed(ctrl).sigma))
    assert out.item("56c-sigma").verdict == REFUTED and out.item("56c").verdict == RESTS


def test_wrong_beta_prime_is_refuted(deriv, result) -> None:
    """β' = β as printed is right; a β' above it (2β) is what the check must catch."""
    ctrl = deriv.controllers["finite_time"]
    item = inequalities.corrected_beta(ctrl, dataclasses.replace(
        corrected(ctrl), beta=2 * printed(ctrl).beta), printed(ctrl))
    assert item.verdict == REFUTED and swapped(result, item)["56c"].verdict == RESTS


def test_wrong_kappa_is_refuted(deriv) -> None:
    out = mutant(deriv, kappa=Fraction(1, 5))
    item = out.item("31")
    assert item.verdict == REFUTED
    assert out.item("56a").verdict == RESTS  # it rests on (31)
    assert item.evidence["counterexample x = eps/c"] == pytest.approx((1 + KAPPA_TRUE) / 2,
                                                                      abs=0.2)


def test_tools_can_fail() -> None:
    x, d = z3.Reals("x D")
    wrong = z3_prove(x * (d - x) <= -x ** 2 / 2 + d ** 2 / 4)
    assert wrong.status == "counterexample"
    xv, dv = wrong.model["x"], wrong.model["D"]
    assert xv * (dv - xv) > -xv ** 2 / 2 + dv ** 2 / 4  # exact rationals
    below = bisect_upper(lambda t: 2 * t / ((2 * t).exp() + 1), 0, 8, arb("0.2784"))
    assert not below.proved and 0.6 < sum(below.stuck_box) / 2 < 0.7


@pytest.mark.slow
def test_the_paper_presets_gains_are_not_covered(result) -> None:
    """The filter errors of the ramp's corner exceed l_1 (η1 ≈ 1 rad/s against l1 = 0.048):
    the corrected theorem does not cover these gains, and says which condition fails."""
    failures = result.gate_failures
    assert any(f.startswith("l1 > eta1") and f.endswith("fails") for f in failures)
    assert all(c.holds for c in result.conditions if c.text.startswith("2 k"))


def test_audit_command_writes_the_errata(tmp_path: Path) -> None:
    out = run_cli("audit", "--out", tmp_path, "--build", tmp_path / "b", "--strict", "--gate")
    assert out.returncode == 1  # the paper's proof has refuted steps; its gains fail the gate
    assert "the corrected Theorem 1 does not cover these gains: " in out.stderr
    assert "[ehbfta] audit: (20)-(54)" in out.stderr  # progress as it goes
    data = json.loads((tmp_path / "audit.json").read_text())
    assert data["summary"][REFUTED] >= 1 and ["56c", "58-runs"] in data["graph"]["edges"]
    md = (tmp_path / "audit.md").read_text()
    assert "```mermaid" in md and "n_56c --> n_58_runs" in md
    errata = (tmp_path / "errata.md").read_text()
    assert "practical finite-time stability" in errata and "**(64)**" in errata


def test_a_wrong_disturbance_bound_is_refuted_and_reaches_the_theorem(deriv, result) -> None:
    """(7)-(8) audited branch by branch: D_1 = N0 h α / J_l holds on every branch of the
    dead zone; without N0 (h α / J_l) the branch θ >= α exceeds it, and the first
    inequality of (56), which needs |Δ_1| <= D_1 through (31), rests on the refutation."""
    item = result.item("7-8")
    assert item.verdict == VERIFIED and "56a" in [i.id for i in result.items
                                                  if "7-8" in i.premises]
    plant = deriv.plant
    n0 = next(p for p in plant.params if p.name == "N0")
    wrong = dataclasses.replace(plant, bounds={**plant.bounds, 2: plant.bounds[2] / n0})
    item = inequalities.element_bounds(wrong)
    assert item.verdict == REFUTED
    out = swapped(result, item)
    assert out["56a"].verdict == RESTS and out["56a"].chain[0] == "7-8"
    assert out["theorem-corrected"].verdict == RESTS


def test_a_wrong_exponent_refutes_the_power_steps(deriv, result) -> None:
    """The two power steps of (56), each proved as a formula: |χ|^(r+1) = 2^p (χ²/2)^p
    and Σ y_j^p >= (Σ y_j)^p (homogeneity, w^p − w = w^p (1 − w^(1−p)), monotonicity,
    1 − p >= 0).  With the exponent changed, p = (r+2)/2 in the first and p = r + 1 in
    the second, each is refuted at a witness, and the corrected (56) and the theorem
    rest on the refutation."""
    ctrl = deriv.controllers["finite_time"]
    r = ctrl.gains["r"]
    for key in ("56-pow", "56c-sub"):
        assert result.item(key).verdict == VERIFIED, key
        assert key in result.item("56c").premises
    assert "56-pow" in result.item("56-chi").premises
    assert all(result.item("56c-sub").evidence["steps"].values())
    wrong_pow = inequalities.power_identity(ctrl, p=(r + 2) / 2)
    assert wrong_pow.verdict == REFUTED
    assert sp.sympify(wrong_pow.evidence["difference at the witness"]) == 6 * sp.sqrt(3)
    wrong_sub = inequalities.subadditivity(ctrl, p=r + 1)
    assert wrong_sub.verdict == REFUTED and wrong_sub.evidence["witness y"] == [1, 1]
    for wrong in (wrong_pow, wrong_sub):
        items = resolve([wrong if i.id == wrong.id else i for i in result.items])
        found = {i.id: i for i in items}
        assert found["56c"].verdict == RESTS and wrong.id in found["56c"].chain
        assert found["theorem-corrected"].verdict == RESTS


def test_the_splits_are_proved_for_every_weight_and_chosen_jointly(deriv, result) -> None:
    """The Young splits of (55) and (57) hold for every weight ν_i, ω > 0 (z3), so the first
    inequality holds with b(ν, ω) (56a-split, exact); the corrected (56) rests on it, and
    μ, ν_i, ω chosen together give a residual level no larger than the paper's splits
    (ν_i = ω = 1) at the same μ.  Mutants: b(ν, ω) with the paper's l_i/2 and λD²/(2γ)
    leaves a residual; σ' without the factor (2 − ω) fails z3 for ω > 1."""
    from ehbfta.derivation.audit import model_values
    from ehbfta.derivation.audit.formulas import (
        MU,
        OMEGA,
        Bound,
        best_split,
        first,
        nu,
        p_of,
        residual_V,
    )

    ctrl = deriv.controllers["finite_time"]
    for key in ("55", "57", "56a-split"):
        assert result.item(key).verdict == VERIFIED, key
    assert "56a-split" in result.item("56c").premises
    base = model_values(deriv, ctrl, deriv.model.gain_values())
    split, level = best_split(ctrl, base)
    paper = base | {MU: split[MU], OMEGA: 1.0} | {nu(i): 1.0 for i in range(1, 5)}
    p = float(p_of(ctrl).xreplace(base))
    assert level <= residual_V(*corrected(ctrl).at(paper), p)
    assert result.item("56c").evidence["omega"] == pytest.approx(split[OMEGA])

    f = first(ctrl)
    unweighted = f.b.xreplace({nu(i): 1 for i in range(1, 5)} | {OMEGA: 1})
    wrong_b = inequalities.first_inequality(ctrl, Bound("first", f.sigma, f.beta, unweighted),
                                            split=True)
    assert wrong_b.verdict == REFUTED
    G, cb = ctrl.gains, corrected(ctrl)
    no_omega = sp.Min(*(2 * G[f"k{i}"] - nu(i) * G[f"l{i}"] for i in range(1, 5)),
                      *(G[f"lambda{m}"] - MU * cb.beta for m in (1, 2)))
    wrong_sigma = inequalities.corrected_sigma(ctrl, dataclasses.replace(cb, sigma=no_omega))
    assert wrong_sigma.verdict == REFUTED and wrong_sigma.evidence["z3"] == "counterexample"
