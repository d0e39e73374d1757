"""The smooth power term ψ_δ(χ) = χ(χ² + δ²)^((r−1)/2) (``controller.delta``): the remedy
for sig^r's unbounded slope at χ = 0, which the command-filter lemma [43] cannot take.
Its two proof items, what it costs the residual constant b, and mutants that turn them."""

from __future__ import annotations

import pytest
import sympy as sp

from ehbfta.derivation import backstepping
from ehbfta.derivation.audit import (
    CONDITIONAL,
    REFUTED,
    RESTS,
    VERIFIED,
    inequalities,
    model_values,
    run_audit,
)
from ehbfta.derivation.audit.formulas import Bound, printed
from ehbfta.derivation.audit.verdicts import resolve
from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import ModelError, load_model

from .helpers import preset_with

DELTA = 0.01


@pytest.fixture(scope="module")
def smooth(tmp_path_factory):
    path = preset_with(tmp_path_factory.mktemp("smooth"), "smooth.toml",
                       controller__delta=str(DELTA))
    return derive(load_model(path))


@pytest.fixture(scope="module")
def smooth_audit(smooth):
    return run_audit(smooth, search_samples=2000)


def _power_terms(expr: sp.Expr) -> set[sp.Basic]:
    return {a for a in sp.preorder_traversal(expr) if isinstance(a, sp.sign | sp.Abs)}


def test_delta_is_a_gain_of_the_finite_time_laws_only(smooth, deriv) -> None:
    """δ enters the model's digest and the runtime parameters; the finite-time laws hold
    ψ_δ and no |χ| or sign(χ) of sig^r; "*" has no power term and no δ."""
    assert smooth.model.digest() != deriv.model.digest()
    assert smooth.model.canonical()["controller"]["delta"] == DELTA
    assert "delta" in {p.name for p in smooth.controller_params}
    for name in ("finite_time", "saturated"):
        ctrl = smooth.controllers[name]
        assert ctrl.delta is not None and ctrl.delta in ctrl.laws[2].free_symbols
        assert not _power_terms(ctrl.laws[2])  # α2 = (... − s1 ψ_δ(χ1)) / g1: no sig^r
        assert _power_terms(deriv.controllers[name].laws[2])  # the paper's: sig^r
    assert smooth.controllers["star"].delta is None


@pytest.mark.parametrize("value", ["0.0", "-0.01", '"x"'])
def test_a_bad_delta_is_one_line_naming_the_field(tmp_path, value) -> None:
    with pytest.raises(ModelError, match=r"controller\.delta") as err:
        load_model(preset_with(tmp_path, controller__delta=value))
    assert "\n" not in str(err.value)


def test_the_audit_proves_the_smooth_terms_and_the_filter_premise(smooth_audit) -> None:
    """psi (χψ_δ >= |χ|^(r+1) − δ^(r+1)) and psi-slope (0 < ψ_δ' <= δ^(r−1)) are proved step
    by step; the first inequality of (56) holds with b + Σ s_i δ^(r+1); the filter item no
    longer says [43] does not cover the design, and the corrected theorem is conditional
    on [43] alone."""
    result = smooth_audit
    for key in ("psi", "psi-slope"):
        item = result.item(key)
        assert item.verdict == VERIFIED and all(item.evidence["steps"].values()), key
    assert result.item("psi").evidence[next(k for k in result.item("psi").evidence
                                            if k.startswith("min over"))] >= 0
    assert result.item("psi-slope").evidence["slope bound δ^(r−1) at the model"] == \
        pytest.approx(DELTA ** (0.5 - 1))  # the preset's r = 1/2
    assert result.item("56a").verdict == VERIFIED and "psi" in result.item("56a").premises
    flt = result.item("filter")
    assert flt.premises == ("psi-slope",) and "does not cover" not in flt.correction
    assert "non-Lipschitz terms" not in result.item("solutions").evidence
    theorem = result.item("theorem-corrected")
    assert theorem.verdict == CONDITIONAL and theorem.chain == ("filter",)


def test_b_without_the_smooth_term_refutes_the_first_inequality(smooth) -> None:
    """The price of ψ_δ in (56): b less Σ s_i δ^(r+1) leaves a nonzero residual in the exact
    comparison of (54) with the bound, and 56a is refuted."""
    ctrl = smooth.controllers["finite_time"]
    G = ctrl.gains
    pb = printed(ctrl)
    cost = sum(G[f"s{i}"] for i in range(1, ctrl.n + 1)) * ctrl.delta ** (G["r"] + 1)
    assert inequalities.first_inequality(ctrl, pb).verdict == VERIFIED
    wrong = Bound(pb.name, pb.sigma, pb.beta, pb.b - cost)
    assert inequalities.first_inequality(ctrl, wrong).verdict == REFUTED


def test_a_wrong_exponent_in_psi_refutes_both_items(smooth, smooth_audit, monkeypatch) -> None:
    """ψ_δ with (r − 1) in place of (r − 1)/2 grows like |χ|^(2r−1) < |χ|^r: the bound fails
    for large χ (a witness, re-checked exactly) and the derivative is not the one proved;
    what rests on them falls."""
    ctrl = smooth.controllers["finite_time"]
    values = model_values(smooth, ctrl, smooth.model.gain_values())

    def wrong(x, r, delta):
        return x * (x ** 2 + delta ** 2) ** (r - 1)
    monkeypatch.setattr(backstepping, "smooth_power", wrong)
    monkeypatch.setattr(inequalities, "smooth_power", wrong)
    bound = inequalities.smooth_power_bound(ctrl, values)
    assert bound.verdict == REFUTED and bound.evidence["witness chi"] != 0
    assert not bound.evidence["steps"]["χψ_δ(χ) = δ^(r+1) t (1+t)^q at χ = δ√t"]
    slope = inequalities.smooth_power_slope(ctrl, values)
    assert slope.verdict == REFUTED
    items = {i.id: i for i in resolve([bound if i.id == "psi" else i
                                       for i in smooth_audit.items])}
    assert items["56a"].verdict == RESTS and "psi" in items["56a"].chain
    assert items["theorem-corrected"].verdict == RESTS


