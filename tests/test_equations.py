"""The plant as equations: whitelisted parsing, strict-feedback form, proved-nonzero g_i.

Every test also feeds a broken input that must be refused with one line naming the field.
"""

from __future__ import annotations

import ast
import builtins
import os
import random

import pytest
import sympy as sp
from mpmath import iv

from ehbfta.derivation import equations
from ehbfta.derivation.equations import (
    MAX_DEPTH,
    MAX_LENGTH,
    parse_expression,
    prove_nonzero,
    strict_feedback_form,
)
from ehbfta.derivation.model import ModelError

X = sp.symbols("x1:5", real=True)
U = sp.Symbol("u", real=True)
PARAMS = {n: sp.Symbol(n, real=True) for n in "J_l J_m C_l C_m N0 h a b k1 k3 D p".split()}
SYMBOLS = {**{s.name: s for s in X}, "u": U, **PARAMS}
x1, x2, x3, x4 = X
J_l, J_m, C_l, C_m, N0, h, a, b, k1, k3, D, p = PARAMS.values()
FIELD = "equations.x2"
FIELDS = tuple(f"equations.x{i}" for i in range(1, 5))

TABLE_1 = {"J_l": 0.5, "J_m": 0.01, "C_l": 0.12, "C_m": 0.1, "N0": 5.0, "h": 0.2}
RANGES = {PARAMS[k]: (0.5 * v, 1.5 * v) for k, v in TABLE_1.items()}  # ±50% of Table 1

GEAR_TRAIN = ("x2", "(N0*(h*(x3 - N0*x1)) - C_l*x2)/J_l",  # eq. (1) with D[θ] = hθ, eq. (3)
              "x4", "(u - h*(x3 - N0*x1) - C_m*x4)/J_m")


def parse(text: str, field: str = FIELD) -> sp.Expr:
    return parse_expression(text, SYMBOLS, field)


def refusal(call, *args, **kwargs) -> str:
    """The one-line message of the ModelError ``call`` raises."""
    with pytest.raises(ModelError) as err:
        call(*args, **kwargs)
    message = str(err.value)
    assert "\n" not in message
    return message


def same(left: sp.Expr, right: sp.Expr) -> bool:
    return sp.simplify(left - right) == 0


# ------------------------------------------------------------------------- parsing

PARSED = {
    "(N0*D - C_l*x2)/J_l": (N0 * D - C_l * x2) / J_l,
    "k1*x1 + k3*x1**3": k1 * x1 + k3 * x1**3,
    "x1^3": x1**3,
    "2*x1^3": 2 * x1**3,  # ^ binds as a power, not as Python's xor
    "-x1^2": -(x1**2),
    "2^3^2": sp.Integer(512),  # right-associative, as **
    "sin(x1)": sp.sin(x1),
    "a*tanh(x2/0.01)": a * sp.tanh(100 * x2),  # decimals are exact: 0.01 is 1/100
    "0.1 + 0.2": sp.Rational(3, 10),
    "1e-3*x1": x1 / 1000,
    "abs(x1) + Abs(x2)": sp.Abs(x1) + sp.Abs(x2),
    "max(x1, 0) - Min(x2, x3, 1)": sp.Max(x1, 0) - sp.Min(x2, x3, 1),
    "sqrt(x1) + exp(-x2) + log(x3)": sp.sqrt(x1) + sp.exp(-x2) + sp.log(x3),
    "cos(x1)*tan(x2) + atan(x3) + sign(x4)": (sp.cos(x1) * sp.tan(x2) + sp.atan(x3)
                                              + sp.sign(x4)),
    "pi*x1": sp.pi * x1,
    "x1/x2/x3 - a - b - u": x1 / (x2 * x3) - a - b - U,
    "  x1 *\n  x2 ": x1 * x2,  # a multi-line TOML string
}


@pytest.mark.parametrize("text", PARSED)
def test_parses_engineer_syntax(text: str) -> None:
    assert parse(text) == PARSED[text]
    broken = text + " )"  # every one of them broken
    assert "does not parse" in refusal(parse, broken)


