"""``derivation.md`` and ``derivation.json``: every derived expression, its size, its checks."""

from __future__ import annotations

import json
from dataclasses import asdict

import sympy as sp

from ehbfta.base.names import PLANNED
from ehbfta.base.version import __version__

from .backstepping import Controller
from .complexity import Row, complexity_table, op_counts
from .derive import Derivation
from .lyapunov import chi_dynamics, identity_residual
from .plant import gear_train_kind
from .spec import build_spec, to_json

_LATEX = {
    "y_r": "y_r", "yd_r": r"\dot{y}_r", "gamma": r"\gamma", "r": "r", "h": "h",
    "N0": "N_0", "J_l": "J_l", "J_m": "J_m", "C_l": "C_l", "C_m": "C_m",
    "alpha": r"\alpha", "alpha_l": r"\alpha_l", "alpha_r": r"\alpha_r",
}
_PREFIXES = {"abar": r"\bar{\alpha}", "Dhat": r"\hat{D}", "eps": r"\varepsilon",
             "lambda": r"\lambda", "alpha": r"\alpha", "chi": r"\chi", "xi": r"\xi",
             "Delta": r"\Delta", "D": "D", "k": "k", "l": "l", "s": "s", "c": "c",
             "a": "a", "b": "b", "x": "x"}


def latex_name(name: str) -> str:
    """LaTeX for one of the derivation's symbol names (abar2 -> \\bar{\\alpha}_{2})."""
    if name in _LATEX:
        return _LATEX[name]
    for prefix in sorted(_PREFIXES, key=len, reverse=True):
        index = name[len(prefix):]
        if name.startswith(prefix) and index.isdigit():
            return f"{_PREFIXES[prefix]}_{{{index}}}"
    return name


def latex(expr: sp.Expr) -> str:
    names = {s: latex_name(s.name) for s in expr.free_symbols}
    return sp.latex(expr, symbol_names=names)


def _entry(label: str, target: str, expr: sp.Expr, expanded: sp.Expr | None = None) -> dict:
    entry = {"label": label, "target": target, "latex": latex(expr), "text": str(expr),
             "ops": int(sp.count_ops(expr))}
    if expanded is not None:
        entry["ops_expanded"], entry["ops_expanded_cse"] = map(int, op_counts(expanded))
    return entry


LAW_EQS = {2: "(19)", 3: "(29)", 4: "(40)", 5: "(49)"}
TITLES = {"finite_time": "finite-time design", "star": '"*" design (no power terms)',
          "saturated": "saturation-aware finite-time design (not in the paper: u = sat(u_c), "
                       "ξ̇4 absorbs b4 (u − u_c))",
          PLANNED: "planned design (not in the paper: the law tracks a planner's copy of "
                     "the model, m, with its torque v as feedforward; the filters pass only "
                     "the correction δ̄_i = ᾱ_i − m_i)"}
XI_EQS = {1: "(13)", 2: "(23)", 3: "(34)", 4: "(44)"}
V_EQS = {1: "(17)", 2: "(27)", 3: "(38)", 4: "(47)"}


def _rate_label(state: str) -> str:
    """The equation a controller state's rate implements."""
    if state.startswith("xi"):
        return f"eq. {XI_EQS.get(int(state[2:]), '')}".strip()
    return "eq. (50)-(51)" if state.startswith("Dhat") else "eq. (10)"


def controller_entries(ctrl: Controller) -> dict:
    """Every derived expression of one controller, as report entries."""
    n = ctrl.n
    laws = [_entry(f"eq. {LAW_EQS.get(i, '')}".strip(),
                   ctrl.virtual[i].name, ctrl.laws[i], ctrl.expand(ctrl.laws[i]))
            for i in range(2, n + 2)]
    if ctrl.saturation:
        laws.append(_entry("not in the paper: the applied torque", ctrl.system.u.name,
                           ctrl.applied))
    rates = [_entry(_rate_label(q.name), f"d{q.name}/dt", ctrl.rates[q]) for q in ctrl.states]
    lyap = [_entry(f"eq. {V_EQS.get(i, '')}".strip(), f"V{i}", ctrl.V[i]) for i in ctrl.V]
    chi = [_entry("closed loop", f"dchi{i}/dt", e) for i, e in chi_dynamics(ctrl).items()]
    residuals = {"eq53": str(identity_residual(ctrl, adaptive_law=False)),
                 "eq54": str(identity_residual(ctrl, adaptive_law=True))}
    return {"laws": laws, "rates": rates, "lyapunov": lyap, "chi_dynamics": chi,
            "identity_residuals": residuals}


