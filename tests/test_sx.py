"""sympy -> casadi conversion against sympy's own (mpmath, 40-digit) evaluation."""

from __future__ import annotations

import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy as sp

from ehbfta.codegen.sx import Ready, UnsupportedNode, dyadic_power, tanh_by_exp, to_sx
from ehbfta.derivation.spec import build_spec

N_RANDOM, N_SWITCHING = 250, 250


def _expressions(spec) -> dict[str, sp.Expr]:
    exprs = {f"plant dx{i}": e for i, e in enumerate(spec.plant.rhs, start=1)}
    for name, s in spec.strategies.items():
        exprs |= {f"{name} {t}": e for t, e in s.assignments}
        exprs |= {f"{name} d{q}/dt": e for q, e in zip(s.states, s.rates, strict=True)}
    return exprs


def _points(symbols: list[sp.Symbol], spec, rng: np.random.Generator) -> list[dict]:
    """Random points, and points exactly on χ_i = 0, ξ_i = 0, θ = 0, θ = α."""
    def base() -> dict:
        point = {}
        for s in symbols:
            if s.name in spec.values and s.name != "r":
                point[s] = spec.values[s.name] * rng.uniform(0.5, 2.0)
            elif s.name == "r":
                point[s] = rng.uniform(0.1, 0.9)
            else:
                point[s] = rng.uniform(-2, 2)
        return point

    points = [base() for _ in range(N_RANDOM)]
    by_name = {s.name: s for s in symbols}
    gap = by_name.get("alpha") or by_name.get("alpha_r")
    for j in range(N_SWITCHING):
        p = base()
        dyadic = lambda: rng.integers(-128, 128) / 64  # noqa: E731 - exact in binary
        for i in range(1, 5):
            xi, x = by_name.get(f"xi{i}"), by_name.get(f"x{i}")
            ref = by_name.get("y_r" if i == 1 else f"abar{i}")
            if xi is not None:
                p[xi] = 0.0 if j % 3 == 0 else dyadic()  # ξ_i = 0 exactly
                if x is not None and ref is not None and j % 2:
                    p[ref] = dyadic()
                    p[x] = p[ref] + p[xi]  # χ_i = 0 exactly
        if {"x1", "x3", "N0"} <= set(by_name):
            p[by_name["N0"]], p[by_name["x1"]] = 5.0, dyadic()
            offset = 0.0
            if gap is not None:
                p[gap] = 0.25
                offset = 0.25 * (j % 2)
            p[by_name["x3"]] = 5.0 * p[by_name["x1"]] + offset  # θ = 0 or θ = α exactly
        points.append(p)
    return points


def magnitude(expr: sp.Basic) -> sp.Basic:
    """expr with every sum replaced by the sum of its terms' magnitudes.

    Evaluated, it bounds what floating-point rounding is relative to: a sum of
    large terms that cancels cannot be computed to 1e-12 of its (small) result
    by any double-precision code, only to 1e-12 of its terms.
    """
    if isinstance(expr, sp.Add):
        return sp.Add(*[sp.Abs(magnitude(a)) for a in expr.args])
    if isinstance(expr, sp.Piecewise):
        return sp.Piecewise(*[(magnitude(p.expr), p.cond) for p in expr.args])
    if expr.is_Atom or (isinstance(expr, sp.Pow) and not expr.exp.is_Integer):
        return expr if expr.is_Atom else sp.Pow(magnitude(expr.base), expr.exp)
    return expr.func(*[magnitude(a) for a in expr.args])


def _check(expr: sp.Expr, spec, rng) -> tuple[float, int]:
    """Worst |casadi - exact| / max(|exact|, magnitude) over the test points."""
    symbols = sorted(expr.free_symbols, key=lambda s: s.name)
    vec = ca.SX.sym("v", len(symbols))
    f = ca.Function("f", [vec], [to_sx(expr, {s: vec[i] for i, s in enumerate(symbols)})])
    ref = sp.lambdify(symbols, expr, modules="mpmath")
    scale = sp.lambdify(symbols, magnitude(expr), modules="mpmath")
    worst = 0.0
    points = _points(symbols, spec, rng)
    with mpmath.workdps(40):
        for p in points:
            values = [p[s] for s in symbols]
            exact = [mpmath.mpf(v) for v in values]
            got, want = float(f(values)), ref(*exact)
            size = max(abs(want), abs(scale(*exact)))
            err = abs(mpmath.mpf(got) - want)
            worst = max(worst, float(err / size) if size != 0 else float(err))
    return worst, len(points)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["unilateral", "asymmetric"])
