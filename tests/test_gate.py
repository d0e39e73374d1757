"""``ehbfta audit --gate``: does the corrected Theorem 1 cover a user's gains?  It exits 0
where every condition holds at the gains and 1 where one fails, and says which."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import sympy as sp

from ehbfta.derivation.audit.theorem import conditions_at

from .helpers import EXAMPLES, run_cli

pytestmark = pytest.mark.slow  # an audit: `make test` runs it, `make quick` skips it


def test_a_design_the_theorem_covers_passes(tmp_path: Path) -> None:
    """(The presets, whose gains it does not cover, are in test_audit.py.)"""
    result = run_cli("audit", "--model", EXAMPLES / "theorem_covered.toml",
                     "--gate", "--out", tmp_path / "o", "--build", tmp_path / "b")
    assert result.returncode == 0, result.stderr[-2000:]
    data = json.loads((tmp_path / "o" / "audit.json").read_text())
    assert data["covered_by_the_theorem"] is True
    assert all(c["holds"] for c in data["conditions_at_the_gains"])
    assert "**Yes**" in (tmp_path / "o" / "audit.md").read_text()
    # the certified |χ| bound beside the worst the run shows, and their ratio
    along = next(i for i in data["items"] if i["id"] == "residual-along")["evidence"]
    worst, bound = along["max |chi_i|, t >= 1 s"], along["bound"]
    assert 0 < worst <= bound
    assert (f"the certified bound is {bound / worst:.3g} times the observed worst"
            in (tmp_path / "o" / "errata.md").read_text())
    # as η -> 0 both sets of (ii) shrink: the linear one by 1/(1 − η) = 2 from η = 1/2, the
    # power one by 2^(1/p) <= 4 (p >= 1/2), at every μ; with μ chosen for each η the limit
    # is at most half the η = 1/2 level (same μ) and at least a quarter of it (its best μ)
    theorem = next(i for i in data["items"] if i["id"] == "theorem-corrected")["evidence"]
    level, tightest = (theorem["residual V4 level V̄ (η = 1/2)"],
                       theorem["residual V4 level as eta -> 0 (T1 -> oo)"])
    assert level / 4 <= tightest <= level / 2
    # no split, μ or η certifies below the design's floor (b' > Σ l²/(4k) + κ Σ c D); the
    # optimised limit comes within 10 % of it here
    floor = theorem["floor of the level at these gains (any split, mu, eta)"]
    assert floor <= tightest <= 1.1 * floor
    assert f"certifies a level below {floor:.4g}" in (tmp_path / "o" / "errata.md").read_text()
    assert f"the level tends to {tightest:.4g}" in (tmp_path / "o" / "errata.md").read_text()


def test_each_condition_is_computed(deriv) -> None:
    """A gain set breaking one condition fails exactly that one (not a fixed verdict)."""
    ctrl = deriv.controllers["finite_time"]
    G = ctrl.gains
    values = {G[f"k{i}"]: 1.0 for i in range(1, 5)} | {G[f"l{i}"]: 1.5 for i in range(1, 5)}
    values |= {G["lambda1"]: 1.0, G["lambda2"]: 1.0, sp.Symbol("a3", real=True): 2.0}
    eta = {"eta1": 1.0, "eta2": 0.5, "eta3": 1.0}
    assert all(c.holds for c in conditions_at(ctrl, values, 0.1, 1.0, eta))
    broken = conditions_at(ctrl, values | {G["l2"]: 2.5}, 0.1, 1.0, eta)
    assert [c.text.split(":")[0] for c in broken if not c.holds] == ["2 k2 > l2"]
    slow = conditions_at(ctrl, values, 0.1, 1.0, eta | {"eta2": 0.8})  # 1.5 < 2 * 0.8
    assert [c.text.split(":")[0] for c in slow if not c.holds] == ["l2 > g2 eta2"]
    assert [c.holds for c in conditions_at(ctrl, values, 0.1, 1.0, None)].count(None) == 3
