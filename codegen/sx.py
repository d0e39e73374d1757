"""sympy expressions -> casadi SX, node by node.

Covers every node the derivation produces: numbers, symbols, Add, Mul, Pow
(integer, rational and symbolic exponents), Abs, sign, tanh, exp, log, Piecewise with its
relational and boolean conditions, Max and Min.  Any other node raises
:class:`UnsupportedNode` naming it.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable, Mapping

import casadi as ca
import sympy as sp

from ehbfta.derivation.model import R_DENOMINATORS


class UnsupportedNode(TypeError):
    """A sympy node the converter does not know."""


def _by_roots(exp: sp.Expr) -> bool:
    """b^exp is evaluated by square roots (:func:`dyadic_power`): exp = p/q > 0 with q one
    of the denominators a model file may fix r with."""
    return bool(exp.is_Rational and exp > 0 and exp.q in R_DENOMINATORS)


LATENCY: dict[type, float] = {sp.Abs: 1, sp.sign: 3, sp.exp: 40, sp.log: 45, sp.tanh: 60,
                               sp.Piecewise: 2}
"""Rough latencies in cycles of an x86-64 core (libm calls included; any other node 4, a
square root 18, a reciprocal 14).  They only order sums and products (:class:`Ready`): a
wrong entry costs speed, never accuracy."""


class Ready:
    """When each expression's value is ready, estimated from its inputs' times (``inputs``;
    other symbols at 0), for association orders that shorten the dependency chain."""

    def __init__(self, inputs: Mapping[sp.Basic, float] | None = None) -> None:
        self.memo: dict[sp.Basic, float] = dict(inputs or {})

    def __call__(self, e: sp.Basic) -> float:
        if e not in self.memo:
            self.memo[e] = self._compute(e)
        return self.memo[e]

    def _compute(self, e: sp.Basic) -> float:
        args = [a for a in e.args if isinstance(a, sp.Basic)]
        if not args:
            return 0.0
        if isinstance(e, sp.Add | sp.Mul):
            return _associate([(self(a), None) for a in args], lambda a, b: None)[0]
        if isinstance(e, sp.Pow):
            exp = e.exp
            cost = (14 if exp == -1 else 8 if exp.is_Integer
                    else 18 * (exp.q.bit_length() - 1) + 8 if _by_roots(exp)
                    else 18 * (exp.q.bit_length() - 1) + 22 if _by_roots(-exp)
                    else LATENCY[sp.log] + LATENCY[sp.exp] + 4)
            return max(self(a) for a in args) + cost
        return max(self(a) for a in args) + LATENCY.get(type(e), 4)


def _associate(items: list[tuple[float, object]], op: Callable) -> tuple[float, object]:
    """Fold ``items`` (ready time, value) by repeatedly combining the two that are ready
    first (Huffman's order: the result is ready as early as any association allows)."""
    heap = [(t, i, v) for i, (t, v) in enumerate(items)]
    heapq.heapify(heap)
    n = len(heap)
    while len(heap) > 1:
        t1, _, a = heapq.heappop(heap)
        t2, _, b = heapq.heappop(heap)
        heapq.heappush(heap, (max(t1, t2) + 4, n, op(a, b)))
        n += 1
    return heap[0][0], heap[0][2]


def _fold(op: Callable[[ca.SX, ca.SX], ca.SX]) -> Callable[..., ca.SX]:
    def apply(*args: ca.SX) -> ca.SX:
        result = args[0]
        for a in args[1:]:
            result = op(result, a)
        return result
    return apply


def _piecewise(*pieces: tuple[ca.SX, ca.SX]) -> ca.SX:
    """if_else chain: the first piece whose condition holds."""
    *rest, (last_value, last_cond) = pieces
    result = last_value if _is_true(last_cond) else ca.if_else(last_cond, last_value, ca.nan)
    for value, cond in reversed(rest):
        result = ca.if_else(cond, value, result)
    return result


def _is_true(cond: object) -> bool:
    return isinstance(cond, bool) and cond


_FUNCTIONS: dict[type, Callable[..., ca.SX]] = {
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    sp.tanh: ca.tanh,
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.sin: ca.sin,  # the functions a model file's equations may use (derivation/equations.py)
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.atan: ca.atan,
    sp.Max: _fold(ca.fmax),
    sp.Min: _fold(ca.fmin),
    sp.StrictLessThan: ca.lt,
    sp.LessThan: ca.le,
    sp.StrictGreaterThan: ca.gt,
    sp.GreaterThan: ca.ge,
    sp.Equality: ca.eq,
    sp.Unequality: ca.ne,
    sp.And: _fold(ca.logic_and),
    sp.Or: _fold(ca.logic_or),
    sp.Not: ca.logic_not,
}


def dyadic_power(b: ca.SX, p: int, q: int) -> ca.SX:
    """b^(p/q), q = 2^m, as b^⌊p/q⌋ times the nested roots b^(2^j/q) of p's set bits.

    m square roots and at most m multiplications: each root is correctly rounded, so the
    relative error is at most about (m + 1) ulp (tests/test_sx.py measures it); 0 at b = 0,
    NaN for b < 0, as pow.  r = 1/2 is one sqrt.
    """
    m = q.bit_length() - 1
    roots = [b]
    for _ in range(m):
        roots.append(ca.sqrt(roots[-1]))
    factors = [roots[m - j] for j in range(m) if (p % q) >> j & 1]
    if p >= q:
        factors.insert(0, b ** (p // q))
    result = factors[0]
    for f in factors[1:]:
        result = result * f
    return result


def tanh_by_exp(x: ca.SX) -> ca.SX:
    """tanh x = 1 − 2/(e^{2x} + 1): one exp and one division, where libm's tanh runs expm1.

    Absolute error below 1e-15 for every x (±1 beyond exp's overflow, 0 at 0, NaN for NaN;
    tests/test_sx.py measures it); no relative accuracy for |x| < 1e-3, where tanh x is
    below every other term it is added to.  With it, inequality (31) holds as
    −δ|ε| <= |ε| − ε tanh(ε/c) <= κ c + δ|ε| (δ = 1e-15).  Not for optimisation: its
    derivative is NaN past exp's overflow.
    """
    return 1 - 2 / (ca.exp(2 * x) + 1)


def to_sx(expr: sp.Basic, symbols: Mapping[sp.Symbol, ca.SX],
          smooth: float | None = None,
          tanh: Callable[[ca.SX], ca.SX] | None = None,
          ready: Ready | None = None) -> ca.SX:
    """Convert ``expr`` with ``symbols`` mapping each free symbol to an SX.

    b^e with a symbolic exponent is exp(e log b) (libm's pow costs an exp, a log and
    extra-precision work): relative error about 2⁻⁵²·|e log b| (below 2e-13), exactly 0
    at b = 0 for e > 0 (log 0 = -inf), NaN for b < 0 as pow.  A rational exponent ±p/2^m
    (m <= 4) is m square roots (:func:`dyadic_power`), and a reciprocal if negative.
    ``tanh``: how tanh is evaluated (default: casadi's tanh).  With ``ready`` (the
    inputs' times, see :class:`Ready`), sums and products are associated so that the
    terms ready last enter last; without it, left to right in sympy's order.

    With ``smooth`` = δ, the two non-smooth nodes of the controller become a
    differentiable surrogate for optimisation: sign(x) -> tanh(x/δ) and
    |x| -> sqrt(x² + δ²).  Generated code never uses it.
    """
    cache: dict[sp.Basic, ca.SX] = {}
    functions = dict(_FUNCTIONS)
    if tanh is not None:
        functions[sp.tanh] = tanh
    if smooth is not None:
        functions[sp.sign] = lambda x: ca.tanh(x / smooth)
        functions[sp.Abs] = lambda x: ca.sqrt(x * x + smooth ** 2)

    def convert(e: sp.Basic) -> ca.SX | bool:
        if e in cache:
            return cache[e]
        if e.is_Symbol:
            if e not in symbols:
                raise UnsupportedNode(f"free symbol {e} has no casadi input")
            out = symbols[e]
        elif e is sp.true or e is sp.false:
            out = bool(e)
        elif e.is_Integer or e.is_Rational or e.is_Float or e.is_NumberSymbol:
            out = ca.SX(float(e))  # a number symbol: pi, which equations may use
        elif isinstance(e, sp.Pow):
            base, exp = e.args
            if exp.is_Integer:
                out = convert(base) ** int(exp)
            elif _by_roots(exp):
                out = dyadic_power(convert(base), exp.p, exp.q)
            elif _by_roots(-exp):  # b^(−p/q) = 1/b^(p/q): the smooth power term's (r−1)/2
                out = 1 / dyadic_power(convert(base), -exp.p, exp.q)
            else:  # b^e = exp(e log b): 0 at b = 0 for e > 0 (log 0 = -inf), NaN for b < 0
                out = ca.exp(convert(exp) * ca.log(convert(base)))
        elif isinstance(e, sp.Add | sp.Mul):
            op = (lambda a, b: a + b) if isinstance(e, sp.Add) else (lambda a, b: a * b)
            out = (_fold(op)(*[convert(a) for a in e.args]) if ready is None
                   else _associate([(ready(a), convert(a)) for a in e.args], op)[1])
        elif isinstance(e, sp.Piecewise):
            out = _piecewise(*[(convert(p.expr), convert(p.cond)) for p in e.args])
        elif type(e) in functions:
            out = functions[type(e)](*[convert(a) for a in e.args])
        else:
            raise UnsupportedNode(f"sympy node {type(e).__name__} ({e}) is not supported")
        cache[e] = out
        return out

    result = convert(sp.sympify(expr))
    return ca.SX(float(result)) if isinstance(result, bool) else result