def test_converter_matches_sympy(model: str, paper_model, request) -> None:
    from ehbfta.derivation.derive import derive
    deriv = request.getfixturevalue("deriv") if model == "unilateral" else \
        derive(_asymmetric(paper_model))
    spec = build_spec(deriv)
    rng = np.random.default_rng(1)
    for name, expr in _expressions(spec).items():
        worst, count = _check(expr, spec, rng)
        assert count == N_RANDOM + N_SWITCHING
        assert worst <= 1e-12, f"{name}: relative error {worst:.2e}"


def _asymmetric(model):
    """The asymmetric backlash with r a runtime parameter (the preset fixes r = 1/2), so
    the symbolic exponent is converted too."""
    import dataclasses

    from .helpers import asymmetric
    return dataclasses.replace(asymmetric(model, 0.02, 0.05),
                               gains=dataclasses.replace(model.gains, r=0.6))


def test_every_node_kind() -> None:
    x, y = sp.symbols("x y", real=True)
    expr = sp.Piecewise((sp.Max(x, y) - sp.Min(x, 2), sp.And(x > 0, y <= 1)),
                        (sp.Abs(x) ** sp.Rational(1, 3) * sp.sign(y), sp.Or(sp.Eq(x, 1), y < -1)),
                        (sp.tanh(x) ** 2 / y + sp.sqrt(sp.Abs(y)), sp.Ne(x, 3)), (x, True))
    vec = ca.SX.sym("v", 2)
    f = ca.Function("f", [vec], [to_sx(expr, {x: vec[0], y: vec[1]})])
    ref = sp.lambdify((x, y), expr, modules="mpmath")
    for xv, yv in [(0.5, 0.5), (1.0, 3.0), (-0.3, -2.0), (2.0, 2.0), (3.0, 0.7)]:
        assert float(f([xv, yv])) == pytest.approx(float(ref(xv, yv)), rel=1e-14)


def test_unsupported_node_is_named() -> None:
    x = sp.Symbol("x")
    with pytest.raises(UnsupportedNode, match="besselj"):
        to_sx(sp.besselj(0, x), {x: ca.SX.sym("x")})
    with pytest.raises(UnsupportedNode, match="free symbol y"):
        to_sx(x + sp.Symbol("y"), {x: ca.SX.sym("x")})


def test_the_check_can_fail(deriv) -> None:
    """A converter with tanh replaced by sin is caught by the same comparison."""
    from ehbfta.codegen import sx
    spec = build_spec(deriv)
    law = dict(spec.strategies["finite_time"].assignments)[sp.Symbol("alpha3", real=True)]
    original = sx._FUNCTIONS[sp.tanh]
    sx._FUNCTIONS[sp.tanh] = ca.sin
    try:
        worst, _ = _check(law, spec, np.random.default_rng(2))
    finally:
        sx._FUNCTIONS[sp.tanh] = original
    assert worst > 1e-6


def _evaluate(form, x: np.ndarray) -> np.ndarray:
    """A scalar SX form evaluated elementwise in double, as the generated C computes it."""
    s = ca.SX.sym("x")
    return np.array(ca.Function("f", [s], [form(s)]).map(x.size)(x)).ravel()


def _tanh_points() -> np.ndarray:
    rng = np.random.default_rng(5)
    tiny = 10.0 ** rng.uniform(-300, 0, 20_000) * rng.choice([-1, 1], 20_000)
    return np.concatenate([rng.uniform(-1, 1, 100_000), rng.uniform(-30, 30, 100_000), tiny,
                           [0.0, 19.0, -19.0, 400.0, -400.0, 1e308, -1e308]])


def test_tanh_by_exp_is_within_its_stated_bound() -> None:
    """|tanh_by_exp(x) − tanh x| <= 1e-15 (the bound its docstring and (31) carry), 0 at 0,
    ±1 past exp's overflow, NaN for NaN; tanh from mpmath at 30 digits where it is worst."""
    x = _tanh_points()
    got = _evaluate(tanh_by_exp, x)
    err = np.abs(got - np.tanh(x))
    worst = np.argsort(-err)[:50]
    with mpmath.workdps(30):
        exact = np.array([float(mpmath.tanh(mpmath.mpf(float(v)))) for v in x[worst]])
    assert np.abs(got[worst] - exact).max() <= 1e-15
    assert got[x == 0.0].tolist() == [0.0] and got[x == 400.0].tolist() == [1.0]
    assert got[x == -1e308].tolist() == [-1.0]
    assert np.isnan(_evaluate(tanh_by_exp, np.array([np.nan]))).all()


