"""Output feedback (derivation/observer.py, the generated *_of_sampled loops,
validate/sensing.py, derivation/audit/output_feedback.py): the sensor list of a model
file, what is refused and why, the observer against independent computations, the loop
against the full-state one, and the audit's items against broken inputs."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import sympy as sp

from ehbfta.codegen.functions import observer_functions
from ehbfta.codegen.library import build
from ehbfta.derivation.audit import output_feedback as of
from ehbfta.derivation.audit.verdicts import REFUTED, RESTS, VERIFIED, resolve
from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import ModelError, load_model, parse_model, preset_path
from ehbfta.derivation.spec import spec_of
from ehbfta.validate import sensing
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.montecarlo import load_sweep
from ehbfta.validate.runner import observer_vector

from .helpers import EXAMPLES, run_cli

ACTUATOR = preset_path("actuator")


def _with_sensors(path: Path, sensors: dict | None) -> dict:
    data = load_model(path).canonical()
    data.pop("sensors", None)
    if sensors is not None:
        data["sensors"] = sensors
    return data


def _matrix(spec) -> np.ndarray:
    """The spec's A − LC at the model's values."""
    return np.array([[float(e.xreplace({q: spec.values[q.name] for q in e.free_symbols}))
                      for e in row] for row in spec.observer.matrix])


@pytest.fixture(scope="module")
def actuator():
    model = load_model(ACTUATOR)
    return model, derive(model), spec_of(model)


def test_the_motor_encoder_alone_is_refused_by_branch(tmp_path: Path) -> None:
    """Only x3 measured: inside the backlash gap D = 0 and nothing links the load to the
    motor, so no observer can see x1, x2 there; the command says so in one line, names
    the branch, exits 2 and writes nothing."""
    text = ACTUATOR.read_text().replace('measured = ["x1", "x3"]', 'measured = ["x3"]')
    assert 'measured = ["x3"]' in text
    model = tmp_path / "encoder.toml"
    model.write_text(text)
    out = tmp_path / "out"
    result = run_cli("codegen", "--model", model, "--out", out)
    assert result.returncode == 2 and not out.exists(), result.stderr
    line = result.stderr.strip()
    assert "\n" not in line and "Traceback" not in line
    assert ('sensors.measured = ["x3"]: x1, x2 cannot be observed on the branch D: 0 < '
            '-N0*x1 + x3 < alpha') in line


@pytest.mark.parametrize(("sensors", "message"), [
    ({"measured": ["x1", "x9"], "bandwidth": 60.0}, "sensors.measured = ['x1', 'x9']: allowed "
                                                    "a list of distinct state names"),
    ({"measured": ["x1", "x1"], "bandwidth": 60.0}, "allowed a list of distinct"),
    ({"measured": ["x1", "x2", "x3", "x4"], "bandwidth": 60.0}, "fewer than all of them"),
    ({"measured": [], "bandwidth": 60.0}, "sensors.measured = []"),
    ({"measured": ["x1", "x3"]}, "missing key sensors.bandwidth"),
    ({"measured": ["x1", "x3"], "bandwidth": -1.0}, "sensors.bandwidth = -1.0: allowed > 0"),
    ({"measured": ["x1", "x3"], "bandwidth": 60.0, "noise": 1}, "unknown key [sensors] 'noise'"),
    ({"measured": ["x2", "x4"], "bandwidth": 60.0}, "x1, x3 cannot be observed on the branch"),
])
def test_a_wrong_sensor_table_names_the_field(sensors: dict, message: str) -> None:
    with pytest.raises(ModelError) as err:
        parse_model(_with_sensors(ACTUATOR, sensors), "m.toml")
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_plant_not_in_observer_form_is_refused_by_its_term() -> None:
    """Coulomb friction on the unmeasured load speed: its input x2 is not measured, so the
    error dynamics would not be linear; the pendulum's sin(x1) is a function of the
    measured angle, so its observer is designed."""
    data = _with_sensors(EXAMPLES / "gear_train_friction.toml",
                         {"measured": ["x1", "x3"], "bandwidth": 60.0})
    with pytest.raises(ModelError, match=r"the element input x2 involves x2, which is not "
                                         r"measured"):
        parse_model(data, "friction.toml")
    pendulum = parse_model(_with_sensors(EXAMPLES / "pendulum.toml",
                                         {"measured": ["x1"], "bandwidth": 40.0}), "p.toml")
    obs = derive(pendulum).observer
    assert obs is not None and obs.measured == (0,)


def test_the_poles_are_where_the_bandwidth_puts_them(actuator) -> None:
    """A − LC at the model's values (numpy, from the spec's symbolic matrix): the poles
    −ω, −1.25ω on each shaft, and L without cross-coupling (the two shafts are separate
    blocks of A)."""
    model, deriv, spec = actuator
    M = _matrix(spec)
    eig = np.sort(np.linalg.eigvals(M).real)
    w = model.sensors.bandwidth
    assert np.allclose(eig, [-1.25 * w, -1.25 * w, -w, -w], rtol=1e-6)
    L = np.array(deriv.observer.L)
    assert L[0, 1] == L[1, 1] == L[2, 0] == L[3, 0] == 0.0
    # a measured state's own rate is in φ: with x1, x2, x3 measured each of x1, x2 is a
    # block of its own (pole −ω), the motor's block keeps −ω, −1.25ω
    from ehbfta.derivation import observer as ob

    three = ob.design(deriv.plant, ("x1", "x2", "x3"), w, model.plant_values())
    M3 = np.array(three.error_matrix(model.plant_values()), dtype=float)
    assert np.allclose(np.sort(np.linalg.eigvals(M3).real), [-1.25 * w] + [-w] * 3,
                       rtol=1e-6)
    # a block with two sensors (x2 unmeasured in the rates of x1 and x3) takes place_poles
    A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    L3 = np.array(ob._place(A, C, w))
    assert np.allclose(np.sort(np.linalg.eigvals(A - L3 @ C).real), [-1.5 * w, -1.25 * w, -w],
                       rtol=1e-6)


def test_the_generated_discretisation_is_the_matrix_exponential(actuator) -> None:
    """observer_prepare's Φ − I and Γ (Taylor and squaring in casadi) against scipy's expm
    of Van Loan's block matrix, at 1 ms and at the sweep's slowest 50 ms."""
    _, _, spec = actuator
    o = spec.observer
    prepare, _ = observer_functions(o, "ehb")
    p_o = observer_vector(spec)
    M = _matrix(spec)
    n = len(M)
    for T in (1e-3, 5e-2):
        q = np.asarray(prepare(p_o, T)).ravel()
        block = scipy.linalg.expm(np.block([[M, np.eye(n)], [np.zeros((n, 2 * n))]]) * T)
        assert np.allclose(q[:n * n].reshape(n, n, order="F") + np.eye(n), block[:n, :n],
                           atol=1e-10)
        assert np.allclose(q[n * n:].reshape(n, n, order="F"), block[:n, n:], atol=1e-12)


def _unrolled(o, taylor: int, squarings: int):
    """observer_prepare as matrix expressions: the series and the squarings written out
    (the generated function calls one Horner step and one squaring in loops)."""
    import casadi as ca

    from ehbfta.codegen.functions import observer_matrix

    n = len(o.estimate)
    p, T = ca.SX.sym("p_o", len(o.params)), ca.SX.sym("T")
    X = ca.vertcat(ca.horzcat(observer_matrix(o, p), ca.SX.eye(n)),
                   ca.SX.zeros(n, 2 * n)) * (T / 2**squarings)
    F = X / taylor
    for k in range(taylor - 1, 0, -1):
        F = ca.mtimes(X, ca.SX.eye(2 * n) + F) / k
    for _ in range(squarings):
        F = 2 * F + ca.mtimes(F, F)
    return ca.Function("unrolled", [p, T], [ca.vertcat(ca.vec(F[:n, :n]), ca.vec(F[:n, n:]))])


def test_the_looped_discretisation_is_the_written_out_one(actuator) -> None:
    """observer_prepare loops over one Horner step and one squaring: to the last bit what
    the series and the squarings written out give, at the preset's values and at 50 draws
    of them and of T.  The comparison sees two Taylor terms less (at 50 ms; at 1 ms the
    last three are below rounding), and one squaring less (the same exponential, rounded
    otherwise)."""
    from ehbfta.codegen.functions import SQUARINGS, TAYLOR

    _, _, spec = actuator
    prepare, _ = observer_functions(spec.observer, "ehb")
    p_o = observer_vector(spec)
    rng = np.random.default_rng(3)
    draws = [(p_o, 1e-3)] + [(p_o * rng.uniform(0.5, 2.0, p_o.shape), rng.uniform(1e-4, 5e-2))
                             for _ in range(50)]
    written = _unrolled(spec.observer, TAYLOR, SQUARINGS)
    for p, T in draws:
        assert np.array_equal(np.asarray(prepare(p, T)), np.asarray(written(p, T))), T
    for taylor, squarings in ((TAYLOR - 2, SQUARINGS), (TAYLOR, SQUARINGS - 1)):
        other = _unrolled(spec.observer, taylor, squarings)
        assert not np.array_equal(np.asarray(prepare(p_o, 5e-2)), np.asarray(other(p_o, 5e-2)))


@pytest.fixture(scope="module")
def library(actuator, tmp_path_factory):
    return build(actuator[2], tmp_path_factory.mktemp("of") / "build")


def test_output_feedback_is_within_13_of_full_state_at_1_khz(actuator, library) -> None:
    """Issue 29's measure: the actuator preset, saturation-aware strategy, 1 kHz with
    zero-order hold, a 4096-count encoder and the sweep's noise: max |e1| for t >= 0.5 s
    within 1.3× of the full-state controller's on Exp. 1 and Exp. 2, on every seed; with
    the observer's gains negated (an unstable error) the same measure fails."""
    model, _, spec = actuator
    sweep = load_sweep(None, model)
    for name in ("exp1", "exp2"):
        row = sensing.compare(library, spec, BY_NAME[name], "saturated", sweep)
        assert row.lost == (0, 0) and row.worst_ratio <= 1.3, row
    names = [p.name for p in spec.observer.params]
    broken = dataclasses.replace(spec, values=spec.values | {
        n: -spec.values[n] for n in names if n.startswith("L")})
    row = sensing.compare(library, broken, BY_NAME["exp1"], "saturated", sweep)
    assert row.lost[1] > 0 or row.worst_ratio > 1.3, row


