"""The inequalities of the proof, (31) to (57), checked on formulas for every admissible
value of the design constants (k_i, l_i, s_i, c_i, γ, λ_m > 0, 2k_i > l_i, 0 < r < 1).

Tools: z3 (nonlinear real arithmetic) where a claim is polynomial once 2^p is a
positive variable q; sympy for identities and explicit witnesses; python-flint
arb interval bisection for (31).  A refutation comes with a witness: a formula
for a violating point valid for every admissible parameter, or a concrete
point re-checked in exact arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp
import z3
from flint import arb

from ..backstepping import Controller, power_rate, smooth_power
from ..lyapunov import canonical_rate
from ..plant import THETA_S, Plant
from .formulas import KAPPA, MU, OMEGA, Bound, c_mu, nu, p_of, split_symbols
from .tools import bisect_upper, kappa_digits, to_z3, z3_prove
from .verdicts import (
    COUNTEREXAMPLE,
    EXACT,
    NOT_CHECKABLE,
    PROVED,
    REFUTED,
    SAMPLED,
    VERIFIED,
    WITNESS,
    Item,
)


def tanh_inequality(kappa: Fraction) -> Item:
    """(31): 0 <= |ε| − ε tanh(ε/c) <= κ c for all real ε, c > 0."""
    w, fixed, g_max = (f"{float(v):.10f}" for v in kappa_digits(20))
    margin = float(Fraction(kappa) - Fraction(kappa_digits(20)[2]))
    # With x = ε/c the claim is 0 <= g(x) <= κ, g(x) = |x| − x tanh x, even in x.
    # g(x) = 2x / (e^{2x} + 1) for x >= 0 (tighter enclosure); beyond X = 8,
    # g(x) <= 2x e^{−2x}, decreasing for x > 1/2, so g <= 16 e^{−16} there.
    bound = arb(f"{kappa.numerator}") / kappa.denominator
    tail = 16 * math.exp(-16)
    upper = bisect_upper(lambda x: 2 * x / ((2 * x).exp() + 1), 0, 8, bound)
    lower = bisect_upper(lambda x: -(1 - x.tanh()), 0, 8, arb(0))  # 1 − tanh x > 0
    claim = f"0 <= |ε| − ε tanh(ε/c) <= {float(kappa):g} c"
    evidence = {"kappa = W(1/e)": w, "kappa from kappa = exp(-(kappa+1))": fixed,
                "kappa = max |x| - x tanh x": g_max, "printed kappa": float(kappa),
                "margin printed - true": margin, "upper bound boxes": upper.boxes,
                "lower bound boxes": lower.boxes, "tail bound x >= 8": tail,
                "box": "x = ε/c in [0, 8] by bisection, x > 8 analytic, x < 0 by symmetry"}
    if upper.proved and tail < float(kappa) and lower.proved:
        return Item("31", "(31)", claim, "interval bisection (python-flint arb) of "
                    "g(x) = 2x/(e^{2x}+1) on [0, 8], analytic tail and symmetry; κ recomputed "
                    "three ways", VERIFIED, evidence)
    grid = [i / 1000 for i in range(1, 8001)]  # the proof got stuck: the largest g is the witness
    x = max(grid, key=lambda v: float(2 * arb(v) / ((2 * arb(v)).exp() + 1)))
    value = 2 * arb(x) / ((2 * arb(x)).exp() + 1)
    evidence |= {"stuck box": upper.stuck_box, "counterexample x = eps/c": x,
                 "g(x) enclosure": value.str(12), "exceeds kappa": bool(value > bound)}
    return Item("31", "(31)", claim, "interval bisection (python-flint arb); the stuck box "
                "evaluated in arb", REFUTED, evidence, basis=COUNTEREXAMPLE,
                correction=f"κ = W(1/e) = {w}: the printed 0.2785 is this rounded up")


def young() -> Item:
    """(55) for every split weight ν > 0 (the paper's ν = 1): χ l sign(ξ) <= (νl/2) χ² +
    l sign(ξ)²/(2ν) <= (νl/2) χ² + l/(2ν); z3 proves the first multiplied by 2ν > 0."""
    chi, l, s, w = z3.Reals("chi l s nu")
    hyp = (l > 0, w > 0, z3.Or(s == -1, s == 0, s == 1))
    first = z3_prove(2 * w * chi * l * s <= w * w * l * chi ** 2 + l * s ** 2, hyp)
    second = z3_prove(l * s ** 2 <= l, hyp)
    return Item("55", "(55)", "χ_i l_i sign(ξ_i) <= (l_i/2) χ_i² + l_i/2 (printed with v_i "
                "for χ_i); and (ν_i l_i/2) χ_i² + l_i/(2ν_i) for every ν_i > 0",
                "z3, nonlinear real arithmetic, sign(ξ) in {−1, 0, 1}, ν > 0",
                VERIFIED if first.proved and second.proved else REFUTED,
                {"first": first.status, "second": second.status, **first.model})


def completion() -> Item:
    """(57) for every split weight ω > 0 (the paper's ω = 1): D̃ D̂ = D̃ (D − D̃) <=
    −(1 − ω/2) D̃² + D²/(2ω); z3 proves it multiplied by 2ω > 0."""
    dt, d, w = z3.Reals("Dtilde D omega")
    result = z3_prove(2 * w * dt * (d - dt) <= -(2 * w - w * w) * dt ** 2 + d ** 2, (w > 0,))
    return Item("57", "(57)", "D̃ D̂ <= −D̃²/2 + D²/2; and −(1 − ω/2) D̃² + D²/(2ω) for every "
                "ω > 0", "z3, nonlinear real arithmetic", VERIFIED if result.proved
                else REFUTED, {"z3": result.status, **result.model})


def _dtilde(ctrl: Controller) -> dict[int, sp.Symbol]:
    return {i: sp.Symbol(f"Dtilde{m}", real=True) for m, i in enumerate(ctrl.Dhat, start=1)}


def first_bound(ctrl: Controller, b: sp.Expr, split: bool = False) -> sp.Expr:
    """−Σ(k_i − ν_i l_i/2)χ_i² − Σ s_i|χ_i|^(r+1) − Σ λ_m(2 − ω) D̃_m²/(2γ) + b: (56)'s
    middle term, with the split weights as symbols (``split``) or the paper's 1."""
    G, chi, dt = ctrl.gains, ctrl.chi_symbols, _dtilde(ctrl)
    omega = OMEGA if split else 1
    out = b
    for i in range(1, ctrl.n + 1):
        w = nu(i) if split else 1
        out += -(G[f"k{i}"] - w * G[f"l{i}"] / 2) * chi[i] ** 2 - G[f"s{i}"] * sp.Abs(
            chi[i]) ** (G["r"] + 1)
    for m, i in enumerate(ctrl.Dhat, start=1):
        out -= G[f"lambda{m}"] * (2 - omega) * dt[i] ** 2 / (2 * G["gamma"])
    return out


def first_inequality(ctrl: Controller, bound: Bound, kappa: sp.Expr = KAPPA,
                     split: bool = False) -> Item:
    """(56), first inequality: exactly (54) minus three gaps, each <= 0 by (31), (55), (57).
    With ``split``, for every split weight ν_i, ω > 0 ("56a-split", what the corrected
    (56) rests on; ``bound`` is then :func:`~.formulas.first`), else the paper's
    ("56a", ``bound`` the printed one)."""
    G, chi, xi, dt = ctrl.gains, ctrl.chi_symbols, ctrl.xi, _dtilde(ctrl)
    omega = OMEGA if split else 1
    exact = canonical_rate(ctrl, adaptive_law=True).xreplace(
        {ctrl.Dhat[i]: ctrl.D[i] - dt[i] for i in ctrl.Dhat})
    gaps = 0
    for i in range(1, ctrl.n + 1):
        w, l = nu(i) if split else 1, G[f"l{i}"]
        gaps += chi[i] * l * sp.sign(xi[i]) - w * l / 2 * chi[i] ** 2 - l / (2 * w)  # (55)
        if ctrl.delta is not None:  # <= 0 by the smooth power term's bound ("psi")
            gaps += G[f"s{i}"] * (sp.Abs(chi[i]) ** (G["r"] + 1) - ctrl.delta ** (G["r"] + 1)
                                  - power_rate(chi[i], G["r"], ctrl.delta))
    for m, i in enumerate(ctrl.Dhat, start=1):
        c = G[f"c{i}"]
        gaps += chi[i] * ctrl.Delta[i] - chi[i] * sp.tanh(chi[i] / c) * ctrl.D[i] \
            - kappa * c * ctrl.D[i]  # <= 0 by (31) and |Δ| <= D
        gaps += G[f"lambda{m}"] / G["gamma"] * (dt[i] * (ctrl.D[i] - dt[i])
                                                 + (1 - omega / 2) * dt[i] ** 2
                                                 - ctrl.D[i] ** 2 / (2 * omega))  # (57)
    residual = sp.expand(exact - first_bound(ctrl, bound.b, split) - gaps)
    weights = ("ν_i", "ω") if split else ("1", "1")
    return Item("56a-split" if split else "56a", "(56), first inequality" + (
        ", any split" if split else ""), f"V̇4 <= −Σ(k_i − {weights[0]} l_i/2)χ_i² − Σ s_i "
        f"|χ_i|^(r+1) − Σ λ_m (2 − {weights[1]}) D̃_m²/(2γ) + b" + (
            " for every ν_i, ω > 0 (the printed one at ν_i = ω = 1)" if split else ""),
        "sympy: the exact (54) equals this bound plus one gap per use of (31), (55), (57), "
        "each gap <= 0 by that step", VERIFIED if residual == 0 else REFUTED,
        {"(54) − bound − Σ gaps": str(residual)},
        premises=("54", "7-8", "31", "55", "57", *(("psi",) if ctrl.delta else ())),
        basis=EXACT)


def element_bounds(plant: Plant) -> Item:
    """(7)-(8) for any plant: |Δ_m| <= D_m, in three steps, each exact (sympy):

    1. Δ_m is linear in the elements' signals d_j: Δ_m = Σ c_j d_j, c_j = ∂Δ_m/∂d_j free of
       every d (so |Δ_m| <= Σ |c_j| |d_j|, the triangle inequality);
    2. each |d_j| <= its bound B_j: a dead zone's at the ends of its branches, where the
       affine d = D[θ] − slope·θ of eq. (4) is largest; a sign element's (Coulomb
       friction) at sign = −1, 0, 1; a declared disturbance's by the model file's
       declaration (a premise, named in the evidence);
    3. D_m − Σ |c_j| B_j >= 0 with the parameters' signs.

    Refuted where a step fails (a wrong D_m, an element bound that does not hold)."""
    theta = THETA_S
    evidence: dict = {}
    ok = True
    by_symbol = {part.symbol: (name.name, part) for name, part in plant.parts.items()}
    for step, delta in plant.disturbances.items():
        used = sorted((d for d in delta.free_symbols if d in plant.signals),
                      key=lambda d: d.name)
        coeffs = {d: sp.diff(delta, d) for d in used}
        linear = sp.expand(delta - sum(c * d for d, c in coeffs.items())) == 0 and not any(
            c.free_symbols & set(used) for c in coeffs.values())
        total = sp.S.Zero
        for d in used:
            name, split = by_symbol[d]
            bound = split.bound
            if split.segments:  # a dead zone: its branch ends
                slope = sp.Poly(split.segments[0].expr, theta).coeffs()[0]
                ends = []
                for seg in split.segments:
                    branch = sp.expand(seg.expr - slope * theta)
                    points = [e for e in (seg.lo, seg.hi) if sp.sympify(e).is_finite]
                    ends += [sp.Abs(branch.subs(theta, e)) for e in points] or [sp.Abs(branch)]
                margins = [sp.simplify(bound - e) for e in ends]
                how = "dead zone, at its branch ends"
            elif split.signal.atoms(sp.sign):  # a sign element
                signs = split.signal.atoms(sp.sign)
                margins = [sp.simplify(bound - sp.Abs(split.signal.xreplace(dict.fromkeys(
                    signs, v)))) for v in (-1, 0, 1)]
                how = "sign element, at sign = -1, 0, 1"
            else:
                margins, how = [], "declared in the model file (a premise)"
            element_ok = all(m.is_nonnegative for m in margins)
            evidence[f"step {step}: |{name}| <= {bound} ({how})"] = (
                [str(m) for m in margins] or "declared")
            ok = ok and element_ok
            total += sp.Abs(coeffs[d]) * bound
        margin = sp.simplify(plant.bounds[step] - total)
        evidence[f"step {step}: Delta linear in its signals"] = linear
        evidence[f"step {step}: D - sum |c_j| B_j"] = str(margin)
        ok = ok and linear and bool(margin.is_nonnegative)
    return Item("7-8", "(7)-(8)", "|Δ_m| <= D_m (the premise of (31) in (56)), given the "
                "model file's declared disturbance bounds", "sympy, exact: Δ_m linear in the "
                "elements' signals, each signal's bound by its element's case analysis, and "
                "D_m against Σ |c_j| B_j", VERIFIED if ok else REFUTED, evidence, basis=EXACT)


def printed_56(ctrl: Controller, printed: Bound, values: dict) -> Item:
    """(56) as printed: the middle term <= −σ V4 − β V4^p + b fails near D̃ = 0, χ = 0.

    Witness for every admissible parameter set: χ = 0, D̃_2.. = 0 and
    x = D̃_1²/(2γ) = (β / (2(λ_1 − σ)))^(1/(1−p)) (any x > 0 if λ_1 = σ), where the
    difference is x (λ_1 − σ) > 0 (σ <= λ_1 by its definition as a minimum).
    """
    S, P, D, w = sp.symbols("sigma p Delta w", positive=True)  # λ = σ + Δ
    # x = (β/(2Δ))^(1/(1−p)) is w with β = 2Δ w^(1−p)
    x, beta_w = w, 2 * D * w ** (1 - P)
    excess = (S - (S + D)) * x + beta_w * x ** P  # (lhs − rhs) at the witness
    identity = sp.simplify(sp.powsimp(excess / x - D, force=True))
    sigma, beta, _ = printed.at(values)
    lam = values[ctrl.gains["lambda1"]]
    p = float(p_of(ctrl).xreplace(values))
    xw = (beta / (2 * (lam - sigma))) ** (1 / (1 - p)) if lam > sigma else 1e-3
    lhs = -arb(lam) * arb(xw)
    rhs = -arb(sigma) * arb(xw) - arb(beta) * arb(xw) ** arb(p)
    return Item("56-printed", "(56), σ, β, b as printed", "−Σ(k−l/2)χ² − Σ s|χ|^(r+1) − Σ λ D̃²/"
                "(2γ) + b <= −σ V4 − β V4^((r+1)/2) + b", "explicit witness for every admissible "
                "parameter (sympy: the excess equals x (λ_1 − σ) > 0), and at the model's "
                "values in interval arithmetic", REFUTED if identity == 0 else NOT_CHECKABLE,
                {"witness": "χ = 0, D̃_2 = 0, D̃_1²/(2γ) = (β/(2(λ_1 − σ)))^(1/(1−p))",
                 "excess / x − (λ_1 − σ), simplified": str(identity),
                 "at the model: x": xw, "lhs (arb)": lhs.str(8), "rhs (arb)": rhs.str(8),
                 "violated in arb": bool(lhs > rhs)},
                correction="the right side needs −β V4^p, and V4 holds x = D̃_m²/(2γ), but "
                           "the left side has no (D̃_m²/(2γ))^p term: only −λ_m x, which "
                           "cannot dominate −β x^p near x = 0 (x^p >> x for p < 1); use σ', "
                           "β', b' of the corrected (56)", premises=("56a",),
                basis=WITNESS)


def _admissible(ctrl: Controller, env: dict) -> list:
    G = ctrl.gains
    hyps = [env[s] > 0 for s in env]
    hyps += [2 * env[G[f"k{i}"]] > env[G[f"l{i}"]] for i in range(1, ctrl.n + 1)]
    return hyps + ([env[OMEGA] < 2] if OMEGA in env else [])


def _z3_env(ctrl: Controller, q: sp.Symbol) -> dict:
    names = {s for s in ctrl.gains.values()} | {q, *split_symbols(ctrl)}
    return {s: z3.Real(s.name) for s in names}


def coefficients(ctrl: Controller, bound: Bound, key: str, name: str) -> Item:
    """The χ terms: −(k_i − l_i/2)χ² − s_i|χ|^(2p) <= −(σ/2)χ² − β(χ²/2)^p for all χ ⟺
    2k_i − l_i >= σ and s_i 2^p >= β for every i (y = χ²/2: (2k−l−σ)y + (s2^p−β)y^p >= 0
    for all y >= 0; a negative coefficient fails at large y, resp. small y)."""
    G, q = ctrl.gains, sp.Symbol("q", positive=True)  # q = 2^p
    env = _z3_env(ctrl, q)
    qsub = {2 ** p_of(ctrl): q}
    sigma, beta = bound.sigma.xreplace(qsub), bound.beta.xreplace(qsub)
    claims = [2 * G[f"k{i}"] - G[f"l{i}"] - sigma >= 0 for i in range(1, ctrl.n + 1)]
    claims += [G[f"s{i}"] * q - beta >= 0 for i in range(1, ctrl.n + 1)]
    result = z3_prove(z3.And(*[to_z3(c.lhs - c.rhs, env) >= 0 for c in claims]),
                      tuple(_admissible(ctrl, env)))
    return Item(key, "(56), σ and β on the χ terms", f"with {name} σ, β: −(k_i − l_i/2)χ² "
                "− s_i|χ|^(r+1) <= −(σ/2)χ² − β(χ²/2)^((r+1)/2)", "z3 over all admissible "
                "design constants (q = 2^p a positive variable): 2k_i − l_i >= σ and "
                "s_i 2^p >= β", VERIFIED if result.proved else REFUTED,
                {"sigma": str(bound.sigma), "beta": str(bound.beta), "z3": result.status,
                 **({"counterexample (design constants)": result.model} if result.model else {})},
                basis=PROVED if result.proved else COUNTEREXAMPLE, premises=("56-pow",))


def corrected_sigma(ctrl: Controller, bound: Bound) -> Item:
    """σ' <= 2k_i − ν_i l_i (χ terms) and σ' <= λ_m(2 − ω) − μβ (D̃ terms), for all
    admissible values and split weights."""
    G, q = ctrl.gains, sp.Symbol("q", positive=True)
    env = _z3_env(ctrl, q)
    qsub = {2 ** p_of(ctrl): q}
    sigma, beta = bound.sigma.xreplace(qsub), bound.beta.xreplace(qsub)
    claims = [2 * G[f"k{i}"] - nu(i) * G[f"l{i}"] - sigma for i in range(1, ctrl.n + 1)]
    claims += [G[f"lambda{m}"] * (2 - OMEGA) - MU * beta - sigma
               for m in range(1, len(ctrl.Dhat) + 1)]
    result = z3_prove(z3.And(*[to_z3(c, env) >= 0 for c in claims]),
                      tuple(_admissible(ctrl, env)))
    return Item("56c-sigma", "(56) corrected: σ'", "σ' <= 2k_i − ν_i l_i and σ' <= λ_m(2 − ω) "
                "− μβ (what the χ and the D̃ terms need)", "z3 over all admissible design "
                "constants, μ > 0, ν_i > 0 and 0 < ω < 2", VERIFIED if result.proved else REFUTED,
                {"sigma'": str(bound.sigma), "z3": result.status,
                 **({"counterexample": result.model} if result.model else {})},
                basis=PROVED if result.proved else COUNTEREXAMPLE)


def corrected_beta(ctrl: Controller, bound: Bound, printed: Bound) -> Item:
    """β' <= s_i 2^p (χ terms) and β' <= β, the power coefficient the D̃ split gives."""
    G, q = ctrl.gains, sp.Symbol("q", positive=True)
    env = _z3_env(ctrl, q)
    qsub = {2 ** p_of(ctrl): q}
    beta, given = bound.beta.xreplace(qsub), printed.beta.xreplace(qsub)
    claims = [G[f"s{i}"] * q - beta for i in range(1, ctrl.n + 1)] + [given - beta]
    result = z3_prove(z3.And(*[to_z3(c, env) >= 0 for c in claims]),
                      tuple(_admissible(ctrl, env)))
    return Item("56c-beta", "(56) corrected: β'", "β' <= s_i 2^((r+1)/2) and β' <= β (the "
                "coefficient of x_m^p that the split of −λ_m x_m provides)", "z3 over all "
                "admissible design constants", VERIFIED if result.proved else REFUTED,
                {"beta'": str(bound.beta), "z3": result.status,
                 **({"counterexample": result.model} if result.model else {})},
                correction="β' = β: the printed β is right", basis=PROVED if result.proved
                else COUNTEREXAMPLE, premises=("56-pow",))


def tangent_lemma() -> tuple[bool, dict]:
    """x^p <= μ x + c_μ for x >= 0: f = μx + c_μ − x^p is convex with f = f' = 0 at
    x* = (p/μ)^(1/(1−p)) (sympy, exact in p, μ)."""
    x, p, w = sp.symbols("x p w", positive=True)
    # x* = (p/μ)^(1/(1−p)) is w with μ = p w^(p−1); then c_μ = (1 − p) w^p
    mu = p * w ** (p - 1)
    f = mu * x + c_mu(p, mu) - x ** p
    at = sp.simplify(sp.powdenest(f.subs(x, w), force=True))
    slope = sp.simplify(sp.powdenest(sp.diff(f, x).subs(x, w), force=True))
    curvature = sp.simplify(sp.diff(f, x, 2) - p * (1 - p) * x ** (p - 2))
    ok = at == 0 and slope == 0 and curvature == 0
    return ok, {"f(x*)": str(at), "f'(x*)": str(slope), "f'' − p(1−p)x^(p−2)": str(curvature)}


def corrected_b(ctrl: Controller, bound: Bound, given: Bound, values: dict) -> Item:
    """b' >= b + M β c_μ: what the D̃ split costs, b the first inequality's for any split
    weights (``given``: :func:`~.formulas.first`); the exact difference, its sign for all
    admissible values (at the paper's splits ν_i = ω = 1 if not decided for all), or a
    witness state where the bound fails."""
    p = p_of(ctrl)
    M = len(ctrl.Dhat)
    lemma, lemma_evidence = tangent_lemma()
    need = given.b + M * given.beta * c_mu(p)
    diff = sp.simplify(bound.b - need)
    evidence = {"b' − (b + M β c_μ)": str(diff), **lemma_evidence}
    signed = _tau_form(diff, ctrl.gains["r"])  # its sign for every admissible value
    if not (signed.is_nonnegative or signed.is_negative):  # a split where it is decided
        signed = sp.simplify(signed.xreplace(dict.fromkeys(split_symbols(ctrl)[1:], 1)))
    if diff == 0 or signed.is_nonnegative:
        verdict, basis = VERIFIED if lemma else REFUTED, PROVED
    elif signed.is_negative:
        # witness: χ = 0, every x_m at the tangent point, where the split is exact
        mu = values[MU]
        xs = float(((p / MU) ** (1 / (1 - p))).xreplace(values | {MU: mu}))
        evidence |= {"witness": "χ = 0, x_m = D̃_m²/(2γ) = (p/μ)^(1/(1−p)) for every m",
                     "x*": xs, "shortfall at the model": float(diff.xreplace(values))}
        verdict, basis = REFUTED, WITNESS
    else:
        verdict, basis = NOT_CHECKABLE, SAMPLED
    return Item("56c-b", "(56) corrected: b'", "b' = b + M β c_μ, c_μ = (1 − p)(p/μ)^(p/(1−p))",
                "sympy: the exact difference b' − (b + M β c_μ) and the tangent lemma "
                "x^p <= μ x + c_μ (convexity, f(x*) = f'(x*) = 0)", verdict, evidence,
                basis=basis)


def power_identity(ctrl: Controller, p: sp.Expr | None = None) -> Item:
    """The χ terms' power: s_i|χ_i|^(r+1) = s_i 2^p (χ_i²/2)^p with p = (r+1)/2, the step
    that puts β on (χ²/2)^p (sympy, exact for every real χ and admissible r); ``p``: a
    mutant's exponent."""
    r = ctrl.gains["r"]
    p = p_of(ctrl) if p is None else p
    chi = sp.Symbol("chi", real=True)
    gap = sp.simplify(2 ** p * (chi ** 2 / 2) ** p - sp.Abs(chi) ** (r + 1))
    claim = "|χ|^(r+1) = 2^p (χ²/2)^p, p = (r+1)/2, for every real χ"
    if gap == 0:
        return Item("56-pow", "(56): the power of the χ terms", claim, "sympy: the exact "
                    "difference 2^p (χ²/2)^p − |χ|^(r+1) simplifies to 0", VERIFIED,
                    {"p": str(p)})
    at = {chi: sp.Integer(3)} | ({r: sp.Rational(1, 2)} if isinstance(r, sp.Symbol) else {})
    return Item("56-pow", "(56): the power of the χ terms", claim, "sympy: the difference "
                "at a witness, exactly", REFUTED, {"p": str(p), "difference": str(gap),
                "witness": {str(k): str(v) for k, v in at.items()},
                "difference at the witness": str(sp.nsimplify(gap.xreplace(at)))},
                basis=WITNESS)


def subadditivity(ctrl: Controller, p: sp.Expr | None = None) -> Item:
    """Σ_j y_j^p >= (Σ_j y_j)^p for y_j >= 0 at p = (r+1)/2 (``p``: a mutant's), proved
    step by step: homogeneity reduces it to w_j = y_j/Σy with Σ w_j = 1; w^p − w =
    w^p (1 − w^(1−p)); w^(1−p) is nondecreasing for 1 − p >= 0, so it is <= 1 on [0, 1];
    both factors are >= 0, so Σ w_j^p >= Σ w_j = 1.  Each step is a sympy check; the
    only premise on the design, 1 − p >= 0, is checked for every admissible r (0 < r < 1
    written r = 1/(1 + τ), τ > 0).  Where it fails, y = (1, 1) is the witness."""
    r = ctrl.gains["r"]
    p = p_of(ctrl) if p is None else p
    y, s, w = sp.symbols("y s w", positive=True)
    q, e = sp.Symbol("q", real=True), sp.Symbol("e", nonnegative=True)
    steps = {
        "homogeneity (y/s)^q = y^q / s^q": sp.expand_power_base((y / s) ** q) == y ** q / s ** q,
        "w^q − w = w^q (1 − w^(1−q))": sp.powsimp(sp.expand(w ** q * (1 - w ** (1 - q))))
        == w ** q - w,
        "d/dw w^e = e w^(e−1) >= 0 for e >= 0": bool(sp.diff(w ** e, w).is_nonnegative),
    }
    exponent = _tau_form(1 - p, r)
    evidence = {"p": str(p), "1 − p (r = 1/(1+τ))": str(exponent), "steps": steps}
    claim = "Σ_j y_j^p >= (Σ_j y_j)^p for y_j >= 0: the power terms of V4 combine into β'V4^p"
    if all(steps.values()) and exponent.is_nonnegative:
        return Item("56c-sub", "(56) corrected: Σ y_j^p >= (Σ y_j)^p", claim, "sympy, step "
                    "by step: homogeneity, w^p − w = w^p (1 − w^(1−p)), w^(1−p) <= 1 on "
                    "[0, 1] by monotonicity, 1 − p >= 0 for every admissible r", VERIFIED,
                    evidence, basis=PROVED)
    if exponent.is_negative:
        witness = sp.nsimplify(2 - 2 ** p.xreplace({r: sp.Rational(1, 2)} if isinstance(
            r, sp.Symbol) else {}))
        return Item("56c-sub", "(56) corrected: Σ y_j^p >= (Σ y_j)^p", claim, "sympy: y = "
                    "(1, 1) gives Σ y^p − (Σ y)^p = 2 − 2^p < 0 for p > 1", REFUTED,
                    evidence | {"witness y": [1, 1], "2 − 2^p (r = 1/2)": str(witness)},
                    basis=WITNESS)
    return Item("56c-sub", "(56) corrected: Σ y_j^p >= (Σ y_j)^p", claim, "sympy: a step "
                "or the sign of 1 − p could not be decided", NOT_CHECKABLE, evidence,
                basis=SAMPLED)


def _tau_form(expr: sp.Expr, r: sp.Expr) -> sp.Expr:
    """``expr`` with r = 1/(1 + τ), τ > 0: every admissible 0 < r < 1, for sympy's signs."""
    tau = sp.Symbol("tau", positive=True)
    return sp.simplify(expr.xreplace({r: 1 / (1 + tau)} if isinstance(r, sp.Symbol) else {}))


def _factored_bases(expr: sp.Expr) -> sp.Expr:
    """Every power's base factored (δ²t + δ² -> δ²(t + 1)), so that positive factors can be
    taken out of it."""
    return expr.replace(lambda e: e.is_Pow, lambda e: sp.Pow(sp.factor(e.base), e.exp))


def smooth_power_bound(ctrl: Controller, values: dict) -> Item:
    """χ ψ_δ(χ) >= |χ|^(r+1) − δ^(r+1) for every real χ: what the smooth power term costs
    (56)'s first inequality (b gains Σ s_i δ^(r+1)).  Proved step by step, each a sympy
    check, with p = (r+1)/2 and q = p − 1 in (−1/2, 0):

    1. homogeneity, χ² = δ² t: χψ_δ(χ) = δ^(r+1) t (1+t)^q and |χ|^(r+1) = δ^(r+1) t^p, so
       the claim is h(t) = t^p − t (1+t)^q <= 1 for t >= 0;
    2. t <= 1: t^p <= 1 (p > 0) and t (1+t)^q >= 0;
    3. t >= 1: Bernoulli, (1+x)^q >= 1 + q x for x >= 0, q <= 0 (f = (1+x)^q − 1 − qx has
       f(0) = 0 and f' = q((1+x)^(q−1) − 1) >= 0); with x = 1/t, t(1+t)^q = t^p (1+1/t)^q
       >= t^p + q t^(p−1), so h(t) <= −q t^(p−1) <= 1 − p <= 1.

    Where a step fails, a witness χ at the model's r and δ is searched for and re-checked
    exactly."""
    r, delta = ctrl.gains["r"], ctrl.delta
    p = p_of(ctrl)
    q = p - 1
    chi = sp.Symbol("chi", real=True)
    t, x = sp.symbols("t x", positive=True)
    form = power_rate(chi, r, delta)
    at = form.xreplace({chi: delta * sp.sqrt(t)})
    steps = {
        "χψ_δ(χ) = δ^(r+1) t (1+t)^q at χ = δ√t": sp.simplify(sp.powsimp(
            sp.expand_power_base(_factored_bases(at / delta ** (r + 1)), force=True),
            force=True) - t * (1 + t) ** q) == 0,
        "|χ|^(r+1) = δ^(r+1) t^p at χ = δ√t": sp.simplify(
            sp.Abs(delta * sp.sqrt(t)) ** (r + 1) / delta ** (r + 1) - t ** p) == 0,
        "p > 0": bool(_tau_form(p, r).is_positive),
        "q <= 0": bool(_tau_form(q, r).is_nonpositive),
        "f(0) = 0": ((1 + x) ** q - 1 - q * x).xreplace({x: 0}) == 0,
        "f'(x) = q((1+x)^(q−1) − 1)": sp.simplify(sp.diff((1 + x) ** q - 1 - q * x, x)
                                                  - q * ((1 + x) ** (q - 1) - 1)) == 0,
        "q − 1 < 0, so (1+x)^(q−1) <= 1 for x >= 0": bool(_tau_form(q - 1, r).is_negative),
        "t (1+t)^q = t^p (1+1/t)^q": sp.simplify(t * (1 + t) ** q
                                                 - t ** p * (1 + 1 / t) ** q) == 0,
        "1 − p <= 1": bool(_tau_form(p, r).is_nonnegative),
    }
    claim = "χ ψ_δ(χ) >= |χ|^(r+1) − δ^(r+1) for every real χ (ψ_δ(χ) = χ(χ² + δ²)^((r−1)/2))"
    evidence: dict = {"steps": steps}
    grid = np.concatenate([-np.logspace(-6, 6, 600), np.logspace(-6, 6, 600)])
    rv, dv = float(values[r]) if isinstance(r, sp.Symbol) else float(r), float(values[delta])
    f = sp.lambdify(chi, (form - sp.Abs(chi) ** (r + 1)).xreplace(
        {r: rv, delta: dv} if isinstance(r, sp.Symbol) else {delta: dv}))
    gap = f(grid) + dv ** (rv + 1)  # >= 0 where the claim holds
    evidence["min over χ of χψ − |χ|^(r+1) + δ^(r+1), model's r and δ (log grid)"] = float(
        gap.min())
    if all(steps.values()):
        return Item("psi", "(56), smooth power term", claim, "sympy, step by step: "
                    "homogeneity, t^p <= 1 on [0, 1], Bernoulli's inequality on [1, oo)",
                    VERIFIED, evidence, basis=PROVED)
    worst = float(grid[int(np.argmin(gap))])
    if gap.min() < 0:
        exact = sp.nsimplify(worst)
        value = (form - sp.Abs(chi) ** (r + 1) + delta ** (r + 1)).xreplace(
            {chi: exact, delta: sp.nsimplify(dv)} | ({r: sp.nsimplify(rv)}
                                                     if isinstance(r, sp.Symbol) else {}))
        evidence |= {"witness chi": worst, "the same, exactly": str(sp.N(value, 12))}
        if sp.N(value) < 0:
            return Item("psi", "(56), smooth power term", claim, "a witness at the model's "
                        "r and δ, re-checked exactly", REFUTED, evidence, basis=COUNTEREXAMPLE)
    return Item("psi", "(56), smooth power term", claim, "sympy: a step could not be shown",
                NOT_CHECKABLE, evidence, basis=SAMPLED)


def smooth_power_slope(ctrl: Controller, values: dict) -> Item:
    """ψ_δ'(χ) = (χ² + δ²)^((r−3)/2) (r χ² + δ²), so 0 < ψ_δ' <= δ^(r−1): the power term,
    and with it every virtual control, is C¹ with a bounded slope, which the filter lemma
    [43] needs of α_{i+1} (sig^r's slope r|χ|^(r−1) is unbounded at 0).  sympy: the
    derivative exactly; r χ² + δ² <= χ² + δ² as (1 − r) χ² >= 0; and (χ² + δ²)^((r−1)/2)
    <= δ^(r−1) as the exponent is negative and χ² + δ² >= δ²."""
    r, delta = ctrl.gains["r"], ctrl.delta
    chi = sp.Symbol("chi", real=True)
    slope = (chi ** 2 + delta ** 2) ** ((r - 3) / 2) * (r * chi ** 2 + delta ** 2)
    steps = {
        "d/dχ ψ_δ = (χ² + δ²)^((r−3)/2) (rχ² + δ²)": sp.simplify(
            sp.diff(smooth_power(chi, r, delta), chi) - slope) == 0,
        "(χ² + δ²) − (rχ² + δ²) = (1 − r)χ² >= 0": bool(_tau_form(
            sp.factor((chi ** 2 + delta ** 2) - (r * chi ** 2 + delta ** 2)), r).is_nonnegative),
        "(r − 1)/2 < 0": bool(_tau_form((r - 1) / 2, r).is_negative),
    }
    rv = float(values[r]) if isinstance(r, sp.Symbol) else float(r)
    bound = float(values[delta]) ** (rv - 1)
    claim = "0 < ψ_δ'(χ) <= δ^(r−1) for every real χ: the virtual controls are C¹"
    evidence = {"steps": steps, "slope bound δ^(r−1) at the model": bound}
    if all(steps.values()):
        return Item("psi-slope", "(19)-(49), smooth power term", claim, "sympy: the exact "
                    "derivative, then two signs for every admissible r", VERIFIED, evidence,
                    basis=PROVED)
    return Item("psi-slope", "(19)-(49), smooth power term", claim, "sympy: a step failed",
                REFUTED if not steps["d/dχ ψ_δ = (χ² + δ²)^((r−3)/2) (rχ² + δ²)"]
                else NOT_CHECKABLE, evidence, basis=EXACT)


def corrected_56(ctrl: Controller, bound: Bound, values: dict) -> Item:
    """The corrected (56) from its obligations; the numbers at the model's values and the
    splits chosen (:func:`~.formulas.best_split`)."""
    sigma, beta, b = bound.at(values)
    mu, omega = values[MU], values.get(OMEGA, 1.0)
    lam_ok = all(values[ctrl.gains[f"lambda{m}"]] * (2 - omega) > mu * beta
                 for m in range(1, len(ctrl.Dhat) + 1))
    weights = ", ".join(f"ν{i} = {values[nu(i)]:.4g}" for i in range(1, ctrl.n + 1))
    return Item("56c", "(56) corrected", "V̇4 <= −σ' V4 − β' V4^((r+1)/2) + b'",
                "term by term from the first inequality (any split) and the three "
                "constants' checks", VERIFIED,
                {"mu": mu, **{f"nu{i}": values[nu(i)] for i in range(1, ctrl.n + 1)},
                 **({"omega": omega} if ctrl.Dhat else {}), "sigma'": sigma, "beta'": beta,
                 "b'": b, "lambda_m (2 - omega) > mu beta at the model": lam_ok},
                correction=f"σ' = min(2k_i − ν_i l_i, λ_m(2 − ω) − μβ) = {sigma:.6g}, β' = β = "
                           f"{beta:.6g}, b' = b(ν, ω) + Mβ(1 − p)(p/μ)^(p/(1−p)) = {b:.6g} at "
                           f"μ = {mu:.4g}, {weights}" + (f", ω = {omega:.4g}" if ctrl.Dhat
                                                       else "") + " (chosen to make the "
                           "residual set smallest; the paper's splits are ν_i = ω = 1)",
                premises=("56a-split", "56c-sigma", "56c-beta", "56c-b", "56c-sub", "56-pow"))


def reachable_search(ctrl: Controller, v4dot: Callable, printed: Bound, values: dict,
                     label: str, seed: int = 0, samples: int = 100000) -> dict:
    """The printed (56) against the exact V̇4 of (54) over states the closed loop can reach.

    Reachable: D̂_m >= 0 (dD̂/dt >= −λ D̂ from D̂(0) = 0), so D̃_m <= D_m; the one-sided
    dead zone's d in [−hα, 0] fixes both disturbances, Δ_1 = N0 d/J_l in [−D_1, 0] and
    Δ_2 = −d/J_m in [0, D_2] with Δ_1/D_1 = −Δ_2/D_2; χ, sign ξ free.
    """
    from scipy.optimize import minimize  # here: a run whose audit is cached needs none

    rng = np.random.default_rng(seed)
    D = np.array([float(ctrl.D[i].xreplace(values)) for i in ctrl.Dhat])
    sigma, beta, b = printed.at(values)
    p, gamma = float(p_of(ctrl).xreplace(values)), float(values[ctrl.gains["gamma"]])
    bound = D.tolist()

    def split(z: np.ndarray) -> tuple:
        chi, sig = z[..., :4], np.round(np.clip(z[..., 4:8], -1, 1))
        d = np.clip(z[..., 8], 0, 1)  # −d / (hα) in [0, 1]
        delta = np.stack([-d * D[0], d * D[1]], axis=-1)
        dhat = np.maximum(z[..., 9:11], 0) * D  # D̂_m >= 0
        return chi, sig, delta, D - dhat

    def margin(z: np.ndarray) -> np.ndarray:
        chi, sig, delta, dtilde = split(z)
        V = 0.5 * np.sum(chi ** 2, axis=-1) + np.sum(dtilde ** 2, axis=-1) / (2 * gamma)
        return (-sigma * V - beta * V ** p + b) - v4dot(chi, sig, delta, dtilde)

    def margin_at(z: np.ndarray) -> float:
        """margin at one point in plain floats: the local searches call it ~35,000 times."""
        v = z.tolist()
        chi, sig = v[:4], [float(round(min(max(s, -1.0), 1.0))) for s in v[4:8]]
        d = min(max(v[8], 0.0), 1.0)
        dtilde = [bound[m] - max(v[9 + m], 0.0) * bound[m] for m in range(2)]
        V = 0.5 * sum(c * c for c in chi) + sum(t * t for t in dtilde) / (2 * gamma)
        return (-sigma * V - beta * V ** p + b) - v4dot.point(
            chi, sig, [-d * bound[0], d * bound[1]], dtilde)

    box = np.array([2.0] * 4 + [1.0] * 4 + [1.0] + [10.0] * 2)
    z = rng.uniform(-box, box, size=(samples, 11))
    z = np.vstack([z, np.r_[np.zeros(8), 0.0, 0.0, 0.0]])  # χ = 0, D̂ = 0
    m = margin(z)
    for start in z[np.argsort(m)[:10]]:
        res = minimize(margin_at, start, method="Nelder-Mead",
                       options={"maxiter": 2000, "xatol": 1e-10, "fatol": 1e-12})
        m, z = np.append(m, res.fun), np.vstack([z, res.x])
    worst = int(np.argmin(m))
    chi, sig, delta, dtilde = (a.tolist() for a in split(z[worst]))
    with mpmath.workdps(50):
        lhs = mpmath.mpf(str(v4dot.exact(*chi, *sig, *delta, *dtilde)))
        V = sum(mpmath.mpf(v) ** 2 for v in chi) / 2 + \
            sum(mpmath.mpf(v) ** 2 for v in dtilde) / (2 * mpmath.mpf(gamma))
        exact = -mpmath.mpf(sigma) * V - mpmath.mpf(beta) * V ** mpmath.mpf(p) + \
            mpmath.mpf(b) - lhs
    return {f"{label}: worst margin": float(m[worst]),
            f"{label}: margin at 50 digits": mpmath.nstr(exact, 12),
            f"{label}: chi": chi, f"{label}: sign xi": sig, f"{label}: Delta": delta,
            f"{label}: Dtilde": dtilde, f"{label}: counterexample": bool(exact < 0)}
