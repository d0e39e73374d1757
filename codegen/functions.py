"""casadi Functions for the sampled-data closed loop, built from the derivation's spec.

Per strategy (``ft``: finite-time, ``star``: the "*" design, ``sat``: the
saturation-aware finite-time design):

* ``controller_prepare(p_c) -> q_c`` and ``plant_prepare(p_p) -> q_p``: the derived
  parameters (:mod:`derivation.prepared`), computed once when the parameters change;
  every function below takes q_c, q_p, never p_c, p_p;
* ``controller_update(x, y_r, yd_r, c, q_c, dt) -> (u, c_next, alpha)``: one
  sample of the deployable controller: α_2..α_n and u in order (eqs. 19, 29,
  40, 49), then one explicit Euler step of the controller state
  c = (ᾱ_2..ᾱ_n, ξ_1..ξ_n, D̂_1, D̂_2) (eqs. 10, 13, 23, 34, 44, 50, 51);
* ``controller_init(x, y_r, yd_r, q_c) -> c0``: ᾱ_i(0) = α_i(0) (eq. 10), ξ = D̂ = 0;
* ``plant_step(x, u, q_p, dt) -> x_next``: one RK4 step of eq. (1) with the dead
  zone (2), u held (zero-order hold);
* ``closed_loop_step(s, y_r, yd_r, q_c, q_p, dt) -> (s_next, u, alpha)`` with
  s = (x, c): controller_update, then plant_step.

The plant step does not depend on the strategy and is generated once.  |χ|^r is
evaluated by square roots when the model fixes r as a fraction (the presets: r = 1/2),
else as exp(r log|χ|); tanh by one exp (see :mod:`.sx`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import sympy as sp

from ehbfta.base.names import DOUBLE, FINITE_TIME, PRECISIONS, SHORT
from ehbfta.derivation.planner import PlannerDesign
from ehbfta.derivation.prepared import Derived, Prepared, prepare
from ehbfta.derivation.spec import ObserverSpec, PlantSpec, Spec, StrategySpec

from .planner import model_rates, plan_function, planner_design
from .sx import Ready, tanh_by_exp, to_sx

OPTIONS = {"cse": True}


@dataclass(frozen=True)
class Sizes:
    """Vector lengths of the C interface."""

    n_x: int
    n_c: int
    n_alpha: int
    n_pc: int
    n_pp: int
    n_qc: int  # derived controller parameters q_c
    n_qp: int  # derived plant parameters q_p


def sizes(spec: Spec, prepared: Prepared) -> Sizes:
    s = spec.strategies[FINITE_TIME]
    return Sizes(n_x=len(spec.plant.states), n_c=len(s.states), n_alpha=len(s.virtual),
                 n_pc=len(spec.controller_params), n_pp=len(spec.plant.params),
                 n_qc=len(prepared.controller.symbols), n_qp=len(prepared.plant.symbols))


@dataclass(frozen=True)
class CasadiCode:
    """What one generation emits from: the prepared spec, its sizes and, per precision
    (a name of :data:`ehbfta.base.names.PRECISIONS`), every function in file order."""

    prepared: Prepared
    sizes: Sizes
    functions: dict[str, list[ca.Function]]


def casadi_code(spec: Spec) -> CasadiCode:
    """Prepare ``spec`` once and convert the controllers and the plant from sympy once:
    every precision's are those expressions under its prefix (its C is rewritten to float
    later, :func:`~.emit.single_precision`); the observer's and the planner's functions,
    built of casadi matrices and nested functions, are built for each.  In file order."""
    prepared = prepare(spec)
    design = planner_design(spec) if spec.planned is not None else None  # once, both precisions
    converted = build_functions(prepared)

    def functions(prefix: str) -> list[ca.Function]:
        observer = observer_functions(spec.observer, prefix) if spec.observer else ()
        return [*(renamed(f, prefix) for f in converted), *observer,
                *planned_functions(spec, design, prefix)]
    return CasadiCode(prepared, sizes(spec, prepared),
                      {p.name: functions(p.prefix) for p in PRECISIONS.values()})


def renamed(f: ca.Function, prefix: str) -> ca.Function:
    """The function ``f`` of the double build (its name's prefix DOUBLE.prefix) under
    ``prefix``: its own expressions, not converted from sympy again."""
    if prefix == DOUBLE.prefix:
        return f
    if not (f.is_a("SXFunction") and f.name().startswith(f"{DOUBLE.prefix}_")):
        raise ValueError(f"{f.name()}: not an SX function of the double build")
    args = f.sx_in()
    return ca.Function(prefix + f.name()[len(DOUBLE.prefix):], args, f.call(args),
                       f.name_in(), f.name_out(), OPTIONS)


def _bind(symbols: tuple[sp.Symbol, ...], vector: ca.SX) -> dict[sp.Symbol, ca.SX]:
    return {s: vector[i] for i, s in enumerate(symbols)}


def _assign(s: StrategySpec, env: dict[sp.Symbol, ca.SX], ready: Ready | None,
            after: dict[sp.Symbol, sp.Symbol] | None = None,
            smooth: float | None = None) -> dict[sp.Symbol, ca.SX]:
    """Evaluate the assignments in order; ``after[target]`` also sets a state to it.
    ``ready`` learns when each assigned value is ready (see :class:`~codegen.sx.Ready`)."""
    env = dict(env)
    for target, expr in s.assignments:
        env[target] = _sx(expr, env, ready, smooth)
        if ready is not None:
            ready.memo[target] = ready(expr)
        for state, source in (after or {}).items():
            if source == target:
                env[state] = env[target]
                if ready is not None:
                    ready.memo[state] = ready.memo[target]
    return env


def _scheduler(s: StrategySpec) -> Ready | None:
    """Latency-ordered sums (:class:`~codegen.sx.Ready`) where every power is a root: there
    they shorten the finite-time step; around the libm calls of exp(r log|χ|) the same
    order measured slower (more values live across the calls), so a symbolic r keeps
    sympy's order (docs/benchmarks.md)."""
    return None if any(not e.is_Rational for e in s.power_exponents) else Ready()


def _sx(expr: sp.Expr, env: dict[sp.Symbol, ca.SX], ready: Ready | None = None,
        smooth: float | None = None) -> ca.SX:
    """to_sx as generated code evaluates it: tanh by one exp (no derivatives are taken)."""
    return to_sx(expr, env, smooth, tanh=tanh_by_exp, ready=ready)


def controller_functions(s: StrategySpec, name: str, smooth: float | None = None
                         ) -> tuple[ca.Function, ca.Function]:
    """``controller_update`` and ``controller_init`` of one strategy (``smooth``: see to_sx);
    ``s.params`` is the vector the functions take (q_c for a prepared spec)."""
    n_x = len(s.inputs) - 2
    x, c = ca.SX.sym("x", n_x), ca.SX.sym("c", len(s.states))
    y_r, yd_r, dt = ca.SX.sym("y_r"), ca.SX.sym("yd_r"), ca.SX.sym("dt")
    p = ca.SX.sym("q_c", len(s.params))
    inputs = _bind(s.inputs, ca.vertcat(x, y_r, yd_r)) | _bind(s.params, p)

    ready = _scheduler(s)
    env = _assign(s, inputs | _bind(s.states, c), ready, smooth=smooth)
    rates = ca.vertcat(*[_sx(r, env, ready, smooth) for r in s.rates])
    alpha = ca.vertcat(*[env[a] for a in s.virtual])
    update = ca.Function(
        f"{name}_controller_update", [x, y_r, yd_r, c, p, dt],
        [env[s.output], c + dt * rates, alpha],
        ["x", "y_r", "yd_r", "c", "q_c", "dt"], ["u", "c_next", "alpha"], OPTIONS)

    zero = {q: ca.SX(0) for q in s.states}
    env0 = _assign(s, inputs | zero, _scheduler(s), after=dict(s.init), smooth=smooth)
    init = ca.Function(f"{name}_controller_init", [x, y_r, yd_r, p],
                       [ca.vertcat(*[env0[q] for q in s.states])],
                       ["x", "y_r", "yd_r", "q_c"], ["c0"], OPTIONS)
    return update, init


def planned_update(law: StrategySpec, prefix: str) -> ca.Function:
    """``pl_update(x, m, v, c, p_c, dt) -> (u, c_next)``: the planned law at the plan's
    state m and torque v (derivation/backstepping.py, the planned design), then one
    explicit Euler step of c = (ξ_1..ξ_n, D̂); it takes p_c itself, not q_c."""
    n = (len(law.inputs) - 1) // 2
    x, m, v = ca.SX.sym("x", n), ca.SX.sym("m", n), ca.SX.sym("v")
    c, p, dt = ca.SX.sym("c", len(law.states)), ca.SX.sym("p_c", len(law.params)), ca.SX.sym("dt")
    env = _assign(law, _bind(law.inputs, ca.vertcat(x, m, v)) | _bind(law.params, p)
                  | _bind(law.states, c), None)
    rates = ca.vertcat(*[_sx(r, env) for r in law.rates])
    return ca.Function(f"{prefix}_pl_update", [x, m, v, c, p, dt],
                       [env[law.output], c + dt * rates],
                       ["x", "m", "v", "c", "p_c", "dt"], ["u", "c_next"], OPTIONS)


def plant_step(plant: PlantSpec, name: str) -> ca.Function:
    """One RK4 step of the plant with u held over the step (``plant.params``: q_p)."""
    x, u = ca.SX.sym("x", len(plant.states)), ca.SX.sym("u")
    p, dt = ca.SX.sym("q_p", len(plant.params)), ca.SX.sym("dt")
    rhs = ca.Function("rhs", [x, u, p], [ca.vertcat(*[
        _sx(e, _bind(plant.states, x) | {plant.input: u} | _bind(plant.params, p))
        for e in plant.rhs])])
    k1 = rhs(x, u, p)
    k2 = rhs(x + dt / 2 * k1, u, p)
    k3 = rhs(x + dt / 2 * k2, u, p)
    k4 = rhs(x + dt * k3, u, p)
    return ca.Function(f"{name}_plant_step", [x, u, p, dt],
                       [x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)],
                       ["x", "u", "q_p", "dt"], ["x_next"], OPTIONS)


