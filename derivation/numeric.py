"""Numeric evaluation of the derived closed loop, straight from the sympy expressions.

This is the reference the generated C is compared with: it shares nothing with
the casadi path but the sympy expressions.  The sampled-data loop it evaluates
is the one the generated code implements:

* the controller samples x, y_r, ẏ_r at t_k, computes α_2..α_n and u in order
  (eqs. 19, 29, 40, 49), and advances its state (ᾱ, ξ, D̂: eqs. 10, 13, 23, 34,
  44, 50, 51) by one explicit Euler step of length dt;
* u is held over [t_k, t_k + dt] and the plant (eq. 1 with the dead zone, eq. 2)
  advances by one classic Runge-Kutta (RK4) step.

The controller state starts at ᾱ_i(0) = α_i(0) (eq. 10), ξ(0) = 0, D̂(0) = 0.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .spec import Spec, StrategySpec


class _Printer(PythonCodePrinter):
    """math-module Python with sign() as copysign (0 at 0, like sympy)."""

    def _print_sign(self, expr: sp.Expr) -> str:
        arg = self._print(expr.args[0])
        return f"(0.0 if {arg} == 0 else math.copysign(1.0, {arg}))"


def _compile(name: str, args: Sequence[sp.Symbol], body: list[tuple[str, sp.Expr]],
             returns: str) -> Callable:
    """Compile straight-line Python: each (target, expr) assignment in order."""
    printer = _Printer({"fully_qualified_modules": True, "standard": "python3"})
    lines = [f"def {name}({', '.join(a.name for a in args)}):"]
    for target, expr in body:
        subs, (reduced,) = sp.cse([expr], symbols=sp.numbered_symbols(f"_{target}_"))
        lines += [f"    {s.name} = {printer.doprint(e)}" for s, e in subs]
        lines.append(f"    {target} = {printer.doprint(reduced)}")
    lines.append(f"    return {returns}")
    namespace: dict = {"math": math}
    exec("\n".join(lines), namespace)
    return namespace[name]


@dataclass(frozen=True)
class ClosedLoop:
    """Python callables for one strategy: controller sample, init, plant rate."""

    controller: Callable  # (x, y_r, yd_r, c, p_c, dt) -> (u, c_next, alphas)
    init: Callable  # (x, y_r, yd_r, p_c) -> c0
    plant_rate: Callable  # (x, u, p_p) -> ẋ
    n_state: int


def closed_loop(spec: Spec, strategy: str) -> ClosedLoop:
    """Compile a strategy's controller and the plant to Python functions."""
    s: StrategySpec = spec.strategies[strategy]
    dt = sp.Symbol("dt", positive=True)
    nexts = [(f"{q.name}_next", q + dt * rate) for q, rate in zip(s.states, s.rates, strict=True)]
    body = [(t.name, e) for t, e in s.assignments]
    step = _compile("controller", (*s.inputs, *s.states, *s.params, dt), [*body, *nexts],
                    f"{s.output.name}, ({', '.join(t for t, _ in nexts)},), "
                    f"({', '.join(a.name for a in s.virtual)},)")

    # ᾱ_i(0) = α_i(0), eq. (10): α_i needs only ᾱ_j, j < i, which are set in order.
    set_abar = dict(s.init)
    init_body = []
    for target, expr in s.assignments:
        init_body.append((target.name, expr))
        init_body += [(abar.name, target) for abar, alpha in s.init if alpha == target]
    zero = [q for q in s.states if q not in set_abar]
    init = _compile("init", (*s.inputs, *zero, *s.params), init_body,
                    f"({', '.join(q.name for q in s.states)},)")

    p = spec.plant
    rate = _compile("plant_rate", (*p.states, p.input, *p.params),
                    [(f"_d{q.name}", e) for q, e in zip(p.states, p.rhs, strict=True)],
                    f"({', '.join(f'_d{q.name}' for q in p.states)},)")

    return ClosedLoop(
        controller=lambda x, yr, ydr, c, pc, h: step(*x, yr, ydr, *c, *pc, h),
        init=lambda x, yr, ydr, pc: init(*x, yr, ydr, *([0.0] * len(zero)), *pc),
        plant_rate=lambda x, u, pp: rate(*x, u, *pp),
        n_state=len(s.states),
    )


def rk4(rate: Callable, x: tuple, u: float, p: Sequence[float], dt: float) -> tuple:
    """One classic Runge-Kutta step of ẋ = rate(x, u, p) with u held."""
    k1 = rate(x, u, p)
    k2 = rate(tuple(a + 0.5 * dt * b for a, b in zip(x, k1, strict=True)), u, p)
    k3 = rate(tuple(a + 0.5 * dt * b for a, b in zip(x, k2, strict=True)), u, p)
    k4 = rate(tuple(a + dt * b for a, b in zip(x, k3, strict=True)), u, p)
    return tuple(a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True))


@dataclass(frozen=True)
class Trajectory:
    """Samples at t_k = k dt: x (N+1, 4), controller state (N+1, m), u and α (N, ...)."""

    t: np.ndarray
    x: np.ndarray
    c: np.ndarray
    u: np.ndarray
    alpha: np.ndarray


def simulate(loop: ClosedLoop, y_r: np.ndarray, yd_r: np.ndarray, p_c: Sequence[float],
             p_p: Sequence[float], dt: float, x0: Sequence[float] = (0.0,) * 4) -> Trajectory:
    """Run the sampled-data closed loop for len(y_r) - 1 steps (y_r sampled at k dt)."""
    steps = len(y_r) - 1
    x = tuple(float(v) for v in x0)
    c = loop.init(x, float(y_r[0]), float(yd_r[0]), p_c)
    xs, cs, us, als = [x], [c], [], []
    for k in range(steps):
        u, c_next, al = loop.controller(x, float(y_r[k]), float(yd_r[k]), c, p_c, dt)
        x = rk4(loop.plant_rate, x, u, p_p, dt)
        c = c_next
        xs.append(x)
        cs.append(c)
        us.append(u)
        als.append(al)
    return Trajectory(t=np.arange(steps + 1) * dt, x=np.array(xs), c=np.array(cs),
                      u=np.array(us), alpha=np.array(als))
