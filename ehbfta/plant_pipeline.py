"""The main job for a model other than the paper's gear train: derive -> audit -> codegen ->
compile -> run its experiments -> check the C against the derivation -> record -> report.

What exists only for the paper's plant (its claims, its printed proof and the studies of
them) does not run here; the report says so by name.  Everything else follows the model
file: its order, its names, its experiments, and under an input limit the physical
benchmark and the causal bound of each experiment (:mod:`ehbfta.validate.optimal`,
computed in worker processes and cached, as the gear train's).
"""

from __future__ import annotations

import json
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

from ehbfta.base import processes
from ehbfta.base.cache import Cache
from ehbfta.base.files import StagedFolder
from ehbfta.base.names import (
    AFTER_TRANSIENT,
    FINITE_TIME,
    benchmark_key,
    build_folder,
    cache_folder,
    causal_key,
)
from ehbfta.base.progress import Say, quiet
from ehbfta.codegen import observability
from ehbfta.codegen.binding import Library
from ehbfta.codegen.library import build, structure_key
from ehbfta.derivation.derive import Derivation, derive
from ehbfta.derivation.model import Model
from ehbfta.derivation.numeric import Trajectory
from ehbfta.derivation.spec import to_json
from ehbfta.options import Checked, Options
from ehbfta.validate import optimal, sensing
from ehbfta.validate.experiments import experiments_of
from ehbfta.validate.output.figures import figure, panels_of
from ehbfta.validate.output.recording import plant_panels, write_recording
from ehbfta.validate.reference import Agreement, derivation_reference
from ehbfta.validate.report import Findings, PresetFindings, recording_info
from ehbfta.validate.runner import Result, run_each, strategies

from .jobs import Jobs, LibraryRef, benchmark_job, causal_job, labels, library_refs

NOT_RUN = ("the paper's simulation claims (they are the paper's plant's)",
           "the audit of the paper's printed equations (20)-(64) (the paper's plant's)",
           "the robustness and step studies of the paper's claims")
"""What the gear train's pipeline runs that this one does not, for the report."""
NOT_RUN_HEADER = "### Not run for this plant"

REFERENCE_SAMPLES = 10000
"""The C's first samples of each strategy recomputed by the derivation's Python reference
(at most :data:`~ehbfta.validate.reference.REFERENCE_HORIZON` s): its loop runs in Python,
a model's step may be 1e-5 s."""


def plant_pipeline(options: Options, checked: list[Checked], say: Say = quiet) -> Findings:
    """``ehbfta pipeline`` (and ``validate``) for models that are not the gear train."""
    findings = Findings(stride=options.stride)
    lines = ["# Validation report", "",
             "Models whose plant is not the paper's gear train: each is derived from its "
             "model file's equations, audited at its gains, generated, compiled and run on "
             "its own experiments.", ""]
    models = [c.model for c in checked]
    refs = library_refs(models, {c.model.digest(): c.spec for c in checked}, options.build)
    with StagedFolder(options.out, replace=True, command="pipeline" if options.audit else
                      "validate", supersedes=("pipeline", "validate")) as staging, \
            processes.pool(options.jobs) if options.jobs > 0 else nullcontext() as pool:
        jobs = Jobs(Cache(cache_folder(options.build)), pool)
        bounds = {c.model.digest(): submit_bounds(jobs, c.model, refs[c.model.digest()])
                  for c in checked}  # the optimal-control problems first: the longest
        names = labels(models)  # models sharing a stem stay apart
        for c in checked:
            start = time.perf_counter()
            lib = build(c.spec, build_folder(options.build, structure_key(c.spec)).path)
            say(f"codegen + compile: {lib.path} in {time.perf_counter() - start:.1f} s")
            found, section = _validate(c, names[c.model.digest()], lib, staging, options, say)
            at = section.lines.index(NOT_RUN_HEADER) - 1  # before what does not run
            section.lines[at:at] = _bounds_lines(c, lib, jobs, bounds[c.model.digest()], found)
            findings.presets.append(found)
            findings.agreements += section.agreements
            lines += section.lines
        (staging / "report.md").write_text("\n".join(lines) + "\n")
    findings.report = options.out / "report.md"
    return findings


@dataclass
class _Section:
    """One model's part of the report, and its checks of the C."""

    lines: list[str] = field(default_factory=list)
    agreements: list[Agreement] = field(default_factory=list)


