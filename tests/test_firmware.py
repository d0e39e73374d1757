"""The float32 controller on an emulated Cortex-M4F (QEMU MPS2-AN386) against the host's
float32 build: it matches, and a deliberately wrong firmware does not."""

from __future__ import annotations

import json
import shlex
import subprocess
from pathlib import Path

import pytest

from ehbfta.codegen.build import compiler
from ehbfta.derivation.model import load_model, preset_path
from ehbfta.derivation.spec import spec_of
from ehbfta.validate import firmware

from .helpers import run_cli

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it


def test_the_m4_run_matches_the_host(tmp_path: Path) -> None:
    result = run_cli("firmware", "--out", tmp_path / "o", "--build", tmp_path / "b")
    assert result.returncode == 0, result.stderr[-2000:]
    check = json.loads((tmp_path / "o" / "firmware.json").read_text())
    assert check["matches"] and check["identical"] == check["samples"] == 501
    # as deployed (newlib against glibc) the first sample is bit-identical and the M4 is
    # far closer to the host than float32 is to double
    assert check["first_identical"]
    assert all(a < d / 10 for a, d in zip(check["m4_vs_host"], check["f32_vs_double"],
                                          strict=True))
    # a casadi update is straight-line code of a few hundred operations plus libm calls
    assert 500 < check["insn_ft"] < 20000 and 500 < check["insn_sat"] < 20000
    assert 5000 < check["text_bytes"] < 200000
    # the typed API's frame plus the casadi function's work arrays; only the C library's
    # frames (expf, and sqrtf's errno path without -fno-math-errno) are not counted
    assert 64 < check["stack_ft"] < 4096 and 64 < check["stack_sat"] < 4096
    assert "expf" in check["stack_unknown"]
    assert set(check["stack_unknown"]) <= {"expf", "logf", "sqrtf"}
    report = (tmp_path / "o" / "firmware.md").read_text()
    assert "**Verdict: matches**" in report and f"saturation-aware {check['stack_sat']} B" in report


def test_a_wrong_gain_on_the_m4_is_caught(tmp_path: Path) -> None:
    spec = spec_of(load_model(preset_path("actuator")))
    check = firmware.firmware_check(spec, tmp_path, "saturated", k1_factor=1.01)
    assert check.first_identical  # the first sample does not see k1 yet...
    assert not check.matches and check.identical < check.samples  # ...the run does


def _libm_accuracy(tmp_path: Path, source: Path) -> tuple[float, float]:
    """Largest errors (ulps) of a portable expf/logf source, by tests/consumer/libm_accuracy.c."""
    exe = tmp_path / "accuracy"
    subprocess.run([*shlex.split(compiler()), "-std=c99", "-O2", "-o", str(exe),
                    str(Path(__file__).parent / "consumer" / "libm_accuracy.c"), str(source),
                    "-lm"], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    return tuple(float(v) for v in out.split())


def test_the_portable_libm_is_within_2_ulp(tmp_path: Path) -> None:
    """What its header claims, over every 997th float; a wrong constant is caught."""
    source = Path(firmware.__file__).with_name("portable_libm.c")
    assert max(_libm_accuracy(tmp_path, source)) <= 2.0
    broken = tmp_path / "broken.c"
    broken.write_text(source.read_text().replace("lg1 = 6.6666668653e-01f", "lg1 = 6.66e-01f"))
    assert _libm_accuracy(tmp_path, broken)[1] > 2.0


def test_missing_cross_tools_are_named(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(firmware.shutil, "which", lambda _name: None)
    spec = spec_of(load_model(preset_path("actuator")))
    with pytest.raises(firmware.FirmwareError, match="gcc-arm-none-eabi, qemu-system-arm"):
        firmware.firmware_check(spec, tmp_path)


CALL_GRAPH = """graph: { title: "a.c"
node: { title: "update" label: "update\\na.c:1:5\\n184 bytes (static)" }
node: { title: "work" label: "work\\na.c:9:5\\n144 bytes (static)" }
node: { title: "small" label: "small\\na.c:20:5\\n16 bytes (static)" }
node: { title: "expf" label: "expf\\nmath.h:1:1" shape : ellipse }
edge: { sourcename: "update" targetname: "work" label: "a.c:3:7" }
edge: { sourcename: "update" targetname: "small" label: "a.c:4:7" }
edge: { sourcename: "work" targetname: "expf" label: "a.c:12:7" }
}
"""


def test_the_stack_is_the_deepest_path() -> None:
    """184 + max(144, 16): the deeper callee counts, not the sum of all; a frame that is
    not compiled here is named, not counted; recursion is refused."""
    frames, calls = firmware.call_graph(CALL_GRAPH)
    assert firmware.deepest_stack(frames, calls, "update") == (328, ["expf"])
    assert firmware.deepest_stack(frames, calls, "work") == (144, ["expf"])
    calls["work"].add("update")
    with pytest.raises(firmware.FirmwareError, match="recursion"):
        firmware.deepest_stack(frames, calls, "update")
