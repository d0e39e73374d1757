"""The plant written as equations: safe parsing, strict-feedback form, proved-nonzero g_i.

The front end for a model file that states the plant as text, one rate per state::

    x1 = "x2"                                          # eq. (6), θ̇_l
    x2 = "(N0*(h*(x3 - N0*x1)) - C_l*x2)/J_l"          # eq. (1) with D[θ] = hθ, eq. (3)
    x3 = "x4"
    x4 = "(u - h*(x3 - N0*x1) - C_m*x4)/J_m"

Three steps, each refusing bad input with a one-line :class:`ModelError` that names
the field:

* :func:`parse_expression`: text -> sympy, through a whitelist of Python AST nodes
  checked *before* anything is built; the sympy expression is built from the AST here,
  never by ``eval``, ``sympify`` or ``parse_expr``, so no text is ever run as code.
* :func:`strict_feedback_form`: ẋ_i = f_i(x_1..x_i) + g_i x_{i+1} (x_{n+1} = u), the
  form eq. (6) puts the gear train in and the design of eqs. (9)-(51) needs; the
  bounded Δ_i of eqs. (7)-(8) is the caller's (a disturbance symbol is a parameter here).
* :func:`prove_nonzero`: g_i ≠ 0 over the declared parameter ranges, proved by interval
  arithmetic with bisection (outward-rounded ball arithmetic of python-flint), not by
  sampling.

**The whitelist** (anything else is refused by name):

* numbers: integer and decimal literals, read as exact rationals of their shortest
  decimal form (``0.01`` is 1/100, ``1e-3`` is 1/1000); the constant ``pi``;
* the declared symbols (the ``symbols`` mapping);
* operators ``+ - * / **`` and ``^`` (a power, as ``**``: ``2*x1^3`` is 2·x1³),
  unary ``+ -``, parentheses (messages quote a ``^`` as ``**``);
* the functions of :data:`FUNCTIONS`: sin cos tan atan tanh exp log sqrt abs/Abs sign
  Min/Max (also min/max), called by name with positional arguments.

Limits: at most :data:`MAX_LENGTH` characters, nesting at most :data:`MAX_DEPTH` deep
(parentheses, calls, powers, unary signs; a flat chain a + b + c ... or a*b*c ... is one
level), numeric exponents at most :data:`MAX_EXPONENT` in magnitude, and the result
must be finite and real (no 1/0, log(0), sqrt(-1)).
"""

from __future__ import annotations

import ast
import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from fractions import Fraction

import flint
import sympy as sp

from .reading import ModelError

MAX_LENGTH = 1000
"""Longest expression text accepted, in characters."""

MAX_DEPTH = 50
"""Deepest nesting accepted (parentheses in the text, and levels of the syntax tree)."""

MAX_EXPONENT = 1000
"""Largest magnitude of a numeric exponent (x**1000 is accepted, x**1001 is not)."""

MAX_NUMBER_BITS = 4096
"""Largest number a numeric power may produce, in bits (10**10**10 is refused)."""

MAX_EXPANDED_TERMS = 2000
"""Largest expansion :func:`strict_feedback_form` tries when a rate is not affine as written."""

MAX_BOXES = 2000
"""Most parameter boxes :func:`prove_nonzero` examines before giving up."""

PRECISION = 128
"""Working precision of the interval arithmetic, in bits."""


@dataclass(frozen=True)
class Function:
    """A whitelisted function: its sympy counterpart and how many arguments it takes."""

    build: Callable[..., sp.Expr]
    min_args: int
    max_args: int | None  # None: any number >= min_args


