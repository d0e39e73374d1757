"""``report.md``: the paper's claims under every preset, the physical benchmark, metrics,
robustness, reference checks, figures and recordings."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from ehbfta.base.names import AFTER_TRANSIENT, PAPER_STRATEGIES, TRANSIENT_S
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec

from . import optimal, paper
from .experiments import EXPERIMENTS
from .metrics import SETTLE_SHARE, Metrics
from .output.recording import LABELS
from .paper import Verdict
from .planning import PlannedScore
from .reference import CONVERGENCE_SHARE, Agreement, Convergence
from .robustness import MISMATCH, MISMATCHED, Robustness
from .torque_limits import smallest_limit

CLAIMS_INTRO = """\
Rules, stated once and applied to every claim:

* **Band** (an error range the paper reports for one strategy): reproduced when
  the largest |error| we measure over the same window is within a factor of 2
  of the paper's (the paper's gains are unknown, so only the order of
  magnitude can be expected to carry over).
* **Reduction** (the finite-time strategy's error range is "X smaller" than the
  "*" strategy's): with R = 1 − width_ft / width_star measured over the same
  window, reproduced when R ≥ X − 0.10; "direction only" when 0 < R < X − 0.10;
  not reproduced when R ≤ 0.
* **Faster** (Exp. 3, qualitative): reproduced when the finite-time settling
  time is shorter than the "*" one.
* A run that blew up or lost the reference (|e1| beyond twice the reference's
  range) reproduces nothing: its claims are "not reproduced (run diverged)".
* The HIL claims (Section 5) were measured on the paper's rig (master
  cylinder, push rod), which the Table 1 model does not describe: they are
  listed as "hardware, not checkable in simulation" and kept out of the count.

Each claim is judged on its primary window; the windows the paper's words
also allow are reported beside it (see :data:`WINDOWS`), since the verdict
can depend on them."""
"""How the paper's claims are judged: the text above the claims table of report.md."""

BENCHMARK_INTRO = """\
This is the best open-loop trajectory found, with full preview: a local optimum
of a non-convex problem, not a proven lower bound on what any controller can
reach.  It shows how far a feedback controller, which sees no preview, is from
what the plant and the torque limit allow."""
"""What the physical benchmark is and is not: the text above its table in report.md."""


@dataclass
class PresetFindings:
    """What one model's validation measured."""

    name: str
    source: str
    digest: str
    u_max: float
    provenance: dict
    metrics: dict[tuple[str, str], Metrics] = field(default_factory=dict)
    verdicts: list[Verdict] = field(default_factory=list)
    benchmarks: dict[str, optimal.Benchmark] = field(default_factory=dict)
    causal: dict[str, optimal.CausalBound] = field(default_factory=dict)
    floors: dict[str, optimal.Floor] = field(default_factory=dict)  # ramps only
    # (experiment, strategy) -> max |e1| after 0.5 s on the alternative reference
    continued: dict[tuple[str, str], float] = field(default_factory=dict)
    planned: dict[str, PlannedScore] = field(default_factory=dict)  # where there is a bound
    planned_note: str = ""  # why the planned strategy was not run (its period, the gains)
    robustness: list[Robustness] = field(default_factory=list)
    output_feedback: list[str] = field(default_factory=list)  # validate/sensing.py's lines
    # dt factor -> claim key -> verdict, the claims judged again at a finer step
    step_verdicts: dict[float, dict[str, str]] = field(default_factory=dict)
    figures: dict[str, str] = field(default_factory=dict)  # experiment -> file name
    recordings: dict[str, str] = field(default_factory=dict)

    @property
    def limit(self) -> str:
        return f"±{self.u_max:g} N m" if math.isfinite(self.u_max) else "no torque limit"

    def peak_u(self, strategies: tuple[str, ...] = PAPER_STRATEGIES) -> float:
        return max((m.u_peak for (_, s), m in self.metrics.items() if s in strategies),
                   default=math.nan)


@dataclass
class Findings:
    """Everything the validation measured."""

    limits: dict | None = None  # the checked-in torque-limit sweep
    sweep: dict | None = None  # the checked-in `ehbfta sweep` summary
    stride: int = 1
    presets: list[PresetFindings] = field(default_factory=list)
    agreements: list[Agreement] = field(default_factory=list)
    convergence: list[Convergence] = field(default_factory=list)
    extra: list[str] = field(default_factory=list)  # sections other stages add
    report: Path | None = None  # where report.md was written

    @property
    def checks_pass(self) -> bool:
        """The generated code agrees with every independent computation (the float32 and
        the step studies are findings about a model, not checks of the code)."""
        return all(a.ok for a in self.agreements if not a.finding)


