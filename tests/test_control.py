"""python-control systems: the interconnected loop reproduces the C run; the margins agree
with a direct evaluation of the loop gain."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import control as ct
import numpy as np
import pytest

import ehbfta.control as ec
from ehbfta.base.errors import UserError
from ehbfta.codegen.library import build
from ehbfta.derivation.model import Gains, ModelError
from ehbfta.derivation.numeric import closed_loop as numeric_loop
from ehbfta.derivation.spec import spec_of
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.reference import reference_tolerance, state_difference
from ehbfta.validate.runner import run
from ehbfta.validate.systems import loop_system

from .helpers import asymmetric

MODERATE = Gains(k=(4.0, 4.0, 40.0, 40.0), l=(0.05,) * 4, s=(0.4, 0.4, 4.0, 4.0), r=0.5,
                 eps=(0.02, 0.008, 0.008),
                 adaptive=(("c2", 0.01), ("c4", 0.01), ("gamma", 1.0), ("lambda1", 1.0),
                           ("lambda2", 1.0)))
DT = 1e-3  # Exp. 1 in 5000 samples: moderate gains, so a 1 ms step is stable


@pytest.fixture(scope="module")
def moderate(paper_model):
    return dataclasses.replace(paper_model, gains=MODERATE, dt=DT)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """One build folder for the tests below that need ``moderate``'s C: compiled once."""
    return tmp_path_factory.mktemp("control")


@pytest.fixture(scope="module")
def heavier(moderate):
    """The plant of ``moderate`` with twice the load inertia J_l (the gains still those of
    ``moderate``: a controller that does not know the heavier load)."""
    return moderate.with_plant(J_l=2 * moderate.plant_values()["J_l"])


def _loop_against_c(spec, lib, strategy: str, loop_spec=None) -> float:
    """Max state difference (units of each state's peak) of the C run and the python-control
    loop (its plant from ``loop_spec``, default the same model)."""
    r = run(lib, spec, BY_NAME["exp1"], strategy)
    t = r.t[:-1]
    response = ct.input_output_response(loop_system(loop_spec or spec, lib, strategy, DT), t,
                                        np.vstack([r.y_r[:-1], r.yd_r[:-1]]),
                                        X0=np.concatenate([r.x[0], r.c[0]]))
    return state_difference(np.hstack([r.x[:-1], r.c[:-1]]), response.states.T)


@pytest.mark.parametrize("strategy", ["finite_time", "star", "saturated"])
def test_python_control_loop_reproduces_the_c_run_of_exp1(moderate, tmp_path, strategy) -> None:
    """Within 1e-9; for the strategies with power terms within their rounding floor
    s·ε^r (the plant's RK4 in Python and in C round differently; see validate.reference)."""
    spec = spec_of(moderate)
    tolerance = reference_tolerance(spec, strategy)
    assert tolerance == (1e-9 if strategy == "star" else pytest.approx(10 * 4 * 2.0 ** -26))
    assert _loop_against_c(spec, build(spec, tmp_path), strategy) <= tolerance


def test_the_comparison_sees_a_wrong_plant(moderate, tmp_path) -> None:
    spec = spec_of(moderate)
    lib = build(spec, tmp_path)
    wrong = dataclasses.replace(spec, values=spec.values | {"C_l": 1.2 * spec.values["C_l"]})
    assert _loop_against_c(spec, lib, "star", loop_spec=wrong) > 1e-6


def test_margins_agree_with_the_direct_evaluation(moderate) -> None:
    L = ec.loop_gain(moderate)
    gm, pm, wpc, wgc = ec.margins(L)
    direct = ec.crossings(L)
    w, margin = min(direct["gain crossovers (rad/s, phase margin deg)"], key=lambda c: c[1])
    assert margin == pytest.approx(pm, abs=0.1) and w == pytest.approx(wgc, rel=1e-3)
    if np.isfinite(gm):
        w_pc, g = min(direct["phase crossovers (rad/s, gain margin)"], key=lambda c: c[1])
        assert g == pytest.approx(gm, rel=1e-2) and w_pc == pytest.approx(wpc, rel=1e-3)
    else:
        assert not direct["phase crossovers (rad/s, gain margin)"]
    # the loop has a pole at z = 1 (the rigid mode): |L| unbounded as ω -> 0
    assert np.min(np.abs(np.linalg.eigvals(np.asarray(L.A)) - 1)) < 1e-9


