"""An independent check of the causal bound: the same problem on the plant's linear model,
solved as a linear program to its global optimum.

The causal bound (:func:`~ehbfta.validate.optimal.causal_bound`) is a nonconvex program
solved by IPOPT from a start, so its optimum is local.  On a plant whose model is linear
(the gear train with the dead zone replaced by its known part hθ: the mesh model the
design uses, eqs. 3-6 without d) the same problem is convex, and as a linear program it
has a certified global optimum.  Here it is written independently of casadi and RK4:

* the linear model ẋ = A x + B u from the plant's equations with every element replaced
  by its known part (:func:`linear_model`), discretised exactly over each substep
  (matrix exponential, u held over each knot of ``KNOT_DT`` as the optimiser holds it);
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

from . import optimal, paper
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
    values = {p: v for p in plant.params if (v := deriv.model.plant_values().get(p.name))
              is not None and np.isfinite(v)}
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


def causal_lp(model: Linear, experiment: Experiment, u_max: float) -> float:
    """The causal bound of ``experiment`` on the linear model: the global optimum E of the
    linear program (module docstring), over the same knots, substeps, window and horizon
    as :func:`~ehbfta.validate.optimal.causal_bound`."""
    if experiment.continued is None:
        raise ValueError(f"{experiment.name}: no corner to continue past")
    references = [experiment.reference, experiment.continued]
    knots = round(experiment.duration / optimal.KNOT_DT)
    shared = optimal.shared_knots(references, knots)
    knots = min(knots, shared + round(optimal.CAUSAL_AFTER / optimal.KNOT_DT))
    s, h = optimal.SUBSTEPS, optimal.KNOT_DT / optimal.SUBSTEPS
    n = model.A.shape[0]
    # exact zero-order hold over one substep: expm of [[A, B], [0, 0]] h
    block = np.zeros((n + 1, n + 1))
    block[:n, :n], block[:n, n:] = model.A * h, model.B * h
    step = scipy.linalg.expm(block)
    ad, bd = step[:n, :n], step[:n, n:]
    markov, x = [], bd
    for _ in range(knots * s):  # x1 after j substeps of a unit torque held from substep 0
        markov.append(x[0, 0])
        x = ad @ x
    markov = np.array(markov)
    # x1 at substep j (1-based) = Σ_m<j markov[j−1−m] u[m // s]
    rows = knots * s
    response = np.zeros((rows, knots))
    for j in range(1, rows + 1):
        m = np.arange(j)
        np.add.at(response[j - 1], m // s, markov[j - 1 - m])
    times = np.arange(1, rows + 1) * h
    key = optimal.window_of(experiment)
    window = paper.WINDOWS[key][1] if key else None
    blocks, rhs = [], []
    for r, reference in enumerate(references):
        y = reference(times)[0]
        inside = window(times, y) if window else np.ones(rows, bool)
        g = response[inside]
        for sign in (1.0, -1.0):  # sign·(G u − y) − E <= 0
            u_part = np.zeros((g.shape[0], 2 * knots))
            u_part[:, r * knots:(r + 1) * knots] = sign * g
            blocks.append(hstack([csr_matrix(u_part), csr_matrix(-np.ones((g.shape[0], 1)))]))
            rhs.append(sign * y[inside])
    a_ub = vstack(blocks).tocsr()
    b_ub = np.concatenate(rhs)
    eq = np.zeros((shared, 2 * knots + 1))
    eq[np.arange(shared), np.arange(shared)] = 1.0
    eq[np.arange(shared), knots + np.arange(shared)] = -1.0
    cost = np.zeros(2 * knots + 1)
    cost[-1] = 1.0
    bounds = [(-u_max, u_max)] * (2 * knots) + [(0, None)]
    result = linprog(cost, A_ub=a_ub, b_ub=b_ub, A_eq=csr_matrix(eq), b_eq=np.zeros(shared),
                     bounds=bounds, method="highs")
    if result.status != 0:
        raise RuntimeError(f"the linear program did not solve: {result.message}")
    return float(result.x[-1])
