"""The main job: outputs, recordings, reference checks, the paper's rules, bad runs."""

from __future__ import annotations

import json
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ehbfta.codegen.library import build
from ehbfta.derivation.spec import build_spec
from ehbfta.options import PRESETS
from ehbfta.validate import paper
from ehbfta.validate.experiments import BY_NAME, EXPERIMENTS, Experiment
from ehbfta.validate.metrics import corners, metrics, settling_time
from ehbfta.validate.output.recording import signals
from ehbfta.validate.runner import Result, SimulationError, run

from .helpers import EXAMPLES, preset_with, read_series, run_cli

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it

RERUN = Path(sys.executable).with_name("rerun")


@pytest.fixture(scope="module")
def lib(deriv, pipeline_out):
    return build(build_spec(deriv), pipeline_out[0] / "build" / "test")


def test_pipeline_writes_everything_and_says_where(pipeline_out) -> None:
    root, result = pipeline_out
    out = root / "out"
    names = {p.name for p in out.iterdir()}
    assert {"derivation.md", "derivation.json", "report.md", *PRESETS} <= names
    for preset in PRESETS:
        files = {p.name for p in (out / preset).iterdir()}
        assert {f"{e.name}.rrd" for e in EXPERIMENTS} <= files
        assert len([n for n in files if n.endswith(".png")]) == len(EXPERIMENTS)
        assert f"{RERUN} {out / preset / 'exp1.rrd'}" in result.stdout
    assert f"report: {out / 'report.md'}" in result.stdout
    assert not [p for p in root.iterdir() if p.name.startswith(".out-")]
    # nothing left in TMPDIR: not the folder of the benchmark's compiled knots (with the
    # pool's workers: test_a_pools_workers_leave_nothing_in_tmpdir)
    assert list((root / "tmp").iterdir()) == []
    # the web-viewer hint opens a recording of this run, named in full
    hint = shlex.split(next(line for line in result.stdout.splitlines() if " view " in line)
                       .strip().removeprefix("(or: ").removesuffix(")"))
    assert hint[1] == "view" and hint[3] == "--web"
    args = dict(zip(hint[4::2], hint[5::2], strict=True))
    assert args["--out"] == str(out) and args["--preset"] in PRESETS
    assert (out / args["--preset"] / f"{hint[2]}.rrd").is_file()


def test_a_pools_workers_leave_nothing_in_tmpdir(tmp_path: Path) -> None:
    """A cold ``validate`` with the pool (``--jobs 2``) of a torque-limited plant (the
    flexible joint) on one short ramp: its benchmark and causal bound go to the pool's
    workers first.  The workers leave by ``os._exit``, without atexit, and compile the
    knots into their maker's folder; nothing is left in TMPDIR.  (The presets' pipeline
    runs without the pool: conftest.pipeline_out.)"""
    model = preset_with(tmp_path, "short.toml", source=EXAMPLES / "flexible_joint.toml",
                        experiments__ramp='{ shape = "ramp", slope = 1.0, hold = 0.5, '
                                          'duration = 1.0 }', experiments__swing=None)
    (tmp_path / "tmp").mkdir()
    result = run_cli("validate", "--model", model, "--out", tmp_path / "out", "--build",
                     tmp_path / "build", "--jobs", "2", shared_results=False,
                     tmpdir=tmp_path / "tmp")
    assert result.returncode == 0, result.stderr[-2000:]
    assert {p.parent.name for p in (tmp_path / "build" / "cache").glob("*/*.json")} >= {
        "benchmark", "causal"}  # the problems were solved, not found
    assert list((tmp_path / "tmp").iterdir()) == []


