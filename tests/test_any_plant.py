"""Any strict-feedback plant from its equations (issue 24): the presets as equation files,
the shipped examples end to end, the order-8 chain, the audit at a model's gains.

Each check is shown to fail on a broken input beside it (a flipped sign, a changed
constant, a wrong layout)."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from ehbfta.codegen.library import build
from ehbfta.derivation.audit import CONDITIONAL, REFUTED, RESTS, VERIFIED
from ehbfta.derivation.audit.formulas import best_split
from ehbfta.derivation.audit.general import audit_model, model_symbols, proof_items
from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import ModelError, load_model, parse_model, preset_path
from ehbfta.derivation.numeric import Trajectory
from ehbfta.derivation.spec import spec_of, to_json
from ehbfta.plant_pipeline import MISSED
from ehbfta.validate.experiments import experiments_of
from ehbfta.validate.reference import derivation_reference
from ehbfta.validate.runner import run

from .helpers import EXAMPLES, TABLES, run_cli

PLANTS = ("pendulum", "flexible_joint", "gear_train_friction", "chain8")


def _closed_loop(spec) -> dict:
    """The spec's closed loop without what names the file: the physics and the laws."""
    data = to_json(spec)
    return {"plant": {k: data["plant"][k] for k in ("states", "input", "params", "rhs")},
            "strategies": data["strategies"]}


@pytest.mark.parametrize("preset", ["paper", "actuator"])
def test_a_preset_as_equations_is_the_paper_tables_closed_loop(preset: str) -> None:
    """The presets' equations derive exactly (srepr) the closed loop the paper's tables
    give, the coefficient names a1..a3, b1..b4 included; a flipped sign in one equation
    does not."""
    text = preset_path(preset).read_text()
    tables = TABLES.read_text()
    if preset == "actuator":  # the same plant with the actuator's limit and gains
        tables = tables.split("[controller]")[0].replace("h = 0.2", "h = 0.2\nu_max = 60.0")
        tables += "[controller]" + text.split("[controller]")[1]
    equations = spec_of(load_model(preset_path(preset)))
    paper = spec_of(parse_model(tomllib.loads(tables), "tables"))
    assert _closed_loop(equations) == _closed_loop(paper)
    assert [c for c, _ in equations.strategies["finite_time"].assignments][:7] == list(
        sp.symbols("a1 a2 a3 b1 b2 b3 b4", real=True))
    flipped = text.replace('x2 = "(N0*D - C_l*x2)/J_l"', 'x2 = "(N0*D + C_l*x2)/J_l"')
    assert flipped != text
    broken = spec_of(parse_model(tomllib.loads(flipped), "flipped"))
    assert _closed_loop(broken) != _closed_loop(paper)


def test_the_float32_c_computes_in_float() -> None:
    """Every example's float32 controller calls the f-suffixed libm functions only (the
    sin and cos of its equations too: sinf, cosf); the double C of the same model calls
    sin, which the check finds."""
    import re

    from ehbfta.codegen.emit import LIBM, generate

    double_call = re.compile(r"(?<![\w.])(" + "|".join(LIBM) + r")\(")
    for name in PLANTS:
        files = generate(spec_of(load_model(EXAMPLES / f"{name}.toml")))
        assert not double_call.findall(files["ehb_controller_f32.c"]), name
    assert "sin" in double_call.findall(files["ehb_controller.c"])  # chain8's sin x_i


@pytest.fixture(scope="module")
def examples_run(tmp_path_factory) -> tuple[Path, str]:
    """``ehbfta pipeline`` with every example (one run, one report: none is the gear
    train): the output folder and the report.  In one process (``--jobs 0``: the suite's
    workers fill the cores already, and one process compiles each plant's benchmark
    knots once; the two-models test below runs this pipeline with its pool, and
    test_validate.py's test_a_pools_workers_leave_nothing_in_tmpdir benchmarks in the
    pool's workers)."""
    tmp = tmp_path_factory.mktemp("examples")
    out = tmp / "out"
    result = run_cli("pipeline", *(a for name in PLANTS
                                   for a in ("--model", EXAMPLES / f"{name}.toml")),
                     "--out", out, "--build", tmp / "build", "--jobs", "0", fresh=True)
    assert result.returncode == 0, result.stderr[-2000:]
    return out, (out / "report.md").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("name", PLANTS)