def _fmt(v: float) -> str:
    return "∞" if math.isinf(v) else f"{v:.3g}"


def _sweep_of(f: Findings, p: PresetFindings) -> dict | None:
    """The sweep rows of a preset, if the checked-in sweep is for this very model."""
    for m in (f.limits or {}).get("models", []):
        if m["model"] == p.name and m["digest"] == p.digest:
            return m
    return None


def claims_table(f: Findings) -> list[str]:
    head = "| claim | the paper reports | window | " + " | ".join(
        f"{p.name} ({p.limit}): we measure | verdict" for p in f.presets)
    head += " | the same at dt/2, dt/4 | smallest limit at which it reproduces |"
    lines = [head, "|---|---|---|" + "---|---|" * len(f.presets) + "---|---|"]
    for claim in paper.CLAIMS:
        cells = [claim.key, claim.text,
                 "—" if claim.hardware else paper.WINDOWS[claim.window][0]]
        for p in f.presets:
            v = next((v for v in p.verdicts if v.claim == claim), None)
            cells += (["—", f"*{paper.HARDWARE}*"] if claim.hardware else
                      [v.measured, f"**{v.verdict}**"] if v else ["—", "—"])
        same = []
        for p in f.presets:
            v = next((v for v in p.verdicts if v.claim == claim), None)
            if v is not None and p.step_verdicts:
                agree = all(s.get(claim.key) == v.verdict for s in p.step_verdicts.values())
                same.append(f"{p.name}: {'yes' if agree else '**no**'}")
        cells.append("; ".join(same) or "—")
        limits = []
        for p in f.presets:
            sweep = _sweep_of(f, p)
            if claim.hardware or sweep is None:
                continue
            found = smallest_limit(sweep, claim.key)
            top = sweep["rows"][-1]["u_max"]
            limits.append(f"{p.name}: {f'{found:g} N m' if found else f'not below {top:g} N m'}")
        cells.append("; ".join(limits) or "—")
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def window_table(f: Findings) -> list[str]:
    lines = ["| preset | claim | window | we measure | verdict |", "|---|---|---|---|---|"]
    for p in f.presets:
        for v in p.verdicts:
            rows = [(v.claim.window, v.measured, v.verdict), *v.by_window]
            lines += [f"| {p.name} | {v.claim.key} | {paper.WINDOWS[w][0]} | {m} | {verdict} |"
                      for w, m, verdict in rows if v.by_window]
    return lines


def benchmark_table(f: Findings) -> list[str]:
    lines = ["| preset | experiment | limit | benchmark max abs(e1), "
             f"{AFTER_TRANSIENT} (optimiser's own) | benchmark RMS e1 | " + " | ".join(
                 f"{LABELS[s]}: max abs(e1) (× benchmark)" for s in _strategies(f)) + " |",
             "|---|---|---|---|---|" + "---|" * len(_strategies(f))]
    for p in f.presets:
        for e, b in p.benchmarks.items():
            cells = [p.name, e, p.limit]
            if b.window is None:
                cells += [f"— (∫e1² only; {b.optimiser_max_e1:.3g} rad peak)", f"{b.rms_e1:.3g}"]
            else:
                cells += [f"{b.max_e1:.3g} ({b.optimiser_max_e1:.3g})", f"{b.rms_e1:.3g}"]
            for s in _strategies(f):
                m = p.metrics.get((e, s))
                if m is None:
                    cells.append("—")
                elif b.window is None:
                    cells.append(f"RMS {m.e1_rms:.3g} ({m.e1_rms / b.rms_e1:.2g}×)")
                else:
                    cells.append(f"{m.max_after:.3g} ({m.max_after / b.max_e1:.2g}×)")
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def causal_table(f: Findings) -> list[str]:
    """Each strategy on both references against the causal bound (the larger error), the
    planned strategy last, sampled at its period."""
    strategies = _strategies(f)
    planned = any(p.planned or p.planned_note for p in f.presets)
    lines = ["| preset | experiment | limit | causal bound: max abs(e1), "
             f"{AFTER_TRANSIENT}, on both references (per reference) | time-invariant "
             "floor (× causal bound) | full-preview benchmark | " + " | ".join(
                 f"{LABELS[s]}: on both (× causal bound)" for s in strategies)
             + (" | planned, sampled with zero-order hold: on both (× causal bound)"
                if planned else "") + " |",
             "|---|---|---|---|---|---|" + "---|" * (len(strategies) + planned)]
    for p in f.presets:
        for e, c in p.causal.items():
            per = ", ".join(f"{k} {v:.3g}" for k, v in c.per_reference.items())
            bench, floor = p.benchmarks.get(e), p.floors.get(e)
            cells = [p.name, e, p.limit, f"{c.max_e1:.3g} ({per})",
                     f"{floor.max_e1:.3g} ({floor.max_e1 / c.max_e1:.2g}×)" if floor else "—",
                     f"{bench.max_e1:.3g}" if bench else "—"]
            for s in strategies:
                m = p.metrics.get((e, s))
                if m is None or (e, s) not in p.continued:
                    cells.append("—")
                    continue
                both = max(m.max_after, p.continued[(e, s)])
                cells.append(f"{both:.3g} ({both / c.max_e1:.2g}×)")
            if planned:
                q = p.planned.get(e)
                cells.append((f"not run: {p.planned_note}" if p.planned_note else "—")
                             if q is None else
                             f"{q.both:.3g} ({q.both / c.max_e1:.3g}×; {e} {q.own:.3g}, "
                             f"continued {q.continued:.3g}; every {1e3 * q.period:g} ms)")
            lines.append("| " + " | ".join(cells) + " |")
    return lines


