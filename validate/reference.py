"""Reference trajectories that do not come from the generated code, and the tolerances.

* **Derivation reference**: the same sampled loop evaluated from the sympy
  expressions (:func:`derivation.numeric.simulate`) at the same step.  Both
  compute the same arithmetic in a different order, so they differ by rounding
  only, amplified by the loop over the run: ``REFERENCE_TOL`` = 1e-9, max abs
  over the run of every state's difference, in units of that state's peak
  magnitude when it exceeds 1 (the filter outputs reach 10^4 rad/s in a
  corner, where 1e-9 absolute would ask for 1e-13 relative after 5e5 steps).
  For the strategies with power terms the tolerance is at least
  ``FLOOR_RUNS`` × max_i s_i · ε^r with ε = 2^-52: near χ = 0 the power term
  s sig^r(χ) turns a rounding-level difference ε in χ into s ε^r (6e-8 at s = 4,
  r = 1/2) at every sample, so no two implementations can agree more closely than
  that; over a run the stable loop adds up a few such kicks (up to 1.7 × the floor
  seen here, over 5000 samples of Exp. 1 at moderate gains), bounded by 10 ×.
* **Step convergence**: the C loop at dt·{4, 2, 1, 1/2, 1/4}; the default dt is
  justified when its estimated error (against dt/4, times 4/3 for a first-order
  method) is at most ``CONVERGENCE_SHARE`` = 5 % of the narrowest error band
  the comparison needs: the run's own and the paper's (a band known to 5 % is
  more than the factor-of-2 rules of :mod:`validate.paper` can use).
* **Plant integration** (scipy ``solve_ivp``, DOP853, rtol = atol = 1e-12) on a
  smooth part of the run (no dead-zone edge crossed), with the C's own held
  torques: what RK4 loses at dt, tolerance ``PLANT_TOL`` = 1e-9.
* **Single precision** (a finding, not a check of the code): the float32 build
  (computing in float throughout) against the double build on the same run;
  within ``SINGLE_SHARE`` = 1 % of the run's error band on x1 or not: whether
  float32 firmware would change the result.
* **Peer simulation** (python-control): the plant as a discrete-time ``nlsys``
  (RK4 of the sympy equations) driven by the compiled controller through
  ``interconnect`` and ``input_output_response``, over the first
  ``PEER_SECONDS``: the same sampled loop assembled by another tool, so again
  rounding only: ``REFERENCE_TOL``.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass

import numpy as np

from ehbfta.codegen.binding import Library
from ehbfta.derivation.numeric import closed_loop, simulate
from ehbfta.derivation.spec import Spec

from .experiments import Experiment
from .metrics import metrics
from .runner import Result, run

REFERENCE_TOL = 1e-9
FLOOR_RUNS = 10
PLANT_TOL = 1e-9
CONVERGENCE_SHARE = 0.05
PEER_SECONDS = 0.05
SINGLE_SHARE = 0.01


def reference_tolerance(spec: Spec, strategy: str) -> float:
    """REFERENCE_TOL, or, for a strategy with power terms, the floor max_i s_i (2^-52)^r
    when that is larger."""
    if not spec.strategies[strategy].power_exponents:
        return REFERENCE_TOL
    s_max = max(v for k, v in spec.values.items() if re.fullmatch(r"s\d+", k))
    return max(REFERENCE_TOL, FLOOR_RUNS * s_max * np.finfo(float).eps ** spec.values["r"])


def state_difference(a: np.ndarray, b: np.ndarray) -> float:
    """max |a − b| over samples, each state in units of max(1, its peak |a|)."""
    scale = np.maximum(np.abs(a).max(axis=0), 1.0)
    return float((np.abs(a - b) / scale).max())


@dataclass(frozen=True)
class Agreement:
    """Largest differences between two computations of one run."""

    what: str
    experiment: str
    strategy: str
    max_state_diff: float  # see state_difference
    max_u_rel_diff: float  # max |Δu| / peak |u|
    tolerance: float
    samples: int
    finding: bool = False  # a property of the controller (float32), not a check of the code

    @property
    def ok(self) -> bool:
        return self.max_state_diff <= self.tolerance


REFERENCE_HORIZON = 1.5
"""s: the derivation's Python reference reruns this much of each run (its Python
loop is far slower a step than the C): the transient and the first corner of every
reference (1 s; 0.4π s)."""


def derivation_reference(spec: Spec, result: Result, horizon: float = REFERENCE_HORIZON,
                         samples: int | None = None) -> Agreement:
    """The run's first ``horizon`` s (at most ``samples`` samples) recomputed from the sympy
    expressions (same dt, same values)."""
    e = result.experiment
    _, y, yd = e.samples(result.dt)
    n = min(len(y), round(horizon / result.dt), samples or len(y))
    y, yd = y[:n], yd[:n]
    ref = simulate(spec, result.strategy, y, yd, result.dt)
    diff = state_difference(np.hstack([result.x[:n + 1], result.c[:n + 1]]),
                            np.hstack([ref.x, ref.c]))
    du = np.abs(result.u[:n] - ref.u).max() / max(np.abs(ref.u).max(), 1e-300)
    return Agreement("derivation (sympy -> Python) reference", e.name, result.strategy,
                     float(diff), float(du), reference_tolerance(spec, result.strategy), len(y))


@dataclass(frozen=True)
class Convergence:
    experiment: str
    strategy: str
    dts: tuple[float, ...]
    errors: tuple[float, ...]  # max |x1(dt) − x1(finest)| on the coarsest grid
    orders: tuple[float, ...]  # observed order between successive dts
    default_error: float  # estimated error of the default dt
    band: float  # the narrowest band to resolve: the run's, or the paper's if narrower
    ok: bool


def convergence(lib: Library, spec: Spec, experiment: Experiment, paper_band: float,
                strategy: str = "finite_time") -> Convergence:
    """Halve the step four times around the default and measure x1 against the finest."""
    dt0 = spec.values["dt"]
    factors = (4, 2, 1, 0.5, 0.25)
    runs = [run(lib, spec, experiment, strategy, dt=dt0 * f) for f in factors]
    coarse = runs[0].t
    finest = np.interp(coarse, runs[-1].t, runs[-1].x[:, 0])
    errors = tuple(float(np.abs(np.interp(coarse, r.t, r.x[:, 0]) - finest).max())
                   for r in runs[:-1])
    orders = tuple(float(np.log2(a / b)) if b > 0 else float("nan")
                   for a, b in itertools.pairwise(errors))
    default_error = errors[2] * 4 / 3  # first-order Richardson estimate of |x(dt0) − x(0)|
    band = min(metrics(runs[2]).band, paper_band)
    return Convergence(experiment.name, strategy, tuple(dt0 * f for f in factors[:-1]),
                       errors, orders, default_error, band,
                       default_error <= CONVERGENCE_SHARE * band)


def single_precision(lib: Library, spec: Spec, result: Result) -> Agreement:
    """The same run through the float32 functions of the library."""
    single = run(Library(lib.path, "float32"), spec, result.experiment, result.strategy)
    diff = float(np.abs(single.x[:, 0].astype(float) - result.x[:, 0]).max())
    du = float(np.abs(single.u.astype(float) - result.u).max() / np.abs(result.u).max())
    return Agreement("float32 build (controller and plant step in float) vs double, x1",
                     result.experiment.name,
                     result.strategy, diff, du, SINGLE_SHARE * metrics(result).band,
                     len(result.u), finding=True)


def smooth_window(result: Result, spec: Spec, length: int) -> slice:
    """The first ``length`` samples after 0.1 s in which θ crosses no dead-zone edge."""
    n0 = spec.values["N0"]
    edges = [0.0, spec.values.get("alpha", spec.values.get("alpha_r"))]
    if "alpha_l" in spec.values:
        edges.append(-spec.values["alpha_l"])
    theta = result.x[:, 2] - n0 * result.x[:, 0]
    side = sum(np.sign(theta - edge) for edge in edges)
    changes = np.flatnonzero(np.diff(side) != 0)
    start = round(0.1 / result.dt)
    for k in [start, *(c + 1 for c in changes if c + 1 >= start)]:
        later = changes[changes >= k]
        if later.size == 0 or later[0] - k >= length:
            return slice(k, k + length)
    raise ValueError("no smooth window of that length")


def plant_integration(spec: Spec, result: Result, length: int = 1000) -> Agreement:
    """RK4 against solve_ivp (DOP853) on a smooth window, with the run's held torques."""
    from scipy.integrate import solve_ivp  # here: a run whose results are cached needs none

    window = smooth_window(result, spec, length)
    loop = closed_loop(spec, result.strategy, spec.values, result.dt)
    x = result.x[window.start]
    worst = 0.0
    for k in range(window.start, window.stop):
        u = float(result.u[k])
        sol = solve_ivp(lambda _t, s, u=u: loop.plant_rate(tuple(s), u), (0.0, result.dt), x,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        worst = max(worst, float(np.abs(x - result.x[k + 1]).max()))
    return Agreement(f"plant RK4 vs solve_ivp DOP853 on t = {window.start * result.dt:.4g}"
                     f"..{window.stop * result.dt:.4g} s", result.experiment.name,
                     result.strategy, worst, 0.0, PLANT_TOL, length)


def peer(lib: Library, spec: Spec, result: Result, seconds: float = PEER_SECONDS) -> Agreement:
    """python-control: plant nlsys + compiled controller, interconnected, vs the C run."""
    import control as ct  # here: its import takes a second, and a cached run needs none

    from .systems import loop_system

    e, strategy, dt = result.experiment, result.strategy, result.dt
    n = round(seconds / dt)
    n_x = result.x.shape[1]
    t = np.arange(n) * dt
    y_r, yd_r = e.reference(t)
    response = ct.input_output_response(loop_system(spec, lib, strategy, dt), t,
                                        np.vstack([y_r, yd_r]),
                                        X0=np.concatenate([result.x[0], result.c[0]]))
    states = response.states.T  # plant states first, then the controller's
    diff = state_difference(np.hstack([result.x[:n], result.c[:n]]), states)
    u = response.outputs[n_x]
    du = np.abs(u[:-1] - result.u[:n - 1]).max() / max(np.abs(result.u[:n]).max(), 1e-300)
    return Agreement(f"python-control peer, first {seconds:g} s", e.name, strategy,
                     float(diff), float(du), reference_tolerance(spec, strategy), n)
