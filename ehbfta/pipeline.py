"""The main job: derive -> audit -> codegen -> compile -> validate -> report.

Everything is written into a staging folder and moved into place at the end,
so a failure (bad input, a run that blows up) leaves ``out/`` as it was.
The reference recomputations, the slowest part, need the compiled library and
run in worker processes while the main process audits, simulates, records
and plots; so the C is generated and compiled right after the derivation.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ehbfta.codegen.binding import Library
from ehbfta.derivation.audit import REFUTED, Audit, run_audit
from ehbfta.derivation.audit.report import report_files as audit_files
from ehbfta.derivation.audit.report import summary as audit_summary
from ehbfta.derivation.derive import Derivation, derive
from ehbfta.derivation.files import StagedFolder
from ehbfta.derivation.model import Model, load_model
from ehbfta.derivation.report import build_report, ehb_complexity, report_files
from ehbfta.derivation.spec import Spec, build_spec, from_json
from ehbfta.derivation.stepsize import check_step
from ehbfta.validate import paper
from ehbfta.validate.experiments import BY_NAME, EXPERIMENTS
from ehbfta.validate.metrics import metrics
from ehbfta.validate.output.figures import figure
from ehbfta.validate.output.recording import write_recording
from ehbfta.validate.reference import (
    Agreement,
    convergence,
    derivation_reference,
    peer,
    plant_integration,
    single_precision,
)
from ehbfta.validate.report import Findings, markdown
from ehbfta.validate.runner import build, run

STRATEGIES = ("finite_time", "star")
CONVERGENCE_RUNS = ("exp1", "exp2")  # a smooth reference and the one with the sharpest corners
PEER_RUNS = ("exp1",)


def _quiet(_message: str) -> None:
    """Library callers get no progress output; the CLI passes its own reporter."""


@dataclass(frozen=True)
class Options:
    model_path: Path | None
    out: Path
    build: Path
    stride: int  # record every stride-th sample
    jobs: int  # worker processes for the reference recomputations


def reference_job(model_path: str | None, library: str, experiment: str,
                  strategy: str) -> Agreement:
    """Worker: rerun one experiment in C and recompute it from the derivation."""
    spec = build_spec(derive(load_model(model_path)))
    result = run(Library(library), spec, BY_NAME[experiment], strategy)
    return derivation_reference(spec, result)


def start_references(pool: ProcessPoolExecutor | None, options: Options,
                     lib: Library) -> list[Future] | None:
    """Submit every run's derivation reference to worker processes (None: no pool)."""
    if pool is None:
        return None
    model = str(options.model_path) if options.model_path else None
    return [pool.submit(reference_job, model, str(lib.path), exp.name, s)
            for exp in EXPERIMENTS for s in STRATEGIES]


def validate(spec: Spec, lib: Library, model: Model, options: Options, staging: Path,
             say: Callable[[str], None] = _quiet,
             references: list[Future] | None = None) -> Findings:
    """Run every experiment with both strategies; fill ``staging`` and return the findings.

    ``references`` are the derivation recomputations already running in workers
    (see :func:`start_references`); without them they are computed here.
    """
    values = spec.values
    gap = (-values.get("alpha_l", 0.0), values.get("alpha", values.get("alpha_r")))
    findings = Findings(model=model.source, digest=spec.model_digest, dt=values["dt"],
                        u_max=values["u_max"], stride=options.stride)
    for exp in EXPERIMENTS:
        start = time.perf_counter()
        runs = {s: run(lib, spec, exp, s) for s in STRATEGIES}
        for s, r in runs.items():
            findings.metrics[(exp.name, s)] = metrics(r)
            if references is None:
                findings.agreements.append(derivation_reference(spec, r))
        findings.verdicts += [paper.judge(c, runs) for c in paper.CLAIMS
                              if c.experiment == exp.name]
        rrd = f"{exp.name}.rrd"
        write_recording(staging / rrd, runs, values["N0"], gap,
                        _info(exp.title, spec), options.stride)
        findings.recordings[exp.name] = rrd
        png = f"fig{exp.figure}_{exp.name}.png"
        figure(runs, values["N0"], staging / png)
        findings.figures[exp.name] = png
        if exp.name in PEER_RUNS:
            findings.agreements += [peer(lib, spec, r) for r in runs.values()]
        if exp.name in CONVERGENCE_RUNS:
            findings.agreements.append(plant_integration(spec, runs["finite_time"]))
            findings.agreements.append(single_precision(lib, spec, runs["finite_time"]))
        say(f"{exp.name}: simulated, recorded and plotted in "
            f"{time.perf_counter() - start:.1f} s")
        del runs
    for name in CONVERGENCE_RUNS:
        findings.convergence.append(convergence(lib, spec, BY_NAME[name],
                                                paper.narrowest_band(name)))
    say("step convergence study done")
    for job in references or []:
        findings.agreements.append(job.result())
    say("reference recomputations done")
    return findings


