"""The float32 controller on a Cortex-M4F, emulated: ``ehbfta firmware`` (``make firmware-check``).

The generated sources and one harness (``exp1_f32.c``: Exp. 1 through the float32 typed
API and plant step) are built twice: for the host (cc) and for QEMU's MPS2-AN386
Cortex-M4F (arm-none-eabi-gcc, newlib, semihosting).  Both print u and x every 1000
samples as the bits of the floats.

What "matches" means: bit for bit.  The loop's libm calls are ``sqrtf`` (correctly
rounded on both) and ``expf``, with ``logf`` where r is a runtime parameter (every power
term |x|^r = sqrtf|x| for the presets' r = 1/2, else expf(r logf|x|); every tanh one
expf), and newlib's expf and logf differ from glibc's by up to an ulp, which the closed
loop amplifies; so the verdict is taken on a second pair of builds, host and M4, both
linked with one portable ``expf``/``logf`` in plain float arithmetic (``portable_libm.c``,
``--wrap``): the same operations on the same IEEE numbers, every sample identical bit for
bit.  A firmware with k1 off by 1 % is
rejected (tested).  The deployed pair (each with its own C library) is reported beside
it: how far newlib's M4 run lies from glibc's host run, and float32 from double.

The cycle estimate counts executed instructions: QEMU runs with ``-icount shift=0`` (one
instruction per virtual nanosecond), SysTick is read around 1000 calls of the update and
calibrated against a block of 100 nops.  A Cortex-M4 takes at least one cycle per
instruction (loads, divisions and taken branches take more), so the count is a lower
bound on the cycles.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import time
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ehbfta.base.errors import UserError
from ehbfta.base.names import FINITE_TIME, FLOAT32, SATURATED, SHORT
from ehbfta.codegen.build import compiler
from ehbfta.codegen.emit import CFLAGS, generate
from ehbfta.codegen.library import build
from ehbfta.derivation.spec import Spec
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.runner import run

TOOLS = {"arm-none-eabi-gcc": "gcc-arm-none-eabi", "qemu-system-arm": "qemu-system-arm"}
"""Command -> Debian package (newlib, for rdimon.specs: libnewlib-arm-none-eabi)."""
M4_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
QEMU = ("qemu-system-arm", "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial",
        "none", "-semihosting-config", "enable=on,target=native", "-icount", "shift=0")
SOURCES = ("ehb_controller_f32.c", "ehb_api_f32.c", "ehb_digest.c")
EVERY = 1000
HARNESS_FLAGS = {SATURATED: ["-DEHB_SAT"], FINITE_TIME: []}
"""The strategies the harness runs, with the flag that selects each."""


class FirmwareError(UserError):
    """A cross tool is missing, or a firmware build or run failed."""


@dataclass(frozen=True)
class FirmwareCheck:
    """The M4 run against the host's float32 and double runs of Exp. 1."""

    model: str
    strategy: str
    samples: int  # compared samples (every EVERY-th step and the last)
    identical: int  # samples identical bit for bit, both builds on the portable expf/logf
    first_identical: bool  # the deployed pair (own C libraries): the first sample
    deployed_identical: int  # and every sample, bit for bit
    m4_vs_host: list[float]  # deployed pair: max |x_i (M4) − x_i (host float32)| per state
    f32_vs_double: list[float]  # max |x_i (host float32) − x_i (double)| per state
    u_m4_vs_host: float  # deployed pair: max |u (M4) − u (host float32)| at the samples
    insn_ft: int  # instructions per finite-time update on the M4
    insn_sat: int  # and per saturation-aware update
    text_bytes: int  # .text of the controller objects (three strategies, plant, typed API)
    stack_ft: int  # bytes of stack of one typed-API finite-time update, deepest call path
    stack_sat: int  # and of one saturation-aware update
    stack_unknown: list[str]  # functions on those paths whose frames are not counted (libm)
    seconds: float

    @property
    def matches(self) -> bool:
        """The verdict: on one libm, every sample of the whole run bit for bit."""
        return self.identical == self.samples


def _tools() -> None:
    missing = [pkg for cmd, pkg in TOOLS.items() if shutil.which(cmd) is None]
    if not missing and not _specs().is_file():
        missing.append("libnewlib-arm-none-eabi")
    if missing:
        raise FirmwareError(f"the Cortex-M4 check needs {', '.join(missing)}: install them "
                            f"(apt-get install {' '.join(missing)}, or `make tools`)")


def _specs() -> Path:
    out = subprocess.run(["arm-none-eabi-gcc", "-print-file-name=rdimon.specs"],
                         capture_output=True, text=True, check=False).stdout.strip()
    return Path(out or "rdimon.specs")