REFUSED = {
    "q*x1": "unknown symbol 'q' (declared: x1, x2, x3, x4, u, J_l",
    '__import__("os")': "'__import__' is not an allowed function (allowed: sin, cos",
    'eval("1")': "'eval' is not an allowed function",
    "getattr(x1, 'real')": "'getattr' is not an allowed function",
    "x1.__class__": "attribute access 'x1.__class__' is not allowed",
    "sin.__globals__": "attribute access 'sin.__globals__' is not allowed",
    "(lambda: 1)()": "call of 'lambda: 1' is not allowed",
    "lambda: x1": "lambda 'lambda: x1' is not allowed",
    "'os'": "string literal 'os' is not allowed",
    "b'x'": "string literal b'x' is not allowed",
    "x1[0]": "subscript 'x1[0]' is not allowed",
    "log(x1, base=2)": "keyword argument 'base=' in log(...) is not allowed",
    "sin(*x1)": "starred argument '*x1' is not allowed",
    "x1 if x2 else 0": "conditional 'x1 if x2 else 0' is not allowed",
    "x1 < x2": "comparison 'x1 < x2' is not allowed",
    "x1 and x2": "boolean operator 'x1 and x2' is not allowed",
    "[x1]": "list '[x1]' is not allowed",
    "[c for c in x1]": "comprehension '[c for c in x1]' is not allowed",
    "(x1 := 2)": "assignment expression 'x1 := 2' is not allowed",
    "f'{x1}'": "f-string \"f'{x1}'\" is not allowed",
    "x1 // 2": "operator '//' is not allowed",
    "x1 % 2": "operator '%' is not allowed",
    "~x1": "operator '~' is not allowed",
    "True": "constant 'True' is not allowed (numbers only)",
    "1j*x1": "constant '1j' is not allowed (numbers only)",
    "sin(x1, x2)": "sin takes 1 argument (got 2)",
    "Max(x1)": "Max takes at least 2 arguments (got 1)",
    "sin + 1": "function 'sin' needs an argument: sin(...)",
    "x1(2)": "'x1' is a symbol, not a function",
    "": "empty expression",
    " \n ": "empty expression",
    "x1 +": "'x1 +' does not parse",
    "x1 x2": "'x1 x2' does not parse",
    "import os": "'import os' does not parse",
    "x1 = 2": "'x1 = 2' does not parse",
    "x1; x2": "'x1; x2' does not parse",
    "1/(x1 - x1)": "'1/(x1 - x1)' is not finite",
    "log(0)": "'log(0)' is not finite",
    "sqrt(-1)*x1": "'sqrt(-1)*x1' is not real",
    "1e999": "number '1e999' is not finite",
    "10**10**10": "power '10**10**10' is too large",
    "x1^1001": "power 'x1**1001' is too large",
}


@pytest.mark.parametrize("text", REFUSED)
def test_refuses_naming_field_and_token(text: str) -> None:
    message = refusal(parse, text)
    assert message.startswith(f"{FIELD}: ") and REFUSED[text] in message, message


def test_unknown_symbol_message() -> None:
    symbols = {"x1": x1, "x2": x2, "a": a}
    assert refusal(parse_expression, "a*q + x1", symbols, "equations.x2") == (
        "equations.x2: unknown symbol 'q' (declared: x1, x2, a)")
    assert parse_expression("a*x2 + x1", symbols, "equations.x2") == a * x2 + x1


def test_not_text_and_reserved_names() -> None:
    assert "expected an expression as text, got int" in refusal(parse, 0)
    assert parse_expression("2*pi", {"x1": x1}, FIELD) == 2 * sp.pi
    message = refusal(parse_expression, "x1", {"x1": x1, "sin": a}, FIELD)
    assert "declared symbol 'sin' is reserved" in message


PAYLOADS = ('__import__("os").system("touch {marker}")',
            "__import__('os')",
            'eval("__import__(\'os\').system(\'touch {marker}\')")',
            'exec("open(\'{marker}\', \'w\')")',
            "x1.__class__.__mro__[1].__subclasses__()",
            '(lambda: __import__("os").system("touch {marker}"))()',
            "open('{marker}', 'w')",
            'sin(__import__("os").system("touch {marker}"))',
            "x1 + __builtins__")


