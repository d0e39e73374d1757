"""An independent check of the causal bound and the time-invariant floor: the same
problems on the plant's linear model, solved as linear programs to their global optima.

The causal bound (:func:`~ehbfta.validate.optimal.causal_bound`) is a nonconvex program
solved by IPOPT from a start, so its optimum is local.  On a plant whose model is linear
(the gear train with the dead zone replaced by its known part hθ: the mesh model the
design uses, eqs. 3-6 without d) the same problem is convex, and as a linear program it
has a certified global optimum.  Here it is written independently of casadi and RK4:

* the linear model ẋ = A x + B u from the plant's equations with every element replaced
  by its known part (:func:`linear_model`), discretised exactly over each substep
  (matrix exponential, u held over each knot of the optimiser's grid);
* x1 at every substep is a linear map of the knot torques (a lower-triangular matrix of
  the model's step response), from rest;
* variables: the two torque histories and the bound E; |u| <= u_max; the histories equal
  over the knots where the references agree; |x1 − y_r| <= E at every substep of the
  window, for both references; minimise E (HiGHS, through scipy).

The optimiser's own value on the same linear plant must match the program's optimum
(``tests/test_optimal.py``): a discretisation, a constraint or a solve that is wrong in
one of them makes the two differ.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg
import sympy as sp
from scipy.optimize import linprog
from scipy.sparse import csr_matrix, hstack, vstack

from ehbfta.derivation.derive import Derivation
from ehbfta.derivation.spec import Spec

from . import optimal
from .experiments import Experiment


@dataclass(frozen=True)
class Linear:
    """ẋ = A x + B u at the model's values."""

    A: np.ndarray
    B: np.ndarray


def linear_model(deriv: Derivation) -> tuple[Linear, tuple[sp.Expr, ...]]:
    """The plant's known model (every element replaced by its known part, disturbances
    by 0) as (A, B) at the model's values, and its rates ẋ(x, u) as sympy; a ValueError
    when the known model is not linear in the states and the input."""
    plant = deriv.plant
    known = {name: part.known for name, part in plant.parts.items()}
    rates = tuple(r.xreplace(known) for r in plant.rates)
    given = deriv.model.plant_values()
    values = {p: given[p.name] for p in plant.params
              if p.name in given and np.isfinite(given[p.name])}
    A = sp.Matrix(rates).jacobian(plant.x)
    B = sp.Matrix(rates).jacobian([plant.u])
    if (A.free_symbols | B.free_symbols) & {*plant.x, plant.u}:
        raise ValueError(f"{deriv.model.name}: the plant's known model is not linear")
    return (Linear(np.array(A.xreplace(values), dtype=float),
                   np.array(B.xreplace(values), dtype=float)), rates)


def linear_spec(spec: Spec, rates: tuple[sp.Expr, ...]) -> Spec:
    """``spec`` whose optimiser plant is the known linear model (for the IPOPT side of the
    comparison: the same problem as the program's)."""
    return replace(spec, plant=replace(spec.plant, smooth_rhs=rates))


