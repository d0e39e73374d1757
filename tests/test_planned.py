"""The planned strategy: its design, its audit items, its planner and its generated C."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize as so
import sympy as sp

from ehbfta.codegen.binding import BindingError
from ehbfta.codegen.functions import planned_update, plant_step
from ehbfta.codegen.library import build
from ehbfta.codegen.planner import model_rates, momentum, plan_function, planner_design
from ehbfta.derivation.audit import planned
from ehbfta.derivation.backstepping import design
from ehbfta.derivation.model import load_model
from ehbfta.derivation.planner import PlannerConfig, steady_map
from ehbfta.derivation.plant import build_plant
from ehbfta.derivation.spec import Spec, spec_of
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.planning import sampled
from ehbfta.validate.runner import parameter_vectors

ACTUATOR = Path(__file__).resolve().parent.parent / "derivation" / "presets" / "actuator.toml"


@pytest.fixture(scope="module")
def spec() -> Spec:
    return spec_of(load_model(ACTUATOR))


@pytest.fixture(scope="module")
def ctrl():
    system = build_plant(load_model(ACTUATOR).plant).system
    return design(system, finite_time=True, saturation=True, planned=True)


def test_the_planned_design_needs_the_limit() -> None:
    system = build_plant(load_model(ACTUATOR).plant).system
    with pytest.raises(ValueError, match="saturation=True"):
        design(system, planned=True)


def test_a_model_without_a_limit_has_no_planned_strategy() -> None:
    assert spec_of(load_model()).planned is None  # the paper preset: no torque limit


def test_the_audit_items_hold_and_fail_on_a_wrong_law(ctrl) -> None:
    """Both items are exact: the V̇ identity with Δ_i − Δ̂_i and the law being the plan
    on the model.  A law with a wrong sign on the plan's rate in α3 fails both."""
    assert [i.verdict for i in planned.items(ctrl)] == ["verified", "verified"]
    v = ctrl.plan[5]
    laws = dict(ctrl.laws)
    rate = ctrl.plan_rates()[2] / ctrl.system.g[1]  # dᾱ_2/dt / g_2 in α3
    laws[3] = sp.expand(laws[3] - 2 * rate)
    broken = dataclasses.replace(ctrl, laws=laws)
    assert [i.verdict for i in planned.items(broken)] == ["refuted", "refuted"]
    # a plan torque missing from u_c: the plan is no longer reproduced on the model
    laws = dict(ctrl.laws)
    laws[5] = laws[5].xreplace({v: 0})
    assert planned.on_model(dataclasses.replace(ctrl, laws=laws)).verdict == "refuted"


def _ramp_residual(A: np.ndarray, B: np.ndarray, M: np.ndarray, r: float, yd: float,
                   d: np.ndarray) -> float:
    """x = a + b t, v = c + e t with b = A a + B c + d must give ẋ = b (A b + B e = 0),
    a_1 = r, b_1 = ẏ."""
    n = len(B)
    ace = M @ np.concatenate([[r, yd], d])
    a, c, e = ace[:n], ace[n], ace[n + 1]
    b = A @ a + B * c + d
    return max(np.abs(A @ b + B * e).max(), abs(a[0] - r), abs(b[0] - yd))


def test_the_steady_map_holds_a_ramp(spec) -> None:
    d = planner_design(spec)
    rng = np.random.default_rng(1)
    for _ in range(5):
        dist = rng.normal(size=len(d.B))
        assert _ramp_residual(d.A, d.B, d.steady, 0.3, 1.2, dist) < 1e-9
    wrong = d.A.copy()
    wrong[1, 0] *= -1  # the mesh's restoring term with the wrong sign
    assert _ramp_residual(d.A, d.B, steady_map(wrong, d.B), 0.3, 1.2, np.ones(4)) > 1e-3