# the mismatched loop: controller of ``moderate``, plant ``heavier``

def test_the_mismatched_loop_reproduces_the_c_run_with_that_plant(moderate, heavier,
                                                                    folder) -> None:
    """closed_loop(..., plant=heavier) against the C run given the heavier plant's values
    (runner.run's plant_values), as closely as the matched peer check; the matched loop
    misses that run by far more (by half the peak of the load's speed x2).
    The "*" strategy: rounding only, 1e-9 (the loop's other strategies differ from it in
    the controller, which the matched check covers)."""
    strategy = "star"
    spec, lib = spec_of(moderate), build(spec_of(moderate), folder)
    r = run(lib, spec, BY_NAME["exp1"], strategy, plant_values=spec_of(heavier).values)
    t, refs = r.t[:-1], np.vstack([r.y_r[:-1], r.yd_r[:-1]])
    x0, c_run = np.concatenate([r.x[0], r.c[0]]), np.hstack([r.x[:-1], r.c[:-1]])

    def difference(loop: ct.InterconnectedSystem) -> float:
        return state_difference(c_run, ct.input_output_response(loop, t, refs, X0=x0).states.T)

    mismatched = ec.closed_loop(moderate, strategy, DT, build=folder, plant=heavier)
    assert difference(mismatched) <= reference_tolerance(spec, strategy)
    assert difference(ec.closed_loop(moderate, strategy, DT, build=folder)) > 0.1


def test_rest_is_the_equilibrium_of_the_mismatched_loop(moderate, heavier) -> None:
    """loop_gain linearises the mismatched loop where the matched one is linearised: rest
    (x = 0, controller state 0, y_r = 0, u = 0) is an equilibrium of the heavier plant, and
    of every strategy's controller, which starts there from rest."""
    true = spec_of(heavier)
    assert numeric_loop(true, "star", true.values, DT).plant_rate((0.0,) * 4, 0.0) == (0.0,) * 4
    spec = spec_of(moderate)
    for strategy, s in spec.strategies.items():
        loop = numeric_loop(spec, strategy, spec.values, DT)
        c0 = loop.init((0.0,) * 4, 0.0, 0.0)
        assert c0 == (0.0,) * len(s.states)
        u, c1, _ = loop.controller((0.0,) * 4, 0.0, 0.0, c0)
        assert u == 0.0 and c1 == c0


def _hand_plant(p: SimpleNamespace, w: float) -> np.ndarray:
    """(x1..x4)/u at s = jω: eq. (1) in contact, D = h (x3 − N0 x1), written out by hand,
    J_l ẍ1 = N0 D − C_l ẋ1 and J_m ẍ3 = u − D − C_m ẋ3."""
    a = np.array([[0, 1, 0, 0],
                  [-p.N0 ** 2 * p.h / p.J_l, -p.C_l / p.J_l, p.N0 * p.h / p.J_l, 0],
                  [0, 0, 0, 1],
                  [p.N0 * p.h / p.J_m, 0, -p.h / p.J_m, -p.C_m / p.J_m]])
    return np.linalg.solve(1j * w * np.eye(4) - a, np.array([0, 0, 0, 1 / p.J_m]))


def _hand_loop(matched: ct.StateSpace, p: SimpleNamespace, w: float) -> complex:
    """L(e^{jωT}) of the controller of ``matched`` (its controller rows and output, which do
    not depend on the plant) with the plant ``p`` of :func:`_hand_plant`, the torque held
    over each sample (the zero-order hold's factor (1 − e^{−jωT})/(jωT))."""
    a, c, dt = np.asarray(matched.A), np.asarray(matched.C)[0], matched.dt
    z, n = np.exp(1j * w * dt), 4
    controller = c[:n] + c[n:] @ np.linalg.solve(z * np.eye(len(a) - n) - a[n:, n:], a[n:, :n])
    return complex(controller @ _hand_plant(p, w) * (1 - 1 / z) / (1j * w * dt))


