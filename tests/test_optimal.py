"""The physical benchmark: the optimiser respects the limit, its replay on the true plant
agrees with what it predicted, and a wrong plant model is caught by the replay."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from ehbfta.codegen.library import build
from ehbfta.derivation.spec import spec_of
from ehbfta.validate import optimal, paper
from ehbfta.validate.experiments import BY_NAME, Experiment, ramp, ramp_continued
from ehbfta.validate.runner import run

from .helpers import EXAMPLES

SHORT = Experiment("short", "ramp to 1 rad in 1 s, 1.2 s long", "-", ramp, 1.2)
U_MAX = 20.0


@pytest.fixture(scope="module")
def limited(paper_model):
    model = paper_model.with_plant(u_max=U_MAX)
    return spec_of(model)


@pytest.fixture(scope="module")
def lib(limited, tmp_path_factory):
    return build(limited, tmp_path_factory.mktemp("optimal"))


@pytest.fixture(scope="module")
def best(lib, limited) -> optimal.Benchmark:
    return optimal.benchmark(lib, limited, SHORT, U_MAX)


def test_benchmark_respects_the_limit_and_replays_as_predicted(best) -> None:
    assert best.window is None  # a custom experiment: ∫ e1² only
    assert np.abs(best.u).max() <= U_MAX * (1 + 1e-6)
    assert best.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    # the optimiser's peak error on its grid and the replay's on the true plant agree
    assert best.max_e1 == pytest.approx(best.optimiser_max_e1, rel=0.05)



def test_benchmark_beats_the_feedback_controller(lib, limited, best) -> None:
    """With full preview and the same limit, the best torque history tracks better than
    the saturation-aware controller (which is one torque history within the limit)."""
    r = run(lib, limited, SHORT, "saturated")
    assert np.abs(r.u).max() <= U_MAX
    assert best.rms_e1 < float(np.sqrt(np.mean(r.e1 ** 2)))


def test_replay_catches_a_wrong_plant_model(lib, limited, best) -> None:
    """Optimised for a plant with a doubled load inertia, the torques miss on the true one."""
    wrong = dataclasses.replace(limited, values=limited.values | {"J_l": 2 * limited.values["J_l"]})
    knots, sol = optimal.optimise(wrong, SHORT, U_MAX)
    predicted = sol.bound
    x = optimal.replay(lib, limited, SHORT, sol.u[0], knots, limited.values["dt"])
    t = np.arange(len(x)) * limited.values["dt"]
    replayed = float(np.abs(x[:, 0] - SHORT.reference(t)[0]).max())
    assert replayed > 3 * predicted


def test_the_references_part_where_the_controller_can_tell_them_apart() -> None:
    """The corner, and a knot grid with a node on it: no knot straddles it (a torque shared
    past the corner would ask more of the controller than causality does, and the bound
    would be no lower bound)."""
    # Exp. 1: at t = 1 s the held ramp already reports ẏ_r = 0 (the right derivative)
    assert optimal.corner([ramp, ramp_continued], 5.0) == pytest.approx(1.0, abs=1e-12)
    # Exp. 2: the first corner at 0.4π s = 1.2566 s, inside the uniform knot from 1.25 s
    until, knots = optimal.causal_grid(BY_NAME["exp2"])
    assert until == pytest.approx(0.4 * np.pi, abs=1e-12)
    shared = knots.knots_by(until)
    assert knots.ends[shared - 1] == pytest.approx(until, abs=1e-12)
    # the held torque follows the grid: knot k's from its start up to its end
    ends = knots.ends
    t = np.array([0.0, ends[0] - 1e-6, ends[0], until - 1e-6, until])
    assert knots.held(np.arange(knots.n), t).tolist() == [0, 0, 1, shared - 1, shared]


def test_every_corner_of_a_reference_is_a_node() -> None:
    """The corners of the paper's references are found (a ramp's hold, |sin|'s folds at
    kπ/2.5, the steps), each is a node of the grid (the knot it falls in is split there),
    every other knot is KNOT_DT long, none shorter than MIN_KNOT, and the knots cover
    the run; a smooth reference has none."""
    expected = {"exp1": [1.0], "exp2": [k * 0.4 * np.pi for k in (1, 2, 3)],
                "exp3": [0.5 * k for k in range(1, 10)]}
    for name, at in expected.items():
        e = BY_NAME[name]
        assert optimal.corners(e.reference, e.duration) == pytest.approx(at, abs=1e-12)
        knots = optimal.reference_grid(e)
        assert knots.ends[-1] == pytest.approx(e.duration, abs=1e-12)
        lengths = np.asarray(knots.lengths)
        starts = knots.ends - lengths
        for c in at:
            assert np.abs(knots.ends - c).min() < 1e-12
        beside = np.array([min(abs(s - c) for c in at) < 2 * optimal.KNOT_DT
                           for s in starts])
        assert np.allclose(lengths[~beside], optimal.KNOT_DT)
        assert lengths.min() >= optimal.MIN_KNOT - 1e-12
    assert knots.n == 500  # the steps lie on the uniform grid: no knot is split
    # the folds at 1.2566 and 2.5133 s split a knot each; the one at 3.7699 s lies 0.1 ms
    # before the node at 3.77 s, which gives way to it
    assert optimal.reference_grid(BY_NAME["exp2"]).n == 502
    assert optimal.corners(ramp_continued, 5.0) == ()


def test_a_replay_that_misses_the_optimiser_is_no_bound() -> None:
    """REPLAY_SHARE: Exp. 2's benchmark (0.0787 replayed, 0.0785 predicted) is a bound; the
    flexible joint's swing (0.00305 replayed, 0 predicted: its rounded friction) is not,
    nor a replay 11 % above its prediction."""
    def result(replayed: float, predicted: float) -> optimal.Benchmark:
        return optimal.Benchmark("e", 1.0, "after", (0.01,), np.zeros(1), replayed, 0.0,
                                 predicted, "ok", 1, 0.0)
    assert optimal.replays_as_predicted(result(0.0787, 0.0785))
    assert optimal.replays_as_predicted(result(0.1, 0.091))
    assert not optimal.replays_as_predicted(result(0.00305, 0.0))
    assert not optimal.replays_as_predicted(result(0.1, 0.089))
    assert not optimal.replays_as_predicted(result(0.1, 0.111))


def test_not_seeing_the_corner_costs_what_the_causal_bound_says(limited) -> None:
    """Over 1.3 s of Exp. 1 at 20 N m: one torque history per reference, equal until the
    corner, cannot do as well as two that may differ from the start (the constraint
    binds), nor as well as full preview of the experiment's reference alone."""
    knots, refs = optimal.grid(1.3, [1.0]), [ramp, ramp_continued]
    window = paper.WINDOWS["after"][1]
    shared = knots.knots_by(1.0)
    causal = optimal._solve(limited, knots, refs, window, U_MAX, shared=shared)
    free = optimal._solve(limited, knots, refs, window, U_MAX, shared=0)
    preview = optimal._solve(limited, knots, refs[:1], window, U_MAX)
    assert np.array_equal(causal.u[0][:shared], causal.u[1][:shared])
    assert not np.allclose(causal.u[0][shared:], causal.u[1][shared:])
    assert causal.bound > 2 * free.bound
    assert free.bound >= preview.bound * (1 - 1e-3)