def plant_entries(deriv: Derivation) -> list[dict]:
    """The plant's derived expressions: each element's split (eqs. 2-5 for a dead zone),
    the coefficients (eq. 6), the disturbances and their bounds (eqs. 7-8), the rates."""
    p = deriv.plant
    entries = []
    for name, split in p.splits.items():
        d = str(split.symbol)
        if split.segments:
            entries += [_entry("eq. (2)", f"{name}[theta]", split.true),
                        _entry("eq. (4)", d, split.signal),
                        _entry("eq. (5)", f"sup|{d}|", split.bound)]
        else:
            entries += [_entry("Coulomb friction", name, split.true),
                        _entry("as eq. (4)", d, split.signal),
                        _entry("as eq. (5)", f"sup|{d}|", split.bound)]
    entries += [_entry("declared disturbance", str(symbol), value)
                for symbol, value in p.signals.items()
                if symbol not in {s.symbol for s in p.splits.values()}]
    entries += [_entry("eq. (6)", name, e) for name, e in p.coefficients.items()]
    for m, step in enumerate(p.bounds, start=1):
        entries.append(_entry("eq. (7)-(8)", f"Delta_d{m}", p.disturbances[step]))
        entries.append(_entry("eq. (7)-(8)", f"D{m}", p.bounds[step]))
    entries += [_entry("eq. (1), (6)", f"dx{i}/dt", e) for i, e in enumerate(p.rhs, start=1)]
    return entries


def observer_entries(deriv: Derivation) -> list[dict]:
    """The observer of a model with [sensors] (derivation/observer.py): x̂' per state in
    the estimate, the measurement y and the gains L, then A − LC at the model's values."""
    obs = deriv.observer
    assert obs is not None
    n, m = obs.C.shape[1], obs.C.shape[0]
    xh = sp.Matrix([sp.Symbol(f"xh{i + 1}", real=True) for i in range(n)])
    y = tuple(sp.Symbol(f"y{k + 1}", real=True) for k in range(m))
    L = sp.Matrix(n, m, lambda i, k: sp.Symbol(f"L{i + 1}_{k + 1}", real=True))
    rates = (obs.A * xh + sp.Matrix(obs.phi).xreplace(obs.output_map(y))
             + L * (sp.Matrix(y) - obs.C * xh))
    entries = [_entry("observer (Krener-Isidori form)", f"dxh{i + 1}/dt", rates[i])
               for i in range(n)]
    return [*entries, _entry("observer: A − LC at the model's values (L rounded)", "A - LC",
                             obs.error_matrix(deriv.model.plant_values()).evalf(6))]


def build_report(deriv: Derivation, table: list[Row], observability: dict | None = None
                 ) -> dict:
    """The content of ``derivation.json``; ``observability``: which sensors see the plant
    (``ehbfta.codegen.observability.section``, computed with casadi by the caller)."""
    return {
        "generator": {"ehbfta": __version__, "sympy": sp.__version__},
        "model": {"source": deriv.model.source, "digest": deriv.model.digest()},
        "plant": plant_entries(deriv),
        "controllers": {name: controller_entries(c) for name, c in (
            deriv.controllers | ({PLANNED: deriv.planned} if deriv.planned else {})).items()},
        "complexity": [asdict(row) for row in table],
        **({"observability": observability} if observability is not None else {}),
        **({"observer": {"measured": list(deriv.model.sensors.measured),
                         "bandwidth": deriv.model.sensors.bandwidth,
                         "gains": [list(row) for row in deriv.observer.L],
                         "entries": observer_entries(deriv)}}
           if deriv.observer is not None and deriv.model.sensors is not None else {}),
        "spec": to_json(build_spec(deriv)),
    }