def test_an_example_runs_through_the_pipeline(name: str, examples_run) -> None:
    """``ehbfta pipeline --model examples/NAME.toml``: exit 0, a report with the derived
    plant, the tracking of every experiment, the C against the derivation (agreeing) and
    the audit at the gains; a recording and a figure per experiment."""
    out, whole = examples_run
    report = whole.split(f"## {name}\n", 1)[1].split("\n## ", 1)[0]
    model = load_model(EXAMPLES / f"{name}.toml")
    for section in ("### The plant as derived", "### Tracking", "### Proof audit",
                    "### Not run for this plant"):
        assert section in report, section
    assert "| NO |" not in report and "| yes |" in report
    for e in experiments_of(model, gear_train=False):
        assert (out / name / f"{e.name}.rrd").stat().st_size > 10_000
        assert (out / name / f"{e.name}.png").stat().st_size > 10_000
        assert f"| {e.name} | finite_time | " in report
    audit = json.loads((out / f"{name}_audit.json").read_text())
    assert set(audit["identities"].values()) == {"0"}
    # a model with [sensors] (the pendulum) gets the output-feedback comparison and items
    assert ("### Output feedback" in report) == (model.sensors is not None)
    if model.sensors is not None:
        assert all(f"| {e.name} | finite-time |" in report.split("### Output feedback")[1]
                   for e in experiments_of(model, gear_train=False))
    bounds = report.split("### Physical benchmark and causal bound", 1)[1].split("###")[0]
    if not model.plant.limited:
        assert "has no input limit" in bounds
        return
    for e in experiments_of(model, gear_train=False):
        if e.shape == "steps":
            assert f"| {e.name} |" not in bounds
            continue
        row = next(line for line in bounds.splitlines() if line.startswith(f"| {e.name} |"))
        bench, causal, *strategies = (c.strip() for c in row.strip("|").split("|")[1:])
        # no controller beats the best open loop with full preview, nor, on the worse of
        # the experiment and its continuation, the causal bound: where the replay is what
        # the optimiser predicted; where it is not, the report says so
        for bound, part in ((bench, "benchmark"), (causal, "causal bound")):
            assert bound.endswith(MISSED) == (f"{e.name}'s {part} (replayed" in bounds)
        for cell in strategies:
            own = [float(v) for v in cell.split(" / ")]
            if not bench.endswith(MISSED):
                assert own[0] >= 0.99 * float(bench), (e.name, cell)
            if causal != "—" and not causal.endswith(MISSED):
                assert max(own) >= 0.99 * float(causal), (e.name, cell)
        assert (causal != "—") == (e.continued is not None)
    # the flexible joint's rounded friction: its optimiser plans the swing to 0, and the
    # true plant's replay misses by 0.003 rad (a feedback law beats that); the gear train
    # with friction replays as predicted
    assert (MISSED in bounds) == (name == "flexible_joint")


@pytest.mark.slow
def test_every_example_builds_with_cmake(tmp_path: Path) -> None:
    """The generated package of each example configures and builds with CMake, the
    example program included (the presets' is tests/test_codegen.py's)."""
    assert shutil.which("cmake"), "cmake is missing: install it (apt-get install cmake)"
    for name in PLANTS:
        src, binary = tmp_path / name, tmp_path / f"{name}-build"
        result = run_cli("codegen", "--model", EXAMPLES / f"{name}.toml", "--out", src)
        assert result.returncode == 0, result.stderr
        header = (src / "ehb_params.h").read_text()
        n = len(load_model(EXAMPLES / f"{name}.toml").plant.states)
        assert f"#define EHB_NX {n} " in header
        subprocess.run(["cmake", "-S", str(src), "-B", str(binary)], check=True,
                       capture_output=True)
        subprocess.run(["cmake", "--build", str(binary), "-j", "2"], check=True,
                       capture_output=True)
        assert (binary / "example_main").exists()