FUNCTIONS: dict[str, Function] = {
    "sin": Function(sp.sin, 1, 1),
    "cos": Function(sp.cos, 1, 1),
    "tan": Function(sp.tan, 1, 1),
    "atan": Function(sp.atan, 1, 1),
    "tanh": Function(sp.tanh, 1, 1),
    "exp": Function(sp.exp, 1, 1),
    "log": Function(sp.log, 1, 1),  # natural logarithm; no base argument
    "sqrt": Function(sp.sqrt, 1, 1),
    "abs": Function(sp.Abs, 1, 1),
    "Abs": Function(sp.Abs, 1, 1),
    "sign": Function(sp.sign, 1, 1),
    "Min": Function(sp.Min, 2, None),
    "Max": Function(sp.Max, 2, None),
    "min": Function(sp.Min, 2, None),
    "max": Function(sp.Max, 2, None),
}
"""The functions an expression may call, by the name it calls them with."""

CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi}
"""Names that denote a number; a declared symbol may not reuse them."""

_ADDITIVE = (ast.Add, ast.Sub)
_MULTIPLICATIVE = (ast.Mult, ast.Div)
_BINARY = (*_ADDITIVE, *_MULTIPLICATIVE, ast.Pow)
_UNARY = (ast.UAdd, ast.USub)

_DESCRIPTIONS: dict[type, str] = {
    ast.Attribute: "attribute access", ast.Subscript: "subscript", ast.Lambda: "lambda",
    ast.Compare: "comparison", ast.BoolOp: "boolean operator", ast.IfExp: "conditional",
    ast.NamedExpr: "assignment expression", ast.Starred: "starred argument",
    ast.List: "list", ast.Tuple: "tuple", ast.Set: "set", ast.Dict: "dict",
    ast.ListComp: "comprehension", ast.SetComp: "comprehension",
    ast.DictComp: "comprehension", ast.GeneratorExp: "comprehension",
    ast.JoinedStr: "f-string", ast.FormattedValue: "f-string", ast.Await: "await",
    ast.Slice: "slice",
}
_OPERATORS: dict[type, str] = {
    ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.BitAnd: "&", ast.BitOr: "|",
    ast.BitXor: "^", ast.LShift: "<<", ast.RShift: ">>", ast.Invert: "~", ast.Not: "not",
}


# --------------------------------------------------------------------------- parsing


def parse_expression(text: str, symbols: Mapping[str, sp.Symbol], field: str) -> sp.Expr:
    """``text`` as a sympy expression in the declared ``symbols`` (whitelist: module doc).

    The text is parsed to a Python syntax tree, the whole tree is checked against the
    whitelist, and only then is the sympy expression built from it node by node.
    Raises :class:`ModelError` naming ``field`` and the offending token.
    """
    if not isinstance(text, str):
        raise ModelError(f"{field}: expected an expression as text, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ModelError(f"{field}: expression is {len(text)} characters long "
                         f"(at most {MAX_LENGTH})")
    source = " ".join(text.split()).replace("^", "**")  # one line; ^ is a power
    if not source:
        raise ModelError(f"{field}: empty expression")
    reserved = sorted(set(symbols) & (set(FUNCTIONS) | set(CONSTANTS)))
    if reserved:
        raise ModelError(f"{field}: declared symbol {reserved[0]!r} is reserved "
                         "(a function or constant name)")
    depth = _paren_depth(source)
    if depth > MAX_DEPTH:
        raise ModelError(f"{field}: nested more than {MAX_DEPTH} deep")
    try:
        tree = ast.parse(source, mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as err:
        where = f" at column {err.offset}" if isinstance(err, SyntaxError) and err.offset else ""
        raise ModelError(f"{field}: {_clip(source)!r} does not parse{where}") from None
    _validate(tree, source, symbols, field)
    depth = _tree_depth(tree)
    if depth > MAX_DEPTH:
        raise ModelError(f"{field}: nested more than {MAX_DEPTH} deep")
    expr = _Builder(source, symbols, field).build(tree.body)
    if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ModelError(f"{field}: {_clip(source)!r} is not finite "
                         "(a division by zero or log(0)?)")
    if expr.has(sp.I):
        raise ModelError(f"{field}: {_clip(source)!r} is not real")
    return expr


def _clip(text: str, width: int = 60) -> str:
    return text if len(text) <= width else text[:width - 3] + "..."


def _paren_depth(text: str) -> int:
    depth = deepest = 0
    for ch in text:
        if ch in "([{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in ")]}":
            depth -= 1
    return deepest


