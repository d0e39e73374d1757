"""``audit.md`` (every step, the proof graph), ``audit.json`` and ``errata.md`` (the note a
reviewer could send to the journal)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict

from . import Audit
from .theorem import CONDITIONS
from .verdicts import (
    CONDITIONAL,
    CORRECTED,
    NOT_CHECKABLE,
    REFUTED,
    RESTS,
    VERDICTS,
    VERIFIED,
    Item,
)

_STYLE = {VERIFIED: "fill:#d4f4d4", CORRECTED: "fill:#fff2b3", REFUTED: "fill:#f8c8c8",
          RESTS: "fill:#f4dede,stroke-dasharray: 4 2", NOT_CHECKABLE: "fill:#e0e0e0",
          CONDITIONAL: "fill:#e4eef8"}

REFERENCES = (
    "S. Yu, X. Yu, B. Shirinzadeh, Z. Man, \"Continuous finite-time control for robotic "
    "manipulators with terminal sliding mode\", Automatica 41(11), 1957-1964, 2005.",
    "Z. Zhu, Y. Xia, M. Fu, \"Attitude stabilization of rigid spacecraft with finite-time "
    "convergence\", Int. J. Robust Nonlinear Control 21(6), 686-702, 2011.",
    "J. A. Farrell, M. Polycarpou, M. Sharma, W. Dong, \"Command filtered backstepping\", "
    "IEEE Trans. Automatic Control 54(6), 1391-1395, 2009.",
    "A. F. Filippov, Differential Equations with Discontinuous Righthand Sides, Kluwer, 1988.",
)


def _plain(value: object) -> object:
    """JSON-able form of evidence values (numpy scalars, Fractions)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    if hasattr(value, "item"):
        return value.item()
    return str(value)


def _evidence(evidence: dict) -> str:
    parts = []
    for key, value in evidence.items():
        if isinstance(value, float):
            value = f"{value:.6g}"
        elif isinstance(value, list):
            value = "[" + ", ".join(f"{v:.4g}" if isinstance(v, float) else str(v)
                                    for v in value) + "]"
        parts.append(f"{key}: {value}")
    return _cell("; ".join(parts))


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def summary(audit: Audit) -> str:
    return ", ".join(f"{audit.count(v)} {v}" for v in VERDICTS if audit.count(v))


def section(audit: Audit) -> list[str]:
    """The pipeline report's paragraph on the audit."""
    refuted = [f"{i.eq}" for i in audit.items if i.verdict == REFUTED]
    return [f"{summary(audit)} (see `audit.md` and `errata.md`).  Refuted: "
            f"{'; '.join(refuted) or 'nothing'}."]


def _verdict(item: Item) -> str:
    text = f"**{item.verdict}**"
    if item.chain:
        text += (" (on " + ", ".join(item.chain) + ")" if item.verdict == CONDITIONAL
                 else " (via " + " ← ".join(item.chain) + ")")
    return text


def mermaid(audit: Audit) -> str:
    """The proof graph: an arrow from each premise to the step resting on it."""
    lines = ["```mermaid", "graph TD"]
    for item in audit.items:
        label = f"{item.id}<br/>{item.eq}".replace('"', "'")
        lines.append(f'  {_node(item.id)}["{label}"]')
        lines += [f"  {_node(p)} --> {_node(item.id)}" for p in item.premises]
    for verdict, style in _STYLE.items():
        ids = [_node(i.id) for i in audit.items if i.verdict == verdict]
        if ids:
            name = verdict.replace(" ", "_")
            lines += [f"  classDef {name} {style}", f"  class {','.join(ids)} {name}"]
    return "\n".join([*lines, "```"])


def _node(key: str) -> str:
    return "n_" + key.replace("-", "_").replace("'", "p")


