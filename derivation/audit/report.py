"""``audit.md`` and ``audit.json``."""

from __future__ import annotations

import json
from dataclasses import asdict

from . import Audit
from .verdicts import VERDICTS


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
    return "; ".join(parts).replace("|", "\\|")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def summary(audit: Audit) -> str:
    return ", ".join(f"{audit.count(v)} {v}" for v in VERDICTS)


def markdown(audit: Audit, source: str) -> str:
    lines = ["# Audit of the stability proof (Section 3.2)", "",
             f"Model `{source}`.  Verdicts: {summary(audit)}.  Every verdict is computed "
             "by the method named in its row; the evidence is what that method returned.", "",
             "| eq. | the paper claims | method | verdict | evidence | correction |",
             "|---|---|---|---|---|---|"]
    for item in audit.items:
        cells = [_cell(item.eq), _cell(item.claim), _cell(item.method), f"**{item.verdict}**",
                 _evidence(item.evidence), _cell(item.correction)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def to_json(audit: Audit, source: str) -> str:
    data = {"model": source, "summary": {v: audit.count(v) for v in VERDICTS},
            "items": [_plain(asdict(item)) for item in audit.items]}
    if audit.along is not None:
        data["along_run"] = {"samples": len(audit.along.t),
                             "max_violation_printed": audit.along.violation_printed,
                             "max_violation_corrected": audit.along.violation_corrected,
                             "filter_error": audit.along.filter_error}
    return json.dumps(data, indent=1) + "\n"


def report_files(audit: Audit, source: str) -> dict[str, str]:
    return {"audit.md": markdown(audit, source), "audit.json": to_json(audit, source)}
