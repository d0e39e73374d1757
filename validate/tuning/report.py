"""The markdown report of one gain search (``<out>_report.md`` beside the tuned model file)."""

from __future__ import annotations

from ehbfta.derivation.model import Model

from .search import SearchResult, Setup


def search_report(model: Model, setup: Setup, result: SearchResult, provenance: dict) -> str:
    """The search's start and end scores, its per-quantity detail, the constants before and
    after, and the provenance written into the model file."""
    lines = ["# Gain search", "",
             f"From `{model.source}` (sha256 `{model.digest()}`), objective "
             f"`{setup.objective}`" + (f", strategy `{setup.strategy}`"
                                        if setup.objective != "claims" else "") + ".", "",
             f"- score {result.start.value:.6g} at the start → {result.best.value:.6g} "
             f"({result.evaluations} evaluations, {result.seconds:.0f} s, seed {setup.seed})"]
    if setup.objective == "claims":
        lines.append(f"- simulation claims reproduced: {result.start.reproduced} → "
                     f"{result.best.reproduced} of 6; peak abs(u) {result.start.peak_u:.3g} → "
                     f"{result.best.peak_u:.3g} N m")
    lines += ["", "| quantity | start | found |", "|---|---|---|"]
    lines += [f"| {k} | {result.start.detail.get(k, float('nan')):.4g} | {v:.4g} |"
              for k, v in result.best.detail.items()]
    default = model.gain_values()
    lines += ["", "| constant | start | found |", "|---|---|---|"]
    lines += [f"| {n} | {default[n]:.6g} | {result.values[n]:.6g} |" for n in default]
    lines += ["", "Provenance (also in the model file):", ""]
    lines += [f"- {k}: {v}" for k, v in provenance.items()]
    return "\n".join(lines) + "\n"
