"""sympy expressions -> casadi SX, node by node.

Covers every node the derivation produces: numbers, symbols, Add, Mul, Pow
(integer, rational and symbolic exponents), Abs, sign, tanh, exp, log, Piecewise with its
relational and boolean conditions, Max and Min.  Any other node raises
:class:`UnsupportedNode` naming it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import casadi as ca
import sympy as sp


class UnsupportedNode(TypeError):
    """A sympy node the converter does not know."""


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
    sp.Add: _fold(lambda a, b: a + b),
    sp.Mul: _fold(lambda a, b: a * b),
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    sp.tanh: ca.tanh,
    sp.exp: ca.exp,
    sp.log: ca.log,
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


def to_sx(expr: sp.Basic, symbols: Mapping[sp.Symbol, ca.SX],
          smooth: float | None = None) -> ca.SX:
    """Convert ``expr`` with ``symbols`` mapping each free symbol to an SX.

    With ``smooth`` = δ, the two non-smooth nodes of the controller become a
    differentiable surrogate for optimisation: sign(x) -> tanh(x/δ) and
    |x| -> sqrt(x² + δ²).  Generated code never uses it.
    """
    cache: dict[sp.Basic, ca.SX] = {}
    functions = dict(_FUNCTIONS)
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
        elif e.is_Integer or e.is_Rational or e.is_Float:
            out = ca.SX(float(e))
        elif isinstance(e, sp.Pow):
            base, exp = e.args
            if exp.is_Integer:
                out = convert(base) ** int(exp)
            elif exp == sp.S.Half:
                out = ca.sqrt(convert(base))
            else:
                out = ca.power(convert(base), convert(exp))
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
