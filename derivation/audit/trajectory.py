"""The proof's inequalities along a simulated run (given by the caller: the compiled C).

Along the run: V4(t), the exact V̇4(t) of eq. (54) with the dead zone's actual
disturbances Δd1, Δd2, the right-hand side of (56) with the printed and with the
corrected constants, the command-filter errors |ᾱ_{i+1} − α_{i+1}| (the η_i of
(63)), and |χ_i| after the transient.  The proof assumes the plant receives the
commanded u, so the run must have no torque limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ehbfta.base.names import TRANSIENT_S

from ..backstepping import Controller
from ..derive import Derivation
from ..lyapunov import canonical_rate
from ..numeric import Trajectory
from .formulas import Bound, p_of

SETTLED_S = 1.0
"""|χ_i| is compared with the residual set after this."""


@dataclass(frozen=True)
class Along:
    t: np.ndarray
    V4: np.ndarray
    V4dot: np.ndarray
    rhs_printed: np.ndarray
    rhs_corrected: np.ndarray
    filter_error: dict[str, float]  # η_i measured: max |ᾱ_{i+1} − α_{i+1}| for t >= 0.5 s
    max_chi_settled: float  # max over i of |χ_i| for t >= 1 s

    @property
    def violation_printed(self) -> float:
        return float(np.max(self.V4dot - self.rhs_printed))

    @property
    def violation_corrected(self) -> float:
        return float(np.max(self.V4dot - self.rhs_corrected))


def v4dot_function(deriv: Derivation, ctrl: Controller, values: dict[str, float]) -> Callable:
    """V̇4 of (54) as f(χ[..., 4], sign ξ[..., 4], Δ[..., 2], D̃[..., 2]) over numpy arrays,
    with ``.point`` the same at one point in floats and ``.exact(*point)`` at 50 digits
    (the floats taken as rationals)."""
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
    f_point = sp.lambdify(args, expr.xreplace(fixed), modules="math")
    plant = {p: values[p.name] for p in deriv.plant.params if p.name in values}
    bounds = [float(deriv.plant.bounds[i].subs(plant)) for i in steps]

    def v4dot(chi, sign_xi, delta, dtilde):
        chi, sign_xi, delta, dtilde = map(np.asarray, (chi, sign_xi, delta, dtilde))
        return f(*np.moveaxis(chi, -1, 0), *np.moveaxis(sign_xi, -1, 0),
                 *np.moveaxis(delta, -1, 0), *np.moveaxis(dtilde, -1, 0), *bounds)

    def v4dot_point(chi: list[float], sign_xi: list[float], delta: list[float],
                    dtilde: list[float]) -> float:
        """The same at one point, in plain floats (what a local search calls)."""
        return f_point(*chi, *sign_xi, *delta, *dtilde, *bounds)

    exact_bounds = [deriv.plant.bounds[i].subs({p: sp.Rational(v) for p, v in plant.items()})
                    for i in steps]
    exact_expr = expr.xreplace({g: sp.Rational(values[name]) for name, g in ctrl.gains.items()})

    def v4dot_exact(*point: float) -> sp.Float:
        subs = {a: sp.Rational(v) for a, v in zip(args, (*point, *exact_bounds), strict=True)}
        return sp.N(exact_expr.xreplace(subs), 50)

    v4dot.exact = v4dot_exact
    v4dot.point = v4dot_point
    return v4dot


def filter_errors(run: Trajectory, n: int) -> dict[str, float]:
    """η_i measured on a run: max |ᾱ_{i+1} − α_{i+1}| for t >= TRANSIENT_S (after the
    filters' start-up)."""
    after = run.t[:-1] >= TRANSIENT_S
    return {f"eta{i - 1}": float(np.max(np.abs(run.c[:-1, i - 2] - run.alpha[:, i - 2])[after]))
            for i in range(2, n + 1)}


def along_run(deriv: Derivation, ctrl: Controller, run: Trajectory, y_r: np.ndarray,
              printed: Bound, corrected: Bound, values: dict) -> Along:
    """Evaluate the proof along ``run`` (y_r at every sample of run.t)."""
    by_name = {s.name: v for s, v in values.items()}
    names = [q.name for q in ctrl.states]
    col = {n: run.c[:, i] for i, n in enumerate(names)}
    x, t = run.x, run.t
    n = ctrl.n
    chi = np.stack([x[:, 0] - y_r - col["xi1"]] +
                   [x[:, i - 1] - col[f"abar{i}"] - col[f"xi{i}"] for i in range(2, n + 1)],
                   axis=-1)
    sign_xi = np.sign(np.stack([col[f"xi{i}"] for i in range(1, n + 1)], axis=-1))
    p_values = {p: by_name[p.name] for p in deriv.plant.params if p.name in by_name}
    steps = list(ctrl.Dhat)
    d_signal = sp.Symbol("d", real=True)
    delta = np.stack([np.asarray(sp.lambdify(deriv.plant.x, deriv.plant.disturbances[i].xreplace(
        {d_signal: deriv.plant.d}).xreplace(p_values), "numpy")(*x.T), dtype=float)
        * np.ones(len(t)) for i in steps], axis=-1)
    D = np.array([float(ctrl.D[i].xreplace(values)) for i in steps])
    dhat = np.stack([col[f"Dhat{m}"] for m in range(1, len(steps) + 1)], axis=-1)
    dtilde = D - dhat
    gamma, p = by_name["gamma"], float(p_of(ctrl).xreplace(values))
    V4 = 0.5 * np.sum(chi ** 2, axis=-1) + np.sum(dtilde ** 2, axis=-1) / (2 * gamma)
    V4dot = v4dot_function(deriv, ctrl, by_name)(chi, sign_xi, delta, dtilde)
    eta = filter_errors(run, n)
    (s_p, b_p, c_p), (s_c, b_c, c_c) = printed.at(values), corrected.at(values)
    return Along(t=t, V4=V4, V4dot=V4dot, rhs_printed=-s_p * V4 - b_p * V4 ** p + c_p,
                 rhs_corrected=-s_c * V4 - b_c * V4 ** p + c_c, filter_error=eta,
                 max_chi_settled=float(np.abs(chi[t >= SETTLED_S]).max()))