def closed_loop_step(update: ca.Function, plant: ca.Function, name: str,
                     n_x: int, n_c: int) -> ca.Function:
    """controller_update then plant_step, on the stacked state s = (x, c)."""
    s = ca.SX.sym("s", n_x + n_c)
    y_r, yd_r, dt = ca.SX.sym("y_r"), ca.SX.sym("yd_r"), ca.SX.sym("dt")
    q_c, q_p = ca.SX.sym("q_c", update.size1_in(4)), ca.SX.sym("q_p", plant.size1_in(2))
    x, c = s[:n_x], s[n_x:]
    u, c_next, alpha = update(x, y_r, yd_r, c, q_c, dt)
    x_next = plant(x, u, q_p, dt)
    return ca.Function(f"{name}_closed_loop_step", [s, y_r, yd_r, q_c, q_p, dt],
                       [ca.vertcat(x_next, c_next), u, alpha],
                       ["s", "y_r", "yd_r", "q_c", "q_p", "dt"], ["s_next", "u", "alpha"],
                       OPTIONS)


def prepare_function(derived: Derived, name: str, p: str, q: str) -> ca.Function:
    """``name(p) -> q``: the derived parameters q = values(p)."""
    vector = ca.SX.sym(p, len(derived.params))
    env = _bind(derived.params, vector)
    return ca.Function(name, [vector], [ca.vertcat(*[to_sx(v, env) for v in derived.values])],
                       [p], [q], OPTIONS)


