"""The generic design against the paper: Lyapunov identity, formulas, a broken design."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from ehbfta.derivation.backstepping import Controller, StrictFeedback, design, sig
from ehbfta.derivation.complexity import linear_chain
from ehbfta.derivation.lyapunov import chi_dynamics, identity_residual

from .helpers import gear_plant


def nonlinear_chain() -> StrictFeedback:
    x = sp.symbols("x1:4", real=True)
    a, b = sp.symbols("a b", real=True)
    return StrictFeedback(x=x, u=sp.Symbol("u", real=True),
                          f=(a * x[0] ** 2, sp.sin(x[0]) * x[1], b * x[0] * x[2]),
                          g=(sp.Integer(2), sp.Symbol("g2", positive=True), sp.Integer(1)),
                          disturbed=(1, 3))


SYSTEMS = {
    "chain2": linear_chain(2), "chain3": linear_chain(3), "chain4": linear_chain(4),
    "nonlinear3": nonlinear_chain(), "ehb": gear_plant().system,
}


DESIGNS = {"finite-time": {}, "star": {"finite_time": False}, "saturated": {"saturation": True}}


@pytest.mark.parametrize("options", DESIGNS)
@pytest.mark.parametrize("name", SYSTEMS)
@pytest.mark.parametrize("adaptive_law", [False, True], ids=["eq53", "eq54"])
def test_lyapunov_derivative_is_eq_53_54(name: str, options: str, adaptive_law: bool) -> None:
    ctrl = design(SYSTEMS[name], **DESIGNS[options])
    assert identity_residual(ctrl, adaptive_law=adaptive_law) == 0


@pytest.mark.parametrize("name", SYSTEMS)
def test_saturation_compensation_is_what_keeps_the_identity(name: str) -> None:
    """Without g_n(u − u_c) in ξ̇_n the saturated design's V̇ picks up χ_n g_n (u − u_c)."""
    ctrl = design(SYSTEMS[name], saturation=True)
    n, xi_n = ctrl.n, ctrl.xi[ctrl.n]
    g_n, u, u_c = ctrl.system.g[n - 1], ctrl.system.u, ctrl.virtual[n + 1]
    rates = dict(ctrl.rates) | {xi_n: ctrl.rates[xi_n] - g_n * (u - u_c)}
    residual = identity_residual(dataclasses.replace(ctrl, rates=rates))
    gap = ctrl.to_chi(ctrl.expand(u - u_c))  # sat(u_c) − u_c with the laws substituted
    expected = ctrl.chi_symbols[n] * g_n * gap
    assert residual != 0
    # equal at random points (sign(χ) is written |χ|/χ in the residual, so compare values)
    free = sorted(residual.free_symbols | expected.free_symbols, key=str)
    difference = sp.lambdify(free, residual - expected)
    rng = np.random.default_rng(0)
    for _ in range(20):
        point = rng.uniform(0.1, 2.0, len(free)) * rng.choice([-1, 1], len(free))
        point[[i for i, s in enumerate(free) if s.is_positive]] **= 2  # gains, limits > 0
        assert abs(difference(*point)) < 1e-9 * (1 + abs(sp.lambdify(free, expected)(*point)))


def test_saturated_input_is_bounded_and_nan_safe() -> None:
    ctrl = design(gear_plant().system, saturation=True)
    u_c, u_max = ctrl.virtual[5], sp.Symbol("u_max", positive=True)
    applied = sp.lambdify((u_c, u_max), ctrl.applied)
    assert [applied(v, 20.0) for v in (5.0, 25.0, -1e9, float("nan"))] == [5.0, 20.0, -20.0, 0]
    assert applied(3e4, float("inf")) == 3e4  # no limit: the command itself


def _flip_k_term(ctrl: Controller, step: int) -> Controller:
    """α_{step+1} with the sign of its −k_step z_step term flipped."""
    k, g = ctrl.gains[f"k{step}"], ctrl.system.g[step - 1]
    laws = dict(ctrl.laws)
    laws[step + 1] = laws[step + 1] + 2 * k * ctrl.z[step] / g
    return dataclasses.replace(ctrl, laws=laws)


def test_flipped_sign_in_alpha3_breaks_the_identity() -> None:
    ctrl = _flip_k_term(design(gear_plant().system), step=2)
    residual = identity_residual(ctrl)
    assert residual != 0
    # By hand: α3 enters χ̇2 once, as a3 α3, so the extra term in V̇ is χ2 · 2 k2 z2.
    chi2, xi2, k2 = ctrl.chi_symbols[2], ctrl.xi[2], ctrl.gains["k2"]
    assert sp.expand(residual - 2 * k2 * chi2 * (chi2 + xi2)) == 0


def test_wrong_compensation_breaks_the_identity() -> None:
    ctrl = design(gear_plant().system)
    xi1 = ctrl.xi[1]
    rates = dict(ctrl.rates) | {xi1: ctrl.rates[xi1] + 2 * ctrl.xi[2]}  # + ξ2 -> + 3 ξ2
    assert identity_residual(dataclasses.replace(ctrl, rates=rates)) != 0


