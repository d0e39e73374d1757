"""Shared fixtures: the paper model, its derivation, and one pipeline run, built once per
session."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from ehbfta.codegen.compile_cache import COMPILE_CACHE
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
    """``ehbfta pipeline`` on both presets, from an empty build folder (a cold run), with
    its own TMPDIR (``tmp``: what the run leaves there).  In one process (``--jobs 0``):
    the suite's workers fill the cores already, and beside them the pool's made the run
    take 88, 97, 112 and 142 s of CPU (four suites, 2026-12-25), against 74 and 88 s
    without it (two suites); the pool's own test is test_validate.py's
    test_a_pools_workers_leave_nothing_in_tmpdir."""
    from .helpers import run_cli

    root = tmp_path_factory.mktemp("pipeline")
    (root / "tmp").mkdir()
    result = run_cli("pipeline", "--out", root / "out", "--build", root / "build",
                     "--jobs", "0", tmpdir=root / "tmp", fresh=True)
    assert result.returncode == 0, result.stderr[-3000:]
    return root, result


RESULTS_FOR_COMMANDS = "EHBFTA_TEST_RESULT_CACHE"
"""Where the run's shared result cache is: :func:`helpers.run_cli` hands it to the commands
it starts as :data:`~ehbfta.base.cache.SHARED`.  Only to commands: a test that patches code
in its own process could store a patched result under the real code's key."""


def pytest_configure(config: pytest.Config) -> None:
    """Private caches for the whole run (its workers and the commands they start inherit
    them): the suite builds the same library, and computes the same results, in many fresh
    build folders; a compile of sources already compiled by the same command becomes a
    copy, and so does a result a command already computed (:data:`RESULTS_FOR_COMMANDS`)."""
    if hasattr(config, "workerinput"):
        return
    made = []
    for variable, prefix in ((COMPILE_CACHE, "ehbfta-compile-cache-"),
                             (RESULTS_FOR_COMMANDS, "ehbfta-result-cache-")):
        if variable not in os.environ:
            os.environ[variable] = tempfile.mkdtemp(prefix=prefix)
            made.append(os.environ[variable])
    config._ehbfta_caches = made  # type: ignore[attr-defined]


def pytest_unconfigure(config: pytest.Config) -> None:
    for folder in getattr(config, "_ehbfta_caches", ()):
        shutil.rmtree(folder, ignore_errors=True)


LONGEST_FIRST = ("test_any_plant.py", "test_validate.py", "test_optimal.py", "test_sweep.py",
                 "test_codegen.py", "test_viewer.py", "test_output_feedback.py",
                 "test_audit.py", "test_robustness.py", "test_keys_and_caches.py",
                 "test_design.py", "test_control.py", "test_firmware.py", "test_limits.py",
                 "test_install.py", "test_complexity.py")
"""Files whose tests take longest (tens of seconds each, the sums of `--durations=0` per
file, 2026-12-18), longest first: handed out first, so that the two workers finish
together instead of one running a long file alone at the end.  `--dist loadfile
--no-loadscope-reorder`, as `make test` runs it, hands out files in collection order;
without the second option pytest-xdist orders them by their number of tests (the keys
file, with 37, then ran before the presets' pipeline).  Out of that order:
test_validate.py second, and test_keys_and_caches.py later than its length would put
it, so that the presets' pipeline (both presets' references, checks, claims and
benchmarks) is in the shared result cache when test_keys_and_caches.py validates the
same two models under one stem (a/x.toml and b/x.toml hold the presets' text: the same
digests; that validate took 76 s of CPU before the pipeline, 13 s after it)."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: k for k, name in enumerate(LONGEST_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: order kept