SQUARINGS = 10
"""e^{X} = (e^{X / 2^S})^(2^S): the observer's matrices are a Taylor series of degree
:data:`TAYLOR` at X / 2^S, then S squarings (exact to rounding while ‖M T‖ ≲ 2^S)."""
TAYLOR = 8


def observer_matrix(o: ObserverSpec, p_o: ca.SX) -> ca.SX:
    """The observer's M = A − LC (derivation/observer.py) in terms of its parameters p_o."""
    env = _bind(o.params, p_o)
    return ca.vertcat(*[ca.horzcat(*[_sx(e, env) for e in row]) for row in o.matrix])


def observer_functions(o: ObserverSpec, prefix: str) -> tuple[ca.Function, ca.Function]:
    """``observer_matrices(p_o, T) -> q_o`` and ``observer_step(xh, y, u, p_o, q_o) -> xh_next``
    of the sampled observer (derivation/observer.py): with y and u held over the period T,
    x̂_{k+1} = x̂_k + (Φ − I) x̂_k + Γ v(y_k, u_k), where Φ = e^{MT}, Γ = ∫₀ᵀ e^{Ms} ds, both
    read off e^{[[M, I], [0, 0]] T} (Van Loan, IEEE TAC 1978); q_o = (Φ − I, Γ) by columns.
    Φ − I is kept apart from I throughout (F = e^X − I, squared as F ← 2F + F²) so that
    in float32 the increment of x̂, not x̂ itself, carries the rounding.

    The Horner steps and the squarings are each one function called in a loop (casadi's
    mapaccum and fold), not unrolled: the same operations in the same order (the values
    are bit for bit those of the unrolled expressions, tests/test_output_feedback.py), in
    a quarter of the code: the actuator preset's function alone is 13 kB of x86 text
    against 46 kB and compiles at -O2 in 0.5 s against 1.4 s; its ehb_controller.c, 6,436
    lines against 9,630, in 1.36 s against 1.73 s (the least of 8 alternating compiles)."""
    n = len(o.estimate)
    p, T = ca.SX.sym("p_o", len(o.params)), ca.SX.sym("T")
    env = _bind(o.params, p)
    X = ca.vertcat(ca.horzcat(observer_matrix(o, p), ca.SX.eye(n)),
                   ca.SX(n, 2 * n)) * (T / 2**SQUARINGS)
    upper = ca.Sparsity.dense(n, 2 * n)
    upper.resize(2 * n, 2 * n)  # F = e^X − I has X's zero lower rows
    F, x, k = ca.SX.sym("F", upper), ca.SX.sym("X", X.sparsity()), ca.SX.sym("k")
    horner = ca.Function(f"{prefix}_observer_horner", [F, x, k],  # X (I + F) / k
                         [ca.mtimes(x, ca.SX.eye(2 * n) + F) / k], OPTIONS)
    square = ca.Function(f"{prefix}_observer_square", [F], [2 * F + ca.mtimes(F, F)], OPTIONS)
    scaled = ca.Function(f"{prefix}_observer_scaled", [p, T], [X], OPTIONS)
    p_m, T_m = ca.MX.sym("p_o", len(o.params)), ca.MX.sym("T")
    X_m = scaled(p_m, T_m)
    # Horner: e^X − I = X (I + X/2 (I + ... X/K)), from F = X/K with k = K − 1, ..., 1
    steps = ca.DM([list(range(TAYLOR - 1, 0, -1))])
    F_m = horner.mapaccum(TAYLOR - 1)(ca.project(X_m / TAYLOR, upper),
                                      ca.repmat(X_m, 1, TAYLOR - 1), steps)[:, -2 * n:]
    F_m = square.fold(SQUARINGS)(F_m)  # e^{2Y} − I = 2F + F², F = e^Y − I
    prepare = ca.Function(f"{prefix}_observer_matrices", [p_m, T_m],
                          [ca.vertcat(ca.vec(F_m[:n, :n]), ca.vec(F_m[:n, n:]))],
                          ["p_o", "T"], ["q_o"])
    xh, y, u = ca.SX.sym("xh", n), ca.SX.sym("y", len(o.output)), ca.SX.sym("u")
    q = ca.SX.sym("q_o", 2 * n * n)
    v = ca.vertcat(*[_sx(e, env | _bind(o.output, y) | {_input(o): u}) for e in o.input])
    step, gamma = ca.reshape(q[:n * n], n, n), ca.reshape(q[n * n:], n, n)
    update = ca.Function(f"{prefix}_observer_step", [xh, y, u, p, q],
                         [xh + (ca.mtimes(step, xh) + ca.mtimes(gamma, v))],
                         ["xh", "y", "u", "p_o", "q_o"], ["xh_next"], OPTIONS)
    return prepare, update