def test_report_checks_all_pass(pipeline_out) -> None:
    report = (pipeline_out[0] / "out" / "report.md").read_text()
    table = report.split("## Reference trajectories")[1].split("### Step convergence")[0]
    rows = [line for line in table.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) >= 2 * len(EXPERIMENTS) + 1
    checks = [line for line in rows[1:] if not line.startswith("| float32")]
    assert checks and all(line.rstrip().endswith("yes |") for line in checks), table
    claims = report.split("## The paper's claims under each preset")[1].split("###")[0]
    verdict_rows = [line for line in claims.splitlines() if line.startswith("| exp")]
    assert len(verdict_rows) == 6 and all("paper: yes" in line for line in verdict_rows)
    for claim in paper.CLAIMS:
        assert claim.text in report
    # the actuator preset measures x1, x3: its output-feedback table, every experiment,
    # and the paper preset (every state measured) has none
    feedback = report.split("## Output feedback: actuator\n", 1)[1].split("\n## ", 1)[0]
    assert all(f"| {e.name} | saturation-aware |" in feedback for e in EXPERIMENTS)
    assert "## Output feedback: paper" not in report


def _verify(path: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(RERUN), "rrd", "verify", str(path)], capture_output=True,
                          text=True)


def test_the_benchmarks_replay_is_what_the_optimiser_predicted(pipeline_out) -> None:
    """Every windowed benchmark and causal bound the pipeline computed (the actuator preset
    at 60 N m), replayed on the true plant (sharp dead zone, the model's dt), is within
    2 % of the optimiser's own value on its grid (Exp. 1's benchmark: 1.1 %, 4e-5 rad).
    On a uniform 10 ms grid Exp. 2's replay was 10.7 % high (0.0866 against 0.0783):
    5 ms RK4 substeps across the folds, where the torque reverses and the mesh crosses
    its gap."""
    found = 0
    for kind in ("benchmark", "causal", "floor"):
        for path in (pipeline_out[0] / "build" / "cache" / kind).glob("*.json"):
            value = json.loads(path.read_text())
            if value.get("window", "after") is None or value["u_max"] == float("inf"):
                continue
            found += 1
            assert value["max_e1"] == pytest.approx(value["optimiser_max_e1"], rel=0.02), \
                (kind, value["experiment"])
    assert found >= 5  # exp1, exp2: benchmark and causal bound; exp1's floor


def test_the_planned_strategy_is_within_1_5_times_the_causal_bound(pipeline_out) -> None:
    """Issue 28's target: one gain set (the actuator preset's), sampled at 1 kHz with
    zero-order hold under ±60 N m, max |e1| after 0.5 s within 1.5× the causal bound on
    all four references (Exp. 1 and its continued ramp, Exp. 2 and 2 sin 2.5t)."""
    report = (pipeline_out[0] / "out" / "report.md").read_text()
    rows = [line for line in report.splitlines() if line.startswith("| actuator | exp")
            and "every 1 ms" in line]
    assert {row.split(" | ")[1] for row in rows} == {"exp1", "exp2"}
    for row in rows:
        cell = row.split(" | ")[-1]
        ratio = float(cell.split("(")[1].split("×")[0])
        assert ratio <= 1.5, row


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("name", [e.name for e in EXPERIMENTS])
def test_recording_verifies(pipeline_out, preset: str, name: str) -> None:
    check = _verify(pipeline_out[0] / "out" / preset / f"{name}.rrd")
    assert check.returncode == 0 and "1 file verified without error" in check.stderr


