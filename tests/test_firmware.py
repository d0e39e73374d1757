"""The float32 controller on an emulated Cortex-M4F (QEMU MPS2-AN386) against the host's
float32 build: it matches, and a deliberately wrong firmware does not."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import load_model, preset_path
from ehbfta.derivation.spec import build_spec
from ehbfta.validate import firmware

from .helpers import run_cli

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it


def test_the_m4_run_matches_the_host(tmp_path: Path) -> None:
    result = run_cli("firmware", "--out", tmp_path / "o", "--build", tmp_path / "b")
    assert result.returncode == 0, result.stderr[-2000:]
    check = json.loads((tmp_path / "o" / "firmware.json").read_text())
    assert check["matches"] and check["first_identical"] and check["samples"] == 501
    # the M4 is far closer to the host than float32 is to double, and each state's
    # distance from the host is below the bound the verdict uses
    assert all(a <= firmware.ULP_FACTOR * b for a, b in
               zip(check["m4_vs_host"], check["ulp_response"], strict=True))
    assert all(a < d for a, d in zip(check["m4_vs_host"], check["f32_vs_double"], strict=True))
    # a casadi update is straight-line code of a few hundred operations plus libm calls
    assert 500 < check["insn_ft"] < 20000 and 500 < check["insn_sat"] < 20000
    assert 5000 < check["text_bytes"] < 200000
    assert "**Verdict: matches**" in (tmp_path / "o" / "firmware.md").read_text()


def test_a_wrong_gain_on_the_m4_is_caught(tmp_path: Path) -> None:
    spec = build_spec(derive(load_model(preset_path("actuator"))))
    check = firmware.firmware_check(spec, tmp_path, "saturated", k1_factor=1.01)
    assert check.first_identical  # the first sample does not see k1 yet...
    assert not check.matches  # ...the run does


def test_missing_cross_tools_are_named(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(firmware.shutil, "which", lambda _name: None)
    spec = build_spec(derive(load_model(preset_path("actuator"))))
    with pytest.raises(firmware.FirmwareError, match="gcc-arm-none-eabi, qemu-system-arm"):
        firmware.firmware_check(spec, tmp_path)
