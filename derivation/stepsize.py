"""Is the step dt stable for the gains?  The linearised sampled-data loop decides.

The sampled loop (Euler controller, RK4 plant with u held, see
:mod:`derivation.numeric`) is linearised at rest (x = 0, c = 0, y_r = 0) for
the "*" design with l_i = 0 and the mesh in contact (D = hθ; for any plant every
Piecewise by its last branch, Coulomb friction F sign(v) by 0): the smooth part
of the loop, whose fastest modes set the step limit.  dt is stable when the
spectral radius of that linear map is below 1.  The finite-time terms
(infinite gain at χ = 0) and the switching terms l_i sign(ξ_i) are left out:
they make the discrete loop chatter at an amplitude that shrinks with dt, which
the validation runs measure.
"""

from __future__ import annotations

import re

import numpy as np
import sympy as sp

from .model import ModelError
from .spec import Spec


def linear_loop(spec: Spec) -> tuple[np.ndarray, ...]:
    """(A, B, K, F): ẋ = A x + B u, u = K (x, c), ċ = F (x, c), at rest, in contact."""
    s = spec.strategies["star"]
    values = {p: spec.values[p.name] for p in (*s.params, *spec.plant.params)}
    values |= {p: 0.0 for p in s.params if re.fullmatch(r"l\d+", p.name)}
    rest = {q: 0.0 for q in (*s.inputs, *s.states, spec.plant.input)}
    env: dict[sp.Symbol, sp.Expr] = {}
    for target, expr in s.assignments:
        env[target] = expr.xreplace(env)
    u = env[s.output].xreplace(values)
    rates = [r.xreplace(env).xreplace(values) for r in s.rates]
    contact = [e.replace(sp.Piecewise, lambda *pieces: pieces[-1][0])
               .replace(sp.sign, lambda _: sp.S.Zero).xreplace(values)
               for e in spec.plant.rhs]  # in contact; Coulomb friction by its known part, 0
    x, c = s.inputs[:len(spec.plant.states)], s.states

    def jac(exprs: list[sp.Expr], wrt) -> np.ndarray:
        return np.array(sp.Matrix(exprs).jacobian(list(wrt)).xreplace(rest), dtype=float)

    plant_x = spec.plant.states
    A = jac(contact, plant_x)
    B = jac(contact, [spec.plant.input])
    K = jac([u], [*x, *c])
    F = jac(rates, [*x, *c])
    return A, B, K, F


def sampled_map(A: np.ndarray, B: np.ndarray, K: np.ndarray, F: np.ndarray,
                dt: float) -> np.ndarray:
    """The linear map (x, c)_k -> (x, c)_{k+1} of one sample."""
    n = A.shape[0]
    hA = dt * A
    # RK4 of ẋ = A x + B u with u held: x+ = P x + Q u
    P = np.eye(n) + hA + hA @ hA / 2 + hA @ hA @ hA / 6 + hA @ hA @ hA @ hA / 24
    Q = dt * (np.eye(n) + hA / 2 + hA @ hA / 6 + hA @ hA @ hA / 24) @ B
    top = np.hstack([P, np.zeros((n, F.shape[0]))]) + Q @ K
    bottom = np.eye(F.shape[0], n + F.shape[0], n) + dt * F
    return np.vstack([top, bottom])


Loop = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


def continuous_abscissa(loop: Loop) -> float:
    """Largest real part of the eigenvalues of the linearised continuous-time loop."""
    A, B, K, F = loop
    n = A.shape[0]
    closed = np.vstack([np.hstack([A, np.zeros((n, F.shape[0]))]) + B @ K, F])
    return float(np.max(np.linalg.eigvals(closed).real))


def spectral_radius(loop: Loop, dt: float) -> float:
    """Spectral radius of the linearised sampled map at step dt."""
    return float(np.max(np.abs(np.linalg.eigvals(sampled_map(*loop, dt)))))


def max_stable_step(loop: Loop, upper: float = 1.0) -> float:
    """The largest dt (to 1 %) below ``upper`` with spectral radius < 1."""
    lo, hi = 0.0, upper
    while hi - lo > 0.01 * hi:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if spectral_radius(loop, mid) < 1 else (lo, mid)
    return lo


def check_step(spec: Spec, dt: float | None = None) -> None:
    """Raise :class:`ModelError` naming simulation.dt if the step is unstable."""
    dt = spec.values["dt"] if dt is None else dt
    loop = linear_loop(spec)
    radius = spectral_radius(loop, dt)
    if radius < 1:
        return
    abscissa = continuous_abscissa(loop)
    if abscissa >= 0:
        raise ModelError("controller.k, controller.eps: the linearised closed loop is unstable "
                         f"at any step (an eigenvalue has real part {abscissa:+.3g} 1/s); "
                         "allowed: gains whose eigenvalues all have negative real parts "
                         "(the loops' k_i and the filters' eps_i must give a stable loop: "
                         "each filter faster than the loop it feeds)")
    raise ModelError(f"simulation.dt = {dt!r}: unstable for these gains (spectral radius "
                     f"{radius:.6g} of the linearised sampled loop); allowed 0 < dt < "
                     f"{max_stable_step(loop, dt):.3g}")