def test_the_float32_observer_runs_the_same_loop(actuator, library) -> None:
    """The float32 controller and observer (prepare on the chip too) against double:
    the same Exp. 1 run, max |e1| after the transient within 2 %."""
    _, _, spec = actuator
    from ehbfta.validate.runner import parameter_vectors

    p_c, p_p = parameter_vectors(spec)
    dt = spec.values["dt"]
    exp = BY_NAME["exp1"]
    y, yd = exp.reference(exp.times(dt))
    cfg = np.array([round(1e-3 / dt), 2 * math.pi / 4096, 0.0, 0.0, 1.0])
    window = round(0.5 / dt)
    runs = [library.sampled("saturated", single, p_c, p_p, y, yd, dt, cfg, window,
                            p_o=observer_vector(spec))[0] for single in (False, True)]
    assert runs[0][0] > 0 and abs(runs[1][0] - runs[0][0]) <= 0.02 * runs[0][0], runs


def test_the_audit_items_hold_and_each_fails_on_a_broken_input(actuator) -> None:
    """of-error, of-hurwitz and of-continuity at the preset, and each refuted by what it
    checks: φ with a flipped sign, L negated, a sign(x1) added to the law; the theorem
    then rests on the refutation."""
    model, deriv, _ = actuator
    ctrl, obs, values = deriv.controllers["finite_time"], deriv.observer, model.plant_values()
    items = of.items(deriv.plant, obs, ctrl, values, "of-error")
    assert [i.verdict for i in items[:3]] == [VERIFIED] * 3
    flipped = dataclasses.replace(obs, phi=(obs.phi[0], -obs.phi[1], *obs.phi[2:]))
    assert of.error_identity(deriv.plant, flipped).verdict == REFUTED
    negated = dataclasses.replace(obs, L=tuple(tuple(-v for v in r) for r in obs.L))
    hurwitz = of.error_hurwitz(negated, values)
    assert hurwitz.verdict == REFUTED
    laws = dict(ctrl.laws)
    laws[ctrl.n + 1] = laws[ctrl.n + 1] + sp.sign(ctrl.system.x[0])
    jump = of.control_continuity(dataclasses.replace(ctrl, laws=laws))
    assert jump.verdict == REFUTED and "sign(x1)" in jump.evidence["discontinuous terms"]
    graph = resolve([of.error_identity(deriv.plant, obs), hurwitz,
                     of.control_continuity(ctrl), of.theorem("of-error")])
    assert graph[-1].verdict == RESTS and graph[-1].chain[0] == "of-hurwitz"


