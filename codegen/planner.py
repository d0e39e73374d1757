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
import sympy as sp

from ehbfta.derivation.planner import PlannerConfig, PlannerDesign, design_planner, linear_model
from ehbfta.derivation.spec import PlantSpec, Spec

from .sx import to_sx


def planner_design(spec: Spec, config: PlannerConfig | None = None) -> PlannerDesign:
    """The planner's constants at the model's values (default: :class:`PlannerConfig`'s)."""
    assert spec.planned is not None
    law = spec.planned.law
    n = len(spec.plant.states)
    plan, torque = law.inputs[n:2 * n], law.inputs[2 * n]
    values = {sp.Symbol(k, real=True): v for k, v in spec.values.items()}
    values |= {sp.Symbol(k, positive=True): v for k, v in spec.values.items()}
    A, B = linear_model(spec.planned.nominal, plan, torque, values)
    return design_planner(A, B, spec.values["u_max"], config or PlannerConfig())


def model_rates(plant: PlantSpec, values: dict[str, float]) -> ca.Function:
    """rhs(m, v) of the plant's equations at the model's values (the planner's copy)."""
    m, v = ca.SX.sym("m", len(plant.states)), ca.SX.sym("v")
    env = {q: m[i] for i, q in enumerate(plant.states)} | {plant.input: v}
    env |= {p: ca.SX(values[p.name]) for p in plant.params}
    return ca.Function("model_rates", [m, v], [ca.vertcat(*[to_sx(e, env) for e in plant.rhs])])


def _fista_step(d: PlannerDesign) -> ca.Function:
    """One projected-gradient step with momentum β on the box [lo, hi]: the state is
    (z, v_prev), z the extrapolated point, v_prev the last projected one."""
    N = d.config.blocks
    state, beta = ca.SX.sym("state", 2 * N), ca.SX.sym("beta")
    g0, lo, hi = ca.SX.sym("g0", N), ca.SX.sym("lo", N), ca.SX.sym("hi", N)
    z, previous = state[:N], state[N:]
    gradient = ca.mtimes(ca.DM(d.H), z) + g0
    projected = ca.fmin(ca.fmax(z - d.step * gradient, lo), hi)
    return ca.Function("fista_step", [state, beta, g0, lo, hi],
                       [ca.vertcat(projected + beta * (projected - previous), projected)])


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
    start = ca.fmin(ca.fmax(ca.vertcat(w[1:], w[N - 1]) - v_ss, lo), hi)
    fold = _fista_step(d).fold(c.iterations)
    final = fold(ca.vertcat(start, start), ca.DM(momentum(c.iterations)).T,
                 ca.repmat(g0, 1, c.iterations), ca.repmat(lo, 1, c.iterations),
                 ca.repmat(hi, 1, c.iterations))
    plan = final[N:] + v_ss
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
