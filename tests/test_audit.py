"""The proof audit: each verdict with its evidence, and wrong inputs that must turn them."""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction
from pathlib import Path

import pytest
import sympy as sp
import z3
from flint import arb

from ehbfta.derivation.audit import CORRECTED, NOT_CHECKABLE, REFUTED, VERIFIED, run_audit
from ehbfta.derivation.audit.tools import bisect_upper, z3_prove
from ehbfta.derivation.derive import derive
from ehbfta.pipeline import audit_along_ramp

from .helpers import run_cli

KAPPA_TRUE = 0.2784645427610738  # W(1/e), the Omega-type constant of (31)


@pytest.fixture(scope="module")
def audit(deriv):
    return audit_along_ramp(deriv, deriv.model.dt)


def item(audit, eq: str):
    found = [i for i in audit.items if i.eq == eq]
    assert len(found) == 1, [i.eq for i in audit.items]
    return found[0]


def test_step_identities(audit) -> None:
    assert item(audit, "(17)-(20)").verdict == VERIFIED
    c2, d1, c4, d2 = sp.symbols("c2 D1 c4 D2")
    kappa = sp.Rational("0.2785")  # the printed constant the equalities carry
    expected = {"(27)-(30)": kappa * c2 * d1, "(38)-(41)": kappa * c2 * d1,
                "(47)-(48), (53)": kappa * (c2 * d1 + c4 * d2)}
    for eq, gap in expected.items():
        it = item(audit, eq)
        assert it.verdict == CORRECTED and it.evidence["residual (exact form)"] == "0"
        assert sp.sympify(it.evidence["printed '=' minus V̇ at χ = 0"]) - gap == 0
    assert item(audit, "(50)-(51), (54)").verdict == VERIFIED


def test_tanh_inequality_and_kappa(audit) -> None:
    it = item(audit, "(31)")
    assert it.verdict == VERIFIED
    for key in ("kappa = W(1/e)", "kappa from kappa = exp(-(kappa+1))",
                "kappa = max |x| - x tanh x"):
        assert it.evidence[key] == f"{KAPPA_TRUE:.10f}"
    assert it.evidence["upper bound boxes"] > 100
    assert it.evidence["margin printed - true"] == pytest.approx(0.2785 - KAPPA_TRUE, rel=1e-6)


def test_young_and_completion(audit) -> None:
    assert item(audit, "(55)").verdict == VERIFIED
    assert item(audit, "(57)").verdict == VERIFIED


def test_bound_56_as_printed_is_refuted_and_corrected(audit, paper_model) -> None:
    it = item(audit, "(56), σ, β and b as printed")
    assert it.verdict == REFUTED
    assert it.evidence["chi"] == 0 and it.evidence["violated in arb"]
    g = paper_model.gains
    p = (g.r + 1) / 2
    beta = min(s * 2 ** p for s in g.s)
    sigma_c = min(*(2 * k - l for k, l in zip(g.k, g.l, strict=True)),
                  g.lambda1 - p * beta, g.lambda2 - p * beta)
    assert it.evidence["corrected sigma"] == pytest.approx(sigma_c)
    assert it.evidence["corrected b"] == pytest.approx(it.evidence["printed b"]
                                                       + 2 * (1 - p) * beta)
    assert item(audit, "(56) corrected").verdict == VERIFIED
    assert item(audit, "(56), σ and β on the χ terms").verdict == VERIFIED
    assert item(audit, "(56), first inequality").verdict == VERIFIED


def test_bound_56_fails_for_vdot_itself(audit) -> None:
    it = item(audit, "(56) as a bound on V̇4")
    assert it.verdict == REFUTED
    assert float(it.evidence["margin re-checked at 50 digits"]) < 0
    assert it.evidence["samples"] == 100000


def test_lemma_1(audit) -> None:
    it = item(audit, "(58), (60), Lemma 1")
    assert it.verdict == VERIFIED and it.evidence["max (time to enter) / T1"] <= 1
    chi59 = item(audit, "(59)")
    assert chi59.verdict == CORRECTED
    e = it.evidence
    bound = (e["b'"] / (0.5 * e["beta"])) ** (1 / 0.75)  # B^(1/p) at η = 1/2, p = 3/4
    assert chi59.evidence["derived |chi_i| bound"] == pytest.approx((2 * bound) ** 0.5)
    conclusion = item(audit, "Lemma 1 conclusion")
    assert conclusion.verdict == REFUTED
    v = conclusion.evidence["V* (corrected constants)"]
    e = it.evidence
    assert e["sigma'"] * v + e["beta"] * v ** 0.75 == pytest.approx(e["b'"], rel=1e-9)