def test_a_coulomb_sign_is_rounded_as_wide_as_the_knots_need() -> None:
    """The friction's width: the narrowest DELTA·2^k at which h·|λ| <= STABLE (here a
    friction whose slope c/width is the mode itself, so width >= h·c); a plant whose own
    mode is too fast for the knots is refused, naming the step it would need.  On the
    flexible-joint example (F_c/I = 1.6 1/s per rad/s of width) the rounded friction is
    a tanh over about a centimetre per second, not over DELTA = 1e-4 (an RK4 step of
    5 ms would diverge there)."""
    h = optimal.KNOT_DT / optimal.SUBSTEPS
    c = 40.0
    width = optimal._friction_width(lambda _x, w: np.array([[-c / w]]), 1)
    assert h * c / width <= optimal.STABLE < h * c / (width / 2)
    assert width == optimal.DELTA * 2 ** round(np.log2(width / optimal.DELTA))
    with pytest.raises(optimal.StiffPlant, match=r"needs RK4 steps below 0\.001 s"):
        optimal._friction_width(lambda _x, _w: np.array([[-1000.0]]), 1)
    from ehbfta.derivation.model import load_model

    spec = spec_of(load_model(EXAMPLES / "flexible_joint.toml"))
    rhs = optimal._smooth_rhs(spec)
    slope = (float(rhs([0, 1e-3, 0, 0], 0)[1]) - float(rhs([0, -1e-3, 0, 0], 0)[1])) / 2e-3
    assert -1.0 / h < slope < -0.25 / h  # the friction's slope at rest, within STABLE