def test_the_order_8_chain_tracks_and_its_c_is_its_derivation(tmp_path: Path) -> None:
    """derive -> generate -> compile -> run for n = 8: the C follows the sine after its
    transient and agrees with the sympy expressions' Python loop; the same C driven with
    a flipped sign in the plant (b < 0, a negative input gain) loses the reference."""
    model = load_model(EXAMPLES / "chain8.toml")
    spec = spec_of(model)
    assert len(spec.plant.states) == 8 and len(spec.strategies["finite_time"].virtual) == 7
    lib = build(spec, tmp_path / "build")
    exp = experiments_of(model, gear_train=False)[0]
    r = run(lib, spec, exp, "finite_time")
    late = r.t >= 10.0  # half the run: the cascade's start-up is over
    assert np.abs(r.e1[late]).max() < 0.1 * np.ptp(r.y_r)
    agreement = derivation_reference(spec, r, samples=5000)
    assert agreement.ok, agreement
    wrong = run(lib, spec, exp, "finite_time", plant_values=spec.values | {"b": -2.0})
    assert wrong.lost


def test_the_audit_of_a_model_names_a_failing_condition_and_a_broken_design(
        tmp_path: Path) -> None:
    """At the pendulum's gains every condition holds; with l1 below the measured η1 the
    audit says which condition fails and by how much; with a flipped sign in a virtual
    control the re-derived Lyapunov identity is not 0."""
    model = load_model(EXAMPLES / "pendulum.toml")
    deriv = derive(model)
    spec = spec_of(model)
    lib = build(spec, tmp_path / "build")
    exp = experiments_of(model, gear_train=False)[0]
    r = run(lib, spec, exp, "finite_time")
    run_ = Trajectory(r.t, r.x, r.c, r.u, r.alpha)
    good = audit_model(deriv, run_, r.y_r)
    assert good.failures == [] and good.constants["T1"] > 0
    low = dataclasses.replace(model, gains=dataclasses.replace(model.gains, l=(1e-4, 0.05)))
    failing = audit_model(derive(low), run_, r.y_r)
    assert [f for f in failing.failures if f.startswith("l1 > eta1: 0.0001 >")], failing.failures
    ctrl = deriv.controllers["finite_time"]
    k1 = ctrl.gains["k1"]
    flipped = dataclasses.replace(ctrl, laws={**ctrl.laws, 2: ctrl.laws[2].subs(k1, -k1)})
    broken = dataclasses.replace(deriv, controllers={**deriv.controllers,
                                                     "finite_time": flipped})
    flipped_audit = audit_model(broken, run_, r.y_r)
    assert flipped_audit.identities["finite_time"] != "0"
    # ...and the proof graph carries it down: the identity refuted, the theorem resting on it
    steps = {i.id: i for i in flipped_audit.items}
    assert steps["54"].verdict == REFUTED and steps["theorem-corrected"].verdict == RESTS
    assert "54" in steps["theorem-corrected"].chain


def test_the_proof_graph_serves_any_model() -> None:
    """The corrected theorem for another plant is a graph of the same checks: every step
    proved at the flexible joint except the external filter lemma, so the theorem is
    conditional on it alone; a Coulomb element's bound set to half its level is refuted
    case by case, and the first inequality and the theorem rest on the refutation."""
    deriv = derive(load_model(EXAMPLES / "flexible_joint.toml"))
    ctrl = deriv.controllers["finite_time"]
    values = model_symbols(deriv, ctrl)
    values |= best_split(ctrl, values)[0]
    steps = {i.id: i for i in proof_items(deriv, ctrl, values, None)}
    assert {k for k, i in steps.items() if i.verdict != VERIFIED} == {"filter",
                                                                     "theorem-corrected"}
    assert steps["theorem-corrected"].verdict == CONDITIONAL
    assert steps["theorem-corrected"].chain == ("filter",)
    assert "sign element" in next(iter(steps["7-8"].evidence))
    plant = deriv.plant
    name, part = next((k, v) for k, v in plant.parts.items() if v.signal.atoms(sp.sign))
    half = dataclasses.replace(part, bound=part.bound / 2)
    wrong = dataclasses.replace(deriv, plant=dataclasses.replace(
        plant, parts={**plant.parts, name: half}))
    steps = {i.id: i for i in proof_items(wrong, ctrl, values, None)}
    assert steps["7-8"].verdict == REFUTED
    assert steps["56a-split"].verdict == RESTS and steps["theorem-corrected"].verdict == RESTS


