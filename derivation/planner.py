"""The planner of the planned design: a receding-horizon plan of the torque within the limit.

The planned strategy (``design(..., planned=True)``, derivation/backstepping.py) tracks
a copy of the model, m' = rhs(m, v), and this module designs the torque v that drives
it.  Every sample of period T the planner

1. moves the target lag ℓ toward ``lag``·ẏ_r|ẏ_r| (first order, time constant
   ``lag_time``), so that on a fast ramp the target r = y_r − ℓ runs behind the
   reference and a corner costs a smaller overshoot, and ℓ is not dropped at once when
   ẏ_r jumps;
2. takes the model's remainder d = rhs(m, v) − A m − B v at its state (the part the
   linear model A, B of the strict-feedback form leaves out, for the gear train the
   dead zone's d of eqs. 3-5), held over the horizon;
3. finds the ramp's steady state of the linear model with that remainder,
   x(t) = a + b t, v(t) = c + e t, with a_1 = r and b_1 = ẏ_r;
4. plans ``blocks`` torque blocks of ``block`` seconds, δv_j = v_j − v_ss(t_j), for the
   deviation δx = m − x_ss, ẟx' = A δx + B δv: minimise Σ δx_j' Q δx_j + R δv_j² with the
   discrete Riccati cost P as the last block's weight, subject to |v_j| <= ``share``·u_max;
   the bounds are boxes, so a fixed number of projected-gradient steps with momentum
   (FISTA, Beck and Teboulle 2009) from the last plan shifted by one sample gives a
   feasible plan at a known cost per sample, with no heap;
5. applies v_0 for one period and moves m by ``substeps`` RK4 steps of rhs(m, v_0).

Everything the plan needs that does not change with the state (A, B, the steady-state
map, the condensed H, its step 1/λ_max(H), K_0) is computed here from the model's
values once: the generated planner holds them as constants.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import sympy as sp


@dataclass(frozen=True)
class PlannerConfig:
    """The planner's settings (see the module docstring for each step): the model file's
    optional ``[planner]`` table, each key within :data:`RANGES`."""

    period: float = 1e-3  # s: the controller's sample period T
    block: float = 0.015  # s: one torque block of the plan
    blocks: int = 12  # blocks in the horizon (0.18 s)
    iterations: int = 20  # FISTA steps per sample
    share: float = 0.98  # |v| <= share * u_max
    position: float = 1.0  # Q's weight on δx_1 (rad^-2)
    speed: float = 1e-3  # Q's weight on δx_2
    effort: float = 1e-6  # R (N^-2 m^-2)
    lag: float = 0.036  # s^2/rad: the target lag on a ramp is lag * ẏ_r |ẏ_r|
    lag_time: float = 0.2  # s
    substeps: int = 2  # RK4 steps of the model per sample


RANGES: dict[str, tuple[float, float]] = {
    "period": (1e-6, 0.1), "block": (1e-6, 1.0), "blocks": (1, 64), "iterations": (1, 1000),
    "share": (0.01, 1.0), "position": (1e-9, 1e9), "speed": (0.0, 1e9), "effort": (1e-12, 1e9),
    "lag": (0.0, 10.0), "lag_time": (1e-6, 100.0), "substeps": (1, 100)}
"""The admissible range of each setting (both ends included); blocks, iterations and
substeps are whole numbers, and the period must also be a whole multiple of the model's
dt and at most one block."""
INTEGERS = {f.name for f in fields(PlannerConfig) if f.type in (int, "int")}


@dataclass(frozen=True)
class PlannerDesign:
    """The planner's constants for one model at its values."""

    config: PlannerConfig
    A: np.ndarray  # n × n: the linear model of the strict-feedback form
    B: np.ndarray  # n
    steady: np.ndarray  # (n + 2) × (2 + n): (a, c, e) = steady @ (r, ẏ_r, d)
    H: np.ndarray  # blocks × blocks: the condensed cost's Hessian
    K0: np.ndarray  # blocks × n: its gradient is H δv + K0 δx_0
    step: float  # 1 / λ_max(H)
    limit: float  # share * u_max (N m; inf without a limit)


