"""What a pipeline run is asked to do (kept apart from the pipeline: the command line reads
and checks it before importing anything heavy)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from ehbfta.derivation.model import Model, load_model, preset_path

if TYPE_CHECKING:
    from ehbfta.derivation.spec import Spec

PRESETS = ("paper", "actuator")
"""The models ``make run`` validates side by side: the paper's conditions, a real motor."""


@dataclass(frozen=True)
class Options:
    models: tuple[Path, ...]  # model files; empty: the presets of PRESETS
    out: Path
    build: Path
    stride: int  # record every stride-th sample
    jobs: int  # worker processes (0: compute everything in this process)
    audit: bool = True  # derivation and audit stages (ehbfta pipeline) or not (validate)


def model_paths(options: Options) -> tuple[Path, ...]:
    return options.models or tuple(preset_path(name) for name in PRESETS)


@dataclass(frozen=True)
class Checked:
    """A model file that loads, with its spec, whose gains and step the linearised loop
    accepts: what every command that reads a model checks before any work."""

    model: Model
    spec: Spec


def checked(path: Path | None) -> Checked:
    """Load, derive and step-check one model file (None: the paper preset), once."""
    from ehbfta.derivation.spec import spec_of
    from ehbfta.derivation.stepsize import check_step

    model = load_model(path)
    spec = spec_of(model)
    check_step(spec)
    return Checked(model, spec)