def _info(title: str, spec: Spec) -> str:
    gains = ", ".join(f"{k} = {v:g}" for k, v in spec.values.items())
    return f"# {title}\n\nModel sha256 `{spec.model_digest}`.\n\n{gains}\n"


def _pool(options: Options) -> ProcessPoolExecutor | None:
    return ProcessPoolExecutor(max_workers=options.jobs) if options.jobs > 0 else None


def validate_command(options: Options, say: Callable[[str], None] = _quiet) -> Path:
    """``ehbfta validate``: codegen, compile and validate the model; write the report."""
    model = load_model(options.model_path)
    spec = build_spec(derive(model))
    check_step(spec)
    with StagedFolder(options.out) as staging:
        lib = build(spec, options.build)
        say(f"generated and compiled {lib.path}")
        pool = _pool(options)
        try:
            references = start_references(pool, options, lib)
            findings = validate(spec, lib, model, options, staging, say, references)
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
        (staging / "report.md").write_text(markdown(findings))
    return options.out / "report.md"


def audit_along_ramp(deriv: Derivation, dt: float) -> Audit:
    """The proof audit, with its trajectory checks along Exp. 1 (the ramp) at step dt."""
    exp = BY_NAME["exp1"]
    t, _, _ = exp.samples(dt)
    return run_audit(deriv, (t, *exp.reference(t)))


def audit_stage(deriv: Derivation, dt: float, staging: Path) -> list[str]:
    """Audit the proof; write audit.md/.json into ``staging``; return the report's section."""
    audit = audit_along_ramp(deriv, dt)
    for name, text in audit_files(audit, deriv.model.source).items():
        (staging / name).write_text(text)
    refuted = [f"{i.eq}" for i in audit.items if i.verdict == REFUTED]
    return ["## Proof audit", "", f"{audit_summary(audit)} (see `audit.md`).  Refuted: "
            f"{'; '.join(refuted) or 'nothing'}.", ""]


def pipeline(options: Options, say: Callable[[str], None] = _quiet) -> Path:
    """``ehbfta pipeline``: every stage, outputs replacing ``options.out`` at the end."""
    model = load_model(options.model_path)
    with StagedFolder(options.out, replace=True) as staging:
        start = time.perf_counter()
        deriv = derive(model)
        for name, text in report_files(build_report(deriv, ehb_complexity(deriv, 1.0))).items():
            (staging / name).write_text(text)
        say(f"derive: derivation.md, derivation.json in {time.perf_counter() - start:.1f} s")
        spec = from_json(json.loads((staging / "derivation.json").read_text())["spec"])
        check_step(spec)
        start = time.perf_counter()
        lib = build(spec, options.build)
        say(f"codegen + compile: {lib.path} in {time.perf_counter() - start:.1f} s")
        pool = _pool(options)
        try:
            references = start_references(pool, options, lib)  # run while we audit
            start = time.perf_counter()
            extra = audit_stage(deriv, spec.values["dt"], staging)
            say(f"audit: audit.md, audit.json in {time.perf_counter() - start:.1f} s")
            findings = validate(spec, lib, model, options, staging, say, references)
        finally:
            if pool is not None:
                pool.shutdown(cancel_futures=True)
        findings.extra += extra
        (staging / "report.md").write_text(markdown(findings))
    return options.out / "report.md"