def test_closed_loop_chi_dynamics() -> None:
    ctrl = design(gear_plant().system)
    chi, xi, G = ctrl.chi_symbols, ctrl.xi, ctrl.gains
    a3 = sp.Symbol("a3", real=True)
    g = {0: 0, 1: 1, 2: a3, 3: 1, 4: 0}
    chi = {0: 0, **chi, 5: 0}
    for i, rate in chi_dynamics(ctrl).items():
        expected = (-G[f"k{i}"] * chi[i] - g[i - 1] * chi[i - 1] + g[i] * chi[i + 1]
                    - G[f"s{i}"] * sig(chi[i], G["r"]) + G[f"l{i}"] * sp.sign(xi[i]))
        if i in ctrl.Dhat:
            expected += ctrl.Delta[i] - sp.tanh(chi[i] / G[f"c{i}"]) * ctrl.Dhat[i]
        assert sp.expand(rate - expected) == 0, i


class Paper:
    """The controller as printed in ../shared/paper/equations.md, typed from that page."""

    def __init__(self, ctrl: Controller) -> None:
        s = {name: sp.Symbol(name, real=True) for name in
             ("a1", "a2", "a3", "b1", "b2", "b3", "b4")}
        G = ctrl.gains
        x1, x2, x3, x4 = ctrl.system.x
        ab2, ab3, ab4 = ctrl.abar[2], ctrl.abar[3], ctrl.abar[4]
        A2, A3, A4 = ctrl.virtual[2], ctrl.virtual[3], ctrl.virtual[4]
        xi1, xi2, xi3, xi4 = (ctrl.xi[i] for i in range(1, 5))
        D1h, D2h = ctrl.Dhat[2], ctrl.Dhat[4]
        z1, z2, z3, z4 = x1 - ctrl.y_r, x2 - ab2, x3 - ab3, x4 - ab4
        c1, c2, c3, c4 = z1 - xi1, z2 - xi2, z3 - xi3, z4 - xi4
        dab2, dab3, dab4 = ((A - ab) / G[f"eps{i}"]
                            for i, A, ab in ((2, A2, ab2), (3, A3, ab3), (4, A4, ab4)))
        r = G["r"]
        k1, k2, k3, k4 = (G[f"k{i}"] for i in range(1, 5))
        l1, l2, l3, l4 = (G[f"l{i}"] for i in range(1, 5))
        s1, s2, s3, s4 = (G[f"s{i}"] for i in range(1, 5))
        self.alpha2 = -k1 * z1 + ctrl.yd_r - s1 * sig(c1, r)  # (19)
        self.alpha3 = (-s["a1"] * x1 - s["a2"] * x2 - sp.tanh(c2 / G["c2"]) * D1h + dab2
                       - k2 * z2 - z1 - s2 * sig(c2, r)) / s["a3"]  # (29)
        self.alpha4 = -k3 * z3 + dab3 - s["a3"] * z2 - s3 * sig(c3, r)  # (40)
        self.u = (-s["b1"] * x1 - s["b2"] * x3 - s["b3"] * x4 - sp.tanh(c4 / G["c4"]) * D2h
                  + dab4 - k4 * z4 - z3 - s4 * sig(c4, r)) / s["b4"]  # (49)
        self.xi_rates = {
            xi1: -k1 * xi1 + xi2 + (ab2 - A2) - l1 * sp.sign(xi1),  # (13)
            xi2: -k2 * xi2 + s["a3"] * (ab3 - A3 + xi3) - xi1 - l2 * sp.sign(xi2),  # (23)
            xi3: -k3 * xi3 + (ab4 - A4) + xi4 - s["a3"] * xi2 - l3 * sp.sign(xi3),  # (34)
            xi4: -k4 * xi4 - xi3 - l4 * sp.sign(xi4),  # (44)
        }
        self.Dhat_rates = {
            D1h: G["gamma"] * c2 * sp.tanh(c2 / G["c2"]) - G["lambda1"] * D1h,  # (50)
            D2h: G["gamma"] * c4 * sp.tanh(c4 / G["c4"]) - G["lambda2"] * D2h,  # (51)
        }


def test_derived_controller_equals_equations_md() -> None:
    """Derived α2, α3, α4, u, ξ̇1..ξ̇4, D̂̇ equal the printed formulas exactly.

    They agree once "s_i χ_i^r" is read as s_i sig^r(χ_i) and eq. (23) is grouped
    as a3(ᾱ3 − α3 + ξ3), the two readings equations.md states.
    """
    ctrl = design(gear_plant().system)
    paper = Paper(ctrl)
    derived = {"alpha2": ctrl.laws[2], "alpha3": ctrl.laws[3], "alpha4": ctrl.laws[4],
               "u": ctrl.laws[5]}
    for name, expr in derived.items():
        assert sp.expand(expr - getattr(paper, name)) == 0, name
    for q, rate in (paper.xi_rates | paper.Dhat_rates).items():
        assert sp.expand(ctrl.rates[q] - rate) == 0, q


def test_paper_comparison_detects_a_difference() -> None:
    """The comparison above is not vacuous: the "*" design differs from eq. (29)."""
    star = design(gear_plant().system, finite_time=False)
    paper = Paper(design(gear_plant().system))
    assert sp.expand(star.laws[3] - paper.alpha3) != 0


def test_star_design_has_no_power_terms() -> None:
    star = design(gear_plant().system, finite_time=False)
    for law in star.laws.values():
        assert not law.has(sp.Abs) and "r" not in {s.name for s in law.free_symbols}


def test_rejects_non_strict_feedback() -> None:
    x1, x2 = sp.symbols("x1 x2", real=True)
    with pytest.raises(ValueError, match="strict-feedback"):
        StrictFeedback(x=(x1, x2), u=sp.Symbol("u"), f=(x2, x1), g=(1, 1), disturbed=())
