"""`pip install .` installs one package, ehbfta, with its data (presets, templates, the
checked-in torque-limit sweep) and its entry point."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it

ROOT = Path(__file__).resolve().parent.parent


def test_the_wheel_holds_only_ehbfta(tmp_path: Path) -> None:
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", str(ROOT),
                    "-w", str(tmp_path)], check=True, capture_output=True)
    wheel = next(tmp_path.glob("ehbfta-*.whl"))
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