@pytest.mark.parametrize("payload", PAYLOADS)
def test_code_in_an_expression_is_never_run(payload: str, tmp_path, monkeypatch) -> None:
    """The whitelist is checked on the syntax tree before anything runs: no import, no
    os.system, no eval/exec, no code object compiled, no text handed to sympy's parser."""
    marker = tmp_path / "pwned"
    text = payload.format(marker=marker)
    parse("sin(x1) + x2^2/3")  # warm up: sympy's lazy imports happen before the guards
    calls: list[str] = []
    real_import, real_compile = builtins.__import__, builtins.compile

    def guarded_import(name, *args, **kwargs):
        if name == "os" or name.startswith("os."):
            calls.append(f"import {name}")
        return real_import(name, *args, **kwargs)

    def guarded_compile(source, filename, mode, flags=0, *args, **kwargs):
        if not flags & ast.PyCF_ONLY_AST:
            calls.append(f"compile {mode}")
        return real_compile(source, filename, mode, flags, *args, **kwargs)

    def refuse(name):
        return lambda *args, **kwargs: calls.append(name)

    monkeypatch.setattr(builtins, "__import__", guarded_import)
    monkeypatch.setattr(builtins, "compile", guarded_compile)
    for name in ("eval", "exec", "open"):
        monkeypatch.setattr(builtins, name, refuse(name))
    monkeypatch.setattr(os, "system", refuse("os.system"))
    monkeypatch.setattr("sympy.parsing.sympy_parser.parse_expr", refuse("parse_expr"))
    message = refusal(parse, text)
    monkeypatch.undo()
    assert message.startswith(f"{FIELD}: ")
    assert calls == [] and not marker.exists()


def test_nesting_and_length_limits() -> None:
    deep = "(" * MAX_DEPTH + "x1" + ")" * MAX_DEPTH
    assert parse(deep) == x1
    assert refusal(parse, "(" + deep + ")") == f"{FIELD}: nested more than 50 deep"
    assert refusal(parse, "-" * 60 + "x1") == f"{FIELD}: nested more than 50 deep"
    assert refusal(parse, "-" * 998 + "x1") == f"{FIELD}: nested more than 50 deep"
    calls = "-sin(" * 30 + "x1" + ")" * 30  # 30 parentheses deep, 61 levels of the tree
    assert refusal(parse, calls) == f"{FIELD}: nested more than 50 deep"
    assert parse("-sin(" * 20 + "x1" + ")" * 20).has(sp.sin)
    assert "power '2**2**2**2**2' is too large" in refusal(parse, "x1" + "^2" * 30)
    flat = "+".join(["x1"] * 300)  # a long sum is one level, not 300
    assert parse(flat) == 300 * x1 and parse("*".join(["x1"] * 300)) == x1**300
    longest = "x2" + " " * (MAX_LENGTH - 2)
    assert len(longest) == MAX_LENGTH and parse(longest) == x2
    assert refusal(parse, "x1" + " " * MAX_LENGTH) == (
        f"{FIELD}: expression is 1002 characters long (at most 1000)")


# ------------------------------------------------------------- strict-feedback form


def gear_train(texts: tuple[str, ...] = GEAR_TRAIN) -> tuple[tuple, tuple]:
    rates = [parse(t, f) for t, f in zip(texts, FIELDS, strict=True)]
    return strict_feedback_form(rates, X, U, FIELDS)