def test_the_routh_array_agrees_with_the_roots() -> None:
    """Routh's first column is positive exactly for polynomials whose roots are all in the
    open left half-plane (random cubics and quartics, against numpy's roots)."""
    rng = np.random.default_rng(3)
    for _ in range(200):
        coeffs = [1, *rng.integers(-6, 9, size=rng.integers(3, 5))]
        stable = bool(np.all(np.roots(coeffs).real < -1e-9))
        column = of.routh([sp.Integer(int(c)) for c in coeffs])
        assert all(c > 0 for c in column) == stable, coeffs


def test_the_audit_command_states_the_output_feedback_result(tmp_path: Path) -> None:
    """``ehbfta audit`` of the actuator preset lists the output-feedback items."""
    audit = run_cli("audit", "--model", ACTUATOR, "--out", tmp_path / "audit",
                    "--build", tmp_path / "build")
    assert audit.returncode == 0, audit.stderr[-2000:]
    text = (tmp_path / "audit" / "audit.md").read_text()
    for key in ("of-error", "of-hurwitz", "of-continuity", "of-theorem"):
        assert f"| {key} |" in text, key


CONTRACT = r"""
#include <math.h>
#include <stdio.h>
#include "ehb_api.h"
#define CHECK(what) do { if (!(what)) { printf("FAIL %s\n", #what); return 1; } } while (0)
int main(void)
{
  ehb_params p = EHB_PARAMS_DEFAULT;
  const double p_o[EHB_NPO] = EHB_PO_DEFAULT;
  double bad[EHB_NPO] = EHB_PO_DEFAULT, y[EHB_NY] = {0.01, 0.05}, u = 7, x[EHB_NX], v;
  ehb_prepared q;
  ehb_observer o, o2;
  ehb_state c, before, c2;
  int i;
  CHECK(ehb_prepare(&p, &q) == EHB_OK);
  CHECK(ehb_observer_prepare(0, 1e-3, &o) == EHB_ERR_NULL);
  CHECK(ehb_observer_prepare(p_o, 0.0, &o) == EHB_ERR_DT && o.valid != EHB_PREPARED_VALID);
  bad[0] = NAN;
  CHECK(ehb_observer_prepare(bad, 1e-3, &o) == EHB_ERR_NONFINITE);
  CHECK(ehb_sat_measure(&q, &o, y, 0.0, 0.0, &c, &u) == EHB_ERR_UNPREPARED && u == 0);
  CHECK(ehb_observer_prepare(p_o, 1e-3, &o) == EHB_OK);
  CHECK(ehb_sat_measure_init(&q, &o, y, 0.0, 0.0, &c) == EHB_OK);
  CHECK(o.xh[0] == y[0] && o.xh[2] == y[1] && o.xh[1] == 0 && o.xh[3] == 0);
  CHECK(ehb_sat_measure(&q, &o, y, 0.0, 0.0, &c, 0) == EHB_ERR_NULL);
  before = c;
  y[1] = NAN; u = 7;
  CHECK(ehb_sat_measure(&q, &o, y, 0.0, 0.0, &c, &u) == EHB_ERR_NONFINITE && u == 0);
  CHECK(before.xi1 == c.xi1 && o.xh[2] == 0.05);
  y[1] = 0.05;
  /* an OK sample is the update on (y, x^) and then one observer step */
  o2 = o; c2 = c;
  for (i = 0; i < EHB_NX; ++i) x[i] = o.xh[i];
  x[0] = y[0]; x[2] = y[1];
  CHECK(ehb_sat_update(&q, x, 0.0, 0.0, o.T, &c2, &v) == EHB_OK);
  CHECK(ehb_sat_measure(&q, &o, y, 0.0, 0.0, &c, &u) == EHB_OK && u == v && c.xi1 == c2.xi1);
  CHECK(o.xh[1] != o2.xh[1] || o.xh[3] != o2.xh[3]);
  printf("ok\n");
  return 0;
}
"""


