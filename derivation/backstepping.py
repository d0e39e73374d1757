"""Command-filtered adaptive backstepping for strict-feedback systems of any order.

The system (n >= 2, x_{n+1} = u)::

    ẋ_i = f_i(x_1..x_i) + g_i x_{i+1} + Δ_i,   |Δ_i| <= D_m (unknown constant)

where Δ_i is present only on the ``disturbed`` steps (m numbers them 1, 2, ...).
Step i of the design builds, with the paper's equation numbers for the
gear-train instance (n = 4, disturbed steps 2 and 4):

* error ``z_i = x_i − ᾱ_i`` with ``ᾱ_1 = y_r``                     (9), (11)
* command filter ``ε_i dᾱ_i/dt + ᾱ_i = α_i``                          (10)
* compensation ``ξ̇_i = −k_i ξ_i + g_i(ᾱ_{i+1} − α_{i+1} + ξ_{i+1})
  − g_{i−1} ξ_{i−1} − l_i sign(ξ_i)``                     (13), (23), (34), (44)
* compensated error ``χ_i = z_i − ξ_i``                  (14), (24), (35), (45)
* virtual control ``α_{i+1} = [−f_i − tanh(χ_i/c_i) D̂_m + dᾱ_i/dt − k_i z_i
  − g_{i−1} z_{i−1} − s_i sig^r(χ_i)] / g_i``, α_{n+1} = u (19), (29), (40), (49)
* adaptive law ``dD̂_m/dt = γ χ_i tanh(χ_i/c_i) − λ_m D̂_m``            (50), (51)
* Lyapunov function ``V_i = V_{i−1} + χ_i²/2 [+ (D_m − D̂_m)²/(2γ)]``
                                                            (17), (27), (38), (47)

``sig^r(χ) = |χ|^r sign(χ)`` is the reading of the paper's "χ^r" under which
χ·sig^r(χ) = |χ|^(r+1), as eq. (20) uses.  The "*" design of Remark 4 is the
same construction without the power terms (``finite_time=False``).

**Smooth power term** (``smooth=True``; not in the paper): sig^r(χ) is not Lipschitz at
χ = 0 (its slope r|χ|^(r−1) is unbounded), so α_{i+1}, which holds it, has no bounded
derivative there, and the command-filter lemma [43] the proof rests on needs one.  The
option replaces it by

    ψ_δ(χ) = χ (χ² + δ²)^((r−1)/2),    0 < ψ_δ'(χ) <= δ^(r−1),

which is sig^r(χ) at δ = 0 and smooth for δ > 0, and costs the proof a constant:
χ ψ_δ(χ) >= |χ|^(r+1) − δ^(r+1) (derivation/audit/inequalities.py proves both).

**Saturation-aware design** (``saturation=True``; not in the paper): the last
command u_c (eq. 49's law) passes a magnitude limit, u = sat(u_c) with
|u| <= u_max, and the last compensation signal absorbs what the limit removes,

    ξ̇_n = −k_n ξ_n − g_{n−1} ξ_{n−1} − l_n sign(ξ_n) + g_n (u − u_c),

as in command-filtered backstepping with magnitude-limited filters (Farrell,
Polycarpou, Sharma, Dong, IEEE TAC 54(6), 2009, where the compensated errors
χ_i = z_i − ξ_i are those used here).  The χ dynamics, and so V̇ of (53)-(54),
are then exactly those of the unconstrained design whatever u is; saturation
only drives ξ.  sat() is NaN-safe: a non-finite u_c gives u = 0.

dᾱ_i/dt in α_{i+1} is the filter's own derivative (α_i − ᾱ_i)/ε_i, so no
virtual control is ever differentiated: each α_{i+1} holds α_i once.

**Planned design** (``planned=True``, with saturation; not in the paper): a planner
(derivation/planner.py) runs a copy of the model, m' = f(m) + g m_next + Δ̂(m)
(m_{n+1} = v, the planned torque, |v| < u_max), and gives the law its reference and
feedforward.  ᾱ_1 = m_1 takes the place of y_r, and the command filters filter only
the law's correction to the plan: ᾱ_i = m_i + δ̄_i, ε_i dδ̄_i/dt + δ̄_i = α_i − m_i, with
dᾱ_i/dt = ṁ_i + dδ̄_i/dt, ṁ_i taken as the plan's rate without its remainder,
f_i(m) + g_i m_{i+1}.  On the model (x = m, δ̄ = ξ = D̂ = 0) the law is the plan itself,
α_{i+1} = m_{i+1} and u_c = v, with no filter lag on a ramp; off it, the corrections pass
the filters and ξ as in the paper.  The χ dynamics are those above with Δ_i replaced by
Δ_i(x) − Δ̂_i(m): what the estimates have to dominate is the remainder's variation, not
the remainder.  x1 − y_r is χ_1 + ξ_1 + (m_1 − y_r), the last term the planner's own
error.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


def sig(x: sp.Expr, r: sp.Expr) -> sp.Expr:
    """sig^r(x) = |x|^r sign(x)."""
    return sp.Abs(x) ** r * sp.sign(x)


def smooth_power(x: sp.Expr, r: sp.Expr, delta: sp.Expr) -> sp.Expr:
    """ψ_δ(x) = x (x² + δ²)^((r−1)/2): sig^r(x) at δ = 0, C¹ with slope <= δ^(r−1) for δ > 0."""
    return x * (x ** 2 + delta ** 2) ** ((r - 1) / 2)


def power_rate(x: sp.Expr, r: sp.Expr, delta: sp.Expr | None) -> sp.Expr:
    """x times the power term, the form V̇ holds it in: |x|^(r+1) for sig^r (eq. 20), and
    x² (x² + δ²)^((r−1)/2) for ψ_δ."""
    return sp.Abs(x) ** (r + 1) if delta is None else x * smooth_power(x, r, delta)


U_MAX = sp.Symbol("u_max", positive=True)
"""The torque limit of the saturation-aware design (the plant's ``u_max``)."""


def sat(u: sp.Expr, limit: sp.Expr = U_MAX) -> sp.Expr:
    """u clipped to ±limit; 0 when u is not a number (every comparison with NaN fails)."""
    return sp.Piecewise((u, sp.Abs(u) <= limit), (limit, u > limit), (-limit, u < -limit),
                        (0, True))


@dataclass(frozen=True)
class StrictFeedback:
    """ẋ_i = f_i(x_1..x_i) + g_i x_{i+1} + Δ_i, with x_{n+1} = u."""

    x: tuple[sp.Symbol, ...]
    u: sp.Symbol
    f: tuple[sp.Expr, ...]
    g: tuple[sp.Expr, ...]
    disturbed: tuple[int, ...]  # 1-based steps that carry a bounded Δ_i

    def __post_init__(self) -> None:
        n = len(self.x)
        if n < 2 or len(self.f) != n or len(self.g) != n:
            raise ValueError("need n >= 2 states and one f_i, g_i per state")
        for i, (f, g) in enumerate(zip(self.f, self.g, strict=True), start=1):
            if not f.free_symbols & set(self.x) <= set(self.x[:i]):
                raise ValueError(f"f_{i} depends on states beyond x_{i}: not strict-feedback")
            if g.free_symbols & {*self.x, self.u} or g == 0:
                raise ValueError(f"g_{i} must be a nonzero constant")
        if not set(self.disturbed) <= set(range(1, n + 1)):
            raise ValueError("disturbed steps must lie in 1..n")

    @property
    def n(self) -> int:
        return len(self.x)


def _symbols(prefix: str, indices: range | tuple, **assumptions) -> dict[int, sp.Symbol]:
    return {i: sp.Symbol(f"{prefix}{i}", **assumptions) for i in indices}


@dataclass(frozen=True)
class Controller:
    """The designed controller and its Lyapunov functions (see module docstring).

    ``laws[i]`` (i = 2..n) is α_i and ``laws[n+1]`` is u, each written with the
    previous virtual control as the symbol ``virtual[i-1]``: the step-by-step
    form the command filters make possible.  :meth:`expand` substitutes them.
    With saturation, ``virtual[n+1]`` is the command u_c and ``applied`` is
    sat(u_c), the input the plant receives (else ``applied`` is ``virtual[n+1]``).
    """

    system: StrictFeedback
    finite_time: bool
    saturation: bool
    y_r: sp.Symbol
    yd_r: sp.Symbol
    abar: dict[int, sp.Symbol]  # filter outputs ᾱ_2..ᾱ_n (planned: the corrections δ̄_i)
    xi: dict[int, sp.Symbol]  # compensation signals ξ_1..ξ_n
    Dhat: dict[int, sp.Symbol]  # estimates D̂_m, keyed by step
    D: dict[int, sp.Symbol]  # unknown bounds D_m, keyed by step
    Delta: dict[int, sp.Symbol]  # disturbance signals Δ_i, keyed by step
    gains: dict[str, sp.Symbol]
    virtual: dict[int, sp.Symbol]  # α_2..α_n as symbols; virtual[n+1] is u
    laws: dict[int, sp.Expr]
    z: dict[int, sp.Expr]
    chi: dict[int, sp.Expr]
    rates: dict[sp.Symbol, sp.Expr]  # controller state -> its derivative
    V: dict[int, sp.Expr]
    chi_symbols: dict[int, sp.Symbol]  # coordinates χ_i for the Lyapunov analysis
    applied: sp.Expr  # the plant's input, in virtual[n+1]
    targets: dict[int, sp.Expr]  # ᾱ_1..ᾱ_n: y_r and the filter outputs, or m_i + δ̄_i
    plan: dict[int, sp.Symbol]  # the planned design's m_1..m_n, then v at n + 1; else {}
    remainder: dict[int, sp.Symbol]  # its Δ̂_m (the model's remainder at m), by step

    @property
    def n(self) -> int:
        return self.system.n

    @property
    def delta(self) -> sp.Symbol | None:
        """δ of the smooth power term ψ_δ, or None: the paper's sig^r."""
        return self.gains.get("delta")

    @property
    def states(self) -> tuple[sp.Symbol, ...]:
        """Controller state order: ᾱ_2..ᾱ_n (planned: δ̄_2..δ̄_n), ξ_1..ξ_n, D̂ by step."""
        return (*self.abar.values(), *self.xi.values(), *self.Dhat.values())

    @property
    def planned(self) -> bool:
        """A planner gives ᾱ_i its reference and feedforward (see the module docstring)."""
        return bool(self.plan)

    def seen(self, i: int) -> sp.Expr:
        """The disturbance the χ dynamics of step i see: Δ_i, or Δ_i − Δ̂_i with a plan."""
        return self.Delta[i] - self.remainder[i] if self.planned else self.Delta[i]

    def plan_rates(self) -> dict[int, sp.Expr]:
        """The plan's rates without its remainder (see :func:`plan_rates`)."""
        return plan_rates(self.system, self.plan)

    def expand(self, expr: sp.Expr) -> sp.Expr:
        """Substitute the control laws top-down until no virtual-control symbol is left."""
        expr = expr.xreplace({self.system.u: self.applied}) if self.saturation else expr
        for i in range(self.n + 1, 1, -1):
            expr = expr.xreplace({self.virtual[i]: self.laws[i]})
        return expr

    def closed_loop(self, disturbance: bool = True) -> dict[sp.Symbol, sp.Expr]:
        """State -> derivative of plant and controller, laws expanded (Δ_i as symbols)."""
        sys = self.system
        nxt = (*sys.x[1:], self.system.u)
        field_ = {
            x: f + g * x_next + (self.Delta.get(i, 0) if disturbance else 0)
            for i, (x, f, g, x_next) in enumerate(zip(sys.x, sys.f, sys.g, nxt, strict=True),
                                                  start=1)
        }
        field_ |= self.rates
        if self.planned:  # the planner's model, its torque v a free input
            field_ |= {self.plan[i]: rate + self.remainder.get(i, 0)
                       for i, rate in self.plan_rates().items()}
        return {q: self.expand(rate) for q, rate in field_.items()}

    def to_chi(self, expr: sp.Expr) -> sp.Expr:
        """Rewrite in the coordinates χ_i (x_i = χ_i + ξ_i + ᾱ_i)."""
        return expr.xreplace({
            x: self.chi_symbols[i] + self.xi[i] + self.targets[i]
            for i, x in enumerate(self.system.x, start=1)
        })


def plan_rates(system: StrictFeedback, plan: dict[int, sp.Symbol]) -> dict[int, sp.Expr]:
    """f_i(m) + g_i m_{i+1} (m_{n+1} = v): the dᾱ_i/dt the planned law takes, and the
    planner's linear model."""
    on_plan = {x: plan[i] for i, x in enumerate(system.x, start=1)}
    return {i: f.xreplace(on_plan) + g * plan[i + 1]
            for i, (f, g) in enumerate(zip(system.f, system.g, strict=True), start=1)}


def design(system: StrictFeedback, finite_time: bool = True,
           saturation: bool = False, smooth: bool = False, planned: bool = False) -> Controller:
    """Build the command-filtered adaptive backstepping controller step by step (with
    ``smooth``, the power terms are ψ_δ and δ is a gain, ``delta``; with ``planned``, a
    planner in place of the filters, which needs ``saturation``)."""
    if planned and not saturation:
        raise ValueError("the planned design passes the limit: it needs saturation=True")
    n = system.n
    steps = range(1, n + 1)
    pos = {"positive": True}
    y_r, yd_r = sp.symbols("y_r yd_r", real=True)
    m_of = {step: m for m, step in enumerate(system.disturbed, start=1)}
    # in the model file's order: k, l, s by step, r, c, γ, λ, ε
    gains = {f"{name}{i}": sp.Symbol(f"{name}{i}", **pos) for name in "kls" for i in steps}
    gains |= {"r": sp.Symbol("r", **pos)}
    gains |= {f"c{i}": sp.Symbol(f"c{i}", **pos) for i in system.disturbed}
    gains |= {"gamma": sp.Symbol("gamma", **pos)}
    gains |= {f"lambda{m}": sp.Symbol(f"lambda{m}", **pos) for m in m_of.values()}
    gains |= {f"eps{i}": sp.Symbol(f"eps{i}", **pos) for i in range(2, n + 1)}
    if smooth and finite_time:
        gains |= {"delta": sp.Symbol("delta", **pos)}
    if not finite_time:
        gains = {k: v for k, v in gains.items() if not (k[0] == "s" or k == "r")}
    command = sp.Symbol("u_c", real=True) if saturation else system.u
    applied = sat(command) if saturation else command
    abar = _symbols("dbar" if planned else "abar", range(2, n + 1), real=True)
    plan = _symbols("m", range(1, n + 2), real=True) if planned else {}
    remainder = {i: sp.Symbol(f"Deltahat{m}", real=True) for i, m in m_of.items()} \
        if planned else {}
    xi = _symbols("xi", steps, real=True)
    Dhat = {i: sp.Symbol(f"Dhat{m}", real=True) for i, m in m_of.items()}
    D = {i: sp.Symbol(f"D{m}", **pos) for i, m in m_of.items()}
    Delta = {i: sp.Symbol(f"Delta{m}", real=True) for i, m in m_of.items()}
    virtual = _symbols("alpha", range(2, n + 1), real=True) | {n + 1: command}

    G = gains
    if planned:  # ᾱ_i = m_i + δ̄_i, the plan's rate without its remainder plus δ̄_i's
        nominal = plan_rates(system, plan)
        abar_all = {1: plan[1]} | {i: plan[i] + abar[i] for i in abar}
        abar_rate = {1: nominal[1]} | {
            i: nominal[i] + (virtual[i] - plan[i] - abar[i]) / G[f"eps{i}"] for i in abar}
    else:
        abar_all = {1: y_r, **abar}
        abar_rate = {1: yd_r} | {i: (virtual[i] - abar[i]) / G[f"eps{i}"] for i in abar}
    z = {i: system.x[i - 1] - abar_all[i] for i in steps}
    chi = {i: z[i] - xi[i] for i in steps}
    laws, rates, V = {}, {}, {}
    V_prev = sp.S.Zero
    for i in steps:
        f, g = system.f[i - 1], system.g[i - 1]
        g_prev = system.g[i - 2] if i > 1 else 0
        k, l = G[f"k{i}"], G[f"l{i}"]
        adapt = sp.tanh(chi[i] / G[f"c{i}"]) * Dhat[i] if i in Dhat else 0
        power = 0 if not finite_time else G[f"s{i}"] * (
            sig(chi[i], G["r"]) if "delta" not in G else smooth_power(chi[i], G["r"], G["delta"]))
        laws[i + 1] = (-f - adapt + abar_rate[i] - k * z[i] - g_prev * z.get(i - 1, 0)
                       - power) / g
        coupling = g * (abar_all[i + 1] - virtual[i + 1] + xi[i + 1]) if i < n else \
            g * (system.u - command)  # 0 without saturation
        rates[xi[i]] = -k * xi[i] + coupling - g_prev * xi.get(i - 1, 0) - l * sp.sign(xi[i])
        V[i] = V_prev + chi[i] ** 2 / 2
        if i in Dhat:
            m = m_of[i]
            rates[Dhat[i]] = (G["gamma"] * chi[i] * sp.tanh(chi[i] / G[f"c{i}"])
                              - G[f"lambda{m}"] * Dhat[i])
            V[i] += (D[i] - Dhat[i]) ** 2 / (2 * G["gamma"])
        V_prev = V[i]
    rates = {a: abar_rate[i] - (nominal[i] if planned else 0) for i, a in abar.items()} | rates
    return Controller(
        system=system, finite_time=finite_time, saturation=saturation, y_r=y_r, yd_r=yd_r,
        abar=abar, xi=xi, Dhat=Dhat, D=D, Delta=Delta, gains=gains, virtual=virtual, laws=laws,
        z=z, chi=chi,
        rates={q: rates[q] for q in (*abar.values(), *xi.values(), *Dhat.values())}, V=V,
        chi_symbols=_symbols("chi", steps, real=True), applied=applied, targets=abar_all,
        plan=plan, remainder=remainder,
    )