def test_gear_train_as_equations() -> None:
    f, g = gear_train()
    # Independent re-derivation of eq. (6) by hand: θ = x3 − N0 x1, D = hθ; f_i is ẋ_i
    # without its g_i x_{i+1} term (x3 in ẋ2, u in ẋ4).
    theta = x3 - N0 * x1
    expected_f = (0, (N0 * h * (theta - x3) - C_l * x2) / J_l, 0,
                  (-h * theta - C_m * x4) / J_m)
    expected_g = (1, N0 * h / J_l, 1, 1 / J_m)
    assert all(same(a_, b_) for a_, b_ in zip(f, expected_f, strict=True)), f
    assert all(same(a_, b_) for a_, b_ in zip(g, expected_g, strict=True)), g
    signs = [prove_nonzero(gi, RANGES, fi, label=f"g{i}")
             for i, (gi, fi) in enumerate(zip(g, FIELDS, strict=True), start=1)]
    assert signs == [1, 1, 1, 1]
    broken = {**RANGES, J_m: (-0.01, 0.01)}  # an inertia range through zero
    message = refusal(prove_nonzero, g[3], broken, "equations.x4", label="g4")
    assert message.startswith("equations.x4: g4 = 1/J_m may vanish or change sign over the "
                              "declared ranges"), message


def test_gear_train_matches_the_plant_module() -> None:
    """The equations, typed here, give the same f, g as the gear train's derivation (its
    coefficient naming included)."""
    from ehbfta.derivation import plant

    from .helpers import gear_plant

    symbols = {s.name: s for s in (*plant.X, plant.U, plant.J_l, plant.J_m, plant.C_l,
                                   plant.C_m, plant.N0, plant.h)}
    rates = [parse_expression(t, symbols, fi) for t, fi in zip(GEAR_TRAIN, FIELDS, strict=True)]
    f, g = strict_feedback_form(rates, plant.X, plant.U, FIELDS)
    built = gear_plant()
    coefficients = {sp.Symbol(k, real=True): v for k, v in built.coefficients.items()}
    for mine, theirs in zip((*f, *g), (*built.system.f, *built.system.g), strict=True):
        assert same(mine, sp.sympify(theirs).subs(coefficients))
    broken = list(rates)
    broken[1] = parse_expression("(N0*h*(x3 - N0*x1) - C_l*x4)/J_l", symbols, FIELDS[1])
    assert refusal(strict_feedback_form, broken, plant.X, plant.U, FIELDS) == (
        "equations.x2: depends on x4 (strict-feedback form allows x1..x3)")


def test_pendulum() -> None:
    rates = [parse("x2", "equations.x1"), parse("-a*sin(x1) + b*u")]
    fields = ("equations.x1", "equations.x2")
    f, g = strict_feedback_form(rates, (x1, x2), U, fields)
    assert f == (0, -a * sp.sin(x1)) and g == (1, b)
    assert prove_nonzero(g[1], {b: (0.5, 2.0)}, FIELD, label="g2") == 1
    assert prove_nonzero(g[1], {b: (-2.0, -0.5)}, FIELD, label="g2") == -1
    assert refusal(prove_nonzero, g[1], {b: (-1.0, 1.0)}, FIELD, label="g2") == (
        "equations.x2: g2 = b may vanish or change sign over the declared ranges "
        "(it is 0 at b = 0)")


def test_order_8_chain_with_nonlinear_f() -> None:
    xs = sp.symbols("x1:9", real=True)
    ps = sp.symbols("p1:9", real=True)
    symbols = {s.name: s for s in (*xs, U, *ps)}
    fields = tuple(f"equations.x{i}" for i in range(1, 9))
    texts = [f"p{i}*sin(x{i})*x1 - x{i}^3 + (1 + p{i}^2)*x{i + 1}" for i in range(1, 8)]
    texts.append("tanh(x8) - exp(-x1^2)*x2*x8 + (p8 - 3)*u")
    rates = [parse_expression(t, symbols, fi) for t, fi in zip(texts, fields, strict=True)]
    f, g = strict_feedback_form(rates, xs, U, fields)
    for i in range(7):
        assert same(f[i], ps[i] * sp.sin(xs[i]) * xs[0] - xs[i] ** 3)
        assert same(g[i], 1 + ps[i] ** 2)
    assert same(f[7], sp.tanh(xs[7]) - sp.exp(-xs[0] ** 2) * xs[1] * xs[7])
    assert same(g[7], ps[7] - 3)
    ranges = {s: (-1.0, 1.0) for s in ps[:7]} | {ps[7]: (0.0, 1.0)}
    signs = [prove_nonzero(gi, ranges, fi) for gi, fi in zip(g, fields, strict=True)]
    assert signs == [1] * 7 + [-1]
    rates[4] = parse_expression("x5 + x6 + x7", symbols, fields[4])
    assert refusal(strict_feedback_form, rates, xs, U, fields) == (
        "equations.x5: depends on x7 (strict-feedback form allows x1..x6)")


