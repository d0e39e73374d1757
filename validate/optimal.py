"""The physical benchmark: the best tracking the plant allows under a torque limit.

For one experiment and one limit u_max, an optimal-control problem chooses the
torque u(t), |u| <= u_max, knowing the whole reference in advance, to minimise
the paper's metric, the largest |e1| = |x1 − y_r| after the initial
transient (t >= 0.5 s, :data:`WINDOW`), and, as a second objective, ∫ e1² dt
over the run (alone for Exp. 3: its steps force |e1| = 0.2 at each step, so a
bound over the run means nothing there).

The window is t >= 0.5 s for Exp. 2 too, although its band claim is taken near
y_r = 0: the paper says the error stays "close to 0" away from zero as well,
and a bound near zero alone is reached best by letting the load swing away from
the reference in between, at an RMS error many times that of the best ∫ e1².
A bound after the transient also bounds the error near zero; the report gives
both.

Method (casadi + IPOPT, direct multiple shooting; the knot map and its derivatives are
compiled to C with the project's compiler, :func:`~ehbfta.codegen.build.compiler`):

* u is held over knots of ``KNOT_DT`` = 10 ms; the plant (eq. 1) advances over
  a knot by ``SUBSTEPS`` = 2 RK4 steps, and the error is constrained at every
  substep (5 ms), so the optimiser sees the error between knots (finer knots
  with more substeps each barely improve the replayed bound);
* the dead zone's two kinks are rounded over δ = ``DELTA`` rad
  (:func:`ehbfta.derivation.plant.smoothed_torque`) so that IPOPT has
  derivatives; the plant starts at rest, as every run does;
* stage 1 minimises ∫ e1² (a start); stage 2, warm-started from it, minimises
  the bound E with −E <= e1 <= E on the window, plus ``TIE_BREAK`` = 1e-3 times
  the mean e1²: the second objective, which only chooses among the torque
  histories that reach (nearly) the same bound (its share of the objective is
  negligible beside the bound).

The optimal u is then **replayed on the true plant** (sharp dead zone, the
generated RK4 step at the model's dt, u held over each knot) and what is
reported is the replay, not the optimiser's own number.

The result is a local optimum found with full preview, not a proven lower bound;
report.md says so in :data:`ehbfta.validate.report.BENCHMARK_INTRO`.
"""

from __future__ import annotations

import math
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, replace
from typing import Self

import casadi as ca
import numpy as np
import sympy as sp

from ehbfta.base.cache import Items, dataclass_schema, register
from ehbfta.base.names import BENCHMARK, CAUSAL
from ehbfta.codegen.binding import Library
from ehbfta.codegen.build import compiler
from ehbfta.codegen.sx import to_sx
from ehbfta.derivation.plant import THETA as PLANT_THETA
from ehbfta.derivation.plant import U, X, motion, smoothed_torque
from ehbfta.derivation.spec import Spec

from . import paper
from .experiments import ALTERNATIVES, Experiment, Signal
from .metrics import metrics
from .paper import Window
from .runner import try_run

KNOT_DT = 1e-2
SUBSTEPS = 2
DELTA = 1e-4
TIE_BREAK = 1e-3
WINDOW = {"exp1": "after", "exp2": "after"}
"""Experiment -> the window (key of paper.WINDOWS) of the bound; others: ∫ e1² only."""
MAX_ITER = 3000


class _Torques:
    """JSON for a result that holds knot torques ``u`` as an array (the cache stores it)."""

    u: np.ndarray

    def to_json(self) -> dict:
        return asdict(self) | {"u": self.u.tolist()}  # type: ignore[call-overload]

    @classmethod
    def from_json(cls, data: dict) -> Self:
        return cls(**(data | {"u": np.array(data["u"])}))


@dataclass(frozen=True)
class Benchmark(_Torques):
    """The best open-loop trajectory found for one experiment and torque limit."""

    experiment: str
    u_max: float
    window: str | None  # key of paper.WINDOWS that max_e1 is taken over (None: no band)
    knot_dt: float
    u: np.ndarray  # torque held over [k knot_dt, (k + 1) knot_dt)
    max_e1: float  # max |e1| over the window, replayed on the true plant
    rms_e1: float  # RMS of e1 over the run, replayed
    optimiser_max_e1: float  # the optimiser's own max |e1| on its grid (smoothed plant)
    status: str
    iterations: int
    seconds: float


