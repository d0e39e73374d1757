"""Derived parameters (derivation.prepared): the prepared spec is the same algebra."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import sympy as sp

from ehbfta.derivation.prepared import Prepared, prepare
from ehbfta.derivation.spec import build_spec


def _pairs(spec) -> list[tuple[str, sp.Expr]]:
    """Every expression the step evaluates, by name (coefficients a_1..b_4 folded in)."""
    out = [(f"plant dx{i}", e) for i, e in enumerate(spec.plant.rhs)]
    for name, s in spec.strategies.items():
        out += [(f"{name} {t}", e) for t, e in s.assignments]
        out += [(f"{name} d{q}/dt", e) for q, e in zip(s.states, s.rates, strict=True)]
    return out


def _worst(original, prepared: Prepared, rng: np.random.Generator) -> float:
    """max relative difference of the prepared expressions, with q = values(p) put back,
    from the original ones (coefficient assignments substituted), at random points."""
    coefficients = {}
    for s in original.strategies.values():
        for t, e in s.assignments:
            if e.free_symbols <= set(s.params) | coefficients.keys():
                coefficients[t] = e.xreplace(coefficients)
    back = dict(zip(prepared.controller.symbols, prepared.controller.values, strict=True)) | \
        dict(zip(prepared.plant.symbols, prepared.plant.values, strict=True))
    want = {k: e.xreplace(coefficients) for k, e in _pairs(original)}
    worst = 0.0
    for key, expr in _pairs(prepared.spec):
        a, b = expr.xreplace(back), want[key]
        symbols = sorted(a.free_symbols | b.free_symbols, key=str)
        fa, fb = (sp.lambdify(symbols, e, "math") for e in (a, b))
        for _ in range(20):
            point = [original.values.get(s.name, 0) * rng.uniform(0.5, 2)
                     if s.name in original.values else rng.uniform(-2, 2) for s in symbols]
            point = [rng.uniform(0.2, 0.8) if s.name == "r" else v
                     for s, v in zip(symbols, point, strict=True)]
            x, y = fa(*point), fb(*point)
            worst = max(worst, abs(x - y) / max(abs(y), 1e-300) if y != x else 0.0)
    return worst


def test_prepared_spec_is_the_same_algebra(deriv) -> None:
    spec = build_spec(deriv)
    prepared = prepare(spec)
    assert _worst(spec, prepared, np.random.default_rng(1)) <= 1e-12
    # nothing of p is left in the step: it reads q only
    params = set(spec.controller_params) | set(spec.plant.params)
    assert not any(e.free_symbols & params for _, e in _pairs(prepared.spec))
    # the coefficients a_1..b_4 moved into prepare: the step no longer assigns them
    assert len(prepared.spec.strategies["finite_time"].assignments) == \
        len(spec.strategies["finite_time"].assignments) - 7


def test_a_wrong_derived_value_is_caught(deriv) -> None:
    """The same comparison with one derived value's sign flipped (1/eps2 -> -1/eps2)."""
    spec = build_spec(deriv)
    prepared = prepare(spec)
    values = list(prepared.controller.values)
    values[[str(v) for v in values].index("1/eps2")] *= -1
    broken = replace(prepared, controller=replace(prepared.controller, values=tuple(values)))
    assert _worst(spec, broken, np.random.default_rng(1)) > 1e-3
