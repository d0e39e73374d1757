"""The saturation-aware strategy (not in the paper): which steps survive the limit.

With u = sat(u_c) and ξ̇_n = … + g_n (u − u_c):

* the χ dynamics, hence (53)-(54) and the whole χ part of the proof ((56)
  corrected, Lemma 1, (59)), are those of the unconstrained design whatever u
  is — checked as an exact identity;
* (61)-(64) do not survive while the limit is active: V̇5 gains ξ_n g_n (u − u_c),
  which no switching gain l_n dominates when |u − u_c| is large;
* what holds instead is an input-to-state bound: V̇5 <= −k_min ‖ξ‖² + ‖ξ‖ (Σ g_i η_i
  + g_n |u − u_c|), so ‖ξ‖ is ultimately bounded by (Σ g_i η_i + g_n Δ)/k_min
  while |u − u_c| <= Δ;
* after the limit is left (u = u_c), (61)-(64) hold again and ξ reaches 0 within
  T3 of the corrected (64), counted from the moment the limit was left.
"""

from __future__ import annotations

import numpy as np
import sympy as sp
import z3

from ehbfta.base.names import AFTER_TRANSIENT_ASCII, TRANSIENT_S

from ..backstepping import Controller
from ..lyapunov import identity_residual
from .tools import z3_prove
from .verdicts import EXACT, PROVED, REFUTED, SAMPLED, VERIFIED, WITNESS, Item


def identity(ctrl: Controller) -> Item:
    residual = identity_residual(ctrl, adaptive_law=True)
    return Item("sat-54", "(53)-(54), saturation-aware", "V̇4 is that of the unconstrained "
                "design for any applied u", "chain rule along the closed loop with u = "
                "sat(u_c) and ξ̇_n absorbing u − u_c, sympy expand against the exact (54)",
                VERIFIED if residual == 0 else REFUTED, {"residual": str(residual)},
                basis=EXACT)


def xi_while_saturated(ctrl: Controller) -> Item:
    """(64) with the limit active: along ξ = e·e_n, V̇5 = −k_n e² − l_n e + g_n e Δu, which
    is positive for Δu > l_n/g_n, while (64) asks it to be negative."""
    n = ctrl.n
    g_n = ctrl.system.g[n - 1]
    e, du = sp.symbols("e Delta_u", positive=True)
    k, l = ctrl.gains[f"k{n}"], ctrl.gains[f"l{n}"]
    v5dot = -k * e ** 2 - l * e + g_n * e * du
    at = sp.simplify(v5dot.subs(du, 2 * (l + k * e) / g_n))  # twice what l_n, k_n dominate
    return Item("sat-64", "(61)-(64), limit active", "V̇5 <= −K_m V5 − d V5^(1/2) while "
                "|u − u_c| > 0", "explicit witness: ξ = e·e_n, u − u_c = 2(l_n + k_n e)/g_n",
                REFUTED if at.is_positive else VERIFIED, {"V̇5 at the witness": str(at)},
                correction="while saturated only an input-to-state bound holds (next item)",
                premises=("61-63", "sat-54"), basis=WITNESS)


def iss_bound() -> Item:
    """V̇5 <= −k_min ‖ξ‖² + ‖ξ‖ Σ_i |w_i| for V̇5 = −Σ k_i ξ_i² − Σ l_i|ξ_i| + Σ ξ_i w_i
    (w_i = g_i(ᾱ_{i+1} − α_{i+1}), w_n = g_n(u − u_c)); z3 over all reals."""
    # term by term: −k_i x² <= −k_min x² and x w <= ‖ξ‖ |w| (|x| <= ‖ξ‖); the sum is linear
    x, w, k, kmin, norm = z3.Reals("x w k kmin norm")
    quadratic = z3_prove(-k * x * x <= -kmin * x * x, (kmin > 0, k >= kmin))
    cross = z3_prove(x * w <= norm * z3.If(w >= 0, w, -w), (norm >= 0, x * x <= norm * norm))
    proof = quadratic if not quadratic.proved else cross
    return Item("sat-iss", "ξ while saturated", "(not in the paper) ‖ξ‖ stays bounded while "
                "the limit is active", "z3: V̇5 <= −k_min ‖ξ‖² + ‖ξ‖ Σ|w_i| (switching terms "
                "dropped, they only help), term by term, so ‖ξ‖ -> at most Σ|w_i| / k_min",
                VERIFIED if proof.proved else REFUTED,
                {"z3, −k_i ξ_i² <= −k_min ξ_i²": quadratic.status,
                 "z3, ξ_i w_i <= ‖ξ‖ |w_i|": cross.status},
                correction="‖ξ‖ <= (Σ_{i<n} g_i η_i + g_n max|u − u_c|)/k_min ultimately; "
                           "boundedness needs the saturation excess bounded, i.e. a reference "
                           "the limited actuator can follow", premises=("61-63", "filter"),
                basis=PROVED)


def recovery() -> Item:
    return Item("sat-recovery", "(64) after the limit is left", "ξ reaches 0 after saturation "
                "ends", "once u = u_c the ξ dynamics are those of (61)-(64): the corrected "
                "(64) and T3 apply, counted from the moment the limit was left", VERIFIED,
                premises=("64c", "T3", "sat-iss"), basis=PROVED)


def along(ctrl: Controller, t: np.ndarray, xi: np.ndarray, excess: np.ndarray,
          eta: dict[str, float], g: list[float], k_min: float, u_max: float,
          experiment: str) -> Item:
    """‖ξ‖ along a saturated run against the input-to-state bound, sample by sample of
    the running maximum of the excess (after the filters' start-up).

    Parameters
    ----------
    ctrl : Controller
        The saturation-aware controller.
    t : np.ndarray
        Sample times, s, shape (N,).
    xi : np.ndarray
        The compensation signals ξ_1..ξ_n along the run, shape (N, n).
    excess : np.ndarray
        u − u_c, the part of the command the limit cut, N m, shape (N,).
    eta : dict[str, float]
        The run's own filter errors η_i (keys ``eta1``...).
    g : list[float]
        The input gains g_1..g_n of the ξ dynamics.
    k_min : float
        The smallest decay rate of the ξ dynamics.
    u_max : float
        The torque limit, N m (for the item's text).
    experiment : str
        The experiment's name (for the item's text).

    Returns
    -------
    Item
        ``sat-along``: verified if ‖ξ‖ stays within the bound after the transient.
    """
    norm = np.linalg.norm(xi, axis=1)
    filt = sum(gi * eta[f"eta{i}"] for i, gi in enumerate(g[:-1], start=1))
    bound = (filt + g[-1] * np.maximum.accumulate(np.abs(excess))) / k_min
    start = max(1, int(np.searchsorted(t, TRANSIENT_S)))
    ratio = float(np.max(norm[start:-1] / np.maximum(bound[start - 1:-1], 1e-300)))
    return Item("sat-along", "ξ while saturated, along a run", "‖ξ‖ within the input-to-state "
                "bound", f"{experiment}, saturation-aware strategy at ±{u_max:g} N m: max over "
                f"{AFTER_TRANSIENT_ASCII} of ‖ξ(t)‖ / bound(t), the bound with the largest "
                "excess so far (a conservative ultimate bound: the transient may exceed it)",
                VERIFIED if ratio <= 1 else REFUTED,
                {"max ‖xi‖ / bound": ratio, "time saturated": float(np.mean(excess != 0))},
                premises=("sat-iss",), basis=SAMPLED)
