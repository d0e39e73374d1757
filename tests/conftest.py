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


LONGEST_FIRST = ("test_validate.py", "test_viewer.py", "test_firmware.py", "test_limits.py",
                 "test_keys_and_caches.py", "test_install.py", "test_types.py",
                 "test_complexity.py", "test_optimal.py", "test_codegen.py")
"""Files whose tests take longest (tens of seconds each, `--durations`): handed out first,
so that the two workers finish together instead of one running a long file alone at
the end (`--dist loadfile` hands out files in collection order)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order kept
