"""The "complexity explosion" that command filtering avoids, measured.

Classic adaptive backstepping (no filters) needs dα_i/dt analytically: the
derivative of α_i along the nominal dynamics, the reference derivatives and the
adaptive laws, so α_{i+1} contains every partial derivative of α_i and u grows
exponentially with the order.  With command filters (eq. 10) dᾱ_i/dt is the
filter's own state derivative and each α_{i+1} contains α_i once.

Both designs use the same finite-time adaptive terms, so the op counts of u
compare like with like.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import sympy as sp

from .backstepping import StrictFeedback, design, sig


def linear_chain(n: int) -> StrictFeedback:
    """A benchmark family: f_i = Σ_{j<=i} a_ij x_j, g_i = b_i, Δ on even steps."""
    x = sp.symbols(f"x1:{n + 1}", real=True)
    f = tuple(sp.Add(*[sp.Symbol(f"a{i}_{j}", real=True) * x[j - 1] for j in range(1, i + 1)])
              for i in range(1, n + 1))
    g = tuple(sp.Symbol(f"b{i}", positive=True) for i in range(1, n + 1))
    return StrictFeedback(x=x, u=sp.Symbol("u", real=True), f=f, g=g,
                          disturbed=tuple(range(2, n + 1, 2)))


def classic_control(system: StrictFeedback, finite_time: bool = True) -> sp.Expr:
    """u of adaptive backstepping without filters: each dα_i/dt by the chain rule."""
    n = system.n
    pos = {"positive": True}
    yr = sp.symbols(f"yr0:{n + 1}", real=True)  # y_r and its derivatives
    r, gamma = sp.Symbol("r", **pos), sp.Symbol("gamma", **pos)
    m_of = {step: m for m, step in enumerate(system.disturbed, start=1)}
    Dhat = {i: sp.Symbol(f"Dhat{m}", real=True) for i, m in m_of.items()}
    Dhat_rate: dict[sp.Symbol, sp.Expr] = {}
    nominal = {x: f + g * x_next for x, f, g, x_next in
               zip(system.x, system.f, system.g, (*system.x[1:], system.u), strict=True)}
    alpha, z_prev = yr[0], sp.S.Zero
    for i in range(1, n + 1):
        x_i, f, g = system.x[i - 1], system.f[i - 1], system.g[i - 1]
        g_prev = system.g[i - 2] if i > 1 else 0
        z = x_i - alpha
        alpha_dot = sum(sp.diff(alpha, q) * rate for q, rate in nominal.items()
                        if q in alpha.free_symbols)
        alpha_dot += sum(sp.diff(alpha, yr[j]) * yr[j + 1] for j in range(n))
        alpha_dot += sum(sp.diff(alpha, q) * rate for q, rate in Dhat_rate.items())
        alpha_dot = alpha_dot.replace(sp.DiracDelta, lambda *_: 0)  # z δ(z) = 0 in sig'
        k, c = sp.Symbol(f"k{i}", **pos), sp.Symbol(f"c{i}", **pos)
        adapt = sp.tanh(z / c) * Dhat[i] if i in Dhat else 0
        power = sp.Symbol(f"s{i}", **pos) * sig(z, r) if finite_time else 0
        alpha = (-f - adapt + alpha_dot - k * z - g_prev * z_prev - power) / g
        if i in Dhat:
            lam = sp.Symbol(f"lambda{m_of[i]}", **pos)
            Dhat_rate[Dhat[i]] = gamma * z * sp.tanh(z / c) - lam * Dhat[i]
        z_prev = z
    return alpha


def filtered_control(system: StrictFeedback, finite_time: bool = True) -> sp.Expr:
    """u of the command-filtered design, all virtual controls substituted."""
    ctrl = design(system, finite_time)
    return ctrl.expand(ctrl.laws[system.n + 1])


def op_counts(expr: sp.Expr) -> tuple[int, int]:
    """(operations in the expression tree, operations after common-subexpression elimination)."""
    replacements, (reduced,) = sp.cse([expr])
    return sp.count_ops(expr), sp.count_ops(reduced) + sum(sp.count_ops(e)
                                                          for _, e in replacements)


@dataclass(frozen=True)
class Row:
    """One order of the comparison; ``None`` where the classic design was not attempted."""

    name: str
    n: int
    filtered_tree: int
    filtered_cse: int
    classic_tree: int | None
    classic_cse: int | None
    classic_seconds: float | None


def compare(system: StrictFeedback, name: str, classic: bool) -> Row:
    """Op counts of u for one system, filtered and (optionally) classic."""
    filtered = op_counts(filtered_control(system))
    if not classic:
        return Row(name, system.n, *filtered, None, None, None)
    start = time.perf_counter()
    counts = op_counts(classic_control(system))
    return Row(name, system.n, *filtered, *counts, time.perf_counter() - start)


def complexity_table(max_order: int = 8, budget_s: float = 5.0,
                     extra: tuple[tuple[str, StrictFeedback], ...] = ()) -> list[Row]:
    """Rows for ``linear_chain(n)``, n = 2..max_order, plus ``extra`` systems.

    The classic design is attempted for the next order only while its time,
    extrapolated from the growth between the last two orders, stays within
    ``budget_s`` (it grows roughly tenfold per order).  An ``extra`` system gets the
    classic design only up to the highest order the linear chains reached within the
    budget (the gear train's n = 4 does; an order-8 model's would not finish).
    """
    times: list[float] = []
    chains: list[Row] = []
    for n in range(2, max_order + 1):
        growth = times[-1] / times[-2] if len(times) >= 2 else 1.0
        classic = len(times) == n - 2 and (not times or times[-1] * growth <= budget_s)
        row = compare(linear_chain(n), "linear chain", classic)
        if row.classic_seconds is not None:
            times.append(row.classic_seconds)
        chains.append(row)
    reached = 1 + len(times)  # the classic design ran for n = 2..reached
    return [compare(sys, name, classic=sys.n <= reached) for name, sys in extra] + chains
