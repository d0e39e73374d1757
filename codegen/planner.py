"""The casadi Function of the planned strategy's planner.

* ``pl_plan(m, w, ell, y_r, yd_r) -> (v, m_next, w_next, ell_next)``: one sample of the
  planner (derivation/planner.py, steps 1-5), its constants those of the model's values:
  the model's state m, the last plan w (one torque per block), the target lag ℓ;
and the planned law's ``pl_update`` is in :mod:`.functions` beside the other strategies'.

The FISTA iterations are one casadi Function folded ``iterations`` times, so the C holds
a loop of fixed length, not the iterations unrolled.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ehbfta.derivation.planner import PlannerConfig, PlannerDesign, design_planner, linear_model
from ehbfta.derivation.spec import PlantSpec, Spec

from .sx import to_sx


def spec_settings(spec: Spec) -> PlannerConfig:
    """The model file's ``[planner]`` settings, else the defaults."""
    return PlannerConfig(**spec.model_values.get("planner", {}))


def planner_design(spec: Spec, config: PlannerConfig | None = None) -> PlannerDesign:
    """The planner's constants at the model's values (default settings: the model's)."""
    assert spec.planned is not None
    law = spec.planned.law
    n = len(spec.plant.states)
    plan, torque = law.inputs[n:2 * n], law.inputs[2 * n]
    values = {s: spec.values[s.name] for e in spec.planned.nominal for s in e.free_symbols
              if s.name in spec.values}  # the parameters, whatever their assumptions
    A, B = linear_model(spec.planned.nominal, plan, torque, values)
    return design_planner(A, B, spec.values["u_max"], config or spec_settings(spec))


def model_rates(plant: PlantSpec, values: dict[str, float]) -> ca.Function:
    """rhs(m, v) of the plant's equations at the model's values (the planner's copy)."""
    m, v = ca.SX.sym("m", len(plant.states)), ca.SX.sym("v")
    env = {q: m[i] for i, q in enumerate(plant.states)} | {plant.input: v}
    env |= {p: ca.SX(values[p.name]) for p in plant.params}
    return ca.Function("model_rates", [m, v], [ca.vertcat(*[to_sx(e, env) for e in plant.rhs])])


def _clip(x: ca.SX | ca.MX, lo: ca.SX | ca.MX, hi: ca.SX | ca.MX) -> ca.SX | ca.MX:
    """x within [lo, hi] by comparisons (inline selects in C, where fminf/fmaxf are calls
    into the C library on a Cortex-M4)."""
    low = ca.if_else(x < lo, lo, x)
    return ca.if_else(low > hi, hi, low)


def _fista_step(d: PlannerDesign) -> ca.Function:
    """One projected-gradient step with momentum β on the box [lo, hi].  The state it
    carries is (z, v_prev, s g0, lo, hi): z the extrapolated point, v_prev the last
    projected one, then the step s = 1/λ_max(H) times the gradient's constant term and the
    box, passed on unchanged (so that the fold copies them once, not once per iteration)."""
    N = d.config.blocks
    state, beta = ca.SX.sym("state", 5 * N), ca.SX.sym("beta")
    z, previous, g0, lo, hi = (state[k * N:(k + 1) * N] for k in range(5))
    step = ca.mtimes(ca.DM(d.step * d.H), z) + g0  # s (H z + g0)
    projected = _clip(z - step, lo, hi)
    return ca.Function("fista_step", [state, beta],
                       [ca.vertcat(projected + beta * (projected - previous), projected,
                                   g0, lo, hi)])


def momentum(iterations: int) -> np.ndarray:
    """FISTA's β_k = (t_k − 1)/t_{k+1}, t_1 = 1, t_{k+1} = (1 + √(1 + 4 t_k²))/2: constants."""
    t, out = 1.0, []
    for _ in range(iterations):
        t_next = (1 + np.sqrt(1 + 4 * t * t)) / 2
        out.append((t - 1) / t_next)
        t = t_next
    return np.array(out)


def plan_function(d: PlannerDesign, rates: ca.Function, prefix: str) -> ca.Function:
    """``pl_plan``: one sample of the planner (derivation/planner.py, steps 1-5)."""
    c = d.config
    n, N, T = len(d.B), c.blocks, c.period
    m, w = ca.MX.sym("m", n), ca.MX.sym("w", N)
    ell, y_r, yd_r = ca.MX.sym("ell"), ca.MX.sym("y_r"), ca.MX.sym("yd_r")
    ell_next = ell + T / c.lag_time * (c.lag * yd_r * ca.fabs(yd_r) - ell)  # step 1
    remainder = rates(m, w[0]) - ca.mtimes(ca.DM(d.A), m) - ca.DM(d.B) * w[0]  # step 2
    ace = ca.mtimes(ca.DM(d.steady), ca.vertcat(y_r - ell_next, yd_r, remainder))  # step 3
    a, v_ss = ace[:n], ace[n] + ace[n + 1] * ca.DM(np.arange(N) * c.block)
    lo, hi = -d.limit - v_ss, d.limit - v_ss  # step 4
    g0 = ca.mtimes(ca.DM(d.K0), m - a)
    share = T / c.block  # the last plan moved on by one period: each block takes that
    start = _clip((1 - share) * w + share * ca.vertcat(w[1:], w[N - 1]) - v_ss, lo,
                  hi)  # share of the next one
    fold = _fista_step(d).fold(c.iterations)
    final = fold(ca.vertcat(start, start, d.step * g0, lo, hi),
                 ca.DM(momentum(c.iterations)).T)
    plan = final[N:2 * N] + v_ss
    v = plan[0]
    h, state = T / c.substeps, m  # step 5: RK4 of the model, v held
    for _ in range(c.substeps):
        k1 = rates(state, v)
        k2 = rates(state + h / 2 * k1, v)
        k3 = rates(state + h / 2 * k2, v)
        k4 = rates(state + h * k3, v)
        state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function(f"{prefix}_pl_plan", [m, w, ell, y_r, yd_r],
                       [v, state, plan, ell_next],
                       ["m", "w", "ell", "y_r", "yd_r"], ["v", "m_next", "w_next", "ell_next"])