NOT_STRICT_FEEDBACK = {  # (index, text): message
    (1, "(N0*h*(x3 - N0*x1) - C_l*x4)/J_l"):
        "equations.x2: depends on x4 (strict-feedback form allows x1..x3)",
    (1, "x1 + u"): "equations.x2: depends on u (strict-feedback form allows x1..x3)",
    (1, "x3**2"): "equations.x2: not affine in x3 (the design needs ẋ2 = f2 + g2·x3)",
    (1, "sin(x3)"): "equations.x2: not affine in x3 (the design needs ẋ2 = f2 + g2·x3)",
    (1, "atan(tan(x3))"):  # derivative 1, but a sawtooth, not x3
        "equations.x2: not affine in x3 (the design needs ẋ2 = f2 + g2·x3)",
    (1, "abs(x3)"): "equations.x2: not affine in x3 (the design needs ẋ2 = f2 + g2·x3)",
    (1, "x1*x3 + x2"):
        "equations.x2: g2 = x1 depends on x1; state-dependent g_i is not supported",
    (1, "(x3 + x1)^2 - x3^2"):
        "equations.x2: g2 = 2*x1 depends on x1; state-dependent g_i is not supported",
    (1, "x1 - C_l*x2"):
        "equations.x2: does not depend on x3 (the design needs ẋ2 = f2 + g2·x3, g2 ≠ 0)",
    (3, "u^2/J_m"): "equations.x4: not affine in u (the design needs ẋ4 = f4 + g4·u)",
    (3, "x4*u"):
        "equations.x4: g4 = x4 depends on x4; state-dependent g_i is not supported",
}


@pytest.mark.parametrize("case", NOT_STRICT_FEEDBACK)
def test_not_strict_feedback(case: tuple[int, str]) -> None:
    index, text = case
    texts = list(GEAR_TRAIN)
    texts[index] = text
    assert refusal(gear_train, tuple(texts)) == NOT_STRICT_FEEDBACK[case]


def test_affine_after_expanding() -> None:
    """Affinity is exact, not syntactic: products that cancel are expanded first."""
    texts = ("x2", "x3*(x3 + 1) - x3^2 + x1", "x4", "(u + h)^2 - u^2")
    f, g = gear_train(texts)
    assert (f[1], g[1]) == (x1, 1) and (f[3], g[3]) == (h**2, 2 * h)
    assert "not affine in u" in refusal(gear_train, (*texts[:3], "(u + h)^3 - u^2"))


# ---------------------------------------------------------------- nonzero proof


def test_interval_proof_is_not_sampling() -> None:
    dip = (p - 1) ** 2 - sp.Rational(1, 10**12)  # negative only for |p − 1| < 1e-6
    rng = random.Random(0)
    samples = [rng.uniform(0.5, 2.0) for _ in range(10_000)]
    assert all((s - 1) ** 2 - 1e-12 > 0 for s in samples)  # sampling would pass it
    assert float(dip.subs(p, samples[0])) > 0 and float(dip.subs(p, 1)) < 0
    message = refusal(prove_nonzero, dip, {p: (0.5, 2.0)}, FIELD, label="g2")
    assert message.startswith(f"{FIELD}: g2 = (p - 1)**2 - 1/1000000000000 may vanish or "
                              "change sign over the declared ranges (positive at")
    assert "may vanish or change sign" in refusal(prove_nonzero, p - 1, {p: (0.5, 2.0)}, FIELD)
    assert prove_nonzero(p**2 + sp.Rational(1, 1000), {p: (-1.0, 1.0)}, FIELD) == 1