def _input(o: ObserverSpec) -> sp.Symbol:
    """The plant's input symbol as v uses it."""
    found = {s for e in o.input for s in e.free_symbols} - set(o.params) - set(o.output)
    return next(iter(found)) if found else sp.Symbol("u", real=True)


def build_functions(prepared: Prepared) -> list[ca.Function]:
    """The functions of the double build converted from the prepared spec's sympy
    expressions, in the order they appear in the C file (the observer's follow them,
    :func:`observer_functions`)."""
    spec, prefix = prepared.spec, DOUBLE.prefix
    n_x, n_c = len(spec.plant.states), len(spec.strategies[FINITE_TIME].states)
    plant = plant_step(prepared.spec.plant, prefix)
    functions = [prepare_function(prepared.controller, f"{prefix}_controller_prepare",
                                  "p_c", "q_c"),
                 prepare_function(prepared.plant, f"{prefix}_plant_prepare", "p_p", "q_p"),
                 plant]
    for strategy, s in prepared.spec.strategies.items():
        name = f"{prefix}_{SHORT[strategy]}"
        update, init = controller_functions(s, name)
        functions += [update, init, closed_loop_step(update, plant, name, n_x, n_c)]
    return functions


def planned_functions(spec: Spec, design: PlannerDesign | None,
                      prefix: str = DOUBLE.prefix) -> list[ca.Function]:
    """The planned strategy's ``pl_plan`` and ``pl_update`` (none without one): the planner
    of ``design`` (its constants at the model's values) on the unprepared spec's plant."""
    if spec.planned is None or design is None:
        return []
    return [plan_function(design, model_rates(spec.plant, spec.values), prefix),
            planned_update(spec.planned.law, prefix)]