def test_xi_subsystem(audit) -> None:
    assert item(audit, "(61)-(63)").verdict == CORRECTED
    it = item(audit, "(64)")
    assert it.verdict == REFUTED and it.evidence["lhs"] > it.evidence["printed rhs"]
    assert it.evidence["z3 norm inequality"] == "proved"


def test_along_the_run(audit) -> None:
    it = item(audit, "(56) along the ramp run")
    assert it.verdict == REFUTED
    assert it.evidence["max violation, printed constants"] > 0
    assert it.evidence["max violation, corrected constants"] <= 0
    assumption = item(audit, "(63)-(64), assumption")
    assert assumption.verdict == NOT_CHECKABLE
    assert all(assumption.evidence[f"eta{i}"] > 0 for i in (1, 2, 3))


def test_theorem(audit) -> None:
    assert item(audit, "Theorem 1 (1)-(2)").verdict == CORRECTED
    assert item(audit, "Theorem 1, conclusion").verdict == REFUTED


def test_wrong_kappa_is_refuted(deriv) -> None:
    audit = run_audit(deriv, None, kappa=Fraction(1, 5), search_samples=1000)
    it = item(audit, "(31)")
    assert it.verdict == REFUTED
    assert item(audit, "(56), first inequality").verdict == REFUTED  # it rests on (31)
    assert it.evidence["counterexample x = eps/c"] == pytest.approx((1 + KAPPA_TRUE) / 2,
                                                                      abs=0.2)
    assert it.evidence["exceeds kappa"]


def test_sigma_without_l_terms_is_refuted(paper_model) -> None:
    # With fast leakage, σ = min(2k_i − l_i); dropping −l_i must break the χ step.
    g = dataclasses.replace(paper_model.gains, lambda1=100.0, lambda2=100.0)
    deriv = derive(dataclasses.replace(paper_model, gains=g))
    bad_sigma = min(2 * k for k in g.k)
    audit = run_audit(deriv, None, sigma=bad_sigma, search_samples=1000)
    it = item(audit, "(56), σ and β on the χ terms")
    assert it.verdict == REFUTED and it.evidence["sigma"] == bad_sigma
    good = run_audit(deriv, None, search_samples=1000)
    assert item(good, "(56), σ and β on the χ terms").verdict == VERIFIED


def test_sign_flip_in_alpha3_is_refuted(deriv) -> None:
    ctrl = deriv.controllers["finite_time"]
    laws = dict(ctrl.laws)
    k2, a3 = ctrl.gains["k2"], ctrl.system.g[1]
    laws[3] = laws[3] + 2 * k2 * ctrl.z[2] / a3
    audit = run_audit(deriv, None, controller=dataclasses.replace(ctrl, laws=laws),
                      search_samples=1000)
    assert item(audit, "(17)-(20)").verdict == VERIFIED  # step 1 does not see α3
    for eq in ("(27)-(30)", "(38)-(41)", "(47)-(48), (53)", "(50)-(51), (54)"):
        assert item(audit, eq).verdict == REFUTED, eq


def test_tools_can_fail() -> None:
    x, d = z3.Reals("x D")
    wrong = z3_prove(x * (d - x) <= -x ** 2 / 2 + d ** 2 / 4)
    assert wrong.status == "counterexample"
    xv, dv = wrong.model["x"], wrong.model["D"]
    assert xv * (dv - xv) > -xv ** 2 / 2 + dv ** 2 / 4  # exact rationals
    below = bisect_upper(lambda t: 2 * t / ((2 * t).exp() + 1), 0, 8, arb("0.2784"))
    assert not below.proved and 0.6 < sum(below.stuck_box) / 2 < 0.7
    assert below.stuck_upper > 0.2784


def test_audit_command(tmp_path: Path) -> None:
    result = run_cli("audit", "--out", tmp_path, "--strict")
    assert result.returncode == 1  # the paper's proof has refuted steps
    data = json.loads((tmp_path / "audit.json").read_text())
    assert data["summary"][REFUTED] >= 1 and "(31)" in (tmp_path / "audit.md").read_text()
    assert data["along_run"]["max_violation_printed"] > 0
