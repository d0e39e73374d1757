"""Proof tools for the audit: z3 for polynomial obligations, arb bisection for the rest.

* :func:`z3_prove` — an inequality over the reals, proved by showing its
  negation unsatisfiable (nonlinear real arithmetic), or refuted with the
  model z3 returns, turned into exact rationals where it can.
* :func:`bisect_upper` — sup of a function of one variable below a constant
  on a bounded interval, proved rigorously by interval arithmetic (python-flint
  ``arb``): every box of a subdivision is enclosed and its upper bound compared;
  a box that cannot be decided is split until it is tiny, which then counts
  as a failure and yields the candidate counterexample.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
import z3
from flint import arb, ctx


@dataclass(frozen=True)
class Z3Result:
    status: str  # "proved", "counterexample", "unknown"
    model: dict[str, Fraction | str]

    @property
    def proved(self) -> bool:
        return self.status == "proved"


def _value(v: z3.ExprRef) -> Fraction | str:
    if z3.is_rational_value(v):
        return Fraction(v.numerator_as_long(), v.denominator_as_long())
    if z3.is_algebraic_value(v):
        return v.approx(20).as_decimal(20).rstrip("?")
    return str(v)


def z3_prove(claim: z3.BoolRef, hypotheses: tuple[z3.BoolRef, ...] = (),
             timeout_ms: int = 20000) -> Z3Result:
    """Prove ``hypotheses ⇒ claim`` for all reals, or return a counterexample."""
    solver = z3.Solver()
    solver.set("timeout", timeout_ms)
    solver.add(*hypotheses)
    solver.add(z3.Not(claim))
    verdict = solver.check()
    if verdict == z3.unsat:
        return Z3Result("proved", {})
    if verdict == z3.sat:
        m = solver.model()
        return Z3Result("counterexample",
                        {str(d): _value(m.eval(d(), model_completion=True)) for d in m.decls()})
    return Z3Result("unknown", {"reason": solver.reason_unknown()})


@dataclass(frozen=True)
class Bisection:
    proved: bool
    boxes: int
    stuck_box: tuple[float, float] | None  # where the proof got stuck (the counterexample)
    stuck_upper: float | None  # the enclosure's upper bound there


def bisect_upper(f: Callable[[arb], arb], lo: float | str, hi: float | str, bound: arb,
                 min_width: float = 2.0 ** -40, max_boxes: int = 200000) -> Bisection:
    """Prove f(x) < bound for every x in [lo, hi] by interval bisection."""
    ctx.prec = 80
    stack = [(arb(lo), arb(hi))]
    boxes = 0
    while stack:
        a, b = stack.pop()
        boxes += 1
        value = f(a.union(b))
        if value < bound:
            continue
        if float(b - a) < min_width or boxes >= max_boxes:
            return Bisection(False, boxes, (float(a), float(b)), float(value.upper()))
        mid = (a + b) / 2
        stack += [(a, mid), (mid, b)]
    return Bisection(True, boxes, None, None)


def kappa_digits(digits: int = 10) -> tuple[str, str, str]:
    """κ of eq. (31) three ways: W(1/e), the fixed point κ = e^(−(κ+1)), max of |x| − x tanh x.

    The maximiser of g(x) = x − x tanh x (x > 0) solves g'(x) = 0, i.e.
    2x = 1 + e^(−2x); its value is then exactly κ.  Each is computed with arb.
    """
    ctx.dps = 30
    w = (1 / arb.const_e()).lambertw()
    # fixed point by rigorous bisection of t − e^(−(t+1)) (increasing) on [0, 1]
    lo, hi = arb(0), arb(1)
    while float(hi - lo) > 1e-25:
        mid = (lo + hi) / 2
        if mid - (-(mid + 1)).exp() < 0:
            lo = mid
        else:
            hi = mid
    fixed = (lo + hi) / 2
    # maximiser of g: bisection of g'(x) = 1 − tanh x − x (1 − tanh² x) on [0.1, 2]
    a, b = arb("0.1"), arb(2)

    def dg(x: arb) -> arb:
        t = x.tanh()
        return 1 - t - x * (1 - t * t)

    while float(b - a) > 1e-25:
        mid = (a + b) / 2
        if dg(mid) > 0:
            a = mid
        else:
            b = mid
    x_star = (a + b) / 2
    g_max = x_star - x_star * x_star.tanh()
    ctx.dps = 15
    return tuple(v.str(digits, radius=False) for v in (w, fixed, g_max))


def to_z3(expr: sp.Expr, env: dict[sp.Symbol, z3.ArithRef]) -> z3.ArithRef:
    """A polynomial sympy expression with Min/Max as a z3 real term (symbols from env)."""
    if expr.is_Symbol:
        return env[expr]
    if expr.is_Number:
        return z3.RealVal(str(sp.Rational(expr)))
    args = [to_z3(a, env) for a in expr.args]
    if isinstance(expr, sp.Add):
        return z3.Sum(*args)
    if isinstance(expr, sp.Mul):
        out = args[0]
        for a in args[1:]:
            out = out * a
        return out
    if isinstance(expr, sp.Pow) and expr.exp.is_Integer:
        base, n = args[0], int(expr.exp)
        out = base
        for _ in range(abs(n) - 1):
            out = out * base
        return out if n > 0 else 1 / out
    if isinstance(expr, sp.Min | sp.Max):
        pick = (lambda a, b: z3.If(a <= b, a, b)) if isinstance(expr, sp.Min) else \
            (lambda a, b: z3.If(a >= b, a, b))
        out = args[0]
        for a in args[1:]:
            out = pick(out, a)
        return out
    raise TypeError(f"not a polynomial with Min/Max: {type(expr).__name__} in {expr}")