def _validate(c: Checked, name: str, lib: Library, staging: Path, options: Options,
              say: Say) -> tuple[PresetFindings, _Section]:
    """One model under ``name`` (its folder and its part of the report)."""
    model, spec = c.model, c.spec
    folder = staging / name
    folder.mkdir(parents=True, exist_ok=True)
    found = PresetFindings(name=name, source=model.source, digest=spec.model_digest,
                           u_max=model.plant.u_max, provenance=model.provenance)
    section = _Section()
    out = section.lines
    deriv = derive(model)
    (staging / f"{name}_derivation.json").write_text(json.dumps(to_json(spec), indent=1) + "\n")
    out += [f"## {name}", "", f"Model file `{model.source}` (sha256 `{spec.model_digest}`), "
            f"{found.limit}.", ""]
    out += _plant_lines(deriv, name)
    out += ["### Tracking", "", f"| experiment | strategy | max abs(e1) {AFTER_TRANSIENT} | "
            "RMS e1 | max abs(u) |", "|---|---|---|---|---|"]
    first_run = None
    for exp in experiments_of(model, gear_train=False):
        runs = run_each(lib, spec, exp, strategies(model, spec))
        for s, r in runs.items():
            if r is None:
                out.append(f"| {exp.name} | {s} | diverged | | |")
                continue
            m = r.metrics
            found.metrics[(exp.name, s)] = m
            out.append(f"| {exp.name} | {s} | {m.max_after:.4g} | {m.e1_rms:.4g} | "
                       f"{m.u_peak:.4g} |")
        finite = {s: r for s, r in runs.items() if r is not None}
        if not finite:
            continue
        if first_run is None and FINITE_TIME in finite:
            first_run = finite[FINITE_TIME]
            section.agreements += [derivation_reference(spec, r, samples=REFERENCE_SAMPLES)
                                   for r in finite.values()]
        write_recording(folder / f"{exp.name}.rrd", finite, None, None,
                        recording_info(exp.title, model, spec), options.stride,
                        panels=plant_panels(spec))
        found.recordings[exp.name] = f"{name}/{exp.name}.rrd"
        png = f"{exp.name}.png"
        figure(finite, None, folder / png, panels=panels_of(spec))
        found.figures[exp.name] = f"{name}/{png}"
        say(f"{name} {exp.name}: simulated, recorded and plotted")
    out += ["", "### The generated C against the derivation", "",
            "| run | max state difference | tolerance | agrees |", "|---|---|---|---|"]
    out += [f"| {a.experiment} {a.strategy} ({a.samples} samples) | {a.max_state_diff:.3g} | "
            f"{a.tolerance:.3g} | {'yes' if a.ok else 'NO'} |" for a in section.agreements]
    found.output_feedback = sensing.section(lib, spec, model,
                                            list(experiments_of(model, gear_train=False)),
                                            strategies(model, spec))
    if found.output_feedback:
        out += ["", "### Output feedback", "", *found.output_feedback]
    out += ["", "### Recordings and figures", ""]
    out += [f"- {e}: `{found.recordings[e]}`, `{found.figures[e]}`" for e in found.recordings]
    if options.audit:
        out += ["", "### Proof audit at this model's gains", ""]
        out += _audit(deriv, first_run, staging / f"{name}_audit.json")
    out += ["", NOT_RUN_HEADER, "", *(f"- {what}" for what in NOT_RUN), ""]
    return found, section


def submit_bounds(jobs: Jobs, model: Model, library: LibraryRef) -> dict[str, tuple]:
    """The benchmark ("NAME") and causal bound ("NAME causal") of every experiment with a
    bound after the transient (not steps), at the model's input limit: job handles."""
    if not model.plant.limited:
        return {}
    limit, digest = model.plant.u_max, model.plant_digest()
    handles = {}
    for e in experiments_of(model, gear_train=False):
        if optimal.window_of(e) is None:
            continue
        handles[e.name] = jobs.submit(*benchmark_key(digest, e.key, limit), benchmark_job,
                                      model.source, library, e.name, limit)
        if e.continued is not None:
            handles[f"{e.name} causal"] = jobs.submit(*causal_key(digest, e.key, limit),
                                                      causal_job, model.source, library,
                                                      e.name, limit)
    return handles


