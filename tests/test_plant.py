"""The plant of eqs. (1)-(8): coefficients and bounds against equations.md."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from ehbfta.derivation.plant import (
    ALPHA,
    ALPHA_L,
    ALPHA_R,
    N0,
    THETA_S,
    C_l,
    C_m,
    J_l,
    J_m,
    h,
)

from .helpers import gear_plant


def test_coefficients_match_equations_md() -> None:
    # Typed from ../shared/paper/equations.md, eq. (6), not from the code.
    claimed = {"a1": -N0**2 * h / J_l, "a2": -C_l / J_l, "a3": N0 * h / J_l,
               "b1": N0 * h / J_m, "b2": -h / J_m, "b3": -C_m / J_m, "b4": 1 / J_m}
    derived = gear_plant().coefficients
    assert set(derived) == set(claimed)
    for name, expr in claimed.items():
        assert sp.simplify(derived[name] - expr) == 0, name


def test_disturbance_bounds_match_equations_md() -> None:
    plant = gear_plant()
    assert plant.system.disturbed == (2, 4)
    assert sp.simplify(plant.bounds[2] - N0 * h * ALPHA / J_l) == 0  # eq. (7)
    assert sp.simplify(plant.bounds[4] - h * ALPHA / J_m) == 0  # eq. (8)
    assert sp.simplify(plant.d_bound - h * ALPHA) == 0  # eq. (5)


def test_strict_feedback_form_is_read_off_eq_1() -> None:
    sys = gear_plant().system
    a1, a2, a3, b1, b2, b3, b4 = sp.symbols("a1 a2 a3 b1 b2 b3 b4", real=True)
    x1, x2, x3, x4 = sys.x
    assert sys.f == (0, a1 * x1 + a2 * x2, 0, b1 * x1 + b2 * x3 + b3 * x4)
    assert sys.g == (1, a3, 1, b4)


@pytest.mark.parametrize("model", ["unilateral", "asymmetric"])
def test_reformulation_is_exact_and_bounded(model: str) -> None:
    """D = hθ + d (eq. 3) branch by branch, and |d| <= sup|d| on a dense θ grid."""
    plant = gear_plant(model)
    values = {h: 0.2, ALPHA: 0.05, ALPHA_L: 0.03, ALPHA_R: 0.07}
    theta = sp.Symbol("th", real=True)
    x3_of_theta = {plant.x[0]: 0, plant.x[2]: theta}
    D = sp.lambdify(theta, plant.D.xreplace(x3_of_theta).subs(values))
    d = sp.lambdify(theta, plant.d.xreplace(x3_of_theta).subs(values))
    grid = np.concatenate([np.linspace(-1, 1, 20001), [0.0, 0.05, 0.07, -0.03]])
    D_v, d_v = np.array([D(t) for t in grid]), np.array([d(t) for t in grid])
    np.testing.assert_allclose(D_v, 0.2 * grid + d_v, atol=1e-15)
    bound = float(plant.d_bound.subs(values))
    assert np.abs(d_v).max() == pytest.approx(bound, rel=1e-12)
    # the gap: no torque strictly inside it
    inside = (grid > (-0.03 if model == "asymmetric" else 0.0)) & \
        (grid < (0.07 if model == "asymmetric" else 0.05))
    assert np.all(D_v[inside] == 0)


def test_asymmetric_bound_is_the_wider_flank() -> None:
    plant = gear_plant("asymmetric")
    assert plant.d_bound == sp.Max(h * ALPHA_L, h * ALPHA_R)
    assert plant.params[-3:-1] == (ALPHA_L, ALPHA_R)
    assert THETA_S.name == "theta"


def test_affine_pieces_only() -> None:
    from ehbfta.derivation.plant import Segment, sup_abs

    with pytest.raises(ValueError, match="unbounded"):
        sup_abs((Segment(h * THETA_S, 0, sp.oo),), THETA_S)