def test_the_causal_bound_is_the_linear_programs_global_optimum(tmp_path: Path) -> None:
    """On the actuator preset's linear mesh model (the dead zone replaced by hθ) the causal
    bound of Exp. 1 at 60 N m is convex: the linear program (exact zero-order hold, HiGHS)
    gives its global optimum, and IPOPT on the same plant must reach it (0.02 % apart
    when written; Exp. 2, on its grid with nodes at the cusps, 0.01 %).  An issue's
    independent LP on a 5 ms torque grid found 0.0250 rad for Exp. 1.  An
    optimiser plant with a wrong mesh stiffness (1.5 h) is caught by the comparison."""
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.model import load_model, preset_path
    from ehbfta.derivation.spec import build_spec
    from ehbfta.validate import lp
    from ehbfta.validate.experiments import experiments_by_name

    model = load_model(preset_path("actuator"))
    deriv = derive(model)
    spec = build_spec(deriv)
    linear, rates = lp.linear_model(deriv)
    exp1, exp2 = (experiments_by_name(model)[name] for name in ("exp1", "exp2"))
    exact = lp.causal_lp(linear, exp1, model.plant.u_max)
    assert exact == pytest.approx(0.0250, rel=0.01)
    library = build(spec, tmp_path / "b")
    ipopt = optimal.causal_bound(library, lp.linear_spec(spec, rates), exp1, model.plant.u_max)
    assert ipopt.optimiser_max_e1 == pytest.approx(exact, rel=5e-3)
    # Exp. 2's grid has a short first knot (the node at the cusp): the same agreement
    exact2 = lp.causal_lp(linear, exp2, model.plant.u_max)
    ipopt2 = optimal.causal_bound(library, lp.linear_spec(spec, rates), exp2, model.plant.u_max)
    assert min(ipopt2.knots) < optimal.KNOT_DT
    assert ipopt2.optimiser_max_e1 == pytest.approx(exact2, rel=5e-3)
    h = next(p for p in deriv.plant.params if p.name == "h")
    stiffer = tuple(r.xreplace({h: 1.5 * h}) for r in rates)
    wrong = optimal.causal_bound(library, lp.linear_spec(spec, stiffer), exp1,
                                 model.plant.u_max)
    assert wrong.optimiser_max_e1 != pytest.approx(exact, rel=5e-3)


def test_the_linear_program_refuses_a_plant_that_is_not_linear() -> None:
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.model import load_model
    from ehbfta.validate import lp

    with pytest.raises(ValueError, match="not linear"):
        lp.linear_model(derive(load_model(EXAMPLES / "pendulum.toml")))


def test_the_time_invariant_floor_is_its_linear_programs_optimum(tmp_path: Path) -> None:
    """Exp. 1 of the actuator preset on its linear mesh model: the floor (a constant lag
    from 0.5 s to the corner, then the best recovery) as IPOPT finds it equals the linear
    program's global optimum, and lies above the causal bound (a time-invariant law's
    constant lag continues past the corner, so it is one of the causal problem's pairs
    of histories: the floor cannot be lower); the same problem without the lag held is
    lower, so the constraint is what the floor measures."""
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.model import load_model, preset_path
    from ehbfta.derivation.spec import build_spec
    from ehbfta.validate import lp
    from ehbfta.validate.experiments import experiments_by_name

    model = load_model(preset_path("actuator"))
    deriv = derive(model)
    spec = build_spec(deriv)
    linear, rates = lp.linear_model(deriv)
    exp1 = experiments_by_name(model)["exp1"]
    assert optimal.is_ramp(exp1) and not optimal.is_ramp(experiments_by_name(model)["exp2"])
    exact = lp.floor_lp(linear, exp1, model.plant.u_max)
    assert exact > 1.2 * lp.causal_lp(linear, exp1, model.plant.u_max)
    linear_spec = lp.linear_spec(spec, rates)
    found = optimal.time_invariant_floor(build(spec, tmp_path / "b"), linear_spec, exp1,
                                         model.plant.u_max)
    assert found.optimiser_max_e1 == pytest.approx(exact, rel=5e-3)
    _, knots = optimal.causal_grid(exp1)
    free = optimal._solve(linear_spec, knots, [exp1.reference], optimal.window_test(exp1),
                          model.plant.u_max)
    assert free.bound < 0.5 * exact