def test_verify_catches_a_truncated_file(pipeline_out, tmp_path: Path) -> None:
    data = (pipeline_out[0] / "out" / "paper" / "exp1.rrd").read_bytes()
    broken = tmp_path / "broken.rrd"
    broken.write_bytes(data[: len(data) // 2])
    check = _verify(broken)
    assert check.returncode != 0 or "1 file verified without error" not in check.stderr


def recording_mismatches(path: Path, runs: dict[str, Result], n0: float,
                         stride: int) -> list[str]:
    """Series of a recording that do not hold exactly the simulated samples."""
    bad = []
    for strategy, r in runs.items():
        for name, values in signals(r, n0).items():
            t, v = read_series(path, f"/{strategy}/{name}")
            expect_t = np.round(r.t[::stride] * 1e9) / 1e9
            if not (np.array_equal(t, expect_t) and
                    np.array_equal(v.view(np.uint64), values[::stride].view(np.uint64))):
                bad.append(f"/{strategy}/{name}")
    return bad


@pytest.mark.parametrize("name", ["exp1", "exp3"])
def test_recording_holds_exactly_the_simulated_samples(pipeline_out, lib, deriv,
                                                       name: str) -> None:
    spec = build_spec(deriv)
    runs = {s: run(lib, spec, BY_NAME[name], s) for s in ("finite_time", "star")}
    stride = round(1e-3 / spec.values["dt"])
    path = pipeline_out[0] / "out" / "paper" / f"{name}.rrd"
    assert recording_mismatches(path, runs, spec.values["N0"], stride) == []
    t, _ = read_series(path, "/finite_time/x1")
    assert len(t) == len(runs["finite_time"].t[::stride])


def test_readback_check_catches_a_changed_sample(pipeline_out, lib, deriv) -> None:
    spec = build_spec(deriv)
    runs = {s: run(lib, spec, BY_NAME["exp1"], s) for s in ("finite_time", "star")}
    runs["star"].x[1000, 0] += 1e-12  # one recorded sample, off by far less than printing shows
    stride = round(1e-3 / spec.values["dt"])
    bad = recording_mismatches(pipeline_out[0] / "out" / "paper" / "exp1.rrd", runs,
                               spec.values["N0"], stride)
    assert bad == ["/star/x1", "/star/e1", "/star/theta"]  # x1 and what is computed from it


def test_blow_up_names_experiment_time_and_signal(lib, deriv) -> None:
    spec = build_spec(deriv)

    def poisoned(t: np.ndarray):
        y, yd = BY_NAME["exp1"].reference(t)
        return y, np.where(t >= 0.25, np.inf, yd)

    exp = Experiment("poisoned", "exp1 with an infinite reference rate from 0.25 s", "-",
                     poisoned, 0.5)
    with pytest.raises(SimulationError, match=r"poisoned \(star\): the state became non-finite "
                                              r"at t = 0.25001 s \(x1\)"):
        run(lib, spec, exp, "star")


def test_failed_run_leaves_out_as_it_was(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("earlier results\n")
    model = preset_with(tmp_path, controller__k="[80.0, 80.0, 80.0, 80.0]",
                        controller__eps="[0.02, 0.008, 0.008]",
                        controller__l="[0.05, 0.05, 0.05, 0.05]")
    result = run_cli("validate", "--model", model, "--out", out, "--build", tmp_path / "b")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert lines == [lines[-1]] and "Traceback" not in result.stderr
    assert "controller.k, controller.eps: the linearised closed loop is unstable" in lines[0]
    assert not (tmp_path / "b").exists()  # it stopped before generating anything
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out-")]


def _result(t: np.ndarray, e1: np.ndarray, experiment: str = "exp1") -> Result:
    """A run of an experiment whose load-angle error is ``e1``."""
    n = len(t)
    y_r, yd_r = BY_NAME[experiment].reference(t)
    x = np.zeros((n, 4))
    x[:, 0] = y_r + e1
    return Result(experiment=BY_NAME[experiment], strategy="finite_time",
                  dt=float(t[1] - t[0]), t=t, y_r=y_r, yd_r=yd_r, x=x,
                  c=np.zeros((n, 9)), u=np.zeros(n - 1), alpha=np.zeros((n - 1, 3)),
                  state_names=(), u_max=1.0)


def test_paper_rules() -> None:
    t = np.linspace(0, 5, 5001)
    runs = {"finite_time": _result(t, 0.003 * np.sin(7 * t)),
            "star": _result(t, 0.009 * np.sin(7 * t))}
    band, reduction = (c for c in paper.CLAIMS if c.experiment == "exp1")
    assert paper.judge(band, runs).verdict == "reproduced"  # 0.003 is within 2x of 0.002
    assert paper.judge(reduction, runs).verdict == "reproduced"  # R = 2/3
    runs["finite_time"] = _result(t, 0.005 * np.sin(7 * t))
    assert paper.judge(band, runs).verdict == "not reproduced"  # 2.5x
    assert paper.judge(reduction, runs).verdict == "direction only"  # R = 0.44
    runs["finite_time"] = _result(t, 0.01 * np.sin(7 * t))
    assert paper.judge(reduction, runs).verdict == "not reproduced"  # R < 0


def test_settling_and_corners() -> None:
    t = np.arange(0, 3, 0.001)
    y, yd = BY_NAME["exp1"].reference(t)
    assert np.allclose(corners(t, y, yd), [0.0, 1.0])
    e = np.where(t < 1, 0.1 * np.exp(-5 * t), 0.1 * np.exp(-5 * (t - 1)))
    # |e| <= 0.02 from t = ln(5)/5 after each corner
    assert settling_time(t, e, np.array([0.0, 1.0]), 0.02) == pytest.approx(np.log(5) / 5,
                                                                           abs=2e-3)
    assert settling_time(t, np.full_like(t, 0.5), np.array([0.0]), 0.02) == float("inf")
    r = _result(t, e)
    assert metrics(r).settling == pytest.approx(np.log(5) / 5, abs=2e-3)


def test_rerun_cli_is_installed() -> None:
    assert RERUN.exists() and shutil.which(str(RERUN))


def test_exp3_settling_is_judged_although_the_run_ends_at_a_step() -> None:
    """5.0 mod 1.5 = 0.5: y_r steps at the last sample, which the controller never saw."""
    dt = 1e-3
    t = np.arange(round(5 / dt) + 1) * dt
    y, yd = BY_NAME["exp3"].reference(t)
    starts = corners(t, y, yd)
    assert starts[-1] == pytest.approx(5.0)  # the step at the very end is a corner
    since = t - starts[np.searchsorted(starts, t, side="right") - 1]
    jump = np.concatenate([[0.0], np.diff(y)])[np.searchsorted(t, starts)]
    size = np.abs(jump)[np.searchsorted(starts, t, side="right") - 1]
    e = -size * np.exp(-30 * since)  # each step's error decays from the step's size
    e[-1] = -0.1  # the last sample sits after the final step
    r = _result(t, e, "exp3")
    assert np.isfinite(metrics(r).settling) and metrics(r).settling < 0.2


def test_a_diverged_run_reproduces_nothing() -> None:
    t = np.linspace(0, 5, 5001)
    huge = {"finite_time": _result(t, 2.4e4 * np.sin(7 * t)),
            "star": _result(t, 9.1e5 * np.sin(7 * t))}
    assert huge["finite_time"].lost and not _result(t, 0.1 * np.sin(t)).lost
    for claim in (c for c in paper.CLAIMS if c.experiment == "exp1"):
        verdict = paper.judge(claim, huge)
        assert verdict.verdict == paper.DIVERGED and not verdict.reproduced
    blown = {"finite_time": None, "star": _result(t, 0.009 * np.sin(7 * t))}
    reduction = next(c for c in paper.CLAIMS if c.key == "exp1 reduction")
    assert paper.judge(reduction, blown).verdict == paper.DIVERGED


def test_hardware_claims_are_not_judged_nor_counted() -> None:
    hil = [c for c in paper.CLAIMS if c.experiment.startswith("hil")]
    assert hil and all(c.hardware for c in hil)
    verdicts = [paper.judge(c, {}) for c in hil]
    assert {v.verdict for v in verdicts} == {paper.HARDWARE}
    assert len(paper.SIMULATION_CLAIMS) == 6 and paper.count(verdicts) == 0


def test_abs_sine_starts_from_the_right_derivative() -> None:
    period = np.pi / 2.5
    t = np.array([0.0, period, 2 * period, 0.3])
    y, yd = BY_NAME["exp2"].reference(t)
    assert np.allclose(y[:3], 0, atol=1e-12) and np.allclose(yd[:3], 5.0)
    assert yd[3] == pytest.approx(5 * np.cos(0.75)) and y[3] == pytest.approx(2 * np.sin(0.75))
    assert BY_NAME["exp3"].duration == 5.0
