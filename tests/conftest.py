"""Shared fixtures: the paper model, its derivation, and one pipeline run, built once per
session."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from ehbfta.codegen.build import COMPILE_CACHE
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


def pytest_configure(config: pytest.Config) -> None:
    """One private compile cache for the whole run (its workers and the commands they
    start inherit it): the suite builds the same library in many fresh build folders, and
    a compile of sources already compiled by the same command becomes a copy."""
    if not hasattr(config, "workerinput") and COMPILE_CACHE not in os.environ:
        os.environ[COMPILE_CACHE] = tempfile.mkdtemp(prefix="ehbfta-compile-cache-")
        config._ehbfta_compile_cache = os.environ[COMPILE_CACHE]  # type: ignore[attr-defined]


def pytest_unconfigure(config: pytest.Config) -> None:
    folder = getattr(config, "_ehbfta_compile_cache", None)
    if folder is not None:
        shutil.rmtree(folder, ignore_errors=True)