def _smooth_rhs(spec: Spec) -> ca.Function:
    """ẋ(x, u) of eq. (1) with the smoothed dead zone, at the model's values, u unclipped."""
    delta = sp.Symbol("delta", positive=True)
    rhs = motion(smoothed_torque(spec.plant.gear_train, PLANT_THETA, delta), U)
    x, u = ca.SX.sym("x", len(X)), ca.SX.sym("u")
    values = {p: ca.SX(spec.values[p.name]) for p in spec.plant.params}
    env = {s: x[i] for i, s in enumerate(X)} | {U: u, delta: ca.SX(DELTA)} | values
    return ca.Function("rhs", [x, u], [ca.vertcat(*[to_sx(e, env) for e in rhs])])


def _knot(rhs: ca.Function, jit_dir: str) -> ca.Function:
    """(x, u) -> (x after one knot, x1 at each of the SUBSTEPS substeps), compiled to C in
    ``jit_dir`` with its derivatives (IPOPT evaluates them faster than casadi's virtual
    machine does; at -O2 the Hessian takes a third of its time at -O0, and the compile
    a fraction of a second more)."""
    x, u = ca.SX.sym("x", len(X)), ca.SX.sym("u")
    h = KNOT_DT / SUBSTEPS
    xs, x1 = x, []
    for _ in range(SUBSTEPS):
        k1 = rhs(xs, u)
        k2 = rhs(xs + h / 2 * k1, u)
        k3 = rhs(xs + h / 2 * k2, u)
        k4 = rhs(xs + h * k3, u)
        xs = xs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        x1.append(xs[0])
    cc = compiler()
    # the files go with jit_dir (casadi's own clean-up would run after it is gone)
    jit = {"jit": True, "compiler": "shell", "jit_cleanup": False,
           "jit_options": {"compiler": cc, "linker": cc, "flags": ["-O2"],
                           "directory": jit_dir, "cleanup": False, "verbose": False}}
    return ca.Function("knot", [x, u], [xs, ca.vertcat(*x1)], jit)


def _ipopt(opti: ca.Opti) -> None:
    opti.solver("ipopt", {"expand": False, "print_time": False, "ipopt.print_level": 0,
                          "ipopt.sb": "yes", "ipopt.max_iter": MAX_ITER,
                          "ipopt.tol": 1e-7,
                          "ipopt.acceptable_tol": 1e-4, "ipopt.acceptable_iter": 5})


@dataclass(frozen=True)
class _Solution:
    u: list[np.ndarray]  # (n,) knot torques, one history per reference
    bound: float  # max |e1| on the window at the substeps (over all substeps without one)
    status: str
    iterations: int


def shared_knots(references: Sequence[Signal], n: int) -> int:
    """How many knots from t = 0 start where every reference gives the same (y_r, ẏ_r): a
    controller that sees only those cannot tell the references apart before then."""
    t = np.arange(n) * KNOT_DT
    first = references[0](t)
    same = np.ones(n, bool)
    for reference in references[1:]:
        other = reference(t)
        same &= np.isclose(first[0], other[0], rtol=0, atol=1e-12)
        same &= np.isclose(first[1], other[1], rtol=0, atol=1e-12)
    return int(np.argmin(same)) if not same.all() else n


