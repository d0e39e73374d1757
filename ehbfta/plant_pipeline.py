"""The main job for a model other than the paper's gear train: derive -> audit -> codegen ->
compile -> run its experiments -> check the C against the derivation -> record -> report.

What exists only for the paper's plant (its claims, its printed proof, the optimal-control
benchmark on the linear mesh model, the Monte Carlo sweep's gear-train draws) does not
run here; the report says so by name.  Everything else follows the model file: its order,
its names, its experiments.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from ehbfta.base.files import StagedFolder
from ehbfta.base.names import AFTER_TRANSIENT, FINITE_TIME, build_folder
from ehbfta.base.progress import Say, quiet
from ehbfta.codegen.binding import Library
from ehbfta.codegen.library import build, structure_key
from ehbfta.derivation.derive import Derivation, derive
from ehbfta.derivation.numeric import Trajectory
from ehbfta.derivation.spec import to_json
from ehbfta.options import Checked, Options
from ehbfta.validate.experiments import experiments_of
from ehbfta.validate.output.figures import figure, panels_of
from ehbfta.validate.output.recording import plant_panels, write_recording
from ehbfta.validate.reference import Agreement, derivation_reference
from ehbfta.validate.report import Findings, PresetFindings, recording_info
from ehbfta.validate.runner import Result, run_each, strategies

from .jobs import labels

NOT_RUN = ("the paper's simulation claims (they are the paper's plant's)",
           "the audit of the paper's printed equations (20)-(64) (the paper's plant's)",
           "the optimal-control benchmark and the causal bound (built on the gear train's "
           "linear mesh model)",
           "the robustness and step studies of the paper's claims")
"""What the gear train's pipeline runs that this one does not, for the report."""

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
    with StagedFolder(options.out, replace=True, command="pipeline" if options.audit else
                      "validate", supersedes=("pipeline", "validate")) as staging:
        names = labels([c.model for c in checked])  # models sharing a stem stay apart
        for c in checked:
            start = time.perf_counter()
            lib = build(c.spec, build_folder(options.build, structure_key(c.spec)).path)
            say(f"codegen + compile: {lib.path} in {time.perf_counter() - start:.1f} s")
            found, section = _validate(c, names[c.model.digest()], lib, staging, options, say)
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
    out += ["", "### Recordings and figures", ""]
    out += [f"- {e}: `{found.recordings[e]}`, `{found.figures[e]}`" for e in found.recordings]
    if options.audit:
        out += ["", "### Proof audit at this model's gains", ""]
        out += _audit(deriv, first_run, staging / f"{name}_audit.json")
    out += ["", "### Not run for this plant", "", *(f"- {what}" for what in NOT_RUN), ""]
    return found, section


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
            f"arithmetic); the derivation is in `{name}_derivation.json`.", ""]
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