def test_a_model_file_loads_from_its_own_canonical_form() -> None:
    """canonical() is a model file in the equations layout: it loads to the same model
    (and a changed value does not)."""
    for path in (preset_path("actuator"), EXAMPLES / "chain8.toml", TABLES):
        model = load_model(path)
        again = parse_model(model.canonical(), str(path))
        assert again.digest() == model.digest()
    data = load_model(EXAMPLES / "pendulum.toml").canonical()
    data["parameters"]["m"]["value"] = 2.0
    assert parse_model(data, "x").digest() != load_model(EXAMPLES / "pendulum.toml").digest()


def test_a_wrong_layout_is_refused_in_one_line() -> None:
    data = load_model(EXAMPLES / "pendulum.toml").canonical()
    data["plant"] = {"J_l": 0.5}
    with pytest.raises(ModelError, match=r"^x: tables \[plant\] and \[states\] mix the paper's "
                                         r"layout with the equations layout"):
        parse_model(data, "x")


def test_two_models_of_one_stem_keep_their_own_results(tmp_path: Path) -> None:
    """Red-team case 1 for plants other than the gear train: two pendulums named x.toml
    (one twice as heavy) get a folder and a report section each, under their digests."""
    text = (EXAMPLES / "pendulum.toml").read_text()
    heavy = text.replace('m = { value = 1.0,', 'm = { value = 2.0,')
    assert heavy != text
    paths = []
    for folder, content in (("a", text), ("b", heavy)):
        (tmp_path / folder).mkdir()
        paths.append(tmp_path / folder / "x.toml")
        paths[-1].write_text(content)
    out = tmp_path / "out"
    result = run_cli("validate", "--model", paths[0], "--model", paths[1], "--out", out,
                     "--build", tmp_path / "build")
    assert result.returncode == 0, result.stderr[-2000:]
    digests = [load_model(p).digest() for p in paths]
    report = (out / "report.md").read_text()
    for d in digests:
        name = f"x-{d[:8]}"
        assert (out / name / "swing.rrd").exists() and f"## {name}\n" in report
        assert f"(sha256 `{d}`)" in report
    assert report.count("| swing | finite_time |") == 2


def test_the_python_api_runs_and_audits_any_plant(tmp_path: Path) -> None:
    """``simulate`` takes the model's own experiments (its first by default) and refuses
    the paper's names for it; ``audit`` gives the pendulum's own audit (the corrected
    theorem covers its gains, docs/plants.md), not the paper's printed proof."""
    import ehbfta
    from ehbfta.base.errors import UserError
    from ehbfta.derivation.audit.general import GeneralAudit

    model = ehbfta.load_model(EXAMPLES / "pendulum.toml")
    r = ehbfta.simulate(model, folder=tmp_path)
    assert r.x.shape[1] == 2 and r.t[-1] == pytest.approx(5.0)
    assert np.abs(r.y_r - 0.5 * np.sin(2.0 * r.t)).max() < 1e-12  # swing, from the file
    assert ehbfta.simulate(model, "steps", folder=tmp_path).t[-1] == pytest.approx(6.0)
    with pytest.raises(UserError, match="experiment = 'exp1': allowed 'swing', 'steps'"):
        ehbfta.simulate(model, "exp1", folder=tmp_path)
    found = ehbfta.audit(model, folder=tmp_path)
    assert isinstance(found, GeneralAudit) and found.failures == []
    assert set(found.identities) >= {"finite_time"}


@pytest.mark.slow
def test_the_view_hint_of_another_plant_opens_its_recording(examples_run) -> None:
    """``ehbfta view NAME --preset MODEL`` takes a model file's experiment names (the
    pipeline's hint names them): the recording is found and checked, and only then is the
    missing display refused; a wrong name lists the recordings there; a path is no name."""
    import os

    out, _ = examples_run
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    result = subprocess.run([sys.executable, "-m", "ehbfta", "view", "ramp", "--out", str(out),
                             "--preset", "flexible_joint"], capture_output=True, text=True,
                            env=env, check=False)
    assert result.returncode == 2 and "no display for the native viewer" in result.stderr
    wrong = run_cli("view", "rampx", "--out", out, "--preset", "flexible_joint")
    assert wrong.returncode == 2 and ": ramp, swing (--preset flexible_joint)" in wrong.stderr
    path = run_cli("view", "../flexible_joint/ramp", "--out", out)
    assert path.returncode == 2 and "allowed the name of an experiment" in path.stderr