def test_the_measure_api_keeps_its_contract(tmp_path: Path) -> None:
    """The typed output-feedback API of the actuator preset's C: NULL, an unprepared
    observer, T <= 0 and a NaN measurement are refused with u = 0 and the states left as
    they were; an accepted sample is the update on (y, x̂) then one observer step.  A
    generated API without its T check, or without its check that the observer was
    prepared, fails."""
    from ehbfta.codegen.build import compiler
    from ehbfta.codegen.emit import CFLAGS, generate

    files = generate(spec_of(load_model(ACTUATOR)))
    api = files["ehb_api.c"]
    mutants = {"": api,
               "T check": api.replace("  if (!(T > 0)) return EHB_ERR_DT;\n", "", 1),
               "valid check": api.replace(
                   "  if (o->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;\n"
                   "  observed_double", "  observed_double")}
    assert len({*mutants.values()}) == 3
    import subprocess

    cc = [*compiler().split(), *CFLAGS.split(), "-I", str(tmp_path)]
    for name, text in files.items():  # the headers, and the controller compiled once
        (tmp_path / name).write_text(text)
    controller = tmp_path / "ehb_controller.o"
    subprocess.run([*cc, "-c", str(tmp_path / "ehb_controller.c"), "-o", str(controller)],
                   check=True, capture_output=True, text=True)
    for label, source in mutants.items():
        folder = tmp_path / (label.replace(" ", "_") or "as_generated")
        folder.mkdir()
        (folder / "ehb_api.c").write_text(source)
        (folder / "contract.c").write_text(CONTRACT)
        subprocess.run([*cc, str(folder / "contract.c"), str(folder / "ehb_api.c"),
                        str(controller), "-lm", "-o", str(folder / "contract")],
                       check=True, capture_output=True, text=True)
        run = subprocess.run([str(folder / "contract")], capture_output=True, text=True)
        if label:
            assert run.returncode != 0 and "FAIL" in run.stdout, (label, run.stdout)
        else:
            assert run.returncode == 0 and run.stdout == "ok\n", run.stdout


def test_the_derivation_report_shows_the_observer(actuator) -> None:
    """derivation.md of a model with [sensors]: the observer's rates, one per state, in
    the estimate, the measurement and the gains, and A − LC; the paper preset has none."""
    from ehbfta.derivation.report import build_report, markdown

    _, deriv, _ = actuator
    report = build_report(deriv, [])
    entries = report["observer"]["entries"]
    assert [e["target"] for e in entries] == ["dxh1/dt", "dxh2/dt", "dxh3/dt", "dxh4/dt",
                                              "A - LC"]
    assert "L2_1*(-xh1 + y1)" in entries[1]["text"] and "xh" not in entries[1]["text"].split(
        "Piecewise")[1]  # the dead zone is a function of the measurement only
    assert "## Observer" in markdown(report)
    assert "observer" not in build_report(derive(load_model(preset_path())), [])