def test_the_mismatched_margins_follow_a_hand_calculation(moderate, heavier) -> None:
    """The gain crossover (62 rad/s) lies far above the mesh resonance, √(h (1/J_m +
    N0²/J_l)) = 5.5 rad/s: there the load follows the motor through the mesh only, its
    response ∝ 1/J_l, so doubling J_l halves the load's terms of L (a tenth of |L|, 96°
    behind it) and the phase margin grows by 2.9° (the hand calculation: eq. (1) by hand, the
    controller from the matched L).  loop_gain(plant=heavier) must agree with it to 0.05°
    and so differ from the matched margin by more than 2.5°: ignoring ``plant`` would give
    the matched 57.2°.  (The gain margin is infinite for both: these gains' phase never
    crosses −180°.)"""
    matched, mismatched = ec.loop_gain(moderate), ec.loop_gain(moderate, plant=heavier)
    (gm0, pm0, _, w0), (gm1, pm1, _, w1) = ec.margins(matched), ec.margins(mismatched)
    hand0, hand1 = (_hand_loop(matched, SimpleNamespace(**moderate.plant_values()), w0),
                    _hand_loop(matched, SimpleNamespace(**heavier.plant_values()), w1))
    assert abs(hand0) == pytest.approx(1, abs=1e-3) and abs(hand1) == pytest.approx(1, abs=1e-3)
    predicted = [np.degrees(np.angle(h)) % 360 - 180 for h in (hand0, hand1)]
    assert pm0 == pytest.approx(predicted[0], abs=0.05)
    assert pm1 == pytest.approx(predicted[1], abs=0.05)
    assert predicted[1] - predicted[0] == pytest.approx(2.9, abs=0.1)
    assert pm1 - pm0 > 2.5 and gm0 == gm1 == np.inf


def test_plant_model_gives_exactly_the_matched_loop(moderate, folder) -> None:
    matched, same = ec.loop_gain(moderate), ec.loop_gain(moderate, plant=moderate)
    for m in "ABCD":
        assert np.array_equal(getattr(same, m), getattr(matched, m))
    assert same.dt == matched.dt == DT
    t = np.arange(200) * DT
    refs = np.vstack([np.minimum(t, 1.0), (t < 1.0).astype(float)])
    x0 = np.zeros(4 + len(spec_of(moderate).strategies["star"].states))
    runs = [ct.input_output_response(ec.closed_loop(moderate, "star", DT, build=folder,
                                                    **plant), t, refs, X0=x0).states
            for plant in ({}, {"plant": moderate})]
    assert np.array_equal(*runs) and np.ptp(runs[0][0]) > 0


def test_a_plant_of_another_structure_is_refused_in_one_line(moderate, tmp_path) -> None:
    other = asymmetric(moderate, 0.01, 0.02)
    for make in (lambda: ec.loop_gain(moderate, plant=other),
                 lambda: ec.closed_loop(moderate, "star", DT, build=tmp_path, plant=other)):
        with pytest.raises(UserError) as err:
            make()
        message = str(err.value)
        assert "\n" not in message and message.startswith("plant = ")
        assert message.count(spec_of(moderate).model_source) == 2  # both model files named
        assert "dead zone: asymmetric" in message and "dead zone: unilateral" in message
    assert not any(tmp_path.iterdir())  # refused before building anything
    with pytest.raises(UserError, match=r"^plant = 'x\.toml': allowed a Model"):
        ec.loop_gain(moderate, plant="x.toml")


def test_an_unstable_mismatched_loop_has_no_margins(moderate) -> None:
    """J_m / 100: the matched loop takes 1 ms, the mismatched one needs a shorter step."""
    light = moderate.with_plant(J_m=moderate.plant_values()["J_m"] / 100)
    with pytest.raises(ModelError, match=r"^plant = .* is unstable at dt = 0\.001 \(spectral "
                                         r"radius 1\.5\d+\); allowed 0 < dt < 0\.000687$"):
        ec.loop_gain(moderate, plant=light)
    L = ec.loop_gain(moderate, dt=5e-4, plant=light)
    assert np.max(np.abs(np.linalg.eigvals(np.asarray(L.A - L.B @ L.C)))) < 1
