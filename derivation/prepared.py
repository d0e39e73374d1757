"""Derived parameters: every parameter-only subexpression, computed once per parameter set.

The closed loop divides by inertias (eq. 1), by the filter constants ε_i (eqs. 10, 29,
40, 49) and by b_4, a_3 (eqs. 29, 49), and multiplies gains with signs and constants; none
of it depends on the state.  :func:`prepare` rewrites a :class:`Spec` so that each maximal
parameter-only subexpression is one symbol q_j of a derived-parameter vector, with
q = values(p) evaluated by a separate ``…_prepare`` function when the parameters change:
the step then multiplies by 1/J_l instead of dividing by J_l, and so on.

The rewrite is exact algebra (a sum or product regrouped, x/p written x·(1/p)); the
evaluated step differs from the unprepared one by rounding only.  The Python reference
(:mod:`derivation.numeric`) keeps evaluating the unprepared spec.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from .spec import PlantSpec, Spec, StrategySpec


@dataclass(frozen=True)
class Derived:
    """q = values(p): one derived-parameter vector over one parameter vector."""

    params: tuple[sp.Symbol, ...]  # p
    symbols: tuple[sp.Symbol, ...]  # q_0, q_1, ...
    values: tuple[sp.Expr, ...]  # q_j in terms of p only


@dataclass(frozen=True)
class Prepared:
    """A spec whose strategies and plant take derived parameters (``params`` = q)."""

    spec: Spec
    controller: Derived  # shared by every strategy
    plant: Derived


class _Hoister:
    """Replaces parameter-only subexpressions by symbols, one symbol per distinct value."""

    def __init__(self, params: tuple[sp.Symbol, ...], prefix: str) -> None:
        self.params = params
        self.prefix = prefix
        self.known: dict[sp.Symbol, sp.Expr] = {p: p for p in params}  # symbol -> value in p
        self.table: dict[sp.Expr, sp.Symbol] = {}

    def constant(self, e: sp.Basic) -> bool:
        return e.free_symbols <= self.known.keys()

    def symbol(self, e: sp.Expr) -> sp.Expr:
        """The q standing for parameter-only ``e`` (a number stays itself)."""
        value = e.xreplace(self.known)
        if value.is_Number:
            return value
        if value not in self.table:
            self.table[value] = sp.Symbol(f"{self.prefix}{len(self.table)}", real=True)
        return self.table[value]

    def __call__(self, e: sp.Basic) -> sp.Basic:
        if isinstance(e, sp.Expr) and self.constant(e):
            return self.symbol(e)
        if isinstance(e, sp.Add | sp.Mul):
            fixed = [a for a in e.args if self.constant(a)]
            rest = [self(a) for a in e.args if not self.constant(a)]
            if len(fixed) > 1 or (fixed and not fixed[0].is_Number):
                fixed = [self.symbol(e.func(*fixed))]
            return e.func(*fixed, *rest, evaluate=False)
        if isinstance(e, sp.Piecewise):
            return sp.Piecewise(*[(self(p.expr), self(p.cond)) for p in e.args],
                                evaluate=False)
        if e.args:
            return e.func(*[self(a) for a in e.args], evaluate=False)
        return e

    def derived(self) -> Derived:
        symbols = tuple(self.table.values())
        return Derived(params=self.params, symbols=symbols, values=tuple(self.table))


def _strategy(s: StrategySpec, hoist: _Hoister) -> StrategySpec:
    assignments = []
    for target, expr in s.assignments:
        if hoist.constant(expr):  # a coefficient (a_1..b_4): a parameter itself
            hoist.known[target] = expr.xreplace(hoist.known)
        else:
            assignments.append((target, hoist(expr)))
    return replace(s, assignments=tuple(assignments),
                   rates=tuple(hoist(r) for r in s.rates))


def prepare(spec: Spec) -> Prepared:
    """Hoist the parameter-only subexpressions of every strategy and of the plant."""
    controller = _Hoister(spec.controller_params, "qc")
    strategies = {name: _strategy(s, controller) for name, s in spec.strategies.items()}
    plant = _Hoister(spec.plant.params, "qp")
    rhs = tuple(plant(e) for e in spec.plant.rhs)
    qc, qp = controller.derived(), plant.derived()
    strategies = {name: replace(s, params=qc.symbols) for name, s in strategies.items()}
    plant_spec: PlantSpec = replace(spec.plant, rhs=rhs, params=qp.symbols)
    return Prepared(spec=replace(spec, strategies=strategies, plant=plant_spec),
                    controller=qc, plant=qp)
