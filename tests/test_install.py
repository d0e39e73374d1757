"""`pip install .` installs one package, ehbfta, with its data (presets, templates, the
checked-in torque-limit sweep) and its entry point; and the public API's type hints hold:
mypy on the installed package (the source tree maps ``derivation/`` to
``ehbfta.derivation``, which only an installed copy shows to mypy).  One wheel, built once
for both."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it

ROOT = Path(__file__).resolve().parent.parent
TYPED = ("ehbfta.api", "ehbfta.control", "ehbfta.options", "ehbfta.base.cache")


LOCAL = {".git", ".venv", "build", "out", "ehbfta.egg-info", ".pytest_cache", ".ruff_cache"}
"""What the checkout holds beside its sources (the venv, outputs, caches): not copied."""


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel of the working tree, built from a copy of it: pip builds in the source
    folder, and setuptools would leave ``build/lib`` (a stale copy of the package) and
    ``build/bdist.*`` in the checkout, inside ehbfta's default build folder."""
    import shutil

    source = tmp_path_factory.mktemp("source") / "ehbfta"
    shutil.copytree(ROOT, source, ignore=lambda folder, names: [
        n for n in names if n == "__pycache__" or (Path(folder) == ROOT and n in LOCAL)])
    wheels = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(source),
                    "-w", str(wheels)], check=True, capture_output=True)
    return next(wheels.glob("ehbfta-*.whl"))


@pytest.fixture(scope="module")
def installed(wheel: Path, tmp_path_factory) -> Path:
    target = tmp_path_factory.mktemp("site")
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
                    str(target), str(wheel)], check=True, capture_output=True)
    return target


def test_the_wheel_holds_only_ehbfta(wheel: Path) -> None:
    names = zipfile.ZipFile(wheel).namelist()
    assert {n.split("/")[0] for n in names} == {"ehbfta", wheel.name.split("-py")[0]
                                                + ".dist-info"}
    for data in ("ehbfta/derivation/presets/paper.toml", "ehbfta/derivation/presets/"
                 "actuator.toml", "ehbfta/codegen/templates/api.h.in",
                 "ehbfta/validate/results/limits.json",
                 "ehbfta/derivation/audit/inequalities.py"):
        assert data in names, data
    entry = zipfile.ZipFile(wheel).read(next(n for n in names if n.endswith(
        "entry_points.txt"))).decode()
    assert "ehbfta = ehbfta.cli:main" in entry
    assert not any(n.startswith(("tests/", "bench/", "derivation/", "validate/"))
                   for n in names)


def mypy(installed: Path, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, MYPYPATH=str(installed))
    return subprocess.run([sys.executable, "-m", "mypy", "--ignore-missing-imports",
                           "--follow-imports=silent", "--no-error-summary",
                           "--cache-dir", str(installed / ".mypy_cache"), *args],
                          capture_output=True, text=True, env=env, cwd=installed)


def test_mypy_passes_on_the_public_api(installed: Path) -> None:
    result = mypy(installed, *(a for m in TYPED for a in ("-m", m)))
    assert result.returncode == 0, result.stdout[-3000:]


def test_mypy_catches_a_wrong_type(installed: Path) -> None:
    bad = installed / "bad.py"
    bad.write_text("import ehbfta\nmodel: int = ehbfta.load_model()\n")
    result = mypy(installed, str(bad))
    assert result.returncode == 1 and "Incompatible types" in result.stdout, result.stdout
