"""The gear-train plant of eqs. (1)-(8), built from its physical parameters.

Nothing here is typed from the paper's coefficient list: the dead zone is
written down as gap segments (eq. 2), the disturbance d = D[θ] − hθ (eqs. 3-4)
and its bound (eq. 5) follow from it, and a1..a3, b1..b4, Δd1, Δd2, D1, D2
(eqs. 6-8) are read off the equations of motion (eq. 1) by coefficient
extraction.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .backstepping import U_MAX, StrictFeedback

POSITIVE = {"positive": True}

J_l, J_m, C_l, C_m, N0, h = sp.symbols("J_l J_m C_l C_m N0 h", **POSITIVE)
ALPHA, ALPHA_L, ALPHA_R = sp.symbols("alpha alpha_l alpha_r", **POSITIVE)
X = sp.symbols("x1:5", real=True)
U = sp.Symbol("u", real=True)
D_SIGNAL = sp.Symbol("d", real=True)  # the bounded part of D[θ], eq. (3)
THETA_S = sp.Symbol("theta", real=True)  # θ as a free variable
THETA = X[2] - N0 * X[0]  # relative displacement θ = θ_m − N0 θ_l, eq. (1)


@dataclass(frozen=True)
class Segment:
    """One branch of the dead zone: D[θ] = expr for lo < θ < hi (ends included by order)."""

    expr: sp.Expr
    lo: sp.Expr
    hi: sp.Expr


@dataclass(frozen=True)
class Plant:
    """The plant in state form (6) with its derived coefficients and bounds."""

    params: tuple[sp.Symbol, ...]  # runtime parameter order of the plant
    x: tuple[sp.Symbol, ...]
    u: sp.Symbol
    segments: tuple[Segment, ...]
    D: sp.Expr  # transmitted torque D[θ] as a Piecewise in the states, eq. (2)
    d: sp.Expr  # d = D[θ] − hθ, eq. (4)
    d_bound: sp.Expr  # sup |d|, eq. (5)
    rhs: tuple[sp.Expr, ...]  # ẋ with the dead zone and sat(u), eq. (1) in the states (6)
    coefficients: dict[str, sp.Expr]  # a1..a3, b1..b4 in physical parameters, eq. (6)
    system: StrictFeedback  # eq. (6) in strict-feedback form, coefficients as symbols
    disturbances: dict[int, sp.Expr]  # step -> Δd as a multiple of d, eqs. (7)-(8)
    bounds: dict[int, sp.Expr]  # step -> D_m = sup |Δd|, eqs. (7)-(8)


def dead_zone_segments(model: str, theta: sp.Symbol) -> tuple[tuple[Segment, ...], tuple]:
    """Segments of D[θ] (eq. 2) and the gap parameters, for a dead-zone model.

    ``unilateral``: the paper's eq. (2), closed by contact D = hθ for θ ≤ 0.
    ``asymmetric``: gap (−α_l, α_r) with contact on both flanks.
    """
    if model == "unilateral":
        lower, upper, params = sp.S.Zero, ALPHA, (ALPHA,)
    elif model == "asymmetric":
        lower, upper, params = -ALPHA_L, ALPHA_R, (ALPHA_L, ALPHA_R)
    else:
        raise ValueError(f"unknown dead-zone model {model!r}")
    segments = (
        Segment(h * (theta - upper), upper, sp.oo),
        Segment(sp.S.Zero, lower, upper),
        Segment(h * (theta - lower), -sp.oo, lower),
    )
    return segments, params


def piecewise(segments: tuple[Segment, ...], theta: sp.Expr) -> sp.Piecewise:
    """D[θ] as a Piecewise: θ ≥ α_r, then the open gap, then contact below."""
    first, gap, last = segments
    return sp.Piecewise(
        (first.expr.subs(THETA_S, theta), theta >= first.lo),
        (gap.expr.subs(THETA_S, theta), theta > gap.lo),
        (last.expr.subs(THETA_S, theta), True),
    )



def sup_abs(segments: tuple[Segment, ...], theta: sp.Symbol) -> sp.Expr:
    """sup over θ of |expr| for piecewise-affine segments (eq. 5).

    An affine piece attains its sup at an end of its interval; on an unbounded
    interval it must be constant, else the disturbance is unbounded.
    """
    candidates = []
    for seg in segments:
        poly = sp.Poly(seg.expr, theta)
        if poly.degree() > 1:
            raise ValueError(f"segment {seg.expr} is not affine in theta")
        ends = [e for e in map(sp.sympify, (seg.lo, seg.hi)) if e.is_finite]
        if len(ends) < 2 and poly.degree() == 1:
            raise ValueError(f"unbounded disturbance: {seg.expr} on ({seg.lo}, {seg.hi})")
        candidates += [sp.Abs(seg.expr.subs(theta, e)) for e in ends] or [sp.Abs(seg.expr)]
    return sp.Max(*candidates)


def softplus(x: sp.Expr, delta: sp.Expr) -> sp.Expr:
    """δ log(1 + e^(x/δ)) in the overflow-free form max(x, 0) + δ log(1 + e^(−|x|/δ))."""
    return sp.Max(x, 0) + delta * sp.log(1 + sp.exp(-sp.Abs(x) / delta))


def smoothed_torque(dead_zone_model: str, theta: sp.Expr, delta: sp.Expr) -> sp.Expr:
    """D[θ] with each contact kink rounded over a width δ: h sp(θ − α_r) − h sp(−α_l − θ).

    It tends to D[θ] of eq. (2) as δ → 0 (|error| <= h δ ln 2); for optimisers that need
    derivatives (the benchmark of :mod:`ehbfta.validate.optimal`), never for simulation.
    """
    first, _gap, last = dead_zone_segments(dead_zone_model, THETA_S)[0]
    return h * (softplus(theta - first.lo, delta) - softplus(last.hi - theta, delta))


def motion(torque: sp.Expr, u: sp.Expr) -> tuple[sp.Expr, ...]:
    """Eq. (1) solved for the accelerations, x = (θ_l, θ̇_l, θ_m, θ̇_m), eq. (6)."""
    return (X[1], (N0 * torque - C_l * X[1]) / J_l, X[3], (u - torque - C_m * X[3]) / J_m)


def saturation(u: sp.Expr) -> sp.Expr:
    """The torque the motor delivers: u clipped to ±u_max (not part of the paper's model).

    A NaN torque stays NaN (every comparison with it fails), so a simulation shows
    a broken controller instead of hiding it behind the limit."""
    return sp.Piecewise((U_MAX, u > U_MAX), (-U_MAX, u < -U_MAX), (u, True))


def build_plant(dead_zone_model: str = "unilateral") -> Plant:
    """Derive eqs. (2)-(8) from eq. (1) for the given dead-zone model."""
    segments, gap = dead_zone_segments(dead_zone_model, THETA_S)
    d_segments = tuple(Segment(sp.expand(s.expr - h * THETA_S), s.lo, s.hi) for s in segments)
    D = piecewise(segments, THETA)
    d = piecewise(d_segments, THETA)
    d_bound = sup_abs(d_segments, THETA_S)

    rhs = motion(D, saturation(U))
    linear = [sp.expand(e) for e in motion(h * THETA + D_SIGNAL, U)]  # eq. (3) substituted
    coefficients, f, g, disturbances, bounds = {}, [], [], {}, {}
    names = {1: "a", 3: "b"}  # the paper's letters for the rows of x2' and x4'
    for i, rate in enumerate(linear):
        inputs = (*X, U)
        coeffs = sp.Poly(rate, *inputs, D_SIGNAL).as_dict()
        if any(sum(m) > 1 for m in coeffs):
            raise ValueError(f"x{i + 1}' is not affine in the states")
        row = []
        for j, var in enumerate(inputs):
            c = coeffs.get(tuple(int(k == j) for k in range(len(inputs) + 1)), 0)
            if c == 0:
                continue
            if c != 1:
                name = f"{names[i]}{len([n for n in coefficients if n[0] == names[i]]) + 1}"
                coefficients[name] = c
                c = sp.Symbol(name, real=True)
            row.append((var, c))
        nxt = inputs[i + 1]
        g.append(next(c for var, c in row if var == nxt))
        f.append(sp.Add(*[c * var for var, c in row if var != nxt]))
        d_coeff = coeffs.get((0,) * len(inputs) + (1,), 0)
        if d_coeff != 0:
            disturbances[i + 1] = d_coeff * D_SIGNAL
            bounds[i + 1] = sp.Abs(d_coeff) * d_bound
    system = StrictFeedback(x=X, u=U, f=tuple(f), g=tuple(g), disturbed=tuple(disturbances))
    return Plant(
        params=(J_l, J_m, C_l, C_m, N0, h, *gap, U_MAX), x=X, u=U, segments=segments, D=D, d=d,
        d_bound=d_bound, rhs=rhs, coefficients=coefficients, system=system,
        disturbances=disturbances, bounds=bounds,
    )
