"""The proof's inequalities along a simulated run.

The run is the derivation's own numeric evaluation (:mod:`derivation.numeric`)
of a reference the caller gives (the ramp of Exp. 1), at the model's gains and
without the torque limit: the paper's proof assumes the plant receives u.
Along it: V4(t), the exact V̇4(t) of eq. (54) with the actual disturbances
Δd1, Δd2 of the dead zone, and the right-hand side of (56) with the printed
and the corrected constants; and the command-filter errors |ᾱ_{i+1} − α_{i+1}|.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..derive import Derivation
from ..lyapunov import canonical_rate
from ..numeric import simulate
from ..spec import build_spec
from .constants import Constants

TRANSIENT_S = 0.5


@dataclass(frozen=True)
class Along:
    t: np.ndarray
    V4: np.ndarray
    V4dot: np.ndarray
    rhs_printed: np.ndarray
    rhs_corrected: np.ndarray
    filter_error: dict[str, float]  # η_i measured: max |ᾱ_{i+1} − α_{i+1}| for t >= 0.5 s

    @property
    def violation_printed(self) -> float:
        return float(np.max(self.V4dot - self.rhs_printed))

    @property
    def violation_corrected(self) -> float:
        return float(np.max(self.V4dot - self.rhs_corrected))


def v4dot_function(deriv: Derivation, values: dict[str, float]) -> Callable:
    """V̇4 of (54) as f(χ[..., 4], sign ξ[..., 4], Δ[..., 2], D̃[..., 2]) over numpy arrays."""
    ctrl = deriv.controllers["finite_time"]
    expr = canonical_rate(ctrl, adaptive_law=True)
    signs = sp.symbols("S1:5", real=True)
    d_tilde = sp.symbols("Dt1:3", real=True)
    steps = list(ctrl.Dhat)
    expr = expr.xreplace({sp.sign(ctrl.xi[i]): signs[i - 1] for i in ctrl.xi})
    expr = expr.xreplace({ctrl.Dhat[i]: ctrl.D[i] - d_tilde[m] for m, i in enumerate(steps)})
    fixed = {g: values[name] for name, g in ctrl.gains.items()}
    args = (*ctrl.chi_symbols.values(), *signs, *(ctrl.Delta[i] for i in steps), *d_tilde,
            *(ctrl.D[i] for i in steps))
    f = sp.lambdify(args, expr.xreplace(fixed), modules="numpy")
    bounds = [float(deriv.plant.bounds[i].subs({p: values[p.name] for p in deriv.plant.params}))
              for i in steps]

    def v4dot(chi, sign_xi, delta, dtilde):
        chi, sign_xi, delta, dtilde = map(np.asarray, (chi, sign_xi, delta, dtilde))
        return f(*np.moveaxis(chi, -1, 0), *np.moveaxis(sign_xi, -1, 0),
                 *np.moveaxis(delta, -1, 0), *np.moveaxis(dtilde, -1, 0), *bounds)

    exact_bounds = [deriv.plant.bounds[i].subs({p: sp.Rational(values[p.name])
                                                for p in deriv.plant.params}) for i in steps]
    exact_expr = expr.xreplace({g: sp.Rational(values[name]) for name, g in ctrl.gains.items()})

    def v4dot_exact(*point: float) -> sp.Float:
        """The same V̇4 at a point of floats taken as exact rationals, to 50 digits."""
        subs = {a: sp.Rational(v) for a, v in zip(args, (*point, *exact_bounds), strict=True)}
        return sp.N(exact_expr.xreplace(subs), 50)

    v4dot.exact = v4dot_exact
    return v4dot


def along_run(deriv: Derivation, c: Constants, t: np.ndarray, y_r: np.ndarray,
              yd_r: np.ndarray) -> Along:
    """Simulate the reference (samples y_r[k] at t[k]) and evaluate the proof along it."""
    spec = build_spec(deriv)
    values = dict(spec.values) | {"u_max": float("inf")}
    dt = float(t[1] - t[0])
    run = simulate(spec, "finite_time", y_r[:-1], yd_r[:-1], dt, values=values)
    ctrl = deriv.controllers["finite_time"]
    names = [q.name for q in ctrl.states]
    col = {n: run.c[:, i] for i, n in enumerate(names)}
    x = run.x
    chi = np.stack([x[:, 0] - y_r - col["xi1"]] +
                   [x[:, i - 1] - col[f"abar{i}"] - col[f"xi{i}"] for i in range(2, 5)], axis=-1)
    sign_xi = np.sign(np.stack([col[f"xi{i}"] for i in range(1, 5)], axis=-1))
    p_values = {p: values[p.name] for p in deriv.plant.params}
    x_syms = deriv.plant.x
    steps = list(ctrl.Dhat)
    delta = np.stack([np.asarray(sp.lambdify(x_syms, deriv.plant.disturbances[i].xreplace(
        {sp.Symbol("d", real=True): deriv.plant.d}).xreplace(p_values), "numpy")(*x.T),
        dtype=float) * np.ones(len(t)) for i in steps], axis=-1)
    D = np.array([float(d) for d in c.D])
    dhat = np.stack([col[f"Dhat{m}"] for m in range(1, len(steps) + 1)], axis=-1)
    dtilde = D - dhat
    gamma, p = float(c.gamma), float(c.p)
    V4 = 0.5 * np.sum(chi ** 2, axis=-1) + np.sum(dtilde ** 2, axis=-1) / (2 * gamma)
    V4dot = v4dot_function(deriv, values)(chi, sign_xi, delta, dtilde)
    alpha = run.alpha
    after = t[:-1] >= TRANSIENT_S
    eta = {f"eta{i - 1}": float(np.max(np.abs(run.c[:-1, i - 2] - alpha[:, i - 2])[after]))
           for i in range(2, 5)}
    return Along(t=t, V4=V4, V4dot=V4dot,
                 rhs_printed=-c.sigma * V4 - c.beta * V4 ** p + c.b,
                 rhs_corrected=-c.sigma_corrected * V4 - c.beta * V4 ** p + c.b_corrected,
                 filter_error=eta)
