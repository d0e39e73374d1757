"""The main job: derive -> audit -> codegen -> compile -> validate every preset -> report.

By default two presets are validated side by side: the paper's conditions
(``paper``: no torque limit) and a real actuator (``actuator``: the same plant
with a motor's torque limit); ``--model`` replaces them by the files given.

Everything is written into a staging folder and moved into place at the end,
so a failure (bad input, a run that blows up) leaves ``out/`` as it was.  The
expensive results that are pure functions of the model and the code — the
audit, the derivation report, the physical benchmarks, the reference
recomputations, the robustness study, the step-convergence study, the claims
at finer steps, the python-control peer — come from the cache under the build
folder (:mod:`ehbfta.base.cache`), else are computed in worker processes, submitted
before anything is compiled (the first to need a library compiles it, the
others load it), while the main process simulates, records and plots; when it
would wait, it computes the jobs no worker has started yet (:class:`Jobs`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from ehbfta.base import processes
from ehbfta.base.cache import Cache
from ehbfta.base.errors import UserError
from ehbfta.base.files import StagedFolder
from ehbfta.base.names import (
    FINITE_TIME,
    SATURATED,
    STAR,
    benchmark_key,
    build_folder,
    cache_folder,
    causal_key,
    floor_key,
)
from ehbfta.base.progress import Say, counter, quiet
from ehbfta.codegen.binding import Library
from ehbfta.codegen.library import build, structure_key
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec
from ehbfta.options import Checked, Options
from ehbfta.validate import montecarlo, optimal, paper, planning, sensing, torque_limits
from ehbfta.validate.experiments import ALTERNATIVES, EXPERIMENTS
from ehbfta.validate.output.figures import figure
from ehbfta.validate.output.recording import write_recording
from ehbfta.validate.reference import Agreement, Convergence
from ehbfta.validate.report import Findings, PresetFindings, markdown, recording_info
from ehbfta.validate.robustness import Robustness
from ehbfta.validate.runner import run_each, strategies

from .jobs import (
    Jobs,
    audit_job,
    benchmark_job,
    causal_job,
    checks_job,
    claims_job,
    convergence_job,
    derivation_job,
    distinct,
    floor_job,
    labels,
    library_refs,
    reference_job,
    robustness_job,
)

REFERENCE_RUNS = (("exp1", FINITE_TIME), ("exp1", STAR), ("exp2", FINITE_TIME),
                  ("exp1", SATURATED))
"""(experiment, strategy) recomputed from the derivation, on the first preset where the
strategy runs under a limit it would hit (saturated) or on the first preset (others)."""
CONVERGENCE_RUNS = ("exp1", "exp2")  # a smooth reference and the one with the sharpest corners
ROBUSTNESS = (("exp1", SATURATED), ("exp2", SATURATED))


@dataclass
class PresetJobs:
    """Handles (see :meth:`Jobs.submit`) of one preset's pooled results."""

    bench: dict[str, tuple] = field(default_factory=dict)  # experiment -> benchmark
    causal: dict[str, tuple] = field(default_factory=dict)  # experiment -> causal bound
    floor: dict[str, tuple] = field(default_factory=dict)  # ramp -> time-invariant floor
    robust: list[tuple] = field(default_factory=list)
    steps: dict[float, tuple] = field(default_factory=dict)  # dt factor -> verdicts


