"""Shared fixtures: the paper model, its derivation, and one pipeline run, built once per
session."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from ehbfta.derivation.derive import Derivation, derive
from ehbfta.derivation.model import Model, load_model


@pytest.fixture(scope="session")
def paper_model() -> Model:
    return load_model()


@pytest.fixture(scope="session")
def deriv(paper_model: Model) -> Derivation:
    return derive(paper_model)


@pytest.fixture(scope="session")
def pipeline_out(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    """``ehbfta pipeline`` on both presets, from an empty build folder (a cold run)."""
    from .helpers import run_cli

    root = tmp_path_factory.mktemp("pipeline")
    result = run_cli("pipeline", "--out", root / "out", "--build", root / "build")
    assert result.returncode == 0, result.stderr[-3000:]
    return root, result
