"""``ehbfta sweep``: the sampled-data C, the seeded table (the same whatever the workers,
and whole after a worker is killed), the files, and bad sweep files."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import sys

import numpy as np
import pytest

from ehbfta.codegen.library import build
from ehbfta.derivation.model import load_model, preset_path
from ehbfta.derivation.spec import spec_of
from ehbfta.validate import montecarlo
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.runner import parameter_vectors, run

from .helpers import EXAMPLES, PENDULUM, read_table, run_cli

SMALL = montecarlo.Sweep(plants=3, sample_periods=(1e-5, 1e-3), precisions=("double", "float32"),
                 experiments=("exp1",), strategies=("saturated",), encoder_counts=4096,
                 speed_noise=0.01, torque_noise=0.1, duration=1.0, chunk=2,
                 mismatch=dict.fromkeys(montecarlo.mismatchable_parameters(
                     load_model(preset_path("actuator"))), montecarlo.MISMATCH))


@pytest.fixture(scope="module")
def builds(tmp_path_factory) -> str:
    """The workers' build folder, shared by the tests of this module."""
    return str(tmp_path_factory.mktemp("sweep_builds"))


@pytest.fixture(scope="module")
def actuator():
    model = load_model(preset_path("actuator"))
    return model, spec_of(model)


def test_the_sampled_loop_at_every_step_is_the_simulation(actuator, tmp_path) -> None:
    _, spec = actuator
    lib = build(spec, tmp_path)
    p_c, p_p = parameter_vectors(spec)
    dt = spec.values["dt"]
    exp = BY_NAME["exp1"]
    t = np.arange(round(exp.duration / dt) + 1) * dt
    y, yd = exp.reference(t)
    summary, x, u = lib.sampled("saturated", False, p_c, p_p, y, yd, dt,
                                [1, 0, 0, 0, 1], round(0.5 / dt))
    r = run(lib, spec, exp, "saturated")
    assert np.array_equal(x, r.x) and np.array_equal(u, r.u)  # the same loop, bit for bit
    assert summary[0] == pytest.approx(float(np.abs(r.e1[r.t >= 0.5]).max()), rel=1e-12)
    # a held u (every 2nd step), quantisation and noise each change the run
    for cfg in ([2, 0, 0, 0, 1], [1, 1e-3, 0, 0, 1], [1, 0, 0.01, 0, 1], [1, 0, 0, 0.1, 1]):
        _, other, _ = lib.sampled("saturated", False, p_c, p_p, y, yd, dt, cfg, 1)
        assert not np.array_equal(other, x), cfg
    # the seed fixes the noise
    runs = [lib.sampled("saturated", False, p_c, p_p, y, yd, dt, [1, 0, 0.01, 0.1, s], 1)[1]
            for s in (5, 5, 6)]
    assert np.array_equal(runs[0], runs[1]) and not np.array_equal(runs[0], runs[2])


@pytest.fixture(scope="module")
def serial(actuator, builds) -> list[dict]:
    """The SMALL sweep's rows from one worker: what every way of running it must give."""
    return montecarlo.run_sweep(actuator[0], SMALL, builds, workers=1)


@pytest.mark.slow
def test_the_table_is_the_same_whatever_the_workers(actuator, builds, serial) -> None:
    model, _ = actuator
    one = serial
    two = montecarlo.run_sweep(model, SMALL, builds, workers=2)
    assert one == two
    assert [r["run"] for r in one] == list(range(SMALL.runs))
    assert sum(r["stable"] for r in one) == SMALL.runs  # the preset's gains, ±20 %: stable
    assert {r["plant"] for r in one if r["mismatch"] == 0} == {0}  # plant 0 is nominal


@pytest.mark.slow
def test_a_killed_worker_loses_no_row_and_duplicates_none(actuator, builds, serial) -> None:
    from dask.distributed import Client

    model, _ = actuator
    expected = serial
    with montecarlo.local_cluster(2) as cluster, Client(cluster) as client:
        # forked from a server that imported them: a spawned worker holds none before a task
        names = montecarlo.WORKER_MODULES  # (the function sent names no module of them)
        preloaded = client.run(lambda names=names: [m for m in names if m in sys.modules])
        assert list(preloaded.values()) == [list(names)] * 2, preloaded
        pids = list(client.run(os.getpid).values())
        killed: list[int] = []

        def kill_one() -> None:  # after the first chunk, kill a worker process outright
            if not killed:
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])

        rows = montecarlo.run_sweep(model, SMALL, builds, client=client, step=kill_one)
    assert killed
    assert rows == expected


