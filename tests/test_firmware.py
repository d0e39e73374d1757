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
from ehbfta.validate import firmware

from .helpers import EXAMPLES, run_cli

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it


def test_the_m4_run_matches_the_host(tmp_path: Path) -> None:
    """The actuator preset's Exp. 1, its first second (100 000 plant steps; `make
    firmware-check` runs all 5 s), the controller at 1 kHz with u held in between, as
    firmware runs it: on the measured x1, x3 and the observer (the preset's [sensors]),
    bit for bit on the M4, and float32 as close to the double output-feedback loop of
    the same hold as at every step (1e-3 rad, docs/firmware.md); one measure call
    (controller and observer) well within 20 % of a 1 kHz period at 168 MHz."""
    result = run_cli("firmware", "--horizon", "1", "--sample-period", "1e-3", "--out",
                     tmp_path / "o", "--build", tmp_path / "b")
    assert result.returncode == 0, result.stderr[-2000:]
    check = json.loads((tmp_path / "o" / "firmware.json").read_text())
    assert check["matches"] and check["identical"] == check["samples"] == 501
    assert check["sample_period"] == pytest.approx(1e-3) and check["f32_vs_double"][0] < 5e-3
    # as deployed (newlib against glibc) the first sample is bit-identical and the M4 is
    # far closer to the host than float32 is to double
    assert check["first_identical"]
    assert all(a < d / 10 for a, d in zip(check["m4_vs_host"], check["f32_vs_double"],
                                          strict=True))
    # a casadi update is straight-line code of a few hundred operations plus libm calls
    assert 500 < check["insn_ft"] < 20000 and 500 < check["insn_sat"] < 20000
    assert check["measured"] == ["x1", "x3"]
    assert check["insn_sat"] < check["insn_measure"] < 0.2 * 168e6 * 1e-3
    # the planned strategy's sample (issue 28's budget: 20 % of 1 ms at 168 MHz): its
    # planner's 20 iterations of a 12 × 12 product alone are 2880 multiply-adds
    assert 2880 < check["insn_planned"] < 0.2 * 168e6 * 1e-3
    assert 5000 < check["text_bytes"] < 200000
    # the typed API's frame plus the casadi function's work arrays; only the C library's
    # frames (expf, and sqrtf's errno path without -fno-math-errno) are not counted
    assert 64 < check["stack_ft"] < 4096 and 64 < check["stack_sat"] < 4096
    assert "expf" in check["stack_unknown"]
    assert set(check["stack_unknown"]) <= {"expf", "logf", "sqrtf"}
    report = (tmp_path / "o" / "firmware.md").read_text()
    assert "**Verdict: matches**" in report and f"saturation-aware {check['stack_sat']} B" in report
    assert "the controller\nevery 1 ms (zero-order hold)" in report


def test_a_wrong_gain_on_the_m4_is_caught(tmp_path: Path) -> None:
    planned = firmware.harness(load_model(preset_path("actuator")), "saturated", horizon=0.05)
    check = firmware.firmware_check(planned, tmp_path, k1_factor=1.01)
    assert check.samples == 501 and check.horizon == pytest.approx(0.05)
    assert check.first_identical  # the first sample does not see k1 yet...
    assert not check.matches and check.identical < check.samples  # ...the run does


def test_any_plant_runs_on_the_m4_with_its_sin_and_cos(tmp_path: Path) -> None:
    """The pendulum (n = 2, sin x1 in its equation, a sine reference): the float32 C
    calls sinf, the harness's reference sinf and cosf; the portable pair matches bit for
    bit, the report names the model's experiment and its two states."""
    model = EXAMPLES / "pendulum.toml"
    files = firmware.harness(load_model(model)).files
    assert "sinf" in firmware.libm_calls([files[s] for s in firmware.SOURCES])
    assert firmware.libm_calls([files["harness_reference.h"]]) == {"sinf", "cosf"}
    result = run_cli("firmware", "--model", model, "--horizon", "1", "--out", tmp_path / "o",
                     "--build", tmp_path / "b")
    assert result.returncode == 0, result.stderr[-2000:]
    check = json.loads((tmp_path / "o" / "firmware.json").read_text())
    assert check["matches"] and check["experiment"] == "swing" and check["states"] == ["x1", "x2"]
    assert len(check["m4_vs_host"]) == 2 and check["identical"] == check["samples"] == 501
    assert "| x2 |" in (tmp_path / "o" / "firmware.md").read_text()


def test_a_libm_call_without_a_portable_version_is_refused(tmp_path: Path) -> None:
    """atan in the model's equations: atanf in the float32 C, which newlib and glibc round
    differently and the check has no portable version of: one line, exit 2, nothing
    written; --horizon out of range likewise."""
    text = (EXAMPLES / "pendulum.toml").read_text()
    model = tmp_path / "atan.toml"
    model.write_text(text.replace("m*g0*L*sin(x1)", "m*g0*L*atan(x1)"))
    for args, words in (((), "calls atanf, which the check cannot compare"),
                        (("--horizon", "9"), "--horizon 9.0: allowed 0.0001 <= horizon <= 5 s"),
                        (("--sample-period", "1.5e-4"), "--sample-period 0.00015: allowed a "
                         "whole multiple of the model's dt = 0.0001 s")):
        result = run_cli("firmware", "--model", model, *args, "--out", tmp_path / "o",
                         "--build", tmp_path / "b")
        assert result.returncode == 2 and words in result.stderr, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "o").exists()


def _libm_accuracy(tmp_path: Path, source: Path) -> tuple[float, ...]:
    """Largest errors (ulps) of a portable expf/logf/sinf/cosf source, by
    tests/consumer/libm_accuracy.c."""
    exe = tmp_path / "accuracy"
    subprocess.run([*shlex.split(compiler()), "-std=c99", "-O2", "-o", str(exe),
                    str(Path(__file__).parent / "consumer" / "libm_accuracy.c"), str(source),
                    "-lm"], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    return tuple(float(v) for v in out.split())


def test_the_portable_libm_is_within_2_ulp(tmp_path: Path) -> None:
    """What its header claims, over every 997th float; a wrong constant in logf, or in the
    sine kernel, is caught."""
    source = Path(firmware.__file__).with_name("portable_libm.c")
    assert max(_libm_accuracy(tmp_path, source)) <= 2.0
    broken = tmp_path / "broken.c"
    for old, new, which in (("lg1 = 6.6666668653e-01f", "lg1 = 6.66e-01f", 1),
                            ("s2 = 0x111110896efbb2.0p-59", "s2 = 0x111110896efbb2.0p-58", 2)):
        assert old in source.read_text()
        broken.write_text(source.read_text().replace(old, new))
        assert _libm_accuracy(tmp_path, broken)[which] > 2.0


def test_missing_cross_tools_are_named(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(firmware.shutil, "which", lambda _name: None)
    with pytest.raises(firmware.FirmwareError, match="gcc-arm-none-eabi, qemu-system-arm"):
        firmware.firmware_check(firmware.harness(load_model(preset_path("actuator"))), tmp_path)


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
