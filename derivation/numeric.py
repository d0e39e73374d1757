"""Numeric evaluation of the derived closed loop, straight from the sympy expressions.

This is the reference the generated C is compared with: it shares nothing with
the casadi path but the sympy expressions, printed here as plain Python
(``math`` module).  The sampled-data loop it evaluates is the one the
generated code implements:

* the controller samples x, y_r, ẏ_r at t_k, computes α_2..α_n and u in order
  (eqs. 19, 29, 40, 49), and advances its state (ᾱ, ξ, D̂: eqs. 10, 13, 23, 34,
  44, 50, 51) by one explicit Euler step of length dt;
* u is held over [t_k, t_k + dt] and the plant (eq. 1 with the dead zone, eq. 2)
  advances by one classic Runge-Kutta (RK4) step.

The controller state starts at ᾱ_i(0) = α_i(0) (eq. 10), ξ(0) = 0, D̂(0) = 0.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from .spec import Spec, StrategySpec

DT = sp.Symbol("dt", positive=True)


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


def _names(symbols: Sequence[sp.Symbol]) -> str:
    return ", ".join(s.name for s in symbols)


@dataclass(frozen=True)
class ClosedLoop:
    """Compiled Python for one strategy, on flat arguments.

    ``step(*x, y_r, yd_r, *c[, *p_c, dt]) -> (u, c_next, alpha)``,
    ``start(*x, y_r, yd_r, *zeros[, *p_c]) -> c0`` and
    ``rate(*x, u[, *p_p]) -> ẋ``; the bracketed parameters are arguments unless
    the loop was built with values.  The methods take vectors.
    """

    step: Callable
    start: Callable
    rate: Callable
    n_zero: int  # controller states that start at 0 (ξ, D̂)

    def controller(self, x: Sequence[float], y_r: float, yd_r: float, c: Sequence[float],
                   *p: object) -> tuple:
        """(u, c_next, alpha) for one sample; ``p`` = (p_c, dt) without values."""
        return self.step(*x, y_r, yd_r, *c, *_flat(p))

    def init(self, x: Sequence[float], y_r: float, yd_r: float, *p: object) -> tuple:
        """c0 with ᾱ_i(0) = α_i(0); ``p`` = (p_c,) without values."""
        return self.start(*x, y_r, yd_r, *([0.0] * self.n_zero), *_flat(p))

    def plant_rate(self, x: Sequence[float], u: float, *p: object) -> tuple:
        """ẋ; ``p`` = (p_p,) without values."""
        return self.rate(*x, u, *_flat(p))


def _flat(items: tuple) -> list[float]:
    out: list[float] = []
    for item in items:
        out.extend(item if isinstance(item, Sequence | np.ndarray) else [item])
    return out


def closed_loop(spec: Spec, strategy: str, values: Mapping[str, float] | None = None,
                dt: float | None = None) -> ClosedLoop:
    """Compile a strategy's controller and the plant to Python functions.

    With ``values`` (parameter name -> number) and ``dt``, they are folded into
    the expressions: fewer operations, and no parameter arguments.
    """
    s: StrategySpec = spec.strategies[strategy]
    p = spec.plant
    fixed = {} if values is None else \
        {q: values[q.name] for q in (*s.params, *p.params)} | {DT: dt}
    p_c, p_p = ((), ()) if values is not None else (s.params, p.params)
    h = () if values is not None else (DT,)

    nexts = [(f"{q.name}_next", (q + DT * rate).xreplace(fixed))
             for q, rate in zip(s.states, s.rates, strict=True)]
    body = [(t.name, e.xreplace(fixed)) for t, e in s.assignments]
    step = _compile("controller", (*s.inputs, *s.states, *p_c, *h), [*body, *nexts],
                    f"{s.output.name}, ({', '.join(t for t, _ in nexts)},), "
                    f"({_names(s.virtual)},)")

    # ᾱ_i(0) = α_i(0), eq. (10): α_i needs only ᾱ_j, j < i, which are set in order.
    abar_of = dict(s.init)
    init_body = []
    for target, expr in body:
        init_body.append((target, expr))
        init_body += [(abar.name, sp.Symbol(target, real=True))
                      for abar, alpha in s.init if alpha.name == target]
    zero = [q for q in s.states if q not in abar_of]
    init = _compile("init", (*s.inputs, *zero, *p_c), init_body, f"({_names(s.states)},)")

    rate = _compile("plant_rate", (*p.states, p.input, *p_p),
                    [(f"_d{q.name}", e.xreplace(fixed)) for q, e in zip(p.states, p.rhs,
                                                                           strict=True)],
                    f"({', '.join(f'_d{q.name}' for q in p.states)},)")
    return ClosedLoop(step=step, start=init, rate=rate, n_zero=len(zero))


def rk4(rate: Callable, x: tuple, u: float, *p: object, dt: float) -> tuple:
    """One classic Runge-Kutta step of ẋ = rate(x, u, *p) with u held."""
    k1 = rate(x, u, *p)
    k2 = rate(tuple(a + 0.5 * dt * b for a, b in zip(x, k1, strict=True)), u, *p)
    k3 = rate(tuple(a + 0.5 * dt * b for a, b in zip(x, k2, strict=True)), u, *p)
    k4 = rate(tuple(a + dt * b for a, b in zip(x, k3, strict=True)), u, *p)
    return tuple(a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4, strict=True))


@dataclass(frozen=True)
class Trajectory:
    """Samples at t_k = k dt: x (N+1, n), controller state (N+1, m), u and α (N, ...)."""

    t: np.ndarray
    x: np.ndarray
    c: np.ndarray
    u: np.ndarray
    alpha: np.ndarray


def _sample_function(loop: ClosedLoop, n_x: int, dt: float) -> Callable:
    """One whole sample (measure, controller, RK4 plant step) as one compiled function.

    Written out rather than composed from :func:`rk4`: the reference runs
    hundreds of thousands of samples, and Python pays for every call.
    """
    x = [f"x{i}" for i in range(n_x)]
    lines = [f"def sample({', '.join(x)}, y_r, yd_r, c):",
             f"    u, c_next, alpha = controller({', '.join(x)}, y_r, yd_r, *c)"]
    stages = [("k1", x), ("k2", [f"{v} + {dt / 2!r} * k1[{i}]" for i, v in enumerate(x)]),
              ("k3", [f"{v} + {dt / 2!r} * k2[{i}]" for i, v in enumerate(x)]),
              ("k4", [f"{v} + {dt!r} * k3[{i}]" for i, v in enumerate(x)])]
    lines += [f"    {k} = rate({', '.join(args)}, u)" for k, args in stages]
    new = [f"{v} + {dt / 6!r} * (k1[{i}] + 2 * k2[{i}] + 2 * k3[{i}] + k4[{i}])"
           for i, v in enumerate(x)]
    lines.append(f"    return ({', '.join(new)},), c_next, u, alpha")
    namespace = {"controller": loop.step, "rate": loop.rate}
    exec("\n".join(lines), namespace)
    return namespace["sample"]


def simulate(spec: Spec, strategy: str, y_r: np.ndarray, yd_r: np.ndarray, dt: float,
             values: Mapping[str, float] | None = None,
             x0: Sequence[float] | None = None) -> Trajectory:
    """Run the sampled-data loop for len(y_r) steps (y_r[k] at t_k = k dt), from rest
    unless ``x0`` is given."""
    values = spec.values if values is None else values
    x0 = (0.0,) * len(spec.plant.states) if x0 is None else x0
    loop = closed_loop(spec, strategy, values, dt)
    sample = _sample_function(loop, len(x0), dt)
    x = tuple(float(v) for v in x0)
    c = loop.init(x, float(y_r[0]), float(yd_r[0]))
    xs, cs, us, als = list(x), list(c), [], []
    collecting = gc.isenabled()
    gc.disable()  # the loop makes only short-lived tuples; collecting scans the long lists
    try:
        for y, yd in zip(y_r.tolist(), yd_r.tolist(), strict=True):
            x, c, u, al = sample(*x, y, yd, c)
            xs += x
            cs += c
            us.append(u)
            als += al
    finally:
        if collecting:
            gc.enable()
    n = len(y_r)
    return Trajectory(t=np.arange(n + 1) * dt, x=np.array(xs).reshape(n + 1, -1),
                      c=np.array(cs).reshape(n + 1, -1), u=np.array(us),
                      alpha=np.array(als).reshape(n, -1))
