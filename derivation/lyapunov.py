"""The Lyapunov derivative along the closed loop, against the paper's eqs. (53)-(54).

``V_n`` is differentiated by the chain rule over every state of the closed
loop (plant x, filter outputs ᾱ, compensations ξ, estimates D̂, and the
reference y_r), the control laws are substituted, and the result is written in
the coordinates χ_i.  Eq. (53), read as the exact identity it abbreviates, is

    V̇_n = Σ −k_i χ_i² − s_i |χ_i|^(r+1) + χ_i l_i sign(ξ_i)     (χ_i ψ_δ(χ_i) for |χ_i|^(r+1)
                                                              with the smooth power term)
          + Σ_m [χ_i Δ_m − χ_i tanh(χ_i/c_i) D_m]
          + Σ_m (1/γ) D̃_m (γ χ_i tanh(χ_i/c_i) − dD̂_m/dt),   D̃_m = D_m − D̂_m

(the paper replaces the bracket on the second line by its bound 0.2785 c_i D_m,
eq. 31), and eq. (54) is the same with the adaptive laws (50)-(51) substituted:
the last line becomes Σ (λ_m/γ) D̃_m D̂_m.  Both differences expand to 0.
"""

from __future__ import annotations

import sympy as sp

from .backstepping import Controller, power_rate


def expanded(expr: sp.Expr) -> sp.Expr:
    """``sp.expand(expr)`` with each Piecewise (sat(u_c) of the saturation-aware design)
    held as one symbol: the same value, and where a Piecewise cancels it cancels whole.
    sympy's expand rebuilds every Piecewise it passes through, and rebuilding one
    re-evaluates its conditions (|u_c| <= u_max) by assumption queries over the whole
    expression of u_c: eq. (53) of the saturated design of a 4-state chain took 5.6 s
    that way and takes 0.4 s this way (test_design.py)."""
    held = {p: sp.Dummy("piecewise") for p in expr.atoms(sp.Piecewise)}
    return sp.expand(expr.xreplace(held)).xreplace({d: p for p, d in held.items()})


def chi_dynamics(ctrl: Controller) -> dict[int, sp.Expr]:
    """Closed-loop χ̇_i in χ coordinates (eqs. 16, 26, 37, 46 with the laws substituted).

    For a correct design this is −k_i χ_i − g_{i−1} χ_{i−1} + g_i χ_{i+1} + Δ_i
    − tanh(χ_i/c_i) D̂_m − s_i sig^r(χ_i) + l_i sign(ξ_i) (Δ_i − Δ̂_i with a plan).
    """
    field = ctrl.closed_loop()
    rates = {}
    for i in range(1, ctrl.n + 1):
        chi = ctrl.chi[i]
        rate = sum(sp.diff(chi, q) * field[q] for q in field) + sp.diff(chi, ctrl.y_r) * ctrl.yd_r
        rates[i] = expanded(ctrl.to_chi(rate))
    return rates


def lyapunov_rate(ctrl: Controller, adaptive_law: bool = True,
                  step: int | None = None) -> sp.Expr:
    """V̇_step (default V̇_n) by the chain rule along the closed loop, in χ coordinates.

    With ``adaptive_law=False`` the estimate rates stay free symbols ``Dhatdot_m``
    (the form of eq. 53); otherwise the laws (50)-(51) are used (eq. 54).
    """
    field = ctrl.closed_loop()
    if not adaptive_law:
        field |= {q: estimate_rate_symbol(q) for q in ctrl.Dhat.values()}
    V = ctrl.V[ctrl.n if step is None else step]
    rate = sum(sp.diff(V, q) * field[q] for q in field) + sp.diff(V, ctrl.y_r) * ctrl.yd_r
    rate = ctrl.to_chi(rate)
    # χ sig^r(χ) = |χ|^(r+1): rewrite sign(χ) = |χ|/χ (both sides vanish at χ = 0).
    rate = rate.xreplace({sp.sign(c): sp.Abs(c) / c for c in ctrl.chi_symbols.values()})
    return expanded(rate)


def estimate_rate_symbol(Dhat: sp.Symbol) -> sp.Symbol:
    return sp.Symbol(f"{Dhat.name}dot", real=True)


def canonical_rate(ctrl: Controller, adaptive_law: bool = True,
                   step: int | None = None) -> sp.Expr:
    """The right-hand side of eq. (53) (or (54) with the adaptive laws), exactly.

    For ``step`` i < n, the same terms up to step i plus the coupling
    g_i χ_i χ_{i+1} that step i + 1 cancels: eqs. (20), (30), (41).
    """
    G, chi = ctrl.gains, ctrl.chi_symbols
    last = ctrl.n if step is None else step
    total = sp.S.Zero
    for i in range(1, last + 1):
        total += -G[f"k{i}"] * chi[i] ** 2 + chi[i] * G[f"l{i}"] * sp.sign(ctrl.xi[i])
        if ctrl.finite_time:
            total -= G[f"s{i}"] * power_rate(chi[i], G["r"], ctrl.delta)
    if last < ctrl.n:
        total += ctrl.system.g[last - 1] * chi[last] * chi[last + 1]
    for m, (i, Dhat) in enumerate(ctrl.Dhat.items(), start=1):
        if i > last:
            continue
        D, tanh = ctrl.D[i], sp.tanh(chi[i] / G[f"c{i}"])
        total += chi[i] * ctrl.seen(i) - chi[i] * tanh * D
        if adaptive_law:
            total += G[f"lambda{m}"] / G["gamma"] * (D - Dhat) * Dhat
        else:
            total += (D - Dhat) * (G["gamma"] * chi[i] * tanh - estimate_rate_symbol(Dhat)) \
                / G["gamma"]
    return total


def identity_residual(ctrl: Controller, adaptive_law: bool = True,
                      step: int | None = None) -> sp.Expr:
    """V̇ − RHS of eq. (53)/(54) (or of step ``step``), expanded: 0 when the design is right."""
    return expanded(lyapunov_rate(ctrl, adaptive_law, step)
                    - canonical_rate(ctrl, adaptive_law, step))
