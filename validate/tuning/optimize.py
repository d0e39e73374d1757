"""Gain tuning by optimisation (``ehbfta tune``): casadi + IPOPT through the simulation.

Decision variables: the design constants (k_i, l_i, s_i, r, c2, c4, γ, λ_m,
ε_i), in logarithms (r linearly), within the bounds of :data:`BOUNDS`.

Objective: Σ over the experiments of mean((e1/A)²), e1 the load-angle error as
the paper plots it and A the reference's range, for the finite-time strategy.

Constraints: the commanded torque |u_k| <= (1 − margin) u_max at every sample
of every experiment (scaled by u_max); 2k_i − l_i >= δ (σ > 0 in eq. 56); and
λ_m − p s_1 2^p >= δ, a sufficient form (β <= s_1 2^p) of λ_m > pβ, which the
audit's corrected (56) needs.

The default gains command about 2000 times u_max at the reference corners,
and IPOPT's restoration phase cannot recover feasibility from there (nor,
with thousands of torque constraints, reliably from small violations).  So the
torque limit is imposed by an exterior penalty μ·mean(max(0, |u|/u_max −
limit)²) with μ raised in ``PENALTY_STAGES``, each stage warm-started from the
last; the margin below u_max absorbs what the last stage leaves, and the
result is checked on the true controller (see :mod:`ehbfta.validate.tuning.study`).

Method: single shooting.  The only unknowns are ~22 constants, the closed
loop is simulated over thousands of fixed steps, and it is stable for the
gains of interest; multiple shooting would add 13 states per step as
variables for no gain in conditioning here.  Gradients are casadi's reverse
mode AD through ``mapaccum``; the Hessian is IPOPT's limited-memory
approximation.  sign(x) and |x| are smoothed (tanh(x/δ), sqrt(x² + δ²)) in
the optimised surrogate, which runs at a coarser step; the result is then
validated on the true controller at the model's step (see ``tune_report``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ehbfta.codegen.functions import controller_functions, plant_step
from ehbfta.derivation.spec import Spec

from ..experiments import EXPERIMENTS, Experiment

# k_i and 1/ε_i are kept ≤ 0.2 / dt of the surrogate (dt = 2 ms): faster modes would be
# resolved by the surrogate's coarse Euler step differently from the true controller.
BOUNDS: dict[str, tuple[float, float]] = {
    **{f"k{i}": (0.1, 100.0) for i in range(1, 5)},
    **{f"l{i}": (1e-3, 2.0) for i in range(1, 5)},
    **{f"s{i}": (1e-3, 100.0) for i in range(1, 5)},
    "r": (0.1, 0.9),
    "c2": (1e-3, 1.0), "c4": (1e-3, 1.0),
    "gamma": (1e-2, 100.0), "lambda1": (1e-2, 100.0), "lambda2": (1e-2, 100.0),
    **{f"eps{i}": (0.01, 0.5) for i in range(2, 5)},
}
LINEAR = {"r"}
CONDITION_MARGIN = 1e-3
PENALTY_STAGES = (1e-2, 1.0, 1e2, 1e4, 1e6)
STAGE_SECONDS = 60.0  # IPOPT wall-clock limit per stage


@dataclass(frozen=True)
class Setup:
    """What the tuner optimises over."""

    experiments: tuple[Experiment, ...] = EXPERIMENTS
    dt: float = 2e-3  # surrogate step
    horizon: float | None = 2.6  # seconds of each experiment: its first corners and steps
    u_max: float | None = None  # None: the model's
    torque_margin: float = 0.1
    smooth: float = 1e-3
    max_iter: int = 30  # per stage (three times that for the last)


@dataclass
class Result:
    values: dict[str, float]  # every parameter, the tuned gains included
    cost_start: float
    cost: float
    iterations: int
    status: str
    seconds: float
    constraints: dict[str, float] = field(default_factory=dict)  # worst margin per kind


def _encode(name: str, value: float) -> float:
    return value if name in LINEAR else math.log(value)


def _decode(name: str, w: ca.MX) -> ca.MX:
    return w if name in LINEAR else ca.exp(w)


class _Progress(ca.Callback):
    """IPOPT iteration callback: one line per iteration on the terminal."""

    def __init__(self, nx: int, ng: int, say: Callable[[str], None]) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.say, self.iteration = nx, ng, say, 0
        self.construct("progress", {})

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, _i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        if name in ("f",):
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, args: list) -> list:
        self.iteration += 1
        self.say(f"tune: iteration {self.iteration}, cost {float(args[1]):.4g}")
        return [0]


def _closed_loop(spec: Spec, smooth: float, geared_sensing: bool) -> ca.Function:
    """One smoothed sample of the finite-time closed loop: (s, y, yd, p_c, p_p, dt) -> (s+, u)."""
    update, _ = controller_functions(spec.strategies["finite_time"], "tune_ft", smooth)
    plant = plant_step(spec.plant, "tune")
    n_x = len(spec.plant.states)
    n_c = update.size1_in(3)
    s = ca.MX.sym("s", n_x + n_c)
    y, yd, dt = ca.MX.sym("y"), ca.MX.sym("yd"), ca.MX.sym("dt")
    p_c, p_p = ca.MX.sym("p_c", update.size1_in(4)), ca.MX.sym("p_p", plant.size1_in(2))
    x, c = s[:n_x], s[n_x:]
    n0 = p_c[[p.name for p in spec.controller_params].index("N0")]
    seen = ca.vertcat(x[2] / n0, x[3] / n0, x[2:]) if geared_sensing else x
    u, c_next, _ = update(seen, y, yd, c, p_c, dt)
    return ca.Function("sample", [s, y, yd, p_c, p_p, dt],
                       [ca.vertcat(plant(x, u, p_p, dt), c_next), u])


def tune(spec: Spec, setup: Setup = Setup(), say: Callable[[str], None] = lambda _m: None,
         start: dict[str, float] | None = None, stages: tuple[float, ...] = PENALTY_STAGES
         ) -> Result:
    """Optimise the gains from ``start`` (default: the model's) under ``setup``.

    ``stages`` are the penalty weights, in order (a refinement runs the last only).
    """
    begin = time.perf_counter()
    values = dict(spec.values)
    if start:
        values |= start
    u_max = setup.u_max if setup.u_max is not None else values["u_max"]
    s_params = spec.controller_params
    names = list(BOUNDS)
    w = ca.MX.sym("w", len(names))
    gain = {n: _decode(n, w[i]) for i, n in enumerate(names)}
    p_c = ca.vertcat(*[gain.get(p.name, values[p.name]) for p in s_params])
    p_p = ca.DM([values[p.name] for p in spec.plant.params])
    _, init = controller_functions(spec.strategies["finite_time"], "tune_ft", setup.smooth)

    cost, torques = 0, []
    for exp in setup.experiments:
        n = round((setup.horizon or exp.duration) / setup.dt)
        t = np.arange(n + 1) * setup.dt
        y, yd = exp.reference(t)
        sample = _closed_loop(spec, setup.smooth, exp.geared_sensing)
        x0 = ca.DM.zeros(len(spec.plant.states))
        c0 = init(x0, y[0], yd[0], p_c)
        states, u = sample.mapaccum(n)(ca.vertcat(x0, c0), y[:-1].reshape(1, -1),
                                       yd[:-1].reshape(1, -1), p_c, p_p, setup.dt)
        x1 = states[2, :] / values["N0"] if exp.geared_sensing else states[0, :]
        scale = float(np.ptp(y)) or 1.0
        cost += ca.sumsqr((x1 - y[1:].reshape(1, -1)) / scale) / n
        torques.append(u.T)
    p = (gain["r"] + 1) / 2
    conditions = [2 * gain[f"k{i}"] - gain[f"l{i}"] for i in range(1, 5)]
    conditions += [gain[f"lambda{m}"] - p * gain["s1"] * 2 ** p for m in (1, 2)]
    torque = ca.vertcat(*torques) / u_max
    g = ca.vertcat(torque, *conditions)
    limit = 1 - setup.torque_margin
    lbx = [_encode(n, BOUNDS[n][0]) for n in names]
    ubx = [_encode(n, BOUNDS[n][1]) for n in names]
    x_start = [min(max(_encode(n, values[n]), lo), hi) for n, lo, hi in
               zip(names, lbx, ubx, strict=True)]
    evaluate = ca.Function("evaluate", [w], [cost])
    cost_start = float(evaluate(x_start))
    penalty = ca.sumsqr(ca.fmax(0, ca.fabs(torque) - limit)) / torque.numel()
    x_opt, iterations, status = x_start, 0, ""
    for stage, mu in enumerate(stages, start=1):
        last = stage == len(stages)
        label = f"stage {stage}/{len(stages)}: penalty weight {mu:g}"
        progress = _Progress(len(names), len(conditions),
                             lambda m, label=label: say(f"{m} ({label})"))
        solver = ca.nlpsol("tune", "ipopt", {"x": w, "f": cost + mu * penalty,
                                             "g": ca.vertcat(*conditions)}, {
            "ipopt.hessian_approximation": "limited-memory",
            "ipopt.max_iter": setup.max_iter * (3 if last else 1),
            "ipopt.max_wall_time": STAGE_SECONDS * (2 if last else 1),
            "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-4, "ipopt.print_level": 0,
            "ipopt.sb": "yes", "print_time": False, "show_eval_warnings": False,
            "iteration_callback": progress})
        sol = solver(x0=x_opt, lbx=lbx, ubx=ubx, lbg=CONDITION_MARGIN, ubg=ca.inf)
        x_opt = np.array(sol["x"]).ravel()
        iterations += int(solver.stats().get("iter_count", 0))
        status = str(solver.stats().get("return_status"))
    tuned = {n: float(math.exp(v) if n not in LINEAR else v) for n, v in zip(names, x_opt,
                                                                              strict=True)}
    g_opt = np.array(ca.Function("g", [w], [g])(x_opt)).ravel()
    k = torque.numel()
    return Result(
        values=values | tuned, cost_start=cost_start, cost=float(evaluate(x_opt)),
        iterations=iterations, status=status, seconds=time.perf_counter() - begin,
        constraints={"torque margin, N m": float(u_max * (limit - np.max(np.abs(g_opt[:k])))),
                     "proof conditions, min": float(np.min(g_opt[k:]) - CONDITION_MARGIN)})