def sweep_section(f: Findings) -> list[str]:
    """The checked-in sweep's findings, where it was run for one of these presets."""
    s = f.sweep
    if s is None or s.get("digest") not in {p.digest for p in f.presets}:
        return []
    name = next(p.name for p in f.presets if p.digest == s["digest"])
    return ["## Sample period, float32, sensors and mismatch at scale", "",
            f"From the checked-in `ehbfta sweep` of the `{name}` preset "
            f"(`validate/results/sweep.md`: {s['sweep']['runs']} sampled-data runs, the "
            "controller every sample period with zero-order hold, quantised angles and "
            "noisy speeds, ±20 % mismatch):", "", *s["summary"], ""]


def _strategies(f: Findings) -> list[str]:
    seen: list[str] = []
    for p in f.presets:
        for _, s in p.metrics:
            if s not in seen:
                seen.append(s)
    return seen


def robustness_table(f: Findings) -> list[str]:
    lines = ["| preset | experiment | strategy | plants | unstable | worst max abs(e1), "
             f"{AFTER_TRANSIENT} | nominal | worst RMS e1 |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {p.name} | {r.experiment} | {LABELS[r.strategy]} | {r.plants} | "
              f"{r.unstable} | {_fmt(r.worst_max_e1)} | {_fmt(r.nominal_max_e1)} | "
              f"{_fmt(r.worst_rms_e1)} |" for p in f.presets for r in p.robustness]
    return lines