def validate_preset(model: Model, spec: Spec, lib: Library, jobs: Jobs, pending: PresetJobs,
                    folder: Path, name: str, options: Options, say: Say) -> PresetFindings:
    """Every experiment with every strategy of one model: metrics, verdicts, files.

    Parameters
    ----------
    model, spec : Model, Spec
        The model and its spec.
    lib : Library
        The compiled library of the spec's structure.
    jobs : Jobs
        The pooled, cached studies; ``pending`` holds this model's handles into it.
    pending : PresetJobs
        This model's benchmarks, causal bounds, robustness and step studies.
    folder : Path
        Where the model's recordings and figures go (in the staging folder).
    name : str
        The model's name in the run (:func:`~ehbfta.jobs.labels`): its report column, and
        its folder's name in the output (``folder`` in the staging folder).
    options : Options
        The run's options (the recording stride).
    say : Say
        Progress lines.

    Returns
    -------
    PresetFindings
        What the report says of this model.
    """
    values = spec.values
    gap = (-values.get("alpha_l", 0.0), values.get("alpha", values.get("alpha_r")))
    found = PresetFindings(name=name, source=model.source, digest=spec.model_digest,
                           u_max=model.plant.u_max, provenance=model.provenance)
    folder.mkdir(parents=True, exist_ok=True)
    step = counter(say, name, len(EXPERIMENTS))
    for exp in EXPERIMENTS:
        start = time.perf_counter()
        runs = run_each(lib, spec, exp, strategies(model, spec))
        for s, r in runs.items():
            if r is not None:
                found.metrics[(exp.name, s)] = r.metrics
        found.verdicts += [paper.judge(c, runs) for c in paper.SIMULATION_CLAIMS
                           if c.experiment == exp.name]
        best = None
        if exp.name in pending.bench:
            best = optimal.Benchmark.from_json(jobs.result(pending.bench[exp.name]))
            found.benchmarks[exp.name] = best
        if exp.name in pending.causal:
            found.causal[exp.name] = optimal.CausalBound.from_json(
                jobs.result(pending.causal[exp.name]))
            for s in strategies(model, spec):
                found.continued[(exp.name, s)] = optimal.on_continuation(lib, spec, exp, s)
            if spec.planned is not None:
                found.planned_note = planning.unsteppable(spec) or ""
                if not found.planned_note:
                    found.planned[exp.name] = planning.score(lib, spec, exp)
        if exp.name in pending.floor:
            found.floors[exp.name] = optimal.Floor.from_json(jobs.result(pending.floor[exp.name]))
        finite = {s: r for s, r in runs.items() if r is not None}
        trace = optimal.trace(lib, spec, exp, best) if best else None
        rrd = f"{name}/{exp.name}.rrd"
        write_recording(folder / f"{exp.name}.rrd", finite, values["N0"], gap,
                        recording_info(exp.title, model, spec), options.stride, benchmark=trace)
        found.recordings[exp.name] = rrd
        png = f"fig{exp.figure}_{exp.name}.png"
        figure(finite, values["N0"], folder / png, benchmark=trace)
        found.figures[exp.name] = f"{name}/{png}"
        say(f"{name} {exp.name}: simulated, recorded and plotted in "
            f"{time.perf_counter() - start:.1f} s")
        step()
    found.robustness = [Robustness(**jobs.result(h)) for h in pending.robust]
    found.output_feedback = sensing.section(lib, spec, model, list(EXPERIMENTS),
                                            strategies(model, spec))
    found.step_verdicts = {f: jobs.result(h) for f, h in pending.steps.items()}
    return found


SATURATED_WARNING = 0.5
"""A run at its torque limit more than this share of the time earns a warning line."""


def submit_all(jobs: Jobs, models: list[Model], specs: dict[str, Spec], options: Options
               ) -> tuple[dict[str, PresetJobs], dict[str, list[tuple]]]:
    """Every pooled result of the run, the longest first (the pool runs them in order; the
    optimal-control problems first: they need the compiled C only at the end):
    per preset (by model digest, as ``specs`` is), and the primary model's ("audit",
    "derivation", "checks", "convergence", "references")."""
    primary, lib = models[0], library_refs(models, specs, options.build)
    first: dict[str, list[tuple]] = {k: [] for k in ("audit", "derivation", "checks",
                                                      "convergence", "references")}
    per = {m.digest(): PresetJobs() for m in models}
    for k, e in enumerate(EXPERIMENTS):  # the first experiment's problems before the audit
        for m in (m for m in models if m.plant.limited):
            limit = (m.plant_digest(), m.plant.u_max)
            per[m.digest()].bench[e.name] = jobs.submit(
                *benchmark_key(limit[0], e.name, limit[1]), benchmark_job, m.source,
                lib[m.digest()], e.name, m.plant.u_max)
            if e.name in ALTERNATIVES:
                per[m.digest()].causal[e.name] = jobs.submit(
                    *causal_key(limit[0], e.name, limit[1]), causal_job, m.source,
                    lib[m.digest()], e.name, m.plant.u_max)
            if optimal.is_ramp(e):
                per[m.digest()].floor[e.name] = jobs.submit(
                    *floor_key(limit[0], e.name, limit[1]), floor_job, m.source,
                    lib[m.digest()], e.name, m.plant.u_max)
        if k == 0 and options.audit:
            first["audit"].append(jobs.submit("audit", (primary.digest(), primary.source),
                                              audit_job, primary.source, str(options.build)))
    for m in models:
        d = m.digest()
        per[d].robust = [jobs.submit("robustness", (d, e, s), robustness_job, m.source, lib[d],
                                     e, s)
                         for e, s in ROBUSTNESS if s in strategies(m, specs[d])]
        per[d].steps = {f: jobs.submit("claims-at", (d, f), claims_job, m.source, lib[d], f)
                        for f in paper.STEP_FACTORS}
    if options.audit:
        first["derivation"].append(jobs.submit("derivation", (primary.digest(), primary.source),
                                               derivation_job, primary.source))
    for e, s in REFERENCE_RUNS:
        m = next((m for m in models if s in strategies(m, specs[m.digest()])), None)
        if m is not None:
            first["references"].append(jobs.submit("reference", (m.digest(), e, s),
                                                   reference_job, m.source, lib[m.digest()], e, s))
    for e in CONVERGENCE_RUNS:
        first["checks"].append(jobs.submit("checks", (primary.digest(), e), checks_job,
                                           primary.source, lib[primary.digest()], e))
        first["convergence"].append(jobs.submit("convergence", (primary.digest(), e),
                                                convergence_job, primary.source,
                                                lib[primary.digest()], e))
    return per, first