def test_bisection_tightens_an_enclosure_that_contains_zero() -> None:
    g = p**2 - p + 1  # min 3/4 at p = 1/2, but naive intervals give [0, 1] − [0, 1] + 1
    naive = iv.mpf([0, 1]) ** 2 - iv.mpf([0, 1]) + 1
    assert naive.a <= 0  # the first enclosure does not decide the sign
    assert prove_nonzero(g, {p: (0.0, 1.0)}, FIELD) == 1
    assert prove_nonzero(-g, {p: (0.0, 1.0)}, FIELD) == -1
    assert "may vanish" in refusal(prove_nonzero, g - sp.Rational(3, 4), {p: (0.0, 1.0)}, FIELD)


def test_gain_without_a_range_or_of_unknown_sign() -> None:
    assert refusal(prove_nonzero, b, {}, FIELD, label="g2") == (
        "equations.x2: g2 = b depends on b, which has no declared range")
    assert refusal(prove_nonzero, a * b, {a: (1.0, 2.0)}, FIELD, label="g2") == (
        "equations.x2: g2 = a*b depends on b, which has no declared range")
    assert "(positive at" in refusal(prove_nonzero, a - b, {a: (1.0, 2.0), b: (1.5, 3.0)},
                                     FIELD)
    assert prove_nonzero(a - b, {a: (1.0, 2.0), b: (2.5, 3.0)}, FIELD) == -1


PROVED = {  # g, range of p: sign (None: refused)
    (sp.exp(p) - 1, (0.1, 1.0)): 1,
    (sp.tanh(p), (-1.0, -0.1)): -1,
    (sp.atan(p) + sp.Rational(1, 2), (-0.4, 3.0)): 1,
    (sp.cos(p), (0.0, 1.5)): 1,
    (sp.cos(p), (0.0, 2.0)): None,
    (sp.sin(p) + sp.Rational(1, 100), (0.0, 3.0)): 1,
    (sp.tan(p), (1.0, 2.0)): None,  # a pole at π/2
    (sp.log(p), (0.5, 1.5)): None,
    (sp.log(p), (-1.0, 0.5)): None,  # undefined for p <= 0
    (sp.sqrt(p) - 1, (0.0, 4.0)): None,
    (p**p, (0.1, 2.0)): 1,
    (1 / p, (0.5, 1.0)): 1,
    (1 / (p - 1), (0.0, 2.0)): None,
    (sp.Abs(p) + sp.Rational(1, 10), (-1.0, 1.0)): 1,
    (sp.Max(p, 1) - sp.Min(p, 0), (-1.0, 1.0)): 1,
    (sp.sign(p), (0.1, 1.0)): 1,
    (sp.sin(p) ** 2 + sp.cos(p) ** 2 - 1, (0.0, 1.0)): None,  # 0, not provably nonzero
    (sp.Integer(3), (0.0, 1.0)): 1,
    (sp.Integer(0), (0.0, 1.0)): None,
}


@pytest.mark.parametrize("case", PROVED, ids=lambda c: f"{c[0]} on {c[1]}")
def test_transcendental_gains(case: tuple[sp.Expr, tuple[float, float]]) -> None:
    g, bounds = case
    if PROVED[case] is None:
        assert "may vanish or change sign" in refusal(prove_nonzero, g, {p: bounds}, FIELD)
    else:
        assert prove_nonzero(g, {p: bounds}, FIELD) == PROVED[case]


@pytest.mark.parametrize("bounds", [(2.0, 1.0), (float("inf"), 1.0), (1.0,), "ab"])
def test_bad_ranges(bounds) -> None:
    message = refusal(prove_nonzero, p + 3, {p: bounds}, FIELD)
    assert message.startswith(f"{FIELD}: range of p = ")
    assert prove_nonzero(p + 3, {p: (1, 2)}, FIELD) == 1


def test_the_box_budget_is_bounded(monkeypatch) -> None:
    monkeypatch.setattr(equations, "MAX_BOXES", 50)
    g = sp.sin(p) ** 2 + sp.cos(p) ** 2 - 1  # identically 0: never decided by intervals
    assert "could not be proved nonzero in 50 boxes" in refusal(prove_nonzero, g,
                                                                {p: (0.0, 1.0)}, FIELD)