def ehb_complexity(deriv: Derivation, budget_s: float) -> list[Row]:
    """The complexity table with the model's plant (the gear train: "EHB gear train") as its
    first row."""
    name = "EHB gear train" if gear_train_kind(deriv.plant) else deriv.model.name
    return complexity_table(budget_s=budget_s, extra=((name, deriv.plant.system),))


def complexity_markdown(rows: list[Row]) -> str:
    def cell(v: object) -> str:
        return "—" if v is None else f"{v:.2f}" if isinstance(v, float) else str(v)

    lines = ["| system | n | u ops, filtered | after CSE | u ops, classic | after CSE "
             "| classic derivation s |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {r.name} | {r.n} | {r.filtered_tree} | {r.filtered_cse} | "
              f"{cell(r.classic_tree)} | {cell(r.classic_cse)} | {cell(r.classic_seconds)} |"
              for r in rows]
    return "\n".join(lines)


def markdown(report: dict) -> str:
    """Render ``derivation.json`` content as ``derivation.md``."""
    out = ["# Derivation", "",
           f"Model `{report['model']['source']}` (sha256 `{report['model']['digest']}`), "
           f"sympy {report['generator']['sympy']}.", "",
           "Each expression below was derived, not typed: see `derivation/` for how. "
           "`ops` is sympy's operation count of the expression as shown; for control laws "
           "`ops, expanded` counts it with every earlier virtual control substituted "
           "(tree, and after common-subexpression elimination).", "", "## Plant", ""]
    out += _entries_md(report["plant"])
    for name, ctrl in report["controllers"].items():
        title = TITLES.get(name, name)
        out += ["", f"## Controller: {title}", "", "### Virtual and actual controls", ""]
        out += _entries_md(ctrl["laws"])
        out += ["", "### Command filters, compensation signals, adaptive laws", ""]
        out += _entries_md(ctrl["rates"])
        out += ["", "### Lyapunov functions", ""]
        out += _entries_md(ctrl["lyapunov"])
        out += ["", "### Closed-loop dynamics of the compensated errors", ""]
        out += _entries_md(ctrl["chi_dynamics"])
        res = ctrl["identity_residuals"]
        out += ["", "### Lyapunov derivative against eqs. (53)-(54)", "",
                "V̇ by the chain rule along the closed loop, minus the exact form of eq. (53) "
                f"(estimate rates free): `{res['eq53']}`; minus eq. (54) (adaptive laws "
                f"substituted): `{res['eq54']}`."]
    if "observability" in report:
        seen = report["observability"]
        out += ["", "## Which sensors see the plant", "", seen["note"], "", *seen["lines"]]
    if "observer" in report:
        o = report["observer"]
        out += ["", "## Observer", "",
                f"Measured: {', '.join(o['measured'])}; the observer of derivation/observer.py, "
                f"poles −{o['bandwidth']:g}·(1, 1.25, ...) per block of A, gains L (by row) "
                f"{o['gains']}.  The error obeys ė = (A − LC) e + E w exactly.", ""]
        out += _entries_md(o["entries"])
    out += ["", "## Complexity explosion", "",
            "Operation count of u: command-filtered design versus classic backstepping "
            "(virtual controls differentiated analytically).", "",
            complexity_markdown([Row(**r) for r in report["complexity"]]), ""]
    return "\n".join(out)


def _entries_md(entries: list[dict]) -> list[str]:
    lines = []
    for e in entries:
        ops = f"ops {e['ops']}"
        if "ops_expanded" in e:
            ops += f", expanded {e['ops_expanded']} (CSE {e['ops_expanded_cse']})"
        lines += [f"**{e['target']}** — {e['label']}, {ops}", "",
                  f"$$ {e['latex']} $$", "", f"`{e['text']}`", ""]
    return lines


def report_files(report: dict) -> dict[str, str]:
    """The files ``ehbfta derive`` writes."""
    return {"derivation.json": json.dumps(report, indent=1, sort_keys=True) + "\n",
            "derivation.md": markdown(report)}