def markdown(audit: Audit, source: str) -> str:
    lines = ["# Audit of the stability proof (Section 3.2)", "",
             f"Model `{source}`.  Verdicts: {summary(audit)}.  Every verdict is computed by "
             "the method named in its row; the evidence is what that method returned; "
             "'basis' says how general the check is.  A step whose own check passed but which "
             "rests on a refuted step is marked so, with the chain.  `errata.md` is the short "
             "form.", "", "## The proof graph", "", mermaid(audit), "", "## Steps", "",
             "| id | eq. | the paper claims | method | basis | verdict | evidence | correction "
             "| under each reading of the extracted text |",
             "|---|---|---|---|---|---|---|---|---|"]
    gate = audit.gate_failures
    for item in audit.items:
        readings = "; ".join(f"{r}: {v}" for r, v in item.readings)
        cells = [item.id, _cell(item.eq), _cell(item.claim), _cell(item.method), item.basis,
                 _verdict(item), _evidence(item.evidence), _cell(item.correction),
                 _cell(readings)]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "## The corrected Theorem 1 at this model's gains", "",
              "Does the proof cover this controller?  "
              + ("**Yes**: every condition below holds." if not gate else
                 "**No**: " + "; ".join(gate) + " (`ehbfta audit --gate` exits 1)."), "",
              "| condition | holds | margin (left / right) |", "|---|---|---|"]
    lines += [f"| {c.text} | {'—' if c.holds is None else 'yes' if c.holds else '**no**'} | "
              f"{'—' if c.holds is None else format(c.margin, '.3g')} |"
              for c in audit.conditions]
    return "\n".join(lines) + "\n"


def to_json(audit: Audit, source: str) -> str:
    data = {"model": source, "summary": {v: audit.count(v) for v in VERDICTS},
            "mu": audit.mu,
            "graph": {"nodes": [i.id for i in audit.items],
                      "edges": [[p, i.id] for i in audit.items for p in i.premises]},
            "items": [_plain(asdict(item)) for item in audit.items]}
    data["conditions_at_the_gains"] = [
        {"condition": c.text, "holds": c.holds, "margin": c.margin if c.holds is not None
         else None} for c in audit.conditions]
    data["covered_by_the_theorem"] = not audit.gate_failures
    if audit.along is not None:
        data["along_run"] = {"samples": len(audit.along.t),
                             "max_violation_printed": audit.along.violation_printed,
                             "max_violation_corrected": audit.along.violation_corrected,
                             "filter_error": audit.along.filter_error}
    return json.dumps(data, indent=1) + "\n"


def errata(audit: Audit) -> str:
    """The errata note: the corrected statement, each erratum with its equation, one line of
    evidence each, the conditions, what the proof leaves out."""
    corrected = audit.item("theorem-corrected")
    wrong = [i for i in audit.items if i.verdict in (REFUTED, CORRECTED)
             and not i.id.startswith(("sat-", "56-along", "56c-along", "residual"))]
    fallen = [i for i in audit.items if i.verdict == RESTS]
    lines = ["# Errata: Cao et al., \"Finite-Time Adaptive Control for Electro-Hydraulic "
             "Braking Gear Transmission Mechanism with Unilateral Dead Zone Nonlinearity\", "
             "Machines 2024, 12, 698, Section 3.2", "",
             "Every item below was checked by machine (see `audit.md` for the method and the "
             "full evidence of each); equation numbers are the paper's.", "",
             *_theorem(audit, corrected), "## Errata", ""]
    for n, item in enumerate(wrong, start=1):
        fix = item.correction or "see audit.md"
        readings = ("  Under each reading of the extracted text: " +
                    "; ".join(f"{r}: {v}" for r, v in item.readings) + ".") if item.readings \
            else ""
        lines.append(f"{n}. **{item.eq}** ({item.verdict}).  Printed: {item.claim}.  "
                     f"Correction: {fix}.  Evidence: {item.method} — {item.basis}.{readings}")
    if fallen:
        lines += ["", "## Steps that fall with a refuted premise", ""]
        lines += [f"- **{i.eq}** ({i.claim}): rests on " + " ← ".join(i.chain) + "."
                  for i in fallen]
    left = [i for i in audit.items if i.verdict == NOT_CHECKABLE]
    lines += ["", "## What the proof leaves out", ""]
    lines += [f"- **{i.eq}**: {i.claim}.  {i.correction or i.method}." for i in left]
    lines += ["", "## References for the corrected statement", "",
              *[f"- {r}" for r in REFERENCES], ""]
    return "\n".join(lines)


def _holds(holds: bool | None) -> str:
    return "holds" if holds else "fails" if holds is False else "not evaluated"