def pipeline(options: Options, checked: list[Checked], say: Say = quiet) -> Findings:
    """``ehbfta pipeline`` (and ``validate``) of the checked models of ``options``
    (:func:`ehbfta.options.checked`): its files are moved into ``options.out`` at the end,
    replacing only files an earlier run of it wrote (:mod:`ehbfta.base.files`)."""
    processes.keep_freed_memory()
    checked = distinct(checked, say)  # a model is its content: the same one is run once
    other = [c for c in checked if not c.spec.plant.gear_train]
    if other:
        if len(other) < len(checked):
            raise UserError(f"--model {other[0].model.source}: its plant is not the paper's "
                            "gear train, which the other models are; allowed: run them "
                            "apart (the two kinds share no report)")
        from .plant_pipeline import plant_pipeline
        return plant_pipeline(options, checked, say)
    models = [c.model for c in checked]
    specs = {c.model.digest(): c.spec for c in checked}
    names = labels(models)
    for m in models:
        if names[m.digest()] != m.name:
            say(f"{m.source}: another model is named {m.name} too; this one's results go "
                f"under {names[m.digest()]}")
    cache = Cache(cache_folder(options.build))
    with StagedFolder(options.out, replace=True, command="pipeline" if options.audit else
                      "validate", supersedes=("pipeline", "validate")) as staging:
        findings = Findings(limits=torque_limits.load_results(), sweep=montecarlo.load_results(),
                            stride=options.stride)
        pool = processes.pool(options.jobs) if options.jobs > 0 else None
        try:
            jobs = Jobs(cache, pool)
            per, first = submit_all(jobs, models, specs, options)
            libs: dict[str, Library] = {}
            for m in models:
                key = structure_key(specs[m.digest()])
                if key not in libs:
                    start = time.perf_counter()
                    libs[key] = build(specs[m.digest()], build_folder(options.build, key).path)
                    say(f"codegen + compile: {libs[key].path} in "
                        f"{time.perf_counter() - start:.1f} s")
            for m in models:
                d = m.digest()
                findings.presets.append(validate_preset(
                    m, specs[d], libs[structure_key(specs[d])], jobs, per[d],
                    staging / names[d], names[d], options, say))
            for h in first["derivation"]:
                for name, text in jobs.result(h).items():
                    (staging / name).write_text(text)
                say("derive: derivation.md, derivation.json")
            for h in first["audit"]:
                done = jobs.result(h)
                for name, text in done["files"].items():
                    (staging / name).write_text(text)
                findings.extra += ["## Proof audit", "", *done["section"], ""]
                say("audit: audit.md, audit.json, errata.md")
            findings.agreements += [Agreement(**a) for h in first["checks"]
                                    for a in jobs.result(h)]
            findings.convergence += [Convergence(**jobs.result(h)) for h in first["convergence"]]
            findings.agreements += [Agreement(**jobs.result(h)) for h in first["references"]]
            say("references, benchmarks and robustness done")
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
        (staging / "report.md").write_text(markdown(findings))
    for p in findings.presets:
        for (e, s), m in p.metrics.items():
            if m.saturated > SATURATED_WARNING:
                say(f"warning: {p.name} {e} ({s}) is at its torque limit "
                    f"{100 * m.saturated:.0f} % of the time")
    findings.report = options.out / "report.md"
    return findings