@pytest.mark.slow
def test_the_command_writes_the_table_the_summary_and_the_worst_runs(tmp_path) -> None:
    """``ehbfta sweep`` on another plant than the gear train (the pendulum): the table of
    its own experiment, on all states and on its sensor with the observer, its g0 drawn
    within its declared range, the findings, the worst runs' recording titled by its
    names, the figures."""
    plan = tmp_path / "small.toml"
    plan.write_text('plants = 2\nsample_periods = [1e-4, 1e-2]\nprecisions = ["double"]\n'
                    'strategies = ["saturated"]\nduration = 1.0\n')
    result = run_cli("sweep", "--model", PENDULUM, "--plan", plan, "--out", tmp_path / "o",
                     "--workers", "2")
    assert result.returncode == 0, result.stderr[-2000:]
    out = tmp_path / "o"
    rows = read_table(out / "sweep.parquet")
    assert len(rows) == 8 and {r["sample_period"] for r in rows} == {1e-4, 1e-2}
    assert {r["sensing"] for r in rows} == {"full", "observer"}
    assert {r["experiment"] for r in rows} == {"swing"}
    assert all(9.7 <= r["factor_g0"] * 9.81 <= 9.9 for r in rows)
    found = json.loads((out / "sweep.json").read_text())["findings"]
    assert set(found["largest_period"]) == {"swing saturated double",
                                            "swing saturated+observer double"}
    assert "## Findings" in (out / "sweep.md").read_text()
    assert b"pendulum angle, rad" in (out / "worst.rrd").read_bytes()
    assert (out / "sweep_stability.png").read_bytes()[:4] == b"\x89PNG"


def test_the_default_plan_for_another_plant_is_its_own(tmp_path) -> None:
    """The pendulum: its smooth experiment (not its steps), a band of a tenth of the
    swing's 0.5 rad amplitude, every parameter drawn, no period below its dt = 1e-4 s;
    g0 (±20 % would leave its declared 9.7..9.9) drawn within its range only."""
    model = load_model(PENDULUM)
    sweep = montecarlo.load_sweep(None, model)
    assert sweep.experiments == ("swing",) and sweep.band["swing"] == pytest.approx(0.05)
    assert set(sweep.mismatch) == {"m", "L", "g0", "b", "W"}
    assert min(sweep.sample_periods) == 1e-4 and 1e-5 not in sweep.sample_periods
    drawn = [montecarlo.plant(sweep, j).factors["g0"] * 9.81 for j in range(1, 200)]
    assert 9.7 <= min(drawn) < 9.72 and 9.88 < max(drawn) <= 9.9
    widths = [abs(montecarlo.plant(sweep, j).factors["m"] - 1) for j in range(1, 200)]
    assert 0.19 < max(widths) <= 0.2  # m's range (0.1..10) leaves ±20 % whole
    assert sweep.units == ("rad", "rad/s", "N m")  # as its descriptions end
    chain8 = load_model(EXAMPLES / "chain8.toml")
    chain = montecarlo.load_sweep(None, chain8)
    assert chain.units == ("1", "1", "1")  # dimensionless, as chain8.toml says
    text = montecarlo.markdown({"largest_period": {"sine saturated double": 1e-3},
                                "mismatch": {}, "cases": []}, chain, chain8, 1.0, "x")
    assert "within 0.1 1 up to" in text and " rad" not in text
    slow = dataclasses.replace(model, dt=0.03)  # no default period is a multiple of it
    assert montecarlo._default_data(slow)["sample_periods"] == [0.03]
    plan = tmp_path / "paper_band.toml"
    plan.write_text("[band]\nexp1 = 0.1\n")  # the gear train's experiment: not the pendulum's
    with pytest.raises(montecarlo.SweepError, match=r"allowed a table of swing, steps = rad"):
        montecarlo.load_sweep(plan, model)


@pytest.mark.parametrize(("text", "needle"), [
    ("sample_periods = [3e-6]", "sample_periods"),
    ("sample_periods = [1.5e-5]", "whole multiples"),
    ("plants = 0", "plants"),
    ("precisions = [\"half\"]", "double, float32"),
    ("[mismatch]\nJ_l = 2.0", "mismatch.J_l"),  # only the message: a valid key, bad range
    ("[mismatch]\nmass = 0.1", "mismatch.mass"),
    ("speed_noise = -1", "speed_noise"),
    ("unknown = 1", "unknown key"),
])
def test_a_bad_sweep_file_is_one_line(tmp_path, text: str, needle: str) -> None:
    plan = tmp_path / "bad.toml"
    plan.write_text(text + "\n")
    result = run_cli("sweep", "--plan", plan, "--out", tmp_path / "o")
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1, result.stderr[-2000:]
    assert needle in lines[0] and not (tmp_path / "o").exists()