def _segment(source: str, node: ast.AST) -> str:
    return _clip(ast.get_source_segment(source, node) or type(node).__name__, 40)


def _validate(tree: ast.Expression, source: str, symbols: Mapping[str, sp.Symbol],
              field: str) -> None:
    """Refuse the first node (in reading order) outside the whitelist; builds nothing."""
    stack: list[ast.AST] = [tree.body]
    while stack:
        node = stack.pop()
        children: list[ast.AST] = []
        if isinstance(node, ast.BinOp) and isinstance(node.op, _BINARY):
            children = [node.left, node.right]
        elif isinstance(node, ast.UnaryOp) and isinstance(node.op, _UNARY):
            children = [node.operand]
        elif isinstance(node, ast.BinOp | ast.UnaryOp):
            op = _OPERATORS.get(type(node.op), type(node.op).__name__)
            raise ModelError(f"{field}: operator {op!r} is not allowed "
                             f"(in {_segment(source, node)!r}; allowed: + - * / ** ^)")
        elif isinstance(node, ast.Constant):
            value = node.value
            if isinstance(value, str | bytes):
                raise ModelError(f"{field}: string literal {_segment(source, node)} "
                                 "is not allowed")
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ModelError(f"{field}: constant {_segment(source, node)!r} is not "
                                 "allowed (numbers only)")
            if not math.isfinite(value):
                raise ModelError(f"{field}: number {_segment(source, node)!r} is not finite")
        elif isinstance(node, ast.Name):
            _check_name(node.id, symbols, field)
        elif isinstance(node, ast.Call):
            _check_call(node, source, symbols, field)
            children = list(node.args)
        else:
            kind = _DESCRIPTIONS.get(type(node), type(node).__name__)
            raise ModelError(f"{field}: {kind} {_segment(source, node)!r} is not allowed")
        stack.extend(reversed(children))


def _check_name(name: str, symbols: Mapping[str, sp.Symbol], field: str) -> None:
    if name in symbols or name in CONSTANTS:
        return
    if name in FUNCTIONS:
        raise ModelError(f"{field}: function {name!r} needs an argument: {name}(...)")
    declared = ", ".join(symbols) or "none"
    raise ModelError(f"{field}: unknown symbol {name!r} (declared: {declared})")


def _check_call(node: ast.Call, source: str, symbols: Mapping[str, sp.Symbol],
                field: str) -> None:
    if not isinstance(node.func, ast.Name):
        raise ModelError(f"{field}: call of {_segment(source, node.func)!r} is not allowed "
                         "(only functions called by name)")
    name = node.func.id
    if name not in FUNCTIONS:
        what = "a symbol, not a function" if name in symbols or name in CONSTANTS else (
            "not an allowed function")
        raise ModelError(f"{field}: {name!r} is {what} (allowed: {', '.join(FUNCTIONS)})")
    if node.keywords:
        keyword = node.keywords[0]
        shown = f"{keyword.arg}=" if keyword.arg else "**"
        raise ModelError(f"{field}: keyword argument {shown!r} in {name}(...) is not allowed")
    starred = [a for a in node.args if isinstance(a, ast.Starred)]
    if starred:
        raise ModelError(f"{field}: starred argument {_segment(source, starred[0])!r} "
                         "is not allowed")
    spec, count = FUNCTIONS[name], len(node.args)
    if count < spec.min_args or (spec.max_args is not None and count > spec.max_args):
        wanted = (f"{spec.min_args}" if spec.max_args == spec.min_args
                  else f"at least {spec.min_args}")
        raise ModelError(f"{field}: {name} takes {wanted} argument"
                         f"{'' if wanted == '1' else 's'} (got {count})")