def metrics_table(p: PresetFindings) -> list[str]:
    lines = [f"| run | strategy | e1 band, t ≥ {TRANSIENT_S} s (rad) | peak abs(e1) | RMS e1 | "
             "peak abs(e2) (rad/s) | RMS e2 | peak abs(u) (N m) | RMS u | ∫u² dt | "
             f"time at ±u_max | settling to ±{SETTLE_SHARE:.0%} of the range (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (exp, strategy), m in p.metrics.items():
        lines.append(f"| {exp} | {LABELS[strategy]} | {m.e1_min:+.4f} … {m.e1_max:+.4f} | "
                     f"{m.e1_peak:.4f} | {m.e1_rms:.4f} | {m.e2_peak:.3g} | {m.e2_rms:.3g} | "
                     f"{m.u_peak:.3g} | {m.u_rms:.3g} | {m.effort:.3g} | "
                     f"{100 * m.saturated:.1f} % | {_fmt(m.settling)} |")
    return lines


def agreement_table(f: Findings) -> list[str]:
    lines = ["| check | run | strategy | samples | max state difference | max abs(Δu) / peak "
             "abs(u) | tolerance | pass |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {a.what} | {a.experiment} | {LABELS[a.strategy]} | {a.samples} | "
              f"{a.max_state_diff:.2e} | {a.max_u_rel_diff:.2e} | {a.tolerance:g} | "
              f"{_passed(a)} |" for a in f.agreements]
    return lines


def _passed(a: Agreement) -> str:
    if a.finding:
        return "within" if a.ok else "**beyond** (a finding: float32 changes the result)"
    return "yes" if a.ok else "**no**"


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


def summary(f: Findings) -> list[str]:
    n = len(paper.SIMULATION_CLAIMS)
    lines = []
    for p in f.presets:
        lines.append(f"- **{p.name}** ({p.limit}): {paper.count(p.verdicts)} of {n} simulation "
                     f"claims reproduce; the paper's two strategies command up to "
                     f"{p.peak_u():.3g} N m.")
    for p in f.presets:
        for e, b in p.benchmarks.items():
            if b.window is None:
                continue
            ratios = [f"{LABELS[s]} {m.max_after / b.max_e1:.2g}×" for (ee, s), m in
                      p.metrics.items() if ee == e]
            lines.append(f"- {p.name}, {e}: the best open-loop torque history within "
                         f"{p.limit} reaches max abs(e1) = {b.max_e1:.3g} rad after "
                         f"{TRANSIENT_S} s; "
                         f"the controllers: {', '.join(ratios)} that.")
            c = p.causal.get(e)
            if c is not None:
                both = [f"{LABELS[s]} {max(m.max_after, p.continued[(e, s)]) / c.max_e1:.2g}×"
                        for (ee, s), m in p.metrics.items() if ee == e and (ee, s) in p.continued]
                if e in p.planned:
                    q = p.planned[e]
                    both.append(f"planned (sampled every {1e3 * q.period:g} ms) "
                                f"{q.both / c.max_e1:.3g}×")
                lines.append(f"- {p.name}, {e}, without preview: no controller that sees "
                             f"only y_r(t), ẏ_r(t) can do better than {c.max_e1:.3g} rad on "
                             f"both this reference and its continuation past the first "
                             f"corner; on both, the controllers reach {', '.join(both)} that.")
    return lines


def markdown(f: Findings) -> str:
    out = [
        "# Validation report", "",
        "Every run goes through the compiled generated C, from rest (x = 0, ξ = 0, D̂ = 0, "
        "ᾱ_i(0) = α_i(0)), at each model's dt.  Presets: " + "; ".join(
            f"`{p.name}` ({p.source}, sha256 `{p.digest[:12]}`, {p.limit})"
            for p in f.presets) + ".", "",
        "## Summary", "", *summary(f), "",
        "## The paper's claims under each preset", "", CLAIMS_INTRO,
        "", *claims_table(f), "",
        "The last column comes from the checked-in torque-limit sweep (`ehbfta limits`, "
        "`validate/results/limits.md`), where it was run for this very model.", "",
        "### Sensitivity to the window", "",
        "The windows the paper's words allow, beside the primary one:", "", *window_table(f), "",
        "## The physical benchmark", "", BENCHMARK_INTRO, "",
        *benchmark_table(f), "",
        "### The causal bound", "", optimal.CAUSAL_NOTE, "", optimal.FLOOR_NOTE, "",
        *causal_table(f), "",
        *sweep_section(f),
        "## Robustness to plant mismatch (Remark 3)", "",
        f"True plant's {', '.join(MISMATCHED)} each ×(1 ± {MISMATCH:g}) against the "
        "controller's nominal model: every corner and a seeded sample.", "",
        *robustness_table(f), "",
    ]
    for p in f.presets:
        if p.output_feedback:
            out += [f"## Output feedback: {p.name}", "", *p.output_feedback, ""]
    for p in f.presets:
        prov = "; ".join(f"{k}: {v}" for k, v in p.provenance.items())
        out += [f"## Metrics: {p.name} ({p.limit})", "",
                f"Gains' provenance: {prov or 'as written in the model file'}.", "",
                *metrics_table(p), ""]
    out += ["e1 = x1 − y_r is the load-angle error (the paper's z1).", "",
            "## Reference trajectories independent of the generated code", "",
            *agreement_table(f), "", "### Step convergence", "", *convergence_table(f), ""]
    out += f.extra
    out += ["## Figures", ""]
    for p in f.presets:
        for exp in EXPERIMENTS:
            if exp.name in p.figures:
                out += [f"### {p.name}: {exp.title}", "",
                        f"![{p.name} {exp.name}]({p.figures[exp.name]})", ""]
    out += ["## Rerun recordings", "",
            f"Each holds every strategy of one experiment at every {f.stride}-th simulated "
            "sample, and the benchmark where there is a limit; `ehbfta view` opens one.", ""]
    out += [f"- `{name}`" for p in f.presets for name in p.recordings.values()]
    return "\n".join(out) + "\n"


def recording_info(title: str, model: Model, spec: Spec) -> str:
    """The text a recording of one experiment opens with: the model and its values."""
    gains = ", ".join(f"{k} = {v:g}" for k, v in spec.values.items())
    return f"# {title}\n\nModel `{model.name}` (sha256 `{spec.model_digest}`).\n\n{gains}\n"
