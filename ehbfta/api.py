"""The public API: the pipeline's stages as plain functions on a model.

Each function takes a :class:`~ehbfta.derivation.model.Model` (from
:func:`load_model`) and returns the stage's result; build folders default to
``build`` in the working directory.  ``docs/api.md`` shows them in use.
"""

from __future__ import annotations

from pathlib import Path

from ehbfta.codegen.binding import Library
from ehbfta.codegen.emit import generate as generate_files
from ehbfta.derivation.audit import Audit
from ehbfta.derivation.derive import Derivation
from ehbfta.derivation.derive import derive as derive_model
from ehbfta.derivation.files import write_files
from ehbfta.derivation.model import Model
from ehbfta.derivation.model import load_model as load
from ehbfta.derivation.spec import build_spec
from ehbfta.derivation.stepsize import check_step
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.runner import Result, run
from ehbfta.validate.runner import build as build_library


def load_model(path: str | Path | None = None) -> Model:
    """Read and check a model file (default: the paper preset); raises ModelError."""
    return load(path)


def derive(model: Model) -> Derivation:
    """The plant (eqs. 1-8) and every controller strategy (eqs. 9-51), symbolically."""
    return derive_model(model)


def generate(model: Model, out: str | Path | None = None) -> dict[str, str]:
    """The generated C files by name; written into ``out`` when given."""
    files = generate_files(build_spec(derive_model(model)))
    if out is not None:
        write_files(out, files)
    return files


def build(model: Model, folder: str | Path = "build") -> Library:
    """Generate, compile and load the C (double precision) for a model."""
    return build_library(build_spec(derive_model(model)), Path(folder) / model.name)


def simulate(model: Model, experiment: str = "exp1", strategy: str = "finite_time",
             folder: str | Path = "build") -> Result:
    """One experiment (exp1, exp2, exp3) with one strategy (finite_time, star, saturated)
    through the compiled C, from rest.  The result holds t, y_r, x, u, e1 and every
    state by name (``result.column("xi1")``)."""
    spec = build_spec(derive_model(model))
    check_step(spec)
    return run(build(model, folder), spec, BY_NAME[experiment], strategy)


def audit(model: Model, folder: str | Path = "build") -> Audit:
    """The proof audit with its along-run checks (see ``ehbfta audit``)."""
    from ehbfta.proof import audit as audit_stage

    return audit_stage(derive_model(model), Path(folder))


def tune(model: Model, objective: str = "tracking", strategy: str = "saturated",
         evaluations: int = 400, seed: int = 1, folder: str | Path = "build") -> str:
    """Search the gains (see ``ehbfta tune``); returns the tuned model file's text."""
    from ehbfta.tune import tune_command
    from ehbfta.validate.tuning.search import Setup

    out = Path(f"{model.name}_tuned.toml")
    setup = Setup(objective=objective, strategy=strategy, evaluations=evaluations, seed=seed)
    files = tune_command(model, build_spec(derive_model(model)), setup, Path(folder), out,
                         lambda _message: None)
    return files[out.name]