def _qp(d, g0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The box-constrained QP min ½ z'Hz + g0'z solved by scipy (L-BFGS-B)."""
    res = so.minimize(lambda z: 0.5 * z @ d.H @ z + g0 @ z, np.zeros(len(g0)),
                      jac=lambda z: d.H @ z + g0, bounds=list(zip(lo, hi, strict=True)),
                      method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-12, "maxiter": 5000})
    return res.x


def test_the_plan_is_the_qp_optimum_within_the_limit(spec) -> None:
    """The generated plan (folded FISTA, 2000 iterations) against scipy's solution of the
    same QP, from a state far from the ramp's steady state so that the limit binds; every
    planned torque within share·u_max.  A gradient with the wrong sign plans otherwise."""
    config = PlannerConfig(iterations=2000)
    d = planner_design(spec, config)
    plan = plan_function(d, model_rates(spec.plant, spec.values), "t")
    m, w = np.array([0.0, 0.0, 0.0, 0.0]), np.zeros(config.blocks)
    v, _, w_next, ell = plan(m, w, 0.0, 0.5, 1.0)
    w_next = np.array(w_next).ravel()
    assert np.all(np.abs(w_next) <= d.limit * (1 + 1e-12))
    assert np.isclose(float(v), w_next[0])
    # the same QP by hand: remainder 0 at rest, steady state of r = 0.5 − ℓ, ẏ = 1
    ace = d.steady @ np.concatenate([[0.5 - float(ell), 1.0], np.zeros(4)])
    a, v_ss = ace[:4], ace[4] + ace[5] * np.arange(config.blocks) * config.block
    g0 = d.K0 @ (m - a)
    z = _qp(d, g0, -d.limit - v_ss, d.limit - v_ss)
    assert np.abs(z + v_ss).max() >= d.limit * 0.999  # the limit binds
    np.testing.assert_allclose(w_next, z + v_ss, atol=1e-3 * d.limit)
    assert np.abs(_qp(d, -g0, -d.limit - v_ss, d.limit - v_ss) - z).max() > 1.0


def test_momentum_is_fistas() -> None:
    beta = momentum(3)  # t = 1, 1.618.., 2.193.., 2.750..
    t = [1.0]
    for _ in range(3):
        t.append((1 + np.sqrt(1 + 4 * t[-1] ** 2)) / 2)
    np.testing.assert_allclose(beta, [(t[k] - 1) / t[k + 1] for k in range(3)])
    assert beta[0] == 0.0


@pytest.fixture(scope="module")
def lib(spec, tmp_path_factory):
    return build(spec, tmp_path_factory.mktemp("planned"))


def test_the_c_loop_is_the_casadi_functions_loop(spec, lib) -> None:
    """ehb_pl_sampled against the same functions evaluated by casadi in a Python loop
    (plan, law, 100 RK4 steps of the plant per 1 ms sample), over the first 1.2 s of Exp. 1
    (through its corner): the C and casadi's own evaluator agree to rounding."""
    dt, every, n = spec.values["dt"], 100, 1200
    exp = BY_NAME["exp1"]
    t = np.arange(n * every + 1) * dt
    y, yd = exp.reference(t)
    p_c, p_p = parameter_vectors(spec)
    _, x_c, u_c = lib.sampled("planned", False, p_c, p_p, y, yd, dt,
                              np.array([every, 0, 0, 0, 1.0]), 0)
    plan = plan_function(planner_design(spec), model_rates(spec.plant, spec.values), "t")
    law = planned_update(spec.planned.law, "t")
    steps = plant_step(spec.plant, "t").fold(every)
    x, m, w, ell = np.zeros(4), np.zeros(4), np.zeros(PlannerConfig().blocks), 0.0
    c = np.zeros(len(spec.planned.law.states))
    for k in range(n):
        v, m_next, w, ell = plan(m, w, ell, y[k * every], yd[k * every])
        u, c = law(x, m, v, c, p_c, every * dt)
        assert float(u) == pytest.approx(u_c[k * every], abs=1e-9)
        x = np.array(steps(x, float(u), p_p, dt)).ravel()
        m = np.array(m_next).ravel()
    np.testing.assert_allclose(x, x_c[n * every], atol=1e-9)


def test_the_planned_run_refuses_another_period(spec, lib) -> None:
    exp = BY_NAME["exp1"]
    t = np.arange(1001) * spec.values["dt"]
    y, yd = exp.reference(t)
    p_c, p_p = parameter_vectors(spec)
    with pytest.raises(BindingError, match="EHB_PL_PERIOD"):
        lib.sampled("planned", True, p_c, p_p, y, yd, spec.values["dt"],
                    np.array([50, 0, 0, 0, 1.0]), 0)


def test_float32_plans_as_double(spec, lib) -> None:
    exp = dataclasses.replace(BY_NAME["exp1"], duration=1.5)
    e64, u64 = sampled(lib, spec, exp)
    e32, u32 = sampled(lib, spec, exp, single=True)
    assert e32 == pytest.approx(e64, rel=0.02) and u32 == pytest.approx(u64, rel=0.02)


def test_the_robust_objective_scores_the_plan_and_the_mismatch(spec, lib) -> None:
    """The planned strategy's tuning objective: each experiment's error on both references
    in units of its causal bound, plus the worst mismatched plant's error in units of the
    nominal one (1 with no plant drawn, more with one); an unstable gain set (ε_2 far
    below the 1 ms sample period: its Euler step diverges, the limit holds u) scores
    far worse."""
    from ehbfta.validate.tuning import objectives

    bounds = {"exp1": (0.0251, 0.0), "exp2": (0.547, 0.0)}
    alone = objectives.robust(lib, spec, spec.values, bounds, ())
    assert alone.detail["exp1 worst mismatched / nominal"] == 1.0
    assert 1.3 < alone.detail["exp1 on both / causal bound"] < 1.5
    heavier = objectives.robust(lib, spec, spec.values, bounds, ({"J_l": 1.2, "N0": 0.8},))
    assert heavier.detail["exp1 worst mismatched / nominal"] > 1.05
    assert heavier.value > alone.value
    unstable = objectives.robust(lib, spec, dict(spec.values) | {"eps2": 1e-5}, bounds, ())
    assert unstable.value > 10 * alone.value


def test_the_robust_tune_needs_a_torque_limit(tmp_path: Path) -> None:
    from .helpers import run_cli

    result = run_cli("tune", "--objective", "robust", "--out", tmp_path / "t.toml",
                     "--build", tmp_path / "b")
    assert result.returncode == 2 and "plant.u_max is absent" in result.stderr
    assert not (tmp_path / "t.toml").exists()


def test_gains_the_planners_period_cannot_step_are_refused(tmp_path: Path) -> None:
    """The flexible joint's filters (ε = 1e-4 s, made for its 10 µs step) cannot be stepped
    once per 1 ms sample: its planned runs are refused in one line naming the gain, a
    sweep of them before any work; the robust objective scores such a candidate as lost."""
    from ehbfta.base.errors import UserError
    from ehbfta.validate.planning import unsteppable
    from ehbfta.validate.tuning import objectives

    from .helpers import EXAMPLES, run_cli

    joint = spec_of(load_model(EXAMPLES / "flexible_joint.toml"))
    assert unsteppable(joint) == ("controller.eps2 = 0.0001: the planned strategy steps its "
                                  "filter once per 1 ms sample; allowed eps2 > T / 2 = "
                                  "0.0005 s")
    actuator = spec_of(load_model(ACTUATOR))
    assert unsteppable(actuator) is None
    assert "k3 < 2 / T" in unsteppable(actuator, dict(actuator.values) | {"k3": 2500.0})
    with pytest.raises(UserError, match="eps2"):
        sampled(None, joint, BY_NAME["exp1"])  # refused before the library is touched
    lost = objectives.robust(None, actuator, dict(actuator.values) | {"eps4": 1e-4}, {}, ())
    assert lost.value >= objectives.LOST
    plan = tmp_path / "plan.toml"
    plan.write_text('strategies = ["planned"]\nsample_periods = [1e-3]\nplants = 2\n')
    result = run_cli("sweep", "--model", EXAMPLES / "flexible_joint.toml", "--plan",
                     plan, "--out", tmp_path / "s")
    assert result.returncode == 2 and "strategies: planned: controller.eps2" in result.stderr
    assert not (tmp_path / "s").exists()


def _with_planner(tmp_path: Path, table: str, source: Path = ACTUATOR) -> Path:
    path = tmp_path / "planned.toml"
    path.write_text(source.read_text().split("\n[provenance]")[0] + "\n[planner]\n" + table)
    return path


def test_the_planner_settings_come_from_the_model_file(tmp_path: Path) -> None:
    """[planner] sets the generated planner (its period, blocks, lag...), is part of the
    model's digest, and reaches the planned run: at a 2 ms period the run samples every
    2 ms and the C is generated for it."""
    from ehbfta.codegen.emit import generate

    model = load_model(_with_planner(tmp_path, "period = 2e-3\nblock = 0.02\nblocks = 10\n"
                                               "iterations = 15\nlag = 0.03\n"))
    assert model.digest() != load_model(ACTUATOR).digest()
    assert model.plant_digest() == load_model(ACTUATOR).plant_digest()  # the same plant
    spec = spec_of(model)
    d = planner_design(spec)
    assert (d.config.period, d.config.blocks, d.config.iterations, d.config.lag) == \
        (2e-3, 10, 15, 0.03) and d.H.shape == (10, 10)
    assert "#define EHB_PL_PERIOD 0.002" in generate(spec)["ehb_params.h"]
    lib = build(spec, tmp_path / "b")
    error, peak = sampled(lib, spec, dataclasses.replace(BY_NAME["exp1"], duration=1.5))
    assert 0 < error < 0.1 and peak <= spec.values["u_max"]


@pytest.mark.parametrize(("table", "message"), [
    ("horizon = 1.0\n", "unknown key [planner] 'horizon'"),
    ("blocks = 0\n", "planner.blocks = 0: allowed a whole number in [1, 64]"),
    ("blocks = 2.5\n", "planner.blocks = 2.5: allowed a whole number"),
    ("share = 1.5\n", "planner.share = 1.5: allowed 0.01 <= share <= 1"),
    ("period = 1.5e-5\n", "planner.period = 1.5e-05: allowed a whole multiple of "
                          "simulation.dt = 1e-05 s"),
    ("period = 0.02\nblock = 0.01\n", "at most planner.block = 0.01 s"),
])
def test_a_bad_planner_table_is_refused_by_field(tmp_path: Path, table: str, message: str
                                                 ) -> None:
    from ehbfta.derivation.reading import ModelError

    with pytest.raises(ModelError, match=message.replace("[", r"\[").replace("]", r"\]")
                       .replace("+", r"\+").replace(".", r"\.")):
        load_model(_with_planner(tmp_path, table))


def test_a_planner_table_needs_a_limit(tmp_path: Path) -> None:
    from ehbfta.derivation.model import preset_path
    from ehbfta.derivation.reading import ModelError

    with pytest.raises(ModelError, match=r"\[planner\] needs a torque limit"):
        load_model(_with_planner(tmp_path, "lag = 0.03\n", preset_path("paper")))


def test_the_documented_planner_table_is_the_defaults() -> None:
    """docs/plants.md shows a [planner] table with every key: it must be the defaults."""
    import tomllib

    from ehbfta.derivation.planner import RANGES

    text = (Path(__file__).resolve().parent.parent / "docs" / "plants.md").read_text()
    block = text.split("```toml\n[planner]\n", 1)[1].split("```", 1)[0]
    shown = tomllib.loads(block)
    assert shown == dataclasses.asdict(PlannerConfig()) and set(shown) == set(RANGES)
