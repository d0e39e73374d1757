"""python-control systems: the interconnected loop reproduces the C run; the margins agree
with a direct evaluation of the loop gain."""

from __future__ import annotations

import dataclasses

import control as ct
import numpy as np
import pytest

import ehbfta.control as ec
from ehbfta.codegen.library import build
from ehbfta.derivation.model import Gains
from ehbfta.derivation.spec import spec_of
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.reference import reference_tolerance, state_difference
from ehbfta.validate.runner import run
from ehbfta.validate.systems import loop_system

MODERATE = Gains(k=(4.0, 4.0, 40.0, 40.0), l=(0.05,) * 4, s=(0.4, 0.4, 4.0, 4.0), r=0.5,
                 c2=0.01, c4=0.01, gamma=1.0, lambda1=1.0, lambda2=1.0, eps=(0.02, 0.008, 0.008))
DT = 1e-3  # Exp. 1 in 5000 samples: moderate gains, so a 1 ms step is stable


@pytest.fixture(scope="module")
def moderate(paper_model):
    return dataclasses.replace(paper_model, gains=MODERATE, dt=DT)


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