def _hold(model: Linear, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d) of the exact zero-order hold over h s: expm of [[A, B], [0, 0]] h."""
    n = model.A.shape[0]
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n:] = model.A * h, model.B * h
    step = scipy.linalg.expm(block)
    return step[:n, :n], step[:n, n:]


def response(model: Linear, grid: optimal.Grid) -> np.ndarray:
    """x1 at every substep end (rows) for a unit torque held over each knot alone
    (columns), from rest: the linear map from the knot torques to x1 on the optimiser's
    grid."""
    s, knots = optimal.SUBSTEPS, grid.n
    _, lengths = grid.substeps()
    holds = {h: _hold(model, h) for h in set(lengths)}
    out = np.zeros((knots * s, knots))
    for k in range(knots):
        x = np.zeros((model.A.shape[0], 1))
        for j in range(k * s, knots * s):  # nothing before knot k; u = 1 on it, 0 after
            ad, bd = holds[lengths[j]]
            x = ad @ x + (bd if j < (k + 1) * s else 0.0)
            out[j, k] = x[0, 0]
    return out


def causal_lp(model: Linear, experiment: Experiment, u_max: float) -> float:
    """The causal bound of ``experiment`` on the linear model: the global optimum E of the
    linear program (module docstring), over the same knots (a node at the corner),
    substeps, window and horizon as :func:`~ehbfta.validate.optimal.causal_bound`."""
    until, grid = optimal.causal_grid(experiment)
    knots, shared = grid.n, grid.knots_by(until)
    references = [experiment.reference, experiment.continued]
    g_all = response(model, grid)
    times, _ = grid.substeps()
    window = optimal.window_test(experiment)
    blocks, rhs = [], []
    for r, reference in enumerate(references):
        y = reference(times)[0]
        inside = window(times, y) if window else np.ones(len(times), bool)
        g = g_all[inside]
        for sign in (1.0, -1.0):  # sign·(G u − y) − E <= 0
            u_part = np.zeros((g.shape[0], 2 * knots))
            u_part[:, r * knots:(r + 1) * knots] = sign * g
            blocks.append(hstack([csr_matrix(u_part), csr_matrix(-np.ones((g.shape[0], 1)))]))
            rhs.append(sign * y[inside])
    eq = np.zeros((shared, 2 * knots + 1))
    eq[np.arange(shared), np.arange(shared)] = 1.0
    eq[np.arange(shared), knots + np.arange(shared)] = -1.0
    cost = np.zeros(2 * knots + 1)
    cost[-1] = 1.0
    bounds = [(-u_max, u_max)] * (2 * knots) + [(0, None)]
    result = linprog(cost, A_ub=vstack(blocks).tocsr(), b_ub=np.concatenate(rhs),
                     A_eq=csr_matrix(eq), b_eq=np.zeros(shared), bounds=bounds,
                     method="highs")
    if result.status != 0:
        raise RuntimeError(f"the linear program did not solve: {result.message}")
    return float(result.x[-1])


def floor_lp(model: Linear, experiment: Experiment, u_max: float) -> float:
    """The time-invariant floor of a ramp on the linear model (the global optimum of
    :func:`~ehbfta.validate.optimal.time_invariant_floor`'s problem): one torque history,
    x1 − y_r equal to a free constant ℓ at every substep from TRANSIENT_S to the corner,
    |x1 − y_r| <= E over the window; minimise E, on the causal bound's grid (the floor's)."""
    until, grid = optimal.causal_grid(experiment)
    knots = grid.n
    g = response(model, grid)
    times, _ = grid.substeps()
    y = experiment.reference(times)[0]
    window = optimal.window_test(experiment)
    inside = window(times, y) if window else np.ones(len(times), bool)
    # variables (u_1..u_n, ℓ, E); sign·(G u − y) − E <= 0 over the window
    rows = [np.hstack([sign * g[inside], np.zeros((int(inside.sum()), 1)),
                       -np.ones((int(inside.sum()), 1))]) for sign in (1.0, -1.0)]
    steady = (times >= optimal.TRANSIENT_S - 1e-12) & (times <= until + 1e-12)
    eq = np.hstack([g[steady], -np.ones((int(steady.sum()), 1)),
                    np.zeros((int(steady.sum()), 1))])  # G u − ℓ = y there
    cost = np.zeros(knots + 2)
    cost[-1] = 1.0
    result = linprog(cost, A_ub=csr_matrix(np.vstack(rows)),
                     b_ub=np.concatenate([y[inside], -y[inside]]), A_eq=csr_matrix(eq),
                     b_eq=y[steady], bounds=[(-u_max, u_max)] * knots + [(None, None),
                                                                        (0, None)],
                     method="highs")
    if result.status != 0:
        raise RuntimeError(f"the linear program did not solve: {result.message}")
    return float(result.x[-1])