def _sh(*command: str | Path, cwd: Path | None = None) -> str:
    result = subprocess.run([str(c) for c in command], capture_output=True, text=True,
                            cwd=cwd, check=False, timeout=600)
    if result.returncode != 0:
        first = (result.stderr.strip().splitlines() or [f"exit {result.returncode}"])[0]
        raise FirmwareError(f"{Path(str(command[0])).name} failed: {first}")
    return result.stdout


def _harness(name: str) -> Path:
    return Path(str(resources.files(__package__) / name))


def call_graph(text: str) -> tuple[dict[str, int | None], dict[str, set[str]]]:
    """Frames (bytes; None: not compiled here, e.g. libm) and callees of every function in
    GCC's ``-fcallgraph-info=su`` output (one or more .ci files, concatenated)."""
    frames: dict[str, int | None] = {}
    calls: dict[str, set[str]] = {}
    for m in re.finditer(r'node: \{ title: "([^"]+)" label: "([^"]*)"', text):
        size = re.search(r"\\n(\d+) bytes \((static|dynamic|bounded)", m.group(2))
        if size or m.group(1) not in frames:
            frames[m.group(1)] = int(size.group(1)) if size else None
    for m in re.finditer(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"', text):
        calls.setdefault(m.group(1), set()).add(m.group(2))
    return frames, calls


def deepest_stack(frames: dict[str, int | None], calls: dict[str, set[str]], entry: str
                  ) -> tuple[int, list[str]]:
    """Stack bytes of the deepest call path from ``entry`` (counting the known frames), and
    the functions reachable from it whose frames are unknown.  The generated code does not
    recurse; a cycle is an error."""
    unknown: set[str] = set()

    def depth(name: str, path: tuple[str, ...]) -> int:
        if name in path:
            raise FirmwareError(f"recursion through {name}: the stack is unbounded")
        frame = frames.get(name)
        if frame is None:
            unknown.add(name)
        return (frame or 0) + max((depth(c, (*path, name)) for c in calls.get(name, ())),
                                  default=0)
    return depth(entry, ()), sorted(unknown)


def _parse(text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, dict[str, int]]:
    """(step index, raw bits (n, 5), floats (n, 5), instruction counts) of a harness run."""
    rows, insn = [], {}
    for line in text.splitlines():
        parts = line.split()
        if parts[:1] == ["insn"]:
            insn[parts[1]] = int(parts[2])
        elif len(parts) == 6:
            rows.append([int(parts[0])] + [int(p, 16) for p in parts[1:]])
    table = np.array(rows, dtype=np.int64)
    raw = table[:, 1:].astype(np.uint32)
    return table[:, 0], raw, raw.view(np.float32).astype(float), insn


def firmware_check(spec: Spec, work: Path, strategy: str = "saturated",
                   k1_factor: float = 1.0) -> FirmwareCheck:
    """Build and run both with ``strategy`` ("finite_time" or "saturated"), compare.
    ``k1_factor`` != 1 scales k1 in the M4 build only: a deliberately wrong firmware that
    the check must reject."""
    if strategy not in HARNESS_FLAGS:
        raise FirmwareError(f"--strategy {strategy}: allowed {', '.join(HARNESS_FLAGS)}")
    _tools()
    start = time.perf_counter()
    src = work / "src"
    src.mkdir(parents=True, exist_ok=True)
    for name, text in generate(spec).items():
        (src / name).write_text(text)
    harness, startup, script, libm = (_harness(n) for n in (
        "exp1_f32.c", "startup_m4.c", "m4.ld", "portable_libm.c"))
    sources = [src / s for s in SOURCES]
    flags = [*CFLAGS.split(), f"-I{src}", *HARNESS_FLAGS[strategy]]
    cc = shlex.split(compiler())
    broken = [] if k1_factor == 1.0 else [f"-DEHB_K1_FACTOR={k1_factor!r}f"]
    m4 = ["arm-none-eabi-gcc", *M4_FLAGS, *flags, "-Wdouble-promotion"]
    binaries = {}
    for name, extra in (("", []), ("_portable", [libm, "-Wl,--wrap=expf,--wrap=logf"])):
        binaries[f"host{name}"] = work / f"exp1_host{name}"
        _sh(*cc, *flags, harness, *sources, *extra, "-lm", "-o", binaries[f"host{name}"])
        binaries[f"m4{name}"] = work / f"exp1_m4{name}.elf"
        _sh(*m4, "-DEHB_M4", *broken, "-ffunction-sections", "-fdata-sections", harness,
            startup, *sources, *extra, f"--specs={_specs()}", "-nostartfiles", "-T", script,
            "-Wl,--gc-sections", "-lm", "-o", binaries[f"m4{name}"])
    objects = []
    for s in sources:
        obj = work / f"{s.stem}.o"
        _sh(*m4, "-fcallgraph-info=su", "-c", s, "-o", obj)
        objects.append(obj)
    frames, calls = call_graph("".join(o.with_suffix(".ci").read_text() for o in objects))
    (stack_ft, unknown_ft), (stack_sat, unknown_sat) = (
        deepest_stack(frames, calls, f"{FLOAT32.prefix}_{SHORT[s]}_update")
        for s in (FINITE_TIME, SATURATED))
    text_bytes = sum(int(line.split()[0]) for line in
                     _sh("arm-none-eabi-size", *objects).splitlines()[1:])
    k_h, raw_h, f_h, _ = _parse(_sh(binaries["host"]))
    k_m, raw_m, f_m, insn = _parse(_sh(*QEMU, "-kernel", binaries["m4"]))
    k_hp, raw_hp, _, _ = _parse(_sh(binaries["host_portable"]))
    k_mp, raw_mp, _, _ = _parse(_sh(*QEMU, "-kernel", binaries["m4_portable"]))
    for k in (k_m, k_hp, k_mp):
        if len(k) != len(k_h) or not np.array_equal(k, k_h):
            raise FirmwareError(f"a run stopped after {len(k)} of {len(k_h)} samples")
    lib = build(spec, work / "double")
    ref = run(lib, spec, BY_NAME["exp1"], strategy)
    x_double = ref.x[k_h + 1]  # the harness prints x after the plant step of sample k
    same = np.all(raw_h == raw_m, axis=1)
    return FirmwareCheck(
        model=spec.model_source, strategy=strategy, samples=len(k_h),
        identical=int(np.all(raw_hp == raw_mp, axis=1).sum()),
        first_identical=bool(same[0]), deployed_identical=int(same.sum()),
        m4_vs_host=np.abs(f_m[:, 1:] - f_h[:, 1:]).max(axis=0).tolist(),
        f32_vs_double=np.abs(f_h[:, 1:] - x_double).max(axis=0).tolist(),
        u_m4_vs_host=float(np.abs(f_m[:, 0] - f_h[:, 0]).max()),
        insn_ft=insn.get("ft_update", -1), insn_sat=insn.get("sat_update", -1),
        text_bytes=text_bytes, stack_ft=stack_ft, stack_sat=stack_sat,
        stack_unknown=sorted(set(unknown_ft) | set(unknown_sat)),
        seconds=time.perf_counter() - start)


def markdown(check: FirmwareCheck, clock_mhz: float = 168.0) -> str:
    """The check as a report section."""
    names = ("x1", "x2", "x3", "x4")
    rows = "\n".join(f"| {n} | {a:.3g} | {d:.3g} |" for n, a, d in zip(
        names, check.m4_vs_host, check.f32_vs_double, strict=True))
    us = check.insn_ft / clock_mhz
    return f"""# The float32 controller on a Cortex-M4F (QEMU MPS2-AN386)

Model {check.model}, strategy {check.strategy}: Exp. 1 through the generated float32 typed
API and plant step, 5 s at the model's dt; {check.samples} samples compared (every
{EVERY}th step and the last).

**Verdict: {'matches' if check.matches else 'DOES NOT MATCH'}** the host's float32 build:
with both on one portable `expf`/`logf`, {check.identical} of {check.samples} samples are
identical bit for bit.

As deployed, each with its own C library (newlib's `expf`/`logf` differ from glibc's by
up to an ulp, which the loop amplifies): first sample bit-identical:
{'yes' if check.first_identical else 'no'}; {check.deployed_identical} of {check.samples}
samples bit-identical.

| state | abs(M4 − host), deployed | f32 − double |
|---|---|---|
{rows}

u, deployed: max abs(M4 − host float32) = {check.u_m4_vs_host:.3g} N m.

**Cost on the M4** (instructions counted by QEMU with -icount, through SysTick):
finite-time update {check.insn_ft} instructions, saturation-aware {check.insn_sat}.  A
Cortex-M4 takes at least a cycle per instruction, so at {clock_mhz:.0f} MHz the finite-time
update takes at least {us:.1f} µs: at the paper's dt = 10 µs (100 kHz) the controller
alone would take {us / 10:.0%} of the core; at 10 kHz it takes {us / 100:.0%} of the
period, at 1 kHz {us / 1000:.1%}.  Code: {check.text_bytes} bytes of .text for the
controller objects (three strategies, the plant step and the typed API, -O2, Thumb-2).

**Stack per update** (GCC's `-fcallgraph-info=su`, the deepest call path from the typed
API's update): finite-time {check.stack_ft} B, saturation-aware {check.stack_sat} B, not
counting {', '.join(f'`{n}`' for n in check.stack_unknown) or 'nothing'} (the C
library's, not compiled here).
"""