def _bounds_lines(c: Checked, lib: Library, jobs: Jobs, handles: dict[str, tuple],
                  found: PresetFindings) -> list[str]:
    """The report's section on the physical benchmark and the causal bound (``found``: the
    strategies' own runs)."""
    model, spec = c.model, c.spec
    out = ["", "### Physical benchmark and causal bound", ""]
    if not model.plant.limited:
        return [*out, "The model has no input limit: the benchmark is the best tracking "
                "within one (give `[input] limit` for it)."]
    names = strategies(model, spec)
    out += [f"At the input limit ±{model.plant.u_max:g}: max abs(e1) {AFTER_TRANSIENT} of the "
            "best torque history with full preview, replayed on the true plant "
            "(`validate/optimal.py`), of the causal bound (the same for the experiment and "
            "its continuation past the first corner at once, equal until they differ), and "
            "of each strategy, on the experiment / on its continuation.  Steps are not "
            "benchmarked (each step forces abs(e1) = its height).", "",
            "| experiment | benchmark | causal bound | " + " | ".join(names) + " |",
            "|---|---|---|" + "---|" * len(names)]
    missed = []
    for e in experiments_of(model, gear_train=False):
        if e.name not in handles:
            continue
        bench = optimal.Benchmark.from_json(jobs.result(handles[e.name]))
        causal = (optimal.CausalBound.from_json(jobs.result(handles[f"{e.name} causal"]))
                  if f"{e.name} causal" in handles else None)
        missed += [f"{e.name}'s {what} (replayed {r.max_e1:.3g}, optimiser "
                   f"{r.optimiser_max_e1:.3g})" for what, r in (("benchmark", bench),
                                                                ("causal bound", causal))
                   if r is not None and not optimal.replays_as_predicted(r)]
        cells = []
        for s in names:
            own = found.metrics.get((e.name, s))
            mine = "diverged" if own is None else f"{own.max_after:.3g}"
            if causal is not None:
                mine += f" / {optimal.on_continuation(lib, spec, e, s):.3g}"
            cells.append(mine)
        out.append(f"| {e.name} | {_bound_cell(bench)} | "
                   f"{'—' if causal is None else _bound_cell(causal)} | "
                   + " | ".join(cells) + " |")
    if missed:
        out += ["", f"{MISSED} The replay on the true plant lies more than "
                f"{optimal.REPLAY_SHARE:.0%} from the optimiser's own value: "
                + "; ".join(missed) + ".  The optimiser's plant has its kinks rounded "
                "(a Coulomb sign as wide as its 5 ms RK4 substeps need), and there it is "
                "another plant: these are no bounds for this one, and a controller may "
                "beat them."]
    return out


MISSED = "†"
"""Marks a benchmark or causal bound whose replay missed the optimiser's value."""


def _bound_cell(result: optimal.Benchmark | optimal.CausalBound) -> str:
    return f"{result.max_e1:.3g}" + ("" if optimal.replays_as_predicted(result) else MISSED)


def _plant_lines(deriv: Derivation, name: str) -> list[str]:
    """The plant in the strict-feedback form the design uses, as derived (eqs. 6-8's
    counterparts for this model), and the derivation file."""
    p = deriv.plant
    out = ["### The plant as derived", "",
           "ẋ_i = f_i + g_i x_{i+1} + Δ_i (x_{n+1} = u), |Δ_i| ≤ D_m; the coefficients "
           "are named as eq. (6) names a1..a3, b1..b4:", "",
           "| state | f_i | g_i | Δ_i | bound D_m |", "|---|---|---|---|---|"]
    for i, x in enumerate(p.x, start=1):
        out.append(f"| {x} | `{p.system.f[i - 1]}` | `{p.system.g[i - 1]}` | "
                   f"`{p.disturbances.get(i, 0)}` | `{p.bounds.get(i, 0)}` |")
    out += ["", "Coefficients: " + (", ".join(f"`{k} = {v}`" for k, v in p.coefficients.items())
                                    or "none") + ".",
            f"The g_i are proved nonzero over the declared parameter ranges (interval "
            f"arithmetic); the derivation is in `{name}_derivation.json`.", "",
            "Which sensors see the plant: " + observability.NOTE, "",
            *observability.lines(observability.observability(p, deriv.model.plant_values())),
            ""]
    return out


def _audit(deriv: Derivation, result: Result | None, path: Path) -> list[str]:
    from ehbfta.derivation.audit.general import audit_model

    if result is None:
        return ["No finite-time run stayed finite: the audit's filter errors cannot be "
                "measured, and the gains are not covered."]
    run = Trajectory(result.t, result.x, result.c, result.u, result.alpha)
    audit = audit_model(deriv, run, result.y_r)
    path.write_text(audit.json_text())
    return [*audit.markdown(result.experiment.name), "", f"(audit data: `{path.name}`)"]