def _chain(node: ast.AST, ops: tuple[type, ...]) -> list[tuple[type | None, ast.AST]]:
    """A left-leaning chain a op b op c ... as [(None, a), (op, b), (op, c), ...]."""
    items: list[tuple[type | None, ast.AST]] = []
    while isinstance(node, ast.BinOp) and isinstance(node.op, ops):
        items.append((type(node.op), node.right))
        node = node.left
    items.append((None, node))
    return items[::-1]


def _group(node: ast.AST) -> tuple[type, ...] | None:
    if isinstance(node, ast.BinOp):
        for ops in (_ADDITIVE, _MULTIPLICATIVE):
            if isinstance(node.op, ops):
                return ops
    return None


def _operands(node: ast.AST) -> list[ast.AST]:
    """The children one nesting level below ``node`` (a flat chain is one level)."""
    ops = _group(node)
    if ops is not None:
        return [operand for _, operand in _chain(node, ops)]
    if isinstance(node, ast.BinOp):
        return [node.left, node.right]
    if isinstance(node, ast.UnaryOp):
        return [node.operand]
    if isinstance(node, ast.Call):
        return list(node.args)
    return []


def _tree_depth(tree: ast.Expression) -> int:
    """Nesting depth of a validated tree (MAX_DEPTH + 1 if deeper), without recursion."""
    deepest = 0
    stack: list[tuple[ast.AST, int]] = [(tree.body, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        if deepest > MAX_DEPTH:
            return deepest
        stack.extend((child, depth + 1) for child in _operands(node))
    return deepest


class _Builder:
    """sympy from a validated tree (depth <= MAX_DEPTH, so recursion is bounded)."""

    def __init__(self, source: str, symbols: Mapping[str, sp.Symbol], field: str) -> None:
        self.source, self.symbols, self.field = source, symbols, field

    def build(self, node: ast.AST) -> sp.Expr:
        ops = _group(node)
        if ops is _ADDITIVE:
            terms = [self.build(x) if op is not ast.Sub else -self.build(x)
                     for op, x in _chain(node, ops)]
            return sp.Add(*terms)
        if ops is _MULTIPLICATIVE:
            factors = [self.build(x) if op is not ast.Div else sp.Pow(self.build(x), -1)
                       for op, x in _chain(node, ops)]
            return sp.Mul(*factors)
        if isinstance(node, ast.BinOp):  # a power, the one binary operator left
            return self.power(node, self.build(node.left), self.build(node.right))
        if isinstance(node, ast.UnaryOp):
            operand = self.build(node.operand)
            return -operand if isinstance(node.op, ast.USub) else operand
        if isinstance(node, ast.Constant):
            if isinstance(node.value, int):
                return sp.Integer(node.value)
            return sp.Rational(repr(node.value))  # the decimal as written: 0.01 is 1/100
        if isinstance(node, ast.Name):
            return CONSTANTS[node.id] if node.id in CONSTANTS else self.symbols[node.id]
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name)
            return FUNCTIONS[node.func.id].build(*(self.build(a) for a in node.args))
        raise AssertionError(f"unvalidated node {type(node).__name__}")  # pragma: no cover

    def power(self, node: ast.BinOp, base: sp.Expr, exp: sp.Expr) -> sp.Expr:
        """base**exp, refusing numeric exponents that are too large to be meant."""
        if exp.is_Number:
            too_big = bool(abs(exp) > MAX_EXPONENT)
            if base.is_Rational and base not in (0, 1, -1):
                bits = max(abs(base.p).bit_length(), base.q.bit_length())
                too_big = too_big or bool(bits * abs(exp) > MAX_NUMBER_BITS) or (
                    not exp.is_Integer and bits > 256)
            if too_big:
                raise ModelError(f"{self.field}: power {_segment(self.source, node)!r} is "
                                 f"too large (numeric exponents up to {MAX_EXPONENT}, "
                                 f"numbers up to {MAX_NUMBER_BITS} bits)")
        return sp.Pow(base, exp)


# ------------------------------------------------------------- strict-feedback form


def strict_feedback_form(
    rates: Sequence[sp.Expr], states: Sequence[sp.Symbol], u: sp.Symbol,
    field_names: Sequence[str],
) -> tuple[tuple[sp.Expr, ...], tuple[sp.Expr, ...]]:
    """(f, g) with ẋ_i = f_i(x_1..x_i) + g_i x_{i+1}, x_{n+1} = u (eq. 6's form).

    ``rates[i]`` is ẋ_{i+1}; ``field_names[i]`` names it in messages.  ẋ_i may depend
    on x_1..x_{i+1} only and must be affine in x_{i+1} with a nonzero coefficient g_i
    that depends on parameters only (symbols other than the states and u).  Affinity is
    read off the expression as written (:func:`_affine`), after expanding products and
    powers of sums if that gives at most :data:`MAX_EXPANDED_TERMS` terms; no
    simplification is attempted (sympy's simplify can run for minutes).
    """
    n = len(states)
    if not (len(rates) == n == len(field_names)) or n < 1:
        raise ValueError("need one rate and one field name per state")
    if len(set(states)) != n or u in states:
        raise ValueError("states and u must be distinct symbols")
    chain = (*states, u)
    f: list[sp.Expr] = []
    g: list[sp.Expr] = []
    for i, (rate, field) in enumerate(zip(rates, field_names, strict=True)):
        step, nxt = i + 1, chain[i + 1]
        allowed = chain[:i + 2]
        beyond = [s for s in chain if s in rate.free_symbols and s not in allowed]
        if beyond:
            shown = (f"{allowed[0]}..{allowed[-1]}" if step < n
                     else f"{allowed[0]}..{allowed[-2]}, {allowed[-1]}")
            raise ModelError(f"{field}: depends on {', '.join(map(str, beyond))} "
                             f"(strict-feedback form allows {shown})")
        design = f"the design needs ẋ{step} = f{step} + g{step}·{nxt}"
        split = _affine(rate, nxt)
        if split is None and _expanded_terms(rate, MAX_EXPANDED_TERMS) <= MAX_EXPANDED_TERMS:
            split = _affine(sp.expand(rate, power_base=False, power_exp=False, log=False), nxt)
        if split is None:
            raise ModelError(f"{field}: not affine in {nxt} ({design})")
        gain, rest = split
        if gain == 0:
            raise ModelError(f"{field}: does not depend on {nxt} ({design}, g{step} ≠ 0)")
        varying = [s for s in chain if s in gain.free_symbols]
        if varying:
            raise ModelError(f"{field}: g{step} = {_clip(str(gain))} depends on "
                             f"{', '.join(map(str, varying))}; state-dependent g_i is "
                             "not supported")
        f.append(rest)
        g.append(gain)
    return tuple(f), tuple(g)


def _affine(expr: sp.Expr, v: sp.Symbol) -> tuple[sp.Expr, sp.Expr] | None:
    """(c, r) with expr = c·v + r read off the expression tree (c, r free of v), or None.

    Purely structural, so it is exact and cheap: sums split term by term, a product
    may have one factor that contains v; v inside any other node (a power, a function)
    is not affine, even where an identity would make it so (then None: refused, never
    wrongly accepted; atan(tan(v)) has derivative 1 but is not v).
    """
    if v not in expr.free_symbols:
        return sp.S.Zero, expr
    if expr == v:
        return sp.S.One, sp.S.Zero
    if expr.is_Add:
        parts = [_affine(a, v) for a in expr.args]
        if any(p is None for p in parts):
            return None
        return (sp.Add(*(p[0] for p in parts if p)), sp.Add(*(p[1] for p in parts if p)))
    if expr.is_Mul:
        holding = [a for a in expr.args if v in a.free_symbols]
        part = _affine(holding[0], v) if len(holding) == 1 else None
        if part is None:
            return None
        others = sp.Mul(*(a for a in expr.args if v not in a.free_symbols))
        return part[0] * others, part[1] * others
    return None


def _expanded_terms(expr: sp.Expr, cap: int) -> int:
    """Terms sympy's expand of products and integer powers gives (> cap: cap + 1)."""
    if expr.is_Add:
        return min(cap + 1, sum(_expanded_terms(a, cap) for a in expr.args))
    if expr.is_Mul:
        count = 1
        for a in expr.args:
            count = min(cap + 1, count * _expanded_terms(a, cap))
        return count
    if expr.is_Pow and expr.exp.is_Integer:
        n, k = _expanded_terms(expr.base, cap), abs(int(expr.exp))
        count = min(cap + 1, math.comb(n + k - 1, n - 1)) if n <= cap else cap + 1
        return count if expr.exp > 0 or count > cap else 1
    # anything else (a function, a fractional power) is expanded inside
    return cap + 1 if any(_expanded_terms(a, cap) > cap for a in expr.args) else 1


# ---------------------------------------------------------------- nonzero proof


class _Undefined(Exception):
    """No finite enclosure over this box (a pole, or outside a function's domain)."""


@dataclass(frozen=True)
class _Iv:
    """A closed interval [lo, hi] with exact arb endpoints."""

    lo: flint.arb
    hi: flint.arb

    @staticmethod
    def of(*values: flint.arb) -> _Iv:
        """The hull of enclosures (balls), rounded outward to exact endpoints."""
        if not all(v.is_finite() for v in values):
            raise _Undefined
        return _Iv(min(v.lower() for v in values), max(v.upper() for v in values))

    def contains_zero(self) -> bool:
        return bool(self.lo <= 0 <= self.hi)

    def ball(self) -> flint.arb:
        """A ball containing the interval (for the non-monotone functions)."""
        mid = ((self.lo + self.hi) / 2).mid()
        return flint.arb(mid, max((self.hi - mid).upper(), (mid - self.lo).upper()))


def _iv_number(value: sp.Rational) -> _Iv:
    return _Iv.of(flint.arb(flint.fmpq(int(value.p), int(value.q))))


def _iv_mul(a: _Iv, b: _Iv) -> _Iv:
    return _Iv.of(a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi)


def _iv_inv(a: _Iv) -> _Iv:
    if a.contains_zero():
        raise _Undefined
    return _Iv.of(1 / a.lo, 1 / a.hi)


def _iv_pow_int(a: _Iv, k: int) -> _Iv:
    if k < 0:
        return _iv_inv(_iv_pow_int(a, -k))
    if k == 0:
        return _Iv(flint.arb(1), flint.arb(1))
    if k % 2:
        return _Iv.of(a.lo ** k, a.hi ** k)
    mags = (abs(a.lo), abs(a.hi))
    top = max(mags) ** k
    return _Iv(flint.arb(0), top.upper()) if a.contains_zero() else _Iv.of(
        min(mags) ** k, top)


def _monotone(a: _Iv, fn: Callable[[flint.arb], flint.arb]) -> _Iv:
    return _Iv.of(fn(a.lo), fn(a.hi))


def _positive(a: _Iv, strict: bool) -> None:
    if a.lo < 0 or (strict and a.lo <= 0):
        raise _Undefined


def _iv_pow(a: _Iv, exp: sp.Expr, box: Mapping[sp.Symbol, _Iv]) -> _Iv:
    if exp.is_Integer:
        return _iv_pow_int(a, int(exp))
    if exp.is_Rational:  # x**(p/q) is real for x >= 0 (sympy's principal root)
        e = flint.arb(flint.fmpq(int(exp.p), int(exp.q)))
        _positive(a, strict=exp < 0)
        zero = flint.arb(0)
        ends = [zero if v == 0 else v ** e for v in (a.lo, a.hi)]
        return _Iv.of(*ends)
    _positive(a, strict=True)  # b**e = exp(e log b)
    log_a = _monotone(a, lambda v: v.log())
    return _monotone(_iv_mul(_enclose(exp, box), log_a), lambda v: v.exp())


def _clamp(a: _Iv, bound: int) -> _Iv:
    return _Iv(max(a.lo, flint.arb(-bound)), min(a.hi, flint.arb(bound)))


def _iv_sign(a: _Iv) -> _Iv:
    def sign(v: flint.arb) -> flint.arb:
        return flint.arb(1 if v > 0 else -1 if v < 0 else 0)
    return _Iv(sign(a.lo), sign(a.hi))


def _iv_abs(a: _Iv) -> _Iv:
    if a.lo >= 0:
        return a
    if a.hi <= 0:
        return _Iv(-a.hi, -a.lo)
    return _Iv(flint.arb(0), max(-a.lo, a.hi))


_MONOTONE: dict[type, Callable[[flint.arb], flint.arb]] = {
    sp.exp: lambda v: v.exp(), sp.tanh: lambda v: v.tanh(), sp.atan: lambda v: v.atan(),
}
_BALL: dict[type, tuple[Callable[[flint.arb], flint.arb], int | None]] = {
    sp.sin: (lambda v: v.sin(), 1), sp.cos: (lambda v: v.cos(), 1), sp.tan: (
        lambda v: v.tan(), None),
}


def _enclose(expr: sp.Expr, box: Mapping[sp.Symbol, _Iv]) -> _Iv:
    """An interval containing every value of ``expr`` over ``box`` (or :class:`_Undefined`)."""
    if expr.is_Symbol:
        return box[expr]
    if expr.is_Rational:
        return _iv_number(expr)
    if expr.is_Float:
        return _iv_number(sp.Rational(expr))  # the float's exact binary value
    if expr == sp.pi:
        return _Iv.of(flint.arb.pi())
    if expr == sp.E:
        return _Iv.of(flint.arb.const_e())
    args = [_enclose(a, box) for a in expr.args] if not expr.is_Pow else []
    if expr.is_Add:
        lo, hi = args[0].lo, args[0].hi
        for a in args[1:]:
            lo, hi = (lo + a.lo).lower(), (hi + a.hi).upper()
        return _Iv.of(lo, hi)
    if expr.is_Mul:
        result = args[0]
        for a in args[1:]:
            result = _iv_mul(result, a)
        return result
    if expr.is_Pow:
        return _iv_pow(_enclose(expr.base, box), expr.exp, box)
    kind = type(expr)
    if kind in _MONOTONE:
        return _monotone(args[0], _MONOTONE[kind])
    if kind is sp.log:
        _positive(args[0], strict=True)
        return _monotone(args[0], lambda v: v.log())
    if kind in _BALL:
        fn, bound = _BALL[kind]
        result = _Iv.of(fn(args[0].ball()))
        return result if bound is None else _clamp(result, bound)
    if kind is sp.Abs:
        return _iv_abs(args[0])
    if kind is sp.sign:
        return _iv_sign(args[0])
    if kind in (sp.Min, sp.Max):
        pick = min if kind is sp.Min else max
        return _Iv(pick(a.lo for a in args), pick(a.hi for a in args))
    raise TypeError(f"cannot bound {kind.__name__}")


def _range(value: tuple[float, float], symbol: sp.Symbol, field: str) -> _Iv:
    try:
        lo, hi = (Fraction(v) for v in value)
    except (TypeError, ValueError, OverflowError):
        raise ModelError(f"{field}: range of {symbol} = {value!r} is not a pair of finite "
                         "numbers") from None
    if lo > hi:
        raise ModelError(f"{field}: range of {symbol} = {value!r} has lo > hi")
    lower = flint.arb(flint.fmpq(lo.numerator, lo.denominator)).lower()
    upper = flint.arb(flint.fmpq(hi.numerator, hi.denominator)).upper()
    return _Iv(lower, upper)


def _point(box: Mapping[sp.Symbol, _Iv]) -> dict[sp.Symbol, _Iv]:
    mids = {s: ((iv.lo + iv.hi) / 2).mid() for s, iv in box.items()}
    return {s: _Iv(m, m) for s, m in mids.items()}


def _where(point: Mapping[sp.Symbol, _Iv]) -> str:
    return "".join((" at ", ", ")[k > 0] + f"{s} = {float(iv.lo):.6g}"
                   for k, (s, iv) in enumerate(point.items()))


def _split(box: dict[sp.Symbol, _Iv]) -> tuple[dict[sp.Symbol, _Iv], ...]:
    """Two halves along the widest side (relative to its magnitude); () if none splits."""
    def width(iv: _Iv) -> float:
        w, scale = float(iv.hi - iv.lo), max(abs(float(iv.lo)), abs(float(iv.hi)))
        return w / scale if scale > 0 else w
    wide = sorted((s for s, iv in box.items() if iv.lo < iv.hi), key=lambda s: -width(box[s]))
    if not wide:
        return ()
    s = wide[0]
    iv = box[s]
    mid = ((iv.lo + iv.hi) / 2).mid()
    if not iv.lo < mid < iv.hi:
        return ()
    return {**box, s: _Iv(iv.lo, mid)}, {**box, s: _Iv(mid, iv.hi)}


def prove_nonzero(g: sp.Expr, ranges: Mapping[sp.Symbol, tuple[float, float]], field: str,
                  *, label: str = "g") -> int:
    """The sign (+1 or −1) of ``g`` over the box of parameter ``ranges``, proved.

    Interval arithmetic (exact endpoints, outward rounding) encloses g over the box; an
    enclosure that contains 0 is tightened by bisecting the box, at most
    :data:`MAX_BOXES` boxes.  Raises :class:`ModelError` (naming ``field`` and
    ``label``, e.g. ``g4``) when g depends on a symbol with no range, is shown to vanish
    or change sign (with witnesses), or cannot be proved nonzero.
    """
    shown = f"{label} = {_clip(str(g))}"
    params = [s for s in sorted(g.free_symbols, key=str) if isinstance(s, sp.Symbol)]
    missing = [str(s) for s in params if s not in ranges]
    if missing:
        raise ModelError(f"{field}: {shown} depends on {', '.join(missing)}, which has no "
                         "declared range")
    fail = f"{field}: {shown} may vanish or change sign over the declared ranges"
    with flint.ctx.workprec(PRECISION):
        queue = deque([{s: _range(ranges[s], s, field) for s in params}])
        seen: dict[int, str] = {}  # sign -> where it holds
        undefined = ""  # a point where no finite value was found, for the message
        boxes = 0
        while queue:
            box = queue.popleft()
            boxes += 1
            if boxes > MAX_BOXES:
                raise ModelError(f"{fail} (could not be proved nonzero in {MAX_BOXES} "
                                 f"boxes{undefined})")
            for probe in (box, _point(box)):
                try:
                    enc = _enclose(g, probe)
                except _Undefined:
                    if probe is not box and not undefined:
                        undefined = f"; not finite or not real{_where(probe)}"
                    continue
                except TypeError as err:
                    raise ModelError(f"{field}: {shown}: {err}") from None
                if enc.lo == 0 == enc.hi:
                    raise ModelError(f"{fail} (it is 0{_where(_point(box))})")
                if not enc.contains_zero():
                    sign = 1 if enc.lo > 0 else -1
                    seen.setdefault(sign, _where(_point(box)))
                    if -sign in seen:
                        raise ModelError(f"{fail} (positive{seen[1]}, negative{seen[-1]})")
                    if probe is box:
                        break
            else:
                halves = _split(box)
                if not halves:
                    raise ModelError(f"{fail} (could not be proved nonzero{undefined})")
                queue.extend(halves)
        return next(iter(seen))
