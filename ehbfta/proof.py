"""The proof audit on the compiled closed loop (``ehbfta audit``, the pipeline's audit).

:func:`ehbfta.derivation.audit.run_audit` checks the paper's proof step by step; the
along-run checks need runs of the generated C, which this module supplies.  It imports
nothing of the pipeline's plotting, recording or reference machinery, so that
``ehbfta audit`` starts quickly.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from ehbfta.base.progress import Say, quiet
from ehbfta.codegen.library import build, structure_key
from ehbfta.derivation.audit import Audit, LimitedRun, run_audit
from ehbfta.derivation.audit.general import GeneralAudit, audit_model
from ehbfta.derivation.derive import Derivation
from ehbfta.derivation.model import Model, load_model, preset_path
from ehbfta.derivation.numeric import Trajectory
from ehbfta.derivation.spec import build_spec, spec_of
from ehbfta.validate.experiments import BY_NAME, experiments_of
from ehbfta.validate.runner import run

LIMITED = BY_NAME["exp2"]
"""The saturation-aware run under a limit: the reference whose corners the limit cuts (at
the actuator preset's gains Exp. 1 stays inside ±60 N m)."""


def general_audit(deriv: Derivation, build_dir: Path) -> GeneralAudit:
    """The audit of a model other than the gear train (:mod:`ehbfta.derivation.audit.
    general`) along its first experiment, finite-time design, without a torque limit."""
    spec = build_spec(deriv)
    lib = build(spec, build_dir / structure_key(spec))
    exp = experiments_of(deriv.model, gear_train=False)[0]
    r = run(lib, spec, exp, "finite_time", values=spec.values | {"u_max": math.inf})
    return audit_model(deriv, Trajectory(r.t, r.x, r.c, r.u, r.alpha), r.y_r)


def general_files(result: GeneralAudit, deriv: Derivation) -> dict[str, str]:
    """audit.md and audit.json of :func:`general_audit`."""
    name = experiments_of(deriv.model, gear_train=False)[0].name
    text = "\n".join([f"# Proof audit: {deriv.model.name}", "",
                      f"Model `{deriv.model.source}` (sha256 `{deriv.model.digest()}`).", "",
                      *result.markdown(name), ""])
    return {"audit.md": text, "audit.json": result.json_text()}


def _actuator_with(model: Model) -> Model:
    """The actuator preset, with the model's power term (its δ, if it has one): the limited
    run of a model without a limit is the actuator's, of the same design."""
    actuator = load_model(preset_path("actuator"))
    return dataclasses.replace(actuator, gains=dataclasses.replace(
        actuator.gains, delta=model.gains.delta))


def audit(deriv: Derivation, build_dir: Path, say: Say = quiet) -> Audit:
    """The proof audit with its along-run checks on the compiled C: Exp. 1 without a torque
    limit (what the proof assumes), and the saturation-aware strategy under a limit (the
    model's, or the actuator preset's where the model has none) on :data:`LIMITED`."""
    exp = BY_NAME["exp1"]
    spec = build_spec(deriv)
    lib = build(spec, build_dir / structure_key(spec))
    r = run(lib, spec, exp, "finite_time", values=spec.values | {"u_max": math.inf})
    limited = deriv.model if deriv.model.plant.limited else _actuator_with(deriv.model)
    lspec = spec_of(limited)
    llib = lib if structure_key(lspec) == structure_key(spec) else build(
        lspec, build_dir / structure_key(lspec))
    s = run(llib, lspec, LIMITED, "saturated")
    return run_audit(deriv, (Trajectory(r.t, r.x, r.c, r.u, r.alpha), r.y_r),
                     LimitedRun(Trajectory(s.t, s.x, s.c, s.u, s.alpha), limited.plant.u_max,
                                limited.gain_values(), LIMITED.title), say=say)