def test_the_tanh_bound_can_fail() -> None:
    """A wrong formula (the factor 2 in the exponent dropped) breaks the bound."""
    x = _tanh_points()
    wrong = _evaluate(lambda s: 1 - 2 / (ca.exp(s) + 1), x)
    assert np.abs(wrong - np.tanh(x)).max() > 1e-3


def test_power_by_exp_log() -> None:
    """b^r through to_sx: relative error <= 2e-13 against libm's pow over b in [1e-300, 1e300],
    exactly 0 at b = 0 (r > 0), NaN for b < 0; a wrong exponent is caught."""
    b, r = sp.symbols("b r", real=True)
    rng = np.random.default_rng(6)
    base = 10.0 ** rng.uniform(-300, 300, 50_000)
    def power(exponent: float):
        return lambda s: to_sx(b ** r, {b: s, r: ca.SX(exponent)})

    for exponent in (0.6004, 0.1, 0.95):
        got = _evaluate(power(exponent), base)
        assert np.abs(got / base ** exponent - 1).max() <= 2e-13
        zero_and_negative = _evaluate(power(exponent), np.array([0.0, -1.0]))
        assert zero_and_negative[0] == 0.0 and np.isnan(zero_and_negative[1])
    wrong = _evaluate(power(0.6004 * (1 + 1e-12)), base)
    assert np.abs(wrong / base ** 0.6004 - 1).max() > 2e-13


DYADIC_EXPONENTS = [(1, 2), (3, 4), (5, 8), (15, 16), (3, 2), (7, 4)]


def test_dyadic_power_by_square_roots() -> None:
    """b^(p/q), q = 2^m, by m square roots: within (m + 1) ulp of mpmath's over
    b in [1e-150, 1e150], no exp or log in it, 0 at 0, NaN for b < 0."""
    b = sp.Symbol("b", real=True)
    rng = np.random.default_rng(7)
    base = 10.0 ** rng.uniform(-150, 150, 2_000)  # b^(7/4) stays in range
    for p, q in DYADIC_EXPONENTS:
        s = ca.SX.sym("b")
        form = to_sx(b ** sp.Rational(p, q), {b: s})
        assert "sqrt" in str(form) and "exp" not in str(form) and "log" not in str(form)
        got = _evaluate(lambda x, p=p, q=q: to_sx(b ** sp.Rational(p, q), {b: x}), base)
        with mpmath.workdps(30):
            exact = np.array([float(mpmath.mpf(float(v)) ** (mpmath.mpf(p) / q)) for v in base])
        ulps = (q.bit_length()) * np.finfo(float).eps
        assert np.abs(got / exact - 1).max() <= ulps, (p, q)
        edge = _evaluate(lambda x, p=p, q=q: to_sx(b ** sp.Rational(p, q), {b: x}),
                         np.array([0.0, -1.0]))
        assert edge[0] == 0.0 and np.isnan(edge[1])


def test_the_dyadic_power_check_can_fail() -> None:
    """One root too many (b^(5/16) for b^(5/8)) is caught by the same tolerance."""
    base = 10.0 ** np.random.default_rng(8).uniform(-3, 3, 200)
    got = _evaluate(lambda x: dyadic_power(x, 5, 16), base)
    assert np.abs(got / base ** 0.625 - 1).max() > 1e-3


def test_sums_are_associated_earliest_ready_first() -> None:
    """With ready times, the term that arrives last is added last: in a + b + c + d with a
    ready at 100 (sympy's order puts it first), the sum is ready at 104, where the
    left-to-right order ((a + b) + c) + d waits on a and then adds twice more (112); the
    value is unchanged."""
    a, b, c, d = sp.symbols("a b c d", real=True)
    ready = Ready({a: 100.0})
    assert (a + b + c + d).args[0] == a
    assert ready(a + b + c + d) == 104.0
    assert ready(sp.Add(sp.exp(a), b, c, d)) == 144.0
    x = ca.SX.sym("x", 4)
    env = dict(zip((a, b, c, d), (x[0], x[1], x[2], x[3]), strict=True))
    form = to_sx(a + b + c + d, env, ready=ready)
    plain = to_sx(a + b + c + d, env)
    assert str(plain).startswith("(((x_0") and str(form).endswith("x_0)")
    assert float(ca.Function("f", [x], [form])([1, 2, 3, 4])) == 10
