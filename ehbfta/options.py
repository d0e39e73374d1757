"""What a pipeline run is asked to do (kept apart from the pipeline: the command line reads
and checks it before importing anything heavy)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ehbfta.derivation.model import preset_path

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
