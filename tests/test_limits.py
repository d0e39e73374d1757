"""``ehbfta limits`` end to end on a one-limit grid (the full sweep is a checked-in result,
``validate/results/limits.md``, a minute's run)."""

from __future__ import annotations

import json
from pathlib import Path

from ehbfta.base.progress import quiet
from ehbfta.limits import limits_command
from ehbfta.options import Options, checked, model_paths
from ehbfta.validate import paper, torque_limits

from .helpers import EXAMPLES


def _sweep(folder: Path, monkeypatch, u_max: float) -> dict[str, list[dict]]:
    """Each preset's rows of ``ehbfta limits`` at the one limit u_max (no benchmarks)."""
    monkeypatch.setattr(torque_limits, "GRID", (u_max,))
    monkeypatch.setattr(torque_limits, "BENCHMARK_UP_TO", 0.0)
    options = Options(models=(), out=folder / "out", build=folder / "build", stride=1, jobs=0)
    limits_command(options, [checked(p) for p in model_paths(options)], quiet)
    assert "## paper" in (folder / "out" / "limits.md").read_text()
    data = json.loads((folder / "out" / "limits.json").read_text())
    return {m["model"]: m["rows"] for m in data["models"]}


def test_both_presets_each_through_its_library(tmp_path: Path, monkeypatch) -> None:
    """The two presets share the controller's structure (r = "1/2" both), but the
    actuator's [sensors] add an observer to its C: two libraries, one per structure.
    At 1e8 N m, above every command of the paper preset (1.1e7 N m at most), the limit
    never acts: its six claims reproduce as without a limit."""
    rows = _sweep(tmp_path, monkeypatch, 1e8)
    assert set(rows) == {"paper", "actuator"} and rows["paper"][0]["u_max"] == 1e8
    assert list(rows["paper"][0]["claims"].values()) == [paper.REPRODUCED] * 6
    assert len([p for p in (tmp_path / "build").iterdir() if p.name != "cache"]) == 2


def test_a_binding_limit_loses_the_claims(tmp_path: Path, monkeypatch) -> None:
    """The same check fails where it should: at ±20 N m the paper preset's gains, whose
    commands reach 1e7 N m, reproduce none of the six claims (validate/results/limits.md)."""
    claims = _sweep(tmp_path, monkeypatch, 20.0)["paper"][0]["claims"]
    assert paper.REPRODUCED not in claims.values()


def test_another_plant_sweeps_its_own_limits(tmp_path: Path, monkeypatch) -> None:
    """The pendulum (no limit of its own): its grid is multiples of the largest torque its
    strategies command unlimited; its own experiments run, no paper claims are judged,
    and at each limit no strategy beats the benchmark of its swing (the best torque
    history within that limit, with full preview)."""
    monkeypatch.setattr(torque_limits, "FACTORS", (0.25, 1.0))
    pendulum = EXAMPLES / "pendulum.toml"
    options = Options(models=(pendulum,), out=tmp_path / "out", build=tmp_path / "build",
                      stride=1, jobs=0)
    limits_command(options, [checked(pendulum)], quiet)
    data = json.loads((tmp_path / "out" / "limits.json").read_text())
    (m,) = data["models"]
    assert m["benchmarked"] == ["swing"]
    low, high = (row["u_max"] for row in m["rows"])
    assert low == float(f"{high / 4:.3g}")
    bench = data["benchmarks"][m["plant"]]
    for row in m["rows"]:
        assert row["claims"] == {}
        assert {k.split()[0] for k in row["max_e1"]} == {"swing", "steps"}
        for s in ("finite_time", "saturated"):
            assert row["max_e1"][f"swing {s}"] >= 0.99 * bench[f"swing {row['u_max']:g}"]
    text = (tmp_path / "out" / "limits.md").read_text()
    assert "claims reproduced" not in text and "| swing |" in text