def _solve(spec: Spec, n: int, references: Sequence[Signal], window: Window | None,
           u_max: float, shared: int = 0) -> _Solution:
    """The stages of the module docstring over n knots from rest at t = 0, for one torque
    history per reference that agree over the first ``shared`` knots; the bound is the
    largest error over all of them."""
    with tempfile.TemporaryDirectory(prefix="ehb-ocp-") as jit_dir:
        sub = (np.arange(n * SUBSTEPS) + 1) * (KNOT_DT / SUBSTEPS)  # substep ends
        knot = _knot(_smooth_rhs(spec), jit_dir).map(n)
        opti = ca.Opti()
        stage = opti.parameter()
        bound = opti.variable()
        us, es, masks, ise = [], [], [], 0
        for reference in references:
            y_sub, _ = reference(sub)
            in_window = window(sub, y_sub) if window else np.zeros(len(sub), bool)
            x = opti.variable(len(X), n + 1)
            u = opti.variable(1, n)
            x_next, x1 = knot(x[:, :-1], u)
            opti.subject_to(x[:, 1:] == x_next)
            opti.subject_to(x[:, 0] == 0)
            if np.isfinite(u_max):
                opti.subject_to(opti.bounded(-u_max, u, u_max))
            if us and shared:
                opti.subject_to(u[:shared] == us[0][:shared])  # non-anticipative
            e = ca.vec(x1) - y_sub  # x1 is SUBSTEPS x n: vec() is in time order
            ise += ca.sumsqr(e) * (KNOT_DT / SUBSTEPS)
            y_knots, yd_knots = reference(np.arange(n + 1) * KNOT_DT)
            for row, guess in enumerate((y_knots, yd_knots, spec.values["N0"] * y_knots,
                                         spec.values["N0"] * yd_knots)):
                opti.set_initial(x[row, :], guess)
            if in_window.any():
                opti.subject_to(opti.bounded(-bound, e[np.flatnonzero(in_window)], bound))
            us.append(u)
            es.append(e)
            masks.append(in_window)
        mask, e = np.concatenate(masks), ca.vertcat(*es)
        # one NLP for both stages (built and expanded once): stage = 1 minimises ∫ e1²;
        # stage = 0 the bound, with ∫ e1² as the tie-break among the histories that reach it
        mean_ise = ise / (len(references) * n * KNOT_DT)
        opti.minimize(stage * ise + (1 - stage) * (bound + TIE_BREAK * mean_ise))
        _ipopt(opti)
        opti.set_value(stage, 1)
        opti.set_initial(bound, 10.0)
        sol = opti.solve_limited()
        iterations = int(sol.stats()["iter_count"])
        if mask.any():
            opti.set_initial(sol.value_variables())
            opti.set_initial(bound, float(np.abs(sol.value(e))[mask].max()))
            opti.set_value(stage, 0)
            sol = opti.solve_limited()
            iterations += int(sol.stats()["iter_count"])
        errors = np.abs(np.asarray(sol.value(e)).ravel())
        return _Solution([np.atleast_1d(np.asarray(sol.value(u)).ravel()) for u in us],
                         float(errors[mask].max() if mask.any() else errors.max()),
                         str(sol.stats()["return_status"]), iterations)


def _window(experiment: Experiment) -> Window | None:
    key = WINDOW.get(experiment.name)
    return paper.WINDOWS[key][1] if key else None


def optimise(spec: Spec, experiment: Experiment, u_max: float) -> _Solution:
    """The best torque history with the whole reference known in advance."""
    n = round(experiment.duration / KNOT_DT)
    return _solve(spec, n, [experiment.reference], _window(experiment), u_max)


