"""Figures 6-8 as the report draws them: the paper's panels (a)-(f) and the torque."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ehbfta.base.names import FINITE_TIME, SATURATED, STAR
from ehbfta.codegen.library import build
from ehbfta.derivation.model import load_model, preset_path
from ehbfta.derivation.spec import spec_of
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.output.figures import draw, same_runs
from ehbfta.validate.runner import run


@pytest.fixture(scope="module")
def exp1_runs(tmp_path_factory) -> dict:
    """Exp. 1 of the actuator preset (±60 N m): its gains never reach the limit there, so
    the saturation-aware run is the finite-time one (README, docs/findings.md)."""
    model = load_model(preset_path("actuator"))
    spec = spec_of(model)
    lib = build(spec, tmp_path_factory.mktemp("figures"))
    return {s: run(lib, spec, BY_NAME["exp1"], s, stride=100)
            for s in (FINITE_TIME, STAR, SATURATED)}


def test_the_torque_panel_shows_the_limit(exp1_runs) -> None:
    fig = draw(exp1_runs, 5.0)
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert len(titles) == 7 and titles[-1].startswith("motor torque u")
    torque = next(ax for ax in fig.axes if ax.get_title().startswith("motor torque u"))
    levels = {round(line.get_ydata()[0], 9) for line in torque.get_lines()
              if line.get_linestyle() == "--"}
    assert levels == {60.0, -60.0}
    # the plotted torque is the run's
    solid = next(line for line in torque.get_lines() if line.get_label() == "finite-time")
    assert np.max(np.abs(solid.get_ydata())) == pytest.approx(
        np.max(np.abs(exp1_runs[FINITE_TIME].u)), rel=1e-12)


def test_a_repeated_run_is_named(exp1_runs) -> None:
    assert same_runs(exp1_runs) == {SATURATED: FINITE_TIME}
    labels = [t.get_text() for t in draw(exp1_runs, 5.0).legends[0].get_texts()]
    assert "saturation-aware (the same run as finite-time)" in labels
    assert "* (no power terms)" in labels  # a different run is not marked


def test_different_runs_are_not_merged(exp1_runs) -> None:
    """The check compares the runs, not the names: one changed sample separates them."""
    sat = exp1_runs[SATURATED]
    changed = sat.u.copy()
    changed[-1] += 1e-9
    other = dataclasses.replace(sat, u=changed)
    assert same_runs({FINITE_TIME: exp1_runs[FINITE_TIME], SATURATED: other}) == {}


def test_the_figure_is_written(exp1_runs, tmp_path: Path) -> None:
    from ehbfta.validate.output.figures import figure

    path = figure(exp1_runs, 5.0, tmp_path / "fig6.png")
    assert path.stat().st_size > 10000 and path.read_bytes()[:4] == b"\x89PNG"


def test_the_torque_drawn_is_the_applied_one(exp1_runs) -> None:
    """Panel u is what the motor applies (the command clipped to the limit, eq. (1));
    the command itself is recorded beside it as u_c."""
    from ehbfta.validate.output.recording import signals

    big = dataclasses.replace(exp1_runs[FINITE_TIME], u=exp1_runs[FINITE_TIME].u * 1e3)
    s = signals(big, 5.0)
    assert np.max(np.abs(s["u"])) == 60.0 and np.max(np.abs(s["u_c"])) > 60.0
    assert np.array_equal(s["u_c"][:-1], big.u)
