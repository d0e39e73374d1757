"""Gain tuning: it improves the cost, respects its constraints, and writes usable files."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from ehbfta.derivation.model import ModelError, load_model, parse_model
from ehbfta.derivation.spec import build_spec
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.tuning.optimize import BOUNDS, CONDITION_MARGIN, Setup, tune
from ehbfta.validate.tuning.study import MISMATCH, MISMATCHED, mismatched_plants, model_toml

from .helpers import preset_with, run_cli


@pytest.fixture(scope="module")
def short(deriv):
    setup = Setup(experiments=(BY_NAME["exp1"], BY_NAME["exp3"]), horizon=1.0, max_iter=15)
    return setup, tune(build_spec(deriv), setup)


def test_tuning_improves_the_cost_from_the_defaults(short) -> None:
    _, result = short
    assert result.cost < 0.9 * result.cost_start
    assert result.iterations > 0


def test_constraints_hold_at_the_solution(short, paper_model) -> None:
    _, result = short
    assert result.constraints["torque margin, N m"] >= -1e-6
    assert result.constraints["proof conditions, min"] >= -1e-9
    v = result.values
    for i in range(1, 5):
        assert 2 * v[f"k{i}"] - v[f"l{i}"] >= CONDITION_MARGIN * (1 - 1e-6)
    p = (v["r"] + 1) / 2
    beta = min(v[f"s{i}"] * 2 ** p for i in range(1, 5))
    assert min(v["lambda1"], v["lambda2"]) - p * beta > 0  # the audit's corrected σ' > 0
    for name, (lo, hi) in BOUNDS.items():
        assert lo * (1 - 1e-9) <= v[name] <= hi * (1 + 1e-9), name
    assert v["u_max"] == paper_model.plant.u_max


def test_tuned_model_file_is_accepted(short, paper_model, tmp_path: Path) -> None:
    _, result = short
    text = model_toml(paper_model, result.values, ["test"])
    model = parse_model(tomllib.loads(text))
    assert model.gains.k[0] == pytest.approx(result.values["k1"])
    path = tmp_path / "tuned.toml"
    path.write_text(text)
    assert run_cli("derive", "--model", path, "--out", tmp_path / "o").returncode == 0


def test_gains_file_breaking_a_condition_is_rejected(paper_model, short, tmp_path: Path) -> None:
    _, result = short
    bad = dict(result.values) | {"l1": 2 * result.values["k1"] + 1.0}
    with pytest.raises(ModelError, match=r"controller.l\[1\]"):
        model_toml(paper_model, bad, ["bad"])
    path = preset_with(tmp_path, controller__l="[9.0, 0.05, 0.05, 0.05]")
    with pytest.raises(ModelError):
        load_model(path)
    cli = run_cli("tune", "--model", path, "--out", tmp_path / "t.toml")
    assert cli.returncode == 2 and "l_1 < 2 k_1" in cli.stderr
    assert len(cli.stderr.strip().splitlines()) == 1 and not (tmp_path / "t.toml").exists()


def test_mismatched_plants() -> None:
    values = {"J_l": 0.5, "J_m": 0.01, "C_l": 0.12, "C_m": 0.1, "h": 0.2, "alpha": 0.05,
              "N0": 5.0}
    plants = mismatched_plants(values)
    assert len(plants) == 2 ** len(MISMATCHED) + 16
    corners = plants[: 2 ** len(MISMATCHED)]
    assert {round(p["J_l"] / values["J_l"], 9) for p in corners} == {1 - MISMATCH, 1 + MISMATCH}
    assert all(p["N0"] == 5.0 for p in plants)
    assert all(abs(p[n] / values[n] - 1) <= MISMATCH + 1e-12 for p in plants for n in MISMATCHED)
