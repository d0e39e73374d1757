"""The complexity explosion: measured op counts of u, filtered against classic backstepping."""

from __future__ import annotations

import itertools

from ehbfta.derivation.complexity import complexity_table

from .helpers import run_cli


def test_filtered_grows_linearly_and_classic_explodes() -> None:
    """Up to n = 4, where classic backstepping still finishes in about a second: a budget
    far above that keeps the test independent of the machine's speed (a 3 s budget on a
    loaded machine had cut the classic column at n = 3)."""
    rows = [r for r in complexity_table(max_order=4, budget_s=120.0) if r.name == "linear chain"]
    filtered = [r.filtered_tree for r in rows]
    steps = [b - a for a, b in itertools.pairwise(filtered)]
    assert max(steps) <= 2 * min(steps)  # roughly constant increments: linear growth
    classic = [r.classic_tree for r in rows if r.classic_tree is not None]
    assert len(classic) >= 3  # n = 2, 3, 4 at least
    ratios = [b / a for a, b in itertools.pairwise(classic)]
    assert all(ratio > 5 for ratio in ratios)  # superexponential in practice
    n4 = next(r for r in rows if r.n == 4)
    assert n4.classic_tree > 50 * n4.filtered_tree


def test_derive_prints_the_table(tmp_path) -> None:
    result = run_cli("derive", "--out", tmp_path, "--classic-budget", "1")
    assert result.returncode == 0
    assert "| EHB gear train | 4 |" in result.stdout and "| linear chain | 8 |" in result.stdout
    assert "Complexity explosion" in (tmp_path / "derivation.md").read_text()