def test_remark3_robustness_sees_an_unstable_loop(actuator, tmp_path) -> None:
    """The mismatch study through the sampled-data loop: the preset is stable on all 80
    plants of a short run; with k4 of the wrong sign every plant is counted unstable."""
    import dataclasses

    from ehbfta.validate.experiments import Experiment, ramp
    from ehbfta.validate.robustness import robustness

    _, spec = actuator
    lib = build(spec, tmp_path)
    short = Experiment("short", "ramp, 1.5 s", "-", ramp, 1.5)
    good = robustness(lib, spec, short, "saturated")
    assert good.plants == 80 and good.unstable == 0 and good.worst_max_e1 >= good.nominal_max_e1
    bad = dataclasses.replace(spec, values=spec.values | {"k4": -spec.values["k4"]})
    broken = robustness(lib, bad, short, "saturated")
    assert broken.unstable == 80 and broken.worst_max_e1 == float("inf")


def test_the_default_plan_runs_the_output_feedback_case(actuator, builds, tmp_path) -> None:
    """The actuator preset declares [sensors]: its default plan runs every case on all
    states and on the measured ones with the observer (issue 29); a short sweep of that
    plan keeps every observer run stable on the mismatched plants, within twice the
    full-state worst band.  A plan asking for the observer of a model without sensors
    is refused in one line."""
    import dataclasses

    model, _ = actuator
    plan = montecarlo.load_sweep(None, model)
    assert plan.sensing == (montecarlo.FULL, montecarlo.OBSERVER)
    paper = montecarlo.load_sweep(None, load_model(preset_path()))  # no limit: no planned
    assert "planned" in plan.strategies and "planned" not in paper.strategies
    # twice the cases, and the planned strategy's: 2 experiments × 2 precisions at its one
    # period, on every state
    assert plan.runs == 2 * paper.runs + 2 * 2 * plan.plants
    assert {(c[2], c[4]) for c in plan.cases if c[1] == "planned"} == {(montecarlo.FULL, 1e-3)}
    short = dataclasses.replace(SMALL, plants=4, sample_periods=(1e-3,), precisions=("double",),
                                sensing=plan.sensing)
    rows = montecarlo.run_sweep(model, short, builds, workers=1)
    seen = [r for r in rows if r["sensing"] == montecarlo.OBSERVER]
    full = [r for r in rows if r["sensing"] == montecarlo.FULL]
    assert len(seen) == len(full) == 4 and all(r["stable"] for r in seen)
    assert max(r["max_e1_after"] for r in seen) <= 2 * max(r["max_e1_after"] for r in full)
    found = montecarlo.findings(rows, short)
    assert "exp1 saturated+observer double" in found["largest_period"]
    planned = tmp_path / "planned.toml"
    planned.write_text('strategies = ["planned"]\n')
    with pytest.raises(montecarlo.SweepError, match=r"strategies = \['planned'\]: allowed"):
        montecarlo.load_sweep(planned, load_model(preset_path()))
    bad = tmp_path / "observer.toml"
    bad.write_text('sensing = ["observer"]\n')
    with pytest.raises(montecarlo.SweepError, match=r"sensing = \['observer'\]: allowed "
                                                    r"\[\"full\"\] only: .* declares no "
                                                    r"\[sensors\]"):
        montecarlo.load_sweep(bad, load_model(preset_path()))


@pytest.mark.parametrize("path", [preset_path("paper"), preset_path("actuator"), PENDULUM])
def test_a_worker_rebuilds_the_same_model(path) -> None:
    """What a sweep or tune worker is sent (the canonical form as JSON) loads as the same
    model: the same digest, the same parameter vectors in the same order (the C's
    layout), the same experiments and sensors.  Sorted keys would reorder the
    parameters, which the digest (of sorted keys) would not see."""
    import json

    model = load_model(path)
    again = montecarlo.worker_model(montecarlo.model_text(model))
    assert again.digest() == model.digest() and again.sensors == model.sensors
    a, b = spec_of(model), spec_of(again)
    assert a.controller_params == b.controller_params and a.plant.params == b.plant.params
    assert [e.name for e in again.experiments] == [e.name for e in model.experiments]
    shuffled = json.dumps(model.canonical(), sort_keys=True)
    if model.plant.parameters[0].name != sorted(p.name for p in model.plant.parameters)[0]:
        assert spec_of(montecarlo.worker_model(shuffled)).plant.params != a.plant.params
