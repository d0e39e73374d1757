"""The audit of Section 3.2, step by step.  Every verdict here is computed.

Each function checks one claim of the paper (or one inequality the proof
uses) and returns an :class:`~.verdicts.Item`.  The checks take the object
they judge as an argument (the controller, κ, σ), so a deliberately wrong one
can be fed in and must come out refuted.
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
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

from ..backstepping import Controller
from ..lyapunov import canonical_rate, identity_residual, lyapunov_rate
from .constants import Constants
from .tools import bisect_upper, kappa_digits, z3_prove
from .verdicts import CORRECTED, NOT_CHECKABLE, REFUTED, VERIFIED, Item

STEP_EQS = {1: "(17)-(20)", 2: "(27)-(30)", 3: "(38)-(41)", 4: "(47)-(48), (53)"}


def step_identities(ctrl: Controller, kappa: Fraction) -> list[Item]:
    """V̇_i along the closed loop against the printed (20), (30), (41), (53).

    The paper prints the disturbance term of each step as 0.2785 c D inside an
    equality; the exact term is χΔ − χ tanh(χ/c) D, which (31) bounds by κ c D.
    So the printed equalities hold as inequalities only.
    """
    items = []
    for step in range(1, ctrl.n + 1):
        residual = identity_residual(ctrl, adaptive_law=False, step=step)
        disturbed = [i for i in ctrl.Dhat if i <= step]
        exact_ok = residual == 0
        evidence = {"residual (exact form)": str(residual)}
        if not exact_ok:
            items.append(Item(STEP_EQS[step], f"V̇{step} after substituting the virtual "
                              "controls", "chain rule along the closed loop, sympy expand",
                              REFUTED, evidence))
            continue
        if not disturbed:
            items.append(Item(STEP_EQS[step], f"V̇{step} = −Σ k_i χ_i² − Σ s_i |χ_i|^(r+1) + "
                              "Σ χ_i l_i sign(ξ_i) + coupling", "chain rule along the closed "
                              "loop in χ coordinates, sympy expand: residual 0",
                              VERIFIED, evidence))
            continue
        # The printed equality has κ c_i D_m where the exact form has χΔ − χ tanh(χ/c) D.
        chi = ctrl.chi_symbols
        exact_terms = sum(chi[i] * ctrl.Delta[i] - chi[i] * sp.tanh(chi[i] / ctrl.gains[f"c{i}"])
                          * ctrl.D[i] for i in disturbed)
        printed_terms = sum(sp.Rational(kappa.numerator, kappa.denominator)
                            * ctrl.gains[f"c{i}"] * ctrl.D[i] for i in disturbed)
        printed_rhs = canonical_rate(ctrl, False, step) - exact_terms + printed_terms
        printed_residual = sp.expand(lyapunov_rate(ctrl, False, step) - printed_rhs)
        at_zero = printed_residual.xreplace({c: 0 for c in chi.values()})
        evidence["printed '=' minus V̇ at χ = 0"] = str(-at_zero)
        items.append(Item(
            STEP_EQS[step], f"V̇{step} = … + 0.2785 c_i D_i + (1/γ) D̃(−dD̂/dt + γ χ tanh(χ/c)) "
            "(printed as an equality)", "chain rule along the closed loop, sympy expand; "
            "the printed equality's residual evaluated at χ = 0",
            CORRECTED if at_zero != 0 else VERIFIED, evidence,
            correction="'=' must read '≤': the exact identity has χ_i Δ_m − χ_i tanh(χ_i/c_i) "
                       "D_m (residual 0), bounded by 0.2785 c_i D_m via (31) and |Δ_m| ≤ D_m"))
    return items


def adaptive_identity(ctrl: Controller) -> Item:
    """(54): the laws (50)-(51) turn the estimate terms into (λ_m/γ) D̃_m D̂_m."""
    residual = identity_residual(ctrl, adaptive_law=True)
    return Item("(50)-(51), (54)", "substituting the adaptive laws leaves +(λ_m/γ) D̃_m D̂_m",
                "chain rule with (50)-(51), sympy expand against the exact (54)",
                VERIFIED if residual == 0 else REFUTED, {"residual": str(residual)})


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
    evidence = {"kappa = W(1/e)": w, "kappa from kappa = exp(-(kappa+1))": fixed,
                "kappa = max |x| - x tanh x": g_max, "printed kappa": float(kappa),
                "margin printed - true": margin,
                "upper bound boxes": upper.boxes, "lower bound boxes": lower.boxes,
                "tail bound x >= 8": tail}
    if upper.proved and tail < float(kappa) and lower.proved:
        return Item("(31)", f"0 <= |ε| − ε tanh(ε/c) <= {float(kappa):g} c", "interval bisection "
                    "(python-flint arb) of g(x) = 2x/(e^{2x}+1) on [0, 8], analytic tail "
                    "and symmetry; κ recomputed three ways", VERIFIED, evidence)
    # the proof got stuck: the largest g on a fine grid is the counterexample
    grid = [i / 1000 for i in range(1, 8001)]
    x = max(grid, key=lambda v: float(2 * arb(v) / ((2 * arb(v)).exp() + 1)))
    value = 2 * arb(x) / ((2 * arb(x)).exp() + 1)
    evidence |= {"stuck box": upper.stuck_box, "counterexample x = eps/c": x,
                 "g(x) enclosure": value.str(12), "exceeds kappa": bool(value > bound)}
    return Item("(31)", f"0 <= |ε| − ε tanh(ε/c) <= {float(kappa):g} c", "interval bisection "
                "(python-flint arb); the stuck box evaluated in arb", REFUTED, evidence,
                correction=f"κ = W(1/e) = {w}: the printed 0.2785 is this rounded up")


def young(_c: Constants) -> Item:
    """(55): χ l sign(ξ) <= (l/2) χ² + (l/2) sign(ξ)² <= (l/2) χ² + l/2."""
    chi, l, s = z3.Reals("chi l s")
    hyp = (l > 0, z3.Or(s == -1, s == 0, s == 1))
    first = z3_prove(chi * l * s <= l / 2 * chi ** 2 + l / 2 * s ** 2, hyp)
    second = z3_prove(l / 2 * s ** 2 <= l / 2, hyp)
    ok = first.proved and second.proved
    return Item("(55)", "χ_i l_i sign(ξ_i) <= (l_i/2) χ_i² + l_i/2 (printed with v_i for χ_i)",
                "z3, nonlinear real arithmetic, sign(ξ) in {−1, 0, 1}", VERIFIED if ok else
                REFUTED, {"first": first.status, "second": second.status, **first.model})


def completion(_c: Constants) -> Item:
    """(57): D̃ D̂ = D̃ (D − D̃) <= −D̃²/2 + D²/2."""
    dt, d = z3.Reals("Dtilde D")
    result = z3_prove(dt * (d - dt) <= -dt ** 2 / 2 + d ** 2 / 2)
    return Item("(57)", "D̃ D̂ <= −D̃²/2 + D²/2", "z3, nonlinear real arithmetic",
                VERIFIED if result.proved else REFUTED, {"z3": result.status, **result.model})


def _chi_term(k: float, l: float, s: float, sigma: float, beta: float, p: float
              ) -> dict | None:
    """−(k − l/2)χ² − s|χ|^(2p) <= −(σ/2)χ² − β(χ²/2)^p for all χ, i.e. with y = χ²/2,
    (2k − l − σ) y + (s 2^p − β) y^p >= 0 for y >= 0: both coefficients >= 0 suffice,
    and a negative one gives a counterexample (large y for the first, small for the second).
    """
    lin, pow_ = 2 * k - l - sigma, s * 2 ** p - beta
    if lin >= 0 and pow_ >= 0:
        return None
    y = 1e6 if lin < 0 else 1e-12
    return {"y = chi^2/2": y, "lhs - rhs": -(lin * y + pow_ * y ** p)}


def bound_56(c: Constants, parts: list[Item], sigma: float | None = None) -> list[Item]:
    """(56): the bound after (55) and (57), then −σ V4 − β V4^p + b with printed σ, β, b.

    ``parts`` are the audited (31), (54), (55), (57) whose sum is the first inequality.
    """
    sigma = c.sigma if sigma is None else sigma
    p, beta = float(c.p), c.beta
    held = {i.eq: i.verdict == VERIFIED for i in parts}
    items = [Item("(56), first inequality", "V̇4 <= −Σ(k_i − l_i/2)χ_i² − Σ s_i |χ_i|^(r+1) "
                  "− Σ λ_m D̃_m²/(2γ) + b", "term by term: (54) exactly, then (31) with "
                  "|Δ_m| <= D_m, (55) and (57)", VERIFIED if all(held.values()) else REFUTED,
                  {f"{eq} verified": ok for eq, ok in held.items()})]
    # χ part, per step
    bad = [(i, ce) for i, (k, l, s) in enumerate(zip(c.k, c.l, c.s, strict=True), start=1)
           if (ce := _chi_term(float(k), float(l), float(s), sigma, beta, p)) is not None]
    items.append(Item("(56), σ and β on the χ terms", "−(k_i − l_i/2)χ² − s_i|χ|^(r+1) <= "
                      "−(σ/2)χ² − β(χ²/2)^((r+1)/2)", "exact: both coefficients of "
                      "(2k − l − σ) y + (s 2^p − β) y^p are >= 0 (y = χ²/2)",
                      REFUTED if bad else VERIFIED,
                      {"sigma": sigma, "beta": beta} | ({f"step {bad[0][0]}": bad[0][1]}
                                                        if bad else {})))
    # D̃ part at χ = 0: −λ x <= −σ x − β x^p, x = D̃²/(2γ): fails for small x.
    lam = float(min(c.lam))
    # (λ − σ) x < β x^p  ⟺  x < (β / (λ − σ))^(1/(1−p)): any x > 0 when λ = σ
    x = 1e-3 if lam <= sigma else min(1e-3, (beta / (lam - sigma)) ** (1 / (1 - p)) / 10)
    ball = arb(x)
    lhs, rhs = -arb(lam) * ball, -arb(sigma) * ball - arb(beta) * ball ** arb(p)
    d_tilde = math.sqrt(2 * float(c.gamma) * x)
    evidence = {"chi": 0, "Dtilde_m": d_tilde, "x = Dtilde^2/(2 gamma)": x,
                "bound (lhs)": lhs.str(8), "printed rhs without b": rhs.str(8),
                "violated in arb": bool(lhs > rhs)}
    corrected = _corrected_56(c)
    items.append(Item(
        "(56), σ, β and b as printed", "−Σ(k−l/2)χ² − Σ s|χ|^(r+1) − Σ λ D̃²/(2γ) + b <= "
        "−σ V4 − β V4^((r+1)/2) + b", "counterexample at χ = 0, D̃ ≠ 0, checked in interval "
        "arithmetic; correction proved term by term", REFUTED if lhs > rhs else VERIFIED,
        evidence | corrected.evidence, correction=corrected.correction))
    return items


def _corrected_56(c: Constants) -> Item:
    """σ' = min(2k − l, λ_m − pβ), b' = b + M(1 − p)β: each obligation checked."""
    p, beta = float(c.p), c.beta
    sigma_c = c.sigma_corrected
    chi_ok = all(_chi_term(float(k), float(l), float(s), sigma_c, beta, p) is None
                 for k, l, s in zip(c.k, c.l, c.s, strict=True))
    # x^p <= p x + (1 − p) for x >= 0: f = p x + 1 − p − x^p has f(1) = f'(1) = 0, f'' > 0.
    x, q = sp.symbols("x q", positive=True)
    f = q * x + 1 - q - x ** q
    amgm = (f.subs(x, 1) == 0 and sp.simplify(sp.diff(f, x).subs(x, 1)) == 0
            and sp.simplify(sp.diff(f, x, 2) - q * (1 - q) * x ** (q - 2)) == 0)
    lam_ok = all(float(lam) - p * beta >= sigma_c for lam in c.lam) and sigma_c > 0
    # subadditivity Σ y_j^p >= (Σ y_j)^p: t^p + (1 − t)^p >= 1 on [0, 1] (two terms, then induction)
    sub = bisect_upper(lambda t: 1 - (t.nonnegative_part() ** arb(p)
                                      + (1 - t).nonnegative_part() ** arb(p)),
                       "0.001", "0.999", arb(0))
    ends = 1 - (0.001 ** p + 0.999 ** p) < 0
    ok = chi_ok and amgm and lam_ok and sub.proved and ends
    return Item("(56) corrected", "", "", VERIFIED if ok else REFUTED, {
        "corrected sigma": sigma_c, "corrected b": c.b_corrected, "printed b": c.b,
        "AM-GM x^p <= p x + 1 - p (sympy)": bool(amgm), "lambda_m - p beta >= sigma'": lam_ok,
        "subadditivity boxes": sub.boxes, "corrected obligations hold": ok},
        correction=f"σ' = min(2k_i − l_i, λ_m − pβ) = {sigma_c:.6g} (needs λ_m > pβ), "
                   f"b' = b + 2(1 − p)β = {c.b_corrected:.6g}")


def vdot_search(c: Constants, v4dot: Callable[..., np.ndarray], seed: int = 0,
                samples: int = 100000) -> Item:
    """(56) as a property of V̇4 itself: a seeded random-plus-optimizer search for violations."""
    rng = np.random.default_rng(seed)
    D = np.array([float(d) for d in c.D])
    p = float(c.p)

    def margin(z: np.ndarray) -> np.ndarray:
        """rhs − V̇4 (negative: violation); z = (χ1..4, sign ξ1..4, Δ/D, D̃/D)."""
        chi, sig = z[..., :4], np.round(np.clip(z[..., 4:8], -1, 1))
        dl, dt = np.clip(z[..., 8:10], -1, 1), z[..., 10:12]
        lhs = v4dot(chi, sig, dl * D, dt * D)
        V = 0.5 * np.sum(chi ** 2, axis=-1) + np.sum((dt * D) ** 2, axis=-1) / (2 * float(c.gamma))
        return (-c.sigma * V - c.beta * V ** p + c.b) - lhs

    box = np.array([2.0] * 4 + [1.0] * 6 + [10.0] * 2)
    z = rng.uniform(-box, box, size=(samples, 12))
    z[:, 4:8] = np.round(z[:, 4:8])
    m = margin(z)
    best = z[np.argsort(m)[:20]]
    for start in best:
        res = minimize(lambda v: float(margin(v)), start, method="Nelder-Mead",
                       options={"maxiter": 2000, "xatol": 1e-10, "fatol": 1e-12})
        m = np.append(m, res.fun)
        z = np.vstack([z, res.x])
    worst = int(np.argmin(m))
    point = z[worst]
    chi, sig = point[:4], np.round(np.clip(point[4:8], -1, 1))
    delta, dtilde = np.clip(point[8:10], -1, 1) * D, point[10:12] * D
    evidence = {"domain": "|chi_i| <= 2, sign(xi_i) in {-1,0,1}, |Delta_m| <= D_m, "
                          "|Dtilde_m| <= 10 D_m", "samples": samples, "optimizer starts": 20,
                "seed": seed, "worst margin rhs - Vdot4": float(m[worst]),
                "chi": chi.tolist(), "sign(xi)": sig.tolist(), "Delta": delta.tolist(),
                "Dtilde": dtilde.tolist()}
    # re-check the worst point exactly: the floats as rationals, 50 digits
    with mpmath.workdps(50):
        lhs = mpmath.mpf(str(v4dot.exact(*chi, *sig, *delta, *dtilde)))
        V = sum(mpmath.mpf(v) ** 2 for v in chi) / 2 + \
            sum(mpmath.mpf(v) ** 2 for v in dtilde) / (2 * mpmath.mpf(c.gamma.numerator)
                                                     / c.gamma.denominator)
        rhs = -mpmath.mpf(c.sigma) * V - mpmath.mpf(c.beta) * V ** mpmath.mpf(p) + \
            mpmath.mpf(c.b)
        exact_margin = rhs - lhs
    evidence["margin re-checked at 50 digits"] = mpmath.nstr(exact_margin, 12)
    verdict = REFUTED if exact_margin < 0 else NOT_CHECKABLE
    return Item("(56) as a bound on V̇4", "V̇4 <= −σ V4 − β V4^((r+1)/2) + b with the printed "
                "constants", "no proof (the proof's chain is broken, see above); seeded random "
                "search + Nelder-Mead over the stated domain on the exact (54)", verdict, evidence)


def lemma1(c: Constants) -> list[Item]:
    """Lemma 1, (58)-(60), against the comparison ODE V̇ = −σV − βV^p + b."""
    sigma, beta, b, p = c.sigma_corrected, c.beta, c.b_corrected, float(c.p)
    if sigma <= 0:
        return [Item("(58)-(60), Lemma 1", "residual set and settling time", "comparison ODE",
                     NOT_CHECKABLE, {"reason": "corrected sigma <= 0 for these gains"})]
    worst, runs = -math.inf, 0
    rhs = lambda _t, v: [-sigma * v[0] - beta * max(v[0], 0) ** p + b]  # noqa: E731
    for eta in (0.25, 0.5, 0.75):
        v_set = (b / ((1 - eta) * beta)) ** (1 / p)
        for v0 in (2 * v_set, 10 * v_set, 1000 * v_set):
            t1 = math.log((sigma * v0 ** (1 - p) + eta * beta) / (eta * beta)) / (sigma * (1 - p))
            enter = lambda _t, v, s=v_set: v[0] - s  # noqa: E731
            enter.terminal = True
            sol = solve_ivp(rhs, (0, 2 * t1), [v0], events=enter, rtol=1e-10, atol=1e-12)
            t_in = sol.t_events[0][0] if len(sol.t_events[0]) else math.inf
            worst = max(worst, t_in / t1)
            runs += 1
    v_star = _equilibrium(sigma, beta, b, p)
    # (59): V4^p <= B and V4 >= χ_i²/2 give |χ_i| <= (2 B^(1/p))^(1/2); the extracted
    # print has B^(1/p) with λ for η and no root: compare the two at η = 1/2.
    chi, B, q = sp.symbols("chi B q", positive=True)
    derived = sp.solve(sp.Eq(chi ** 2 / 2, B ** (1 / q)), chi)[0]
    bound_now = float(derived.subs({B: b / (0.5 * beta), q: p}))
    printed_now = (b / (0.5 * beta)) ** (1 / p)
    items = [Item("(58), (60), Lemma 1", "V^p <= b/((1−η)β) is reached within "
                  "T1 <= ln((σV0^(1−p) + ηβ)/(ηβ)) / (σ(1−p))", "analytic: W = V^(1−p) obeys "
                  "Ẇ <= −(1−p)(σW + ηβ) outside the set; checked on the comparison ODE "
                  "(solve_ivp) for η in {1/4, 1/2, 3/4}, V0 in {2, 10, 1000} × the set",
                  VERIFIED if worst <= 1 else REFUTED,
                  {"runs": runs, "max (time to enter) / T1": worst, "sigma'": sigma,
                   "beta": beta, "b'": b})]
    items.append(Item("(59)", "χ_i bounded by (b/((1−λ)β))^(1/p) (as extracted; λ, no root)",
                      "solved from V4 >= χ_i²/2 and (58) with sympy; both bounds evaluated at "
                      "η = 1/2 with the corrected constants",
                      CORRECTED if not math.isclose(bound_now, printed_now) else VERIFIED,
                      {"derived |chi_i| bound": bound_now, "printed form": printed_now},
                      correction="|χ_i| <= (2 (b/((1−η)β))^(1/p))^(1/2) with η of (58); "
                                 "λ there is a misprint for η"))
    items.append(Item("Lemma 1 conclusion", "the system \"converges\" in finite time",
                      "counterexample: V̇ = −σV − βV^p + b satisfies the hypothesis with "
                      "equality; its equilibrium V* solved by bisection",
                      REFUTED if v_star > 0 else VERIFIED,
                      {"V* (corrected constants)": v_star},
                      correction="practical finite-time stability: V enters "
                                 "{V^p <= b/((1−η)β)} in finite time; it does not reach 0"))
    return items


def _equilibrium(sigma: float, beta: float, b: float, p: float) -> float:
    lo, hi = 0.0, b / sigma
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if sigma * mid + beta * mid ** p < b else (lo, mid)
    return lo


def xi_subsystem(ctrl: Controller, c: Constants) -> list[Item]:
    """(61)-(64): V5 = Σ ξ_i²/2 and its bound."""
    xi = ctrl.xi
    abar, virtual = ctrl.abar, ctrl.virtual
    V5 = sum(q ** 2 for q in xi.values()) / 2
    rate = sp.expand(sum(sp.diff(V5, q) * ctrl.rates[q] for q in xi.values()))
    G = ctrl.gains
    g = ctrl.system.g
    filt = [g[i - 1] * xi[i] * (abar[i + 1] - virtual[i + 1]) for i in range(1, ctrl.n)]
    exact = sum(-G[f"k{i}"] * q ** 2 - G[f"l{i}"] * q * sp.sign(q) for i, q in xi.items()) \
        + sum(filt)
    printed = exact + G[f"l{ctrl.n}"] * xi[ctrl.n] * sp.sign(xi[ctrl.n])  # Σ l_i|ξ_i| to 3
    items = [Item("(61)-(63)", "V̇5 = −Σ k_i ξ_i² − Σ_{i=1}^{3} l_i |ξ_i| + ξ1(ᾱ2 − α2) + "
                  "a3 ξ2(ᾱ3 − α3) + ξ3(ᾱ4 − α4)", "sympy expand of Σ ξ_i ξ̇_i with (13), "
                  "(23), (34), (44)", CORRECTED if sp.expand(rate - exact) == 0 and
                  sp.expand(rate - printed) != 0 else REFUTED,
                  {"residual exact": str(sp.expand(rate - exact)),
                   "residual printed": str(sp.expand(rate - printed))},
                  correction="the switching sum runs to 4: −Σ_{i=1}^{4} l_i |ξ_i|")]
    # (64): with m_i = l_i − g_i η_i (η_4 = 0) and K_m = 2 min k_i, the printed
    # d = 2 min m_i fails at ξ = (1, 0, 0, 0) when k1, m1 are the minima;
    # d = √2 min m_i holds because Σ|ξ_i| >= ‖ξ‖₂ = √(2 V5).
    k_min = float(min(c.k))
    m = [float(l) for l in c.l]  # η = 0 satisfies the assumption trivially
    i = int(np.argmin(m))
    e = np.zeros(4)
    e[i] = 1.0
    lhs = -float(c.k[i]) * 1.0 - m[i] * 1.0
    rhs_printed = -2 * k_min * 0.5 - 2 * min(m) * math.sqrt(0.5)
    a = z3.Reals("a1 a2 a3 a4")
    norm = z3_prove(sum(a) ** 2 >= sum(v * v for v in a), tuple(v >= 0 for v in a))
    violated = lhs > rhs_printed + 1e-12 and float(c.k[i]) == k_min
    items.append(Item(
        "(64)", "V̇5 <= −K_m V5 − d V5^(1/2), K_m = 2 min k_i, d = 2 min(l1 − η1, l2 − a3η2, "
        "l3 − η3)", "counterexample ξ = e_i, η = 0; correction by z3 ((Σ|ξ_i|)² >= Σ ξ_i²)",
        REFUTED if violated else NOT_CHECKABLE,
        {"xi": e.tolist(), "lhs": lhs, "printed rhs": rhs_printed, "z3 norm inequality":
         norm.status},
        correction="d = √2 · min(l1 − η1, l2 − a3 η2, l3 − η3, l4), needing l2 > a3 η2 "
                   "(not only l2 > η2)"))
    return items


def filter_assumption(eta: dict[str, float], l: tuple[Fraction, ...], a3: Fraction) -> Item:
    """|ᾱ_{i+1} − α_{i+1}| < η_i after T2 with l_i > η_i: rests on [43]; measured on a run."""
    needed = {"l1 > eta1": float(l[0]) > eta["eta1"],
              "l2 > a3 eta2": float(l[1]) > float(a3) * eta["eta2"],
              "l3 > eta3": float(l[2]) > eta["eta3"]}
    return Item("(63)-(64), assumption", "|ᾱ_{i+1} − α_{i+1}| < η_i in finite time T2, with "
                "l_i > η_i", "external lemma [43], not reproduced; measured on the audit run "
                "(max over t >= 0.5 s)", NOT_CHECKABLE, eta | needed)


def theorem1(corrected: Item, lemma: Item) -> list[Item]:
    """Theorem 1 and the paper's conclusion of global finite-time convergence."""
    holds = corrected.verdict == VERIFIED and lemma.verdict == VERIFIED
    b = corrected.evidence.get("corrected b", math.nan)
    return [
        Item("Theorem 1 (1)-(2)", "all signals bounded; χ_i converges to a compact set",
             "from the corrected (56) and Lemma 1 (both audited above)",
             CORRECTED if holds else NOT_CHECKABLE, {"corrected (56) and Lemma 1 verified": holds},
             correction="holds with σ', b' of the corrected (56) in place of the printed σ, b "
                        "(V4 bounded gives χ, D̃ bounded; ξ and z need the filter lemma)"),
        Item("Theorem 1, conclusion", "global finite-time convergence of the tracking errors "
             "(end of Section 3.2, Conclusions)", "the argument ends in V̇ <= −σV − βV^p + b "
             "with b > 0, whose solutions need not reach 0 (Lemma 1 conclusion above)",
             REFUTED if b > 0 else NOT_CHECKABLE, {"b' (corrected)": b},
             correction="practical finite-time stability: the errors enter a residual set "
                        "whose size grows with b (with l_i, c_i, λ_m D_m²/γ) in finite time"),
    ]