class PlannerError(ValueError):
    """A model the planner cannot plan for."""


def linear_model(nominal: tuple[sp.Expr, ...], states: tuple[sp.Symbol, ...],
                 torque: sp.Symbol, values: dict[sp.Symbol, float]
                 ) -> tuple[np.ndarray, np.ndarray]:
    """A = ∂f/∂x, B = ∂f/∂v of the nominal rates f_i(m) + g_i m_{i+1} at m = 0, v = 0."""
    at = {q: 0 for q in (*states, torque)}
    f = sp.Matrix(nominal).xreplace(values)
    A = np.array(f.jacobian(sp.Matrix(states)).xreplace(at), dtype=float)
    B = np.array(f.jacobian(sp.Matrix([torque])).xreplace(at), dtype=float).ravel()
    return A, B


def steady_map(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The ramp's steady state x = a + b t, v = c + e t of x' = A x + B v + d with a_1 = r,
    b_1 = ẏ: A b + B e = 0, A a + B c + d = b.  Returns M with (a, c, e) = M (r, ẏ, d)."""
    n = len(B)
    # unknowns (a, b, c, e); rows: A b + B e = 0, A a − b + B c = −d, a_1 = r, b_1 = ẏ
    K = np.zeros((2 * n + 2, 2 * n + 2))
    K[:n, n:2 * n], K[:n, 2 * n + 1] = A, B
    K[n:2 * n, :n], K[n:2 * n, n:2 * n], K[n:2 * n, 2 * n] = A, -np.eye(n), B
    K[2 * n, 0] = K[2 * n + 1, n] = 1.0
    rhs = np.zeros((2 * n + 2, 2 + n))
    rhs[n:2 * n, 2:] = -np.eye(n)
    rhs[2 * n, 0] = rhs[2 * n + 1, 1] = 1.0
    if np.linalg.cond(K) > 1e12:
        raise PlannerError("the planner needs a plant whose linear model holds a ramp in "
                           "steady state (its steady-state equations are singular)")
    solution = np.linalg.solve(K, rhs)
    keep = [*range(n), 2 * n, 2 * n + 1]  # a, c, e
    return solution[keep]


def _discrete(A: np.ndarray, B: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """x_{j+1} = Ad x_j + Bd v_j for v held over T (Van Loan's block exponential)."""
    import scipy.linalg as sl  # here: the model loader imports this module for its settings

    n = len(B)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B
    E = sl.expm(M * T)
    return E[:n, :n], E[:n, n]


def design_planner(A: np.ndarray, B: np.ndarray, u_max: float,
                   config: PlannerConfig) -> PlannerDesign:
    """The condensed QP of step 4 and the steady-state map of step 3."""
    import scipy.linalg as sl

    n, N = len(B), config.blocks
    Ad, Bd = _discrete(A, B, config.block)
    Q = np.zeros((n, n))
    Q[0, 0], Q[1, 1] = config.position, config.speed
    try:
        P = sl.solve_discrete_are(Ad, Bd[:, None], Q, np.array([[config.effort]]))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise PlannerError(f"the planner's terminal cost has no solution ({exc}): the "
                           "linear model must be stabilisable") from None
    powers = [np.linalg.matrix_power(Ad, j) for j in range(N + 1)]
    H, K0 = config.effort * np.eye(N), np.zeros((N, n))
    for j in range(1, N + 1):  # δx_j = Ad^j δx_0 + Σ_{i<j} Ad^(j−1−i) Bd δv_i
        Gj = np.zeros((n, N))
        for i in range(j):
            Gj[:, i] = powers[j - 1 - i] @ Bd
        W = P if j == N else Q
        H += Gj.T @ W @ Gj
        K0 += Gj.T @ W @ powers[j]
    return PlannerDesign(config=config, A=A, B=B, steady=steady_map(A, B), H=H, K0=K0,
                         step=1.0 / float(np.linalg.eigvalsh(H).max()),
                         limit=config.share * u_max)