def _theorem(audit: Audit, corrected: Item) -> list[str]:
    """The corrected Theorem 1 as its verdict allows: supported, conditional on the steps
    it rests on, or not supported (with the refuted steps); then the conditions at the
    audited model's gains, and the residual set only where they all hold."""
    if corrected.verdict in (VERIFIED, CORRECTED):
        head = ["## Theorem 1, as the proof supports it", "", corrected.claim]
    elif corrected.verdict == CONDITIONAL:
        on = [audit.item(k) for k in corrected.chain]
        head = ["## Theorem 1, as the proof supports it, conditional on "
                + ", ".join(f"{i.eq} ({i.claim})" for i in on), "", corrected.claim, "",
                "It is proved here only given those steps, which this audit cannot check: "
                + " ".join(f"{i.eq}: {i.correction or i.method}." for i in on)]
    else:
        head = ["## Theorem 1: the proof supports no corrected statement", "",
                "The corrected statement rests on a refuted step ("
                + " ← ".join(corrected.chain) + "); it is not stated as supported."]
    conditions = audit.conditions
    failing = [c for c in conditions if c.holds is False]
    lines = [*head, "", "Conditions, all in one place:", "", *[f"- {c}" for c in CONDITIONS],
             "", "At the audited model's gains:", "",
             *[f"- {c.text}: {_holds(c.holds)} (margin {c.margin:.4g})" for c in conditions],
             "", "(μ and the split weights are chosen to make the residual set smallest, which "
             "balances the rates: the margins of 2k_i > ν_i l_i are small by that choice, "
             "not by the gains; 2k_i > l_i itself is a condition the model file's loader "
             "checks.)", ""]
    floor = corrected.evidence.get("floor of the level at these gains (any split, mu, eta)")
    if floor is not None:
        lines += [f"What these gains can buy: no choice of μ, the splits or η certifies a "
                  f"level below {floor:.4g} (|χ_i| <= {math.sqrt(2 * floor):.4g}): b' > "
                  "Σ l_i²/(4k_i) + κ Σ c_m D_m whatever the splits, so a smaller residual "
                  "needs smaller l_i against larger k_i, and l_i > g_i η_i needs the filter "
                  "errors to fall with them.", ""]
    if failing or corrected.verdict not in (VERIFIED, CORRECTED, CONDITIONAL):
        lines += ["So the theorem does not apply at the audited model: "
                  + ("its conditions fail (" + "; ".join(c.text for c in failing)
                     + "), so parts (iii)-(iv) (ξ reaching 0, z reaching χ's set) do not "
                     "hold there" if failing else "its proof does not stand")
                  + ", and no residual set or settling time is quoted for it.", ""]
    else:
        ev = corrected.evidence
        paper = ev.get("residual V4 level with the paper's splits (ν_i = ω = 1)")
        lines += [f"The theorem applies at the audited model: μ = "
                  f"{ev['mu (chosen to minimise the residual set)']:.4g} and the weights of "
                  f"the Young splits (55), (57), {ev['split weights (chosen with mu)']} "
                  "(the paper's are 1), chosen together to make the residual set smallest"
                  + (f" (the paper's splits give {paper:.4g})" if paper is not None else "")
                  + f": residual level V̄ = "
                  f"{ev['residual V4 level V̄ (η = 1/2)']:.4g}, |χ_i| <= "
                  f"{ev['|chi_i| bound sqrt(2 V̄)']:.4g} (η = 1/2)." + _tightest(ev)
                  + _observed(audit), ""]
    return lines


def _tightest(ev: dict) -> str:
    """The best residual the proof certifies: both sets of (ii) shrink as η -> 0, at the
    price of settling-time bounds that grow without bound."""
    if "residual V4 level as eta -> 0 (T1 -> oo)" not in ev:
        return ""
    return (f"  The smaller η, the smaller both sets of (ii) and the longer T1, T1': as "
            f"η -> 0 the level tends to {ev['residual V4 level as eta -> 0 (T1 -> oo)']:.4g}, "
            f"|χ_i| <= {ev['|chi_i| bound as eta -> 0']:.4g}, the tightest the proof "
            "certifies at these gains.")


def _observed(audit: Audit) -> str:
    """The certified |χ| bound against the worst the audit's run shows, where it ran."""
    found = next((i for i in audit.items if i.id == "residual-along"), None)
    if found is None or "bound" not in found.evidence:
        return ""
    worst, bound = found.evidence["max |chi_i|, t >= 1 s"], found.evidence["bound"]
    if worst > bound:
        return (f"  Along the audit's run max |χ_i| = {worst:.4g} for t >= 1 s EXCEEDS the "
                "certified bound.")
    ratio = f"{bound / worst:.3g} times" if worst > 0 else "infinitely far above"
    return (f"  Along the audit's run the worst is max |χ_i| = {worst:.4g} for t >= 1 s: "
            f"the certified bound is {ratio} the observed worst.")


def report_files(audit: Audit, source: str) -> dict[str, str]:
    return {"audit.md": markdown(audit, source), "audit.json": to_json(audit, source),
            "errata.md": errata(audit)}