def held(u_knots: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The knot torque in force at each time t (held over each knot)."""
    return u_knots[np.minimum((t / KNOT_DT + 1e-9).astype(int), len(u_knots) - 1)]


def replay(lib: Library, spec: Spec, experiment: Experiment, u_knots: np.ndarray,
           dt: float) -> np.ndarray:
    """x at t_k = k dt (N+1 rows) of the true plant (the compiled C) driven open loop by
    the knot torques."""
    t = experiment.times(dt)
    # the knot torques respect their own limit: the replay plant clips nothing
    p_p = [np.inf if p.name == "u_max" else spec.values[p.name] for p in spec.plant.params]
    return lib.plant_run(np.zeros(len(X)), held(u_knots, t[:-1]), p_p, dt)


def _replayed(lib: Library, spec: Spec, experiment: Experiment, u: np.ndarray
              ) -> tuple[float, float]:
    """(max |e1| over the window, RMS e1) of knot torques replayed on the true plant."""
    dt = spec.values["dt"]
    x = replay(lib, spec, experiment, u, dt)
    t = np.arange(len(x)) * dt
    y_r, _ = experiment.reference(t)
    e1 = x[:, 0] - y_r
    window = _window(experiment)
    mask = window(t, y_r) if window else np.ones(len(t), bool)
    return float(np.abs(e1[mask]).max()), float(np.sqrt(np.mean(e1 ** 2)))


def benchmark(lib: Library, spec: Spec, experiment: Experiment, u_max: float) -> Benchmark:
    """Optimise, then replay on the true plant (``lib``, the compiled C of ``spec``) at the
    model's dt (what is reported)."""
    start = time.perf_counter()
    best = optimise(spec, experiment, u_max)
    max_e1, rms_e1 = _replayed(lib, spec, experiment, best.u[0])
    return Benchmark(experiment.name, float(u_max), WINDOW.get(experiment.name), KNOT_DT,
                     best.u[0], max_e1, rms_e1, best.bound, best.status, best.iterations,
                     time.perf_counter() - start)


CAUSAL_AFTER = 1.5
"""s: the causal bound's problem ends this long after the references part."""
CAUSAL_NOTE = """The full-preview benchmark knows every corner in advance.  A controller that
sees only y_r(t) and ẏ_r(t) cannot tell the experiment's reference from one that goes on
smoothly past its first corner (Exp. 1: the ramp continued; Exp. 2: 2 sin 2.5t), until the
corner: whatever it does before, it does for both.  The causal bound is the same
optimal-control problem for both references at once, with one torque history each,
equal until the references differ, minimising the larger of the two bounds; each
controller is scored on both references the same way.  It is a local optimum like the
benchmark; it uses the first corner only and the window up to 1.5 s after it (later
corners and a longer window could only raise it)."""


@dataclass(frozen=True)
class CausalBound(_Torques):
    """The best any controller that sees only y_r(t), ẏ_r(t) can reach on two references
    it cannot tell apart before the experiment's first corner (the experiment's and
    :data:`~ehbfta.validate.experiments.ALTERNATIVES`'): one torque history per reference,
    the same until the references differ, minimising the larger of the two bounds."""

    experiment: str
    u_max: float
    knot_dt: float
    shared_until: float  # s: the torque histories agree over [0, shared_until)
    u: np.ndarray  # (2, n) the two knot torque histories
    max_e1: float  # the larger of the two replayed bounds
    per_reference: dict[str, float]  # replayed max |e1| on the window, per reference
    optimiser_max_e1: float
    status: str
    iterations: int
    seconds: float


# what a cached benchmark or causal bound must hold (ehbfta.base.cache), checked for
# every reader: the pipeline's jobs, limits and tune; u: one torque history (per reference)
register(BENCHMARK, dataclass_schema(Benchmark, u=Items(float)))
register(CAUSAL, dataclass_schema(CausalBound, u=Items(Items(float), 2, 2)))


def causal_bound(lib: Library, spec: Spec, experiment: Experiment, u_max: float
                 ) -> CausalBound:
    """Optimise both references together (non-anticipative torques), replay each."""
    start = time.perf_counter()
    references = {experiment.name: experiment.reference,
                  "continued": ALTERNATIVES[experiment.name]}
    n = round(experiment.duration / KNOT_DT)
    shared = shared_knots(list(references.values()), n)
    # only the window up to CAUSAL_AFTER past the corner: a bound over part of the window
    # is still a lower bound on the whole window's, and the problem is half the size
    n = min(n, shared + round(CAUSAL_AFTER / KNOT_DT))
    short = replace(experiment, duration=n * KNOT_DT)
    best = _solve(spec, n, list(references.values()), _window(experiment), u_max, shared)
    per = {name: _replayed(lib, spec, replace(short, reference=ref), u)[0]
           for (name, ref), u in zip(references.items(), best.u, strict=True)}
    return CausalBound(experiment.name, float(u_max), KNOT_DT, shared * KNOT_DT,
                       np.array(best.u), max(per.values()), per, best.bound, best.status,
                       best.iterations, time.perf_counter() - start)


def on_continuation(lib: Library, spec: Spec, experiment: Experiment, strategy: str,
                    values: Mapping[str, float] | None = None) -> float:
    """A strategy's max |e1| after the transient on the experiment's continuation (the
    causal bound's second reference, what the controllers are scored on beside the
    experiment's own); inf when the run blows up or loses the reference."""
    alternative = replace(experiment, reference=ALTERNATIVES[experiment.name])
    r = try_run(lib, spec, alternative, strategy, values=values)
    return math.inf if r is None or r.lost else metrics(r).max_after


@dataclass(frozen=True)
class Trace:
    """A benchmark's replay at the model's dt: what figures and recordings draw."""

    t: np.ndarray  # (N+1,)
    x1: np.ndarray  # (N+1,)
    e1: np.ndarray  # (N+1,)
    u: np.ndarray  # (N,) the knot torque held at each step


def trace(lib: Library, spec: Spec, experiment: Experiment, bench: Benchmark) -> Trace:
    dt = spec.values["dt"]
    x = replay(lib, spec, experiment, bench.u, dt)
    t = np.arange(len(x)) * dt
    return Trace(t, x[:, 0], x[:, 0] - experiment.reference(t)[0], held(bench.u, t[:-1]))
