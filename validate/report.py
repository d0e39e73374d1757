"""``report.md``: metrics beside the paper, reference checks, figures, recordings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from . import paper
from .experiments import EXPERIMENTS
from .metrics import SETTLE_SHARE, TRANSIENT_S, Metrics
from .output.recording import LABELS
from .paper import Verdict
from .reference import CONVERGENCE_SHARE, Agreement, Convergence


@dataclass
class Findings:
    """Everything the validation measured, filled in experiment by experiment."""

    model: str
    digest: str
    dt: float
    u_max: float
    metrics: dict[tuple[str, str], Metrics] = field(default_factory=dict)
    verdicts: list[Verdict] = field(default_factory=list)
    agreements: list[Agreement] = field(default_factory=list)
    convergence: list[Convergence] = field(default_factory=list)
    figures: dict[str, str] = field(default_factory=dict)  # experiment -> file name
    recordings: dict[str, str] = field(default_factory=dict)
    stride: int = 1
    extra: list[str] = field(default_factory=list)  # sections other stages add

    @property
    def checks_pass(self) -> bool:
        return all(a.ok for a in self.agreements) and all(c.ok for c in self.convergence)


def _fmt(v: float) -> str:
    return "∞" if math.isinf(v) else f"{v:.3g}"


def metrics_table(f: Findings) -> list[str]:
    lines = [f"| run | strategy | e1 band, t ≥ {TRANSIENT_S} s (rad) | peak abs(e1) | RMS e1 | "
             "peak abs(e2) (rad/s) | RMS e2 | peak abs(u) (N m) | RMS u | ∫u² dt | "
             f"time at ±u_max | settling to ±{SETTLE_SHARE:.0%} of the range (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (exp, strategy), m in f.metrics.items():
        lines.append(f"| {exp} | {LABELS[strategy]} | {m.e1_min:+.4f} … {m.e1_max:+.4f} | "
                     f"{m.e1_peak:.4f} | {m.e1_rms:.4f} | {m.e2_peak:.3g} | {m.e2_rms:.3g} | "
                     f"{m.u_peak:.3g} | {m.u_rms:.3g} | {m.effort:.3g} | "
                     f"{100 * m.saturated:.1f} % | {_fmt(m.settling)} |")
    return lines


def claims_table(f: Findings) -> list[str]:
    lines = ["| run | strategy | the paper reports | window | we measure | verdict |",
             "|---|---|---|---|---|---|"]
    for v in f.verdicts:
        c = v.claim
        who = "both" if c.kind != "band" else LABELS[c.strategy]
        lines.append(f"| {c.experiment} | {who} | {c.text} | {paper.WINDOWS[c.window][0]} | "
                     f"{v.measured} | **{v.verdict}** |")
    return lines


def agreement_table(f: Findings) -> list[str]:
    lines = ["| check | run | strategy | samples | max state difference | max abs(Δu) / peak "
             "abs(u) | tolerance | pass |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {a.what} | {a.experiment} | {LABELS[a.strategy]} | {a.samples} | "
              f"{a.max_state_diff:.2e} | {a.max_u_rel_diff:.2e} | {a.tolerance:g} | "
              f"{'yes' if a.ok else '**no**'} |" for a in f.agreements]
    return lines


def convergence_table(f: Findings) -> list[str]:
    lines = ["| run | strategy | dt (s) | max abs(x1(dt) − x1(dt/4 of the default)) (rad) | "
             "observed order |", "|---|---|---|---|---|"]
    for c in f.convergence:
        for i, (dt, err) in enumerate(zip(c.dts, c.errors, strict=True)):
            order = f"{c.orders[i]:.2f}" if i < len(c.orders) else ""
            lines.append(f"| {c.experiment} | {LABELS[c.strategy]} | {dt:g} | {err:.2e} | "
                         f"{order} |")
    lines.append("")
    for c in f.convergence:
        lines.append(f"- {c.experiment}: estimated error of the default dt {c.default_error:.2e} "
                     f"rad = {100 * c.default_error / c.band:.2f} % of the narrowest band to "
                     f"resolve, {c.band:.3g} rad (allowed {100 * CONVERGENCE_SHARE:g} %): "
                     f"{'justified' if c.ok else '**not justified**'}.")
    return lines


def markdown(f: Findings) -> str:
    counts = {v: sum(x.verdict == v for x in f.verdicts)
              for v in ("reproduced", "direction only", "not reproduced")}
    out = [
        "# Validation report", "",
        f"Model `{f.model}` (sha256 `{f.digest}`), dt = {f.dt:g} s, torque limit "
        f"±{f.u_max:g} N m (the plant receives the clipped torque).  Every run goes through "
        "the compiled generated C, from rest (x = 0, ξ = 0, D̂ = 0, ᾱ_i(0) = α_i(0)).", "",
        f"Paper claims: {counts['reproduced']} reproduced, {counts['direction only']} in "
        f"direction only, {counts['not reproduced']} not reproduced at these gains.", "",
        "## Metrics", "", *metrics_table(f), "",
        "e1 is the load-angle error as the paper plots it: for the HIL runs the load angle "
        "the controller sees (motor angle / N0).", "",
        "## Against the paper", "", paper.__doc__.strip().split("\n\n", 1)[1], "",
        *claims_table(f), "",
        "## Reference trajectories independent of the generated code", "",
        *agreement_table(f), "",
        "### Step convergence", "", *convergence_table(f), "",
    ]
    out += f.extra
    out += ["## Figures", ""]
    for exp in EXPERIMENTS:
        if exp.name in f.figures:
            out += [f"### {exp.title}", "", f"![{exp.name}]({f.figures[exp.name]})", ""]
    out += ["## Rerun recordings", "",
            f"Each holds both strategies at every {f.stride}-th simulated sample "
            f"({f.dt * f.stride * 1e3:g} ms), with a blueprint of the panels above.", ""]
    out += [f"- `rerun out/{name}`" for name in f.recordings.values()]
    return "\n".join(out) + "\n"
