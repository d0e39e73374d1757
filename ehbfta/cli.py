"""The ehbfta command line: one subcommand per stage, from a model file to C and a report.

Every subcommand takes --model FILE and --out DIR (each says its defaults).  Bad input
ends with one line on stderr and exit code 2, a bug with one line and exit code 3.
"""

from __future__ import annotations

import argparse
import errno
import json
import math
import os
import re
import shlex
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import replace as dataclass_replace
from pathlib import Path
from typing import TYPE_CHECKING

from ehbfta.base import processes
from ehbfta.base.errors import UserError
from ehbfta.base.files import RESERVED, adopt, check_folder, check_output, write_files
from ehbfta.base.names import cache_folder
from ehbfta.base.progress import Terminal
from ehbfta.base.version import __version__
from ehbfta.options import Checked, Options, checked, model_paths

if TYPE_CHECKING:
    from ehbfta.validate.report import Findings


WRITES: dict[str, tuple[str, ...]] = {
    "derive": ("derivation.md", "derivation.json"),
    "audit": ("audit.md", "audit.json", "errata.md"),
    "codegen": ("Makefile", "CMakeLists.txt", "README.md", "example_main.c",
                "ehb_manifest.json"),
    "firmware": ("firmware.md", "firmware.json"),
    "sweep": ("sweep.md", "sweep.json", "sweep.parquet", "worst.rrd", "sweep_bands.png",
              "sweep_stability.png"),
    "limits": ("limits.json", "limits.md"),
    "validate": ("report.md",),
    "pipeline": ("report.md", "derivation.md", "derivation.json", "audit.md", "audit.json",
                 "errata.md"),
}
"""What each command writes into its --out, checked before the work: each name must hold
nothing or ehbfta's own file, unchanged since (:mod:`ehbfta.base.files`).  Codegen's other
files are checked once generated, before anything is written; validate's and pipeline's
per-model folders by :func:`run_writes`; tune's two files by their names."""


def checked_out(out: Path, command: str, more: Iterable[str] = ()) -> Path:
    """An output folder that can take ``command``'s files (:data:`WRITES`, and ``more``):
    checked before any work, refused in one line naming what is in the way."""
    check_output(out, (*WRITES[command], *more))
    return out


def checked_build(build: Path) -> Path:
    """A build folder the command can write, and a C compiler ($CC) to fill it: checked
    before any work."""
    from ehbfta.codegen.build import compiler

    check_folder(build, "--build")
    compiler()
    return build


def run_writes(models: list[Checked], audit: bool) -> list[str]:
    """What a pipeline (``audit``) or validate run of ``models`` writes into --out; refused
    first, in one line, a model whose folder there would be a name the run writes a file
    under, or one ehbfta keeps for itself."""
    from ehbfta.validate.experiments import EXPERIMENTS, experiments_of

    from .jobs import distinct, labels

    found = distinct(models)
    runs = [c.model for c in found]
    names = labels(runs)
    for m in runs:
        name = names[m.digest()]
        if name in WRITES["pipeline"] or name.startswith(RESERVED) or name in ("", ".", ".."):
            raise UserError(f"--model {m.source}: its results would go into --out's folder "
                            f"{name!r}, a name the run writes a file under or ehbfta keeps for "
                            "itself; allowed: a model file of another name")
    if not all(c.spec.plant.gear_train for c in found):  # ehbfta/plant_pipeline.py's files
        writes = ["report.md"]
        for c in found:
            name = names[c.model.digest()]
            writes += [f"{name}_derivation.json", *([f"{name}_audit.json"] if audit else [])]
            writes += [f"{name}/{e.name}{ext}" for e in experiments_of(c.model, False)
                       for ext in (".rrd", ".png")]
        return writes
    writes = list(WRITES["pipeline" if audit else "validate"])
    for m in runs:
        name = names[m.digest()]
        writes += [f"{name}/{e.name}.rrd" for e in EXPERIMENTS]
        writes += [f"{name}/fig{e.figure}_{e.name}.png" for e in EXPERIMENTS]
    return writes


say = Terminal()
"""Progress on the terminal (stderr, so stdout carries only results)."""


def _checked(path: Path | None) -> Checked:
    """:func:`ehbfta.options.checked`, and a warning where the model's gains were tuned for
    another plant than the one it now describes (its ``[provenance] tuned_for``)."""
    found = checked(path)
    changed = found.model.retuning_needed()
    if changed:
        command = found.model.provenance.get("command", "ehbfta tune")
        say(f"warning: {found.model.source}: the gains were tuned for another plant "
            f"({'; '.join(changed)}): the tuned errors may not hold; re-tune ({command})")
    return found


def cmd_derive(args: argparse.Namespace) -> int:
    """Derive the plant and the three controller strategies; write derivation.md and
    derivation.json."""
    from ehbfta.codegen import observability
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.report import (
        build_report,
        complexity_markdown,
        ehb_complexity,
        report_files,
    )

    model = _checked(args.model).model
    out = checked_out(args.out, "derive")
    start = time.perf_counter()
    deriv = derive(model)
    say(f"derived {model.name} in {time.perf_counter() - start:.2f} s")
    table = ehb_complexity(deriv, budget_s=args.classic_budget)
    report = build_report(deriv, table, observability.section(deriv.plant,
                                                              model.plant_values()))
    paths = write_files(out, report_files(report), command="derive")
    print(complexity_markdown(table))
    for path in paths:
        print(f"wrote {path}")
    return 0


def _derive_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--classic-budget", type=float, default=3.0, metavar="SECONDS",
                   help="time allowed for the next order of the classic (unfiltered) "
                        "design in the complexity table (default 3)")


def cmd_codegen(args: argparse.Namespace) -> int:
    """Generate the controller and integrator C code (default folder: build/generated)."""
    from ehbfta.codegen.emit import generate
    from ehbfta.codegen.manifest import changes

    found = _checked(args.model)
    out = checked_out(args.out, "codegen")
    start = time.perf_counter()
    files = generate(found.spec)
    checked_out(out, "codegen", files)  # every name, known now: before anything is written
    old = out / "ehb_manifest.json"
    if old.is_file():
        try:
            before = json.loads(old.read_text())
        except ValueError:
            before = {}
        summary = changes(before, json.loads(files["ehb_manifest.json"]))
        for line in summary or ["no change to any function or layout"]:
            say(f"codegen: {line}")
    write_files(out, files, command="codegen")
    say(f"generated {len(files)} files in {time.perf_counter() - start:.2f} s")
    print(f"wrote {out}/ ({', '.join(sorted(files))})")
    return 0


def cmd_audit(args: argparse.Namespace) -> int:
    """Audit the paper's stability proof step by step; write audit.md and audit.json."""
    from ehbfta.derivation.audit.report import report_files, summary
    from ehbfta.derivation.derive import derive

    from .proof import audit

    found = _checked(args.model)
    model = found.model
    out = checked_out(args.out, "audit")
    checked_build(args.build)
    start = time.perf_counter()
    if not found.spec.plant.gear_train:  # the printed proof is the paper's plant's
        from .proof import general_audit, general_files

        deriv = derive(model)
        general = general_audit(deriv, args.build)
        paths = write_files(out, general_files(general, deriv), command="audit")
        say(f"audited in {time.perf_counter() - start:.1f} s at the model's gains")
        for path in paths:
            print(f"wrote {path}")
        say("the corrected Theorem 1 covers these gains" if not general.failures else
            f"the corrected Theorem 1 does not cover these gains: "
            f"{'; '.join(general.failures)}")
        return 1 if args.gate and general.failures else 0
    result = audit(derive(model), args.build, say)
    paths = write_files(out, report_files(result, model.source), command="audit")
    say(f"audited in {time.perf_counter() - start:.1f} s: {summary(result)}")
    for path in paths:
        print(f"wrote {path}")
    failures = result.gate_failures
    say("the corrected Theorem 1 covers these gains" if not failures else
        f"the corrected Theorem 1 does not cover these gains: {'; '.join(failures)}")
    if args.gate and failures:
        return 1
    return 1 if args.strict and result.unproven else 0


def _audit_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--gate", action="store_true",
                   help="exit 1 if the corrected Theorem 1 does not cover the model's gains: a "
                        "condition fails at them, or the audit run leaves its residual bound "
                        "(a gate for a design)")
    p.add_argument("--strict", action="store_true",
                   help="exit 1 if any step of the paper's proof is refuted, rests on a "
                        "refuted step or is not checkable (the paper's printed steps are, "
                        "whatever the gains)")
    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the compiled library the along-run checks use "
                        "(default: build)")


MULTI_MODEL = {"validate", "pipeline", "limits"}
"""Commands that take several --model files (default: the presets of the pipeline)."""


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the generated C, the libraries and the cache "
                        "(default: build)")
    p.add_argument("--record-dt", type=float, default=1e-3, metavar="SECONDS",
                   help="sample spacing of the Rerun recordings (default 0.001; the step "
                        "itself records every sample)")
    p.add_argument("--jobs", type=int, default=2,
                   help="worker processes for the cached studies (0: none)")


def _options(args: argparse.Namespace, audit: bool, replace_out: bool = True
             ) -> tuple[Options, list[Checked]]:
    """The run's options and its models, every one checked before any work (the numbers:
    :func:`check_options`)."""
    options = Options(models=tuple(args.model or ()), out=args.out,
                      build=args.build, stride=1, jobs=args.jobs, audit=audit)
    models = [_checked(p) for p in model_paths(options)]
    dt = min(m.model.dt for m in models)
    check_output(options.out, run_writes(models, audit) if replace_out else WRITES["limits"])
    checked_build(options.build)
    check_output(cache_folder(options.build), option="--build")
    return dataclass_replace(options, stride=max(1, round(args.record_dt / dt))), models


def _finish(findings: Findings) -> int:
    """Where the outputs are; exit 1 if a reference check of the generated code failed."""
    report = findings.report
    rerun = Path(sys.executable).with_name("rerun")
    print(f"report: {report}")
    made = [report.parent / rrd for p in findings.presets for rrd in p.recordings.values()]
    for rrd in made:
        print(f"view:   {rerun} {rrd}")
    if made:  # the web viewer on the first recording this run made, named in full
        first = made[0]
        print(f"        (or: {Path(sys.executable).with_name('ehbfta')} view {first.stem} "
              f"--web --out {shlex.quote(str(report.parent))} --preset "
              f"{shlex.quote(first.parent.name)})")
    if not findings.checks_pass:
        say("a reference check failed: the generated code and the derivation disagree (see "
            "the report's reference section)")
        return 1
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """Generate, compile and validate every preset against references, the paper and the
    physical benchmark; record to Rerun."""
    options, models = _options(args, audit=False)
    from .pipeline import pipeline

    return _finish(pipeline(options, models, say=say))


def cmd_pipeline(args: argparse.Namespace) -> int:
    """The main job: derive, audit, codegen, compile, validate both presets, report."""
    options, models = _options(args, audit=True)
    from .pipeline import pipeline

    return _finish(pipeline(options, models, say=say))


def cmd_limits(args: argparse.Namespace) -> int:
    """Sweep the torque limit: the tracking (and for the gear train which of the paper's
    claims reproduce) and the benchmark, against u_max."""
    options, models = _options(args, audit=False, replace_out=False)
    from .limits import limits_command, results_folder

    if args.results:  # the package's checked-in results: this command's own, by definition
        adopt(results_folder(), WRITES["limits"], "limits", option="--results")
    paths = limits_command(options, models, say, results=args.results)
    for path in paths:
        print(f"wrote {path}")
    return 0


def _limits_options(p: argparse.ArgumentParser) -> None:
    _run_options(p)
    p.add_argument("--results", action="store_true",
                   help="write the package's checked-in results (validate/results/limits.json "
                        "and .md, which the report quotes) instead of --out")


def cmd_tune(args: argparse.Namespace) -> int:
    """Search the gains on the compiled controller (CMA-ES); write them as a model file."""
    from ehbfta.validate.tuning.search import Setup

    from .tuner import tune_command

    found = _checked(args.model)
    model, spec = found.model, found.spec
    out = args.out
    if out.is_dir() or out.suffix != ".toml":
        raise UserError(f"--out {out}: allowed a model file name ending in .toml (the tuned "
                        "gains), not a folder")
    check_output(out.parent, (out.name, f"{out.stem}_report.md"))
    checked_build(args.build)
    _check_scheduler(args.scheduler)
    start = time.perf_counter()
    setup = Setup(objective=args.objective, strategy=args.strategy,
                  evaluations=args.evaluations, seed=args.seed, workers=max(1, args.jobs),
                  scheduler=args.scheduler)
    files = tune_command(model, spec, setup, args.build, out, say)
    paths = write_files(out.parent, files, command="tune")
    say(f"tuned in {time.perf_counter() - start:.0f} s")
    for path in paths:
        print(f"wrote {path}")
    return 0


def _tune_options(p: argparse.ArgumentParser) -> None:
    from ehbfta.base.names import STRATEGIES
    from ehbfta.validate.tuning import OBJECTIVES

    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the generated C, the library and the cache (default: build)")
    p.add_argument("--objective", choices=OBJECTIVES, default="tracking",
                   help="claims: the paper's claims, then the least torque; tracking: the "
                        "error against the physical benchmark under the limit (default); "
                        "causal: Exp. 1 and 2 on both references against the causal bound; "
                        "robust: the planned strategy, the same against the causal bound "
                        "plus its worst mismatched plant against the nominal one")
    p.add_argument("--strategy", choices=STRATEGIES, default="saturated",
                   help="the strategy the tracking objective tunes (default: saturated; "
                        "the robust objective tunes the planned one)")
    p.add_argument("--evaluations", type=int, default=400,
                   help="candidate gain sets to simulate, the starting gains included: the "
                        "search runs at most this many (default 400)")
    p.add_argument("--seed", type=int, default=1, help="seed of the search (default 1)")
    p.add_argument("--jobs", type=int, default=2,
                   help="workers of the local Dask cluster (default 2)")
    p.add_argument("--scheduler", default=None,
                   help="an existing Dask scheduler, tcp://HOST:PORT (default: a local "
                        "cluster of --jobs workers)")


def _check_scheduler(scheduler: str | None) -> None:
    """A --scheduler address of the right form that answers (ehbfta sweep and tune)."""
    from .sweep import check_scheduler

    if scheduler is None:
        return
    if not scheduler.startswith(("tcp://", "tls://")):
        raise UserError(f"--scheduler {scheduler}: allowed a Dask scheduler address "
                        "tcp://HOST:PORT (or tls://)")
    check_scheduler(scheduler)


def cmd_view(args: argparse.Namespace) -> int:
    """Open a run's Rerun recording in the viewer of this installation (--web: the web viewer)."""
    out = args.out
    if not re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", args.experiment):
        raise UserError(f"experiment {args.experiment!r}: allowed the name of an experiment "
                        "(letters, digits, _ . -), e.g. exp1")
    path = out / args.preset / f"{args.experiment}.rrd"
    if not path.is_file():
        found = sorted(p.stem for p in (out / args.preset).glob("*.rrd")) if (
            out / args.preset).is_dir() else []
        raise UserError(f"{path}: no such recording; allowed: the experiments of an "
                        f"`ehbfta pipeline` run in {out}: "
                        + (", ".join(found) + f" (--preset {args.preset})" if found else
                           "exp1, exp2, exp3 with --preset paper or actuator, or a model "
                           "file's own with --preset its name"))
    _check_recording(path)
    import rerun_cli

    # the viewer binary itself (the `rerun` script would run it as a child that a signal
    # to this process does not reach)
    binary = Path(rerun_cli.__file__).with_name("rerun")
    rerun = binary if binary.is_file() else Path(sys.executable).with_name("rerun")
    command = [str(rerun), "--bind", args.bind]
    if args.web:
        if args.web_port == args.grpc_port:
            raise UserError(f"--web-port {args.web_port} and --grpc-port {args.grpc_port}: "
                            "allowed: two different ports")
        for option, port in (("--web-port", args.web_port), ("--grpc-port", args.grpc_port)):
            _check_port(args.bind, port, option)
        command += ["-", "--web-viewer", "--web-viewer-port", str(args.web_port),
                    "--port", str(args.grpc_port)]
        host = ("localhost" if args.bind in ("127.0.0.1", "0.0.0.0", "::") else
                f"[{args.bind}]" if ":" in args.bind else args.bind)
        print(f"web viewer: http://{host}:{args.web_port}/?url=rerun%2Bhttp%3A%2F%2F"
              f"{host.replace(':', '%3A')}%3A{args.grpc_port}%2Fproxy", flush=True)
        # the server reads the recording on stdin from a pipe that stays open, not the file
        # (validate.output.feeder: once a source it reads ends, it keeps a core busy)
        read, write = os.pipe()
        subprocess.run([sys.executable, "-m", "ehbfta.validate.output.feeder", str(path),
                        str(write)], pass_fds=(write,), check=True)
        os.close(write)
        os.dup2(read, 0)
        os.close(read)
    elif not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise UserError("no display for the native viewer: use --web (and open the printed "
                        "address in a browser)")
    else:
        command.insert(1, str(path))
    sys.stdout.flush()
    os.execv(command[0], command)  # the viewer replaces this process: a signal reaches it


def _check_recording(path: Path) -> None:
    """Refuse a file Rerun cannot read as a recording (the viewer would show nothing and
    say nothing): it is decoded in full, which takes a fraction of a second."""
    import warnings

    from rerun.chunk import RrdReader

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. "no footer/manifest": still readable
            RrdReader(str(path)).stream().to_chunks()
    except Exception as exc:  # rerun says RuntimeError; anything else means the same here
        raise UserError(f"{path}: not a readable Rerun recording ({one_line(str(exc), 200)}); "
                        "allowed: a .rrd an `ehbfta pipeline` run wrote (run it again)"
                        ) from None


def _check_port(address: str, port: int, option: str) -> None:
    """Refuse a port another program listens on (Rerun would fail with its own errors)."""
    import socket

    family = socket.AF_INET6 if ":" in address else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as Rerun's server
        try:
            probe.bind((address, port))
        except OSError as exc:
            raise UserError(f"{option} {port}: cannot listen on {address} port {port} "
                            f"({exc.strerror}); allowed: a free port (another viewer may "
                            f"be serving there: stop it, or choose another {option})") from None


def _address(value: str) -> str:
    """--bind: an IP address (not a host name: the viewer binds what it is given)."""
    import ipaddress

    try:
        return str(ipaddress.ip_address(value))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not an IP address (e.g. 127.0.0.1, "
                                         "or 0.0.0.0 for every interface)") from None


def _view_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("experiment", help="the experiment's recording: exp1, exp2, exp3 for the "
                   "gear train, a model file's own experiment names for another plant")
    p.add_argument("--preset", default="paper",
                   help="the preset subfolder of the pipeline's output (default: paper)")
    p.add_argument("--web", action="store_true", help="serve the web viewer instead")
    p.add_argument("--web-port", type=int, default=9090, help="web viewer port (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876,
                   help="port of the recording's gRPC server (default 9876)")
    p.add_argument("--bind", type=_address, default="127.0.0.1", metavar="ADDRESS",
                   help="the address the viewer's servers listen on (default 127.0.0.1: this "
                        "machine only; 0.0.0.0: every interface, anyone who can reach it)")


def cmd_firmware(args: argparse.Namespace) -> int:
    """Run the float32 controller on an emulated Cortex-M4F (QEMU) through the model's first
    experiment (the gear train's: Exp. 1) and compare it with the host's float32 build
    (default model: the actuator preset); write
    firmware.md and firmware.json (default folder: out/firmware); exit 1 if they do not
    match."""
    from dataclasses import asdict

    from ehbfta.derivation.model import preset_path
    from ehbfta.validate.firmware import firmware_check, harness, markdown

    found = _checked(args.model or preset_path("actuator"))
    planned = harness(found.model, args.strategy, args.horizon, args.sample_period)
    out = checked_out(args.out, "firmware")
    checked_build(args.build)
    start = time.perf_counter()
    say("firmware: building for the host and the Cortex-M4, running both (QEMU)")
    check = firmware_check(planned, args.build / "firmware")
    paths = write_files(out, {"firmware.md": markdown(check), "firmware.json": json.dumps(
        asdict(check) | {"matches": check.matches}, indent=1) + "\n"}, command="firmware")
    say(f"firmware: {'matches' if check.matches else 'DOES NOT MATCH'} the host's float32 "
        f"build; {check.insn_ft} instructions per finite-time update on the M4 "
        f"({time.perf_counter() - start:.1f} s)")
    for path in paths:
        print(f"wrote {path}")
    return 0 if check.matches else 1


def _firmware_options(p: argparse.ArgumentParser) -> None:
    from ehbfta.validate.firmware import HARNESS_FLAGS

    p.add_argument("--strategy", choices=tuple(HARNESS_FLAGS), default="saturated",
                   help="the controller on the M4 (default: saturated)")
    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the builds (default: build)")
    p.add_argument("--horizon", type=float, default=None, metavar="SECONDS",
                   help="run only the experiment's first SECONDS (default: all of it)")
    p.add_argument("--sample-period", type=float, default=None, metavar="SECONDS",
                   help="run the controller every SECONDS, u held in between (a whole "
                        "multiple of the model's dt; default: every step, e.g. 0.001 for "
                        "1 kHz)")


def cmd_sweep(args: argparse.Namespace) -> int:
    """Monte Carlo over plant mismatch, sample period (zero-order hold), precision, sensor
    quantisation and noise, on Dask (default model: the actuator preset; default sweep:
    Remark 3's ±20 % within each parameter's declared range, on the model's experiments);
    writes sweep.parquet, sweep.md/.json, plots and worst.rrd to
    --out (default out/sweep)."""
    from ehbfta.derivation.model import preset_path
    from ehbfta.validate.montecarlo import load_sweep

    from .sweep import sweep_command

    model = _checked(args.model or preset_path("actuator")).model
    sweep = load_sweep(args.plan, model)
    if args.scheduler is not None and not args.scheduler.startswith(("tcp://", "tls://")):
        raise UserError(f"--scheduler {args.scheduler}: allowed a Dask scheduler address "
                        "tcp://HOST:PORT (or tls://)")
    out = checked_out(args.out, "sweep")
    _check_scheduler(args.scheduler)
    start = time.perf_counter()
    files = sweep_command(model, sweep, args.scheduler, args.workers, say)
    paths = write_files(out, files, command="sweep")
    say(f"swept {sweep.runs} runs in {time.perf_counter() - start:.0f} s")
    for path in paths:
        print(f"wrote {path}")
    return 0


def _sweep_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plan", type=Path, default=None,
                   help="sweep plan (TOML; default: the package's sweeps/default.toml)")
    p.add_argument("--scheduler", default=None,
                   help="an existing Dask scheduler, tcp://HOST:PORT (default: a local "
                        "cluster on this machine's cores)")
    p.add_argument("--workers", type=int, default=None,
                   help="workers of the local cluster (default: one per core)")


DEFAULT_OUT = {
    "derive": ("out", "output folder"),
    "audit": ("out", "output folder"),
    "codegen": ("build/generated", "folder for the generated C"),
    "validate": ("out", "output folder"),
    "pipeline": ("out", "output folder"),
    "tune": ("out/tuned.toml", "the model file of the tuned gains"),
    "limits": ("out/limits", "output folder (--results: the package's checked-in results)"),
    "view": ("out", "the folder of the pipeline run whose recording to open"),
    "firmware": ("out/firmware", "output folder"),
    "sweep": ("out/sweep", "output folder"),
}
"""Each command's own default output, and what its --out names."""

COMMANDS: dict[str, tuple[Callable[[argparse.Namespace], int], Callable]] = {
    "derive": (cmd_derive, _derive_options),
    "audit": (cmd_audit, _audit_options),
    "codegen": (cmd_codegen, lambda p: None),
    "validate": (cmd_validate, _run_options),
    "pipeline": (cmd_pipeline, _run_options),
    "tune": (cmd_tune, _tune_options),
    "limits": (cmd_limits, _limits_options),
    "view": (cmd_view, _view_options),
    "firmware": (cmd_firmware, _firmware_options),
    "sweep": (cmd_sweep, _sweep_options),
}


class _Parser(argparse.ArgumentParser):
    """argparse, with a bad option reported in one line (exit 2) like every other error."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"ehbfta: error: {self.prog}: {message} (see {self.prog} --help)",
              file=sys.stderr)
        sys.exit(2)


BOUNDS: dict[str, tuple[float, float, bool, str]] = {
    "--classic-budget": (0, 600, True, " s"),
    "--record-dt": (0, 1, True, " s"),
    "--horizon": (0, 3600, True, " s"),
    "--sample-period": (0, 0.1, True, " s"),
    "--jobs": (0, 64, False, ""),
    "--workers": (1, 64, False, ""),
    "--evaluations": (1, 100_000, False, ""),
    "--seed": (0, 2 ** 32 - 1, False, ""),
    "--web-port": (1, 65535, False, ""),
    "--grpc-port": (1, 65535, False, ""),
}
"""Every numeric option of every command: (lowest, highest, lowest excluded, unit), checked
by :func:`check_options` before any work (tests/test_bounds_and_signals.py checks that no
numeric option is missing here)."""


def check_options(args: argparse.Namespace) -> None:
    """Refuse a numeric option outside :data:`BOUNDS` (NaN and infinities included), in one
    line naming the option and its allowed range."""
    for option, (low, high, open_low, unit) in BOUNDS.items():
        value = getattr(args, option[2:].replace("-", "_"), None)
        if value is None:
            continue
        finite = isinstance(value, int) or math.isfinite(value)  # (an int may be huge)
        if not (finite and (low < value if open_low else low <= value)
                and value <= high):
            shown = repr(value) if len(repr(value)) <= 40 else f"{repr(value)[:37]}..."
            raise UserError(f"{option} = {shown}: allowed {low} {'<' if open_low else '<='} "
                            f"{option[2:]} <= {high}{unit}")


EXAMPLES = {
    "derive": ["ehbfta derive", "ehbfta derive --model my_model.toml --out my_out"],
    "audit": ["ehbfta audit", "ehbfta audit --model my_model.toml --gate   # does the proof "
              "cover my gains?"],
    "codegen": ["ehbfta codegen --model my_model.toml --out my_generated",
                "make -C my_generated"],
    "validate": ["ehbfta validate", "ehbfta validate --model my_model.toml --out my_out"],
    "pipeline": ["ehbfta pipeline", "ehbfta pipeline --model a.toml --model b.toml"],
    "tune": ["ehbfta tune --objective tracking --model derivation/presets/actuator.toml "
             "--out tuned.toml --evaluations 400"],
    "limits": ["ehbfta limits", "ehbfta limits --results   # rewrite validate/results/"],
    "view": ["ehbfta view exp1", "ehbfta view exp2 --web --out out --preset actuator"],
    "firmware": ["ehbfta firmware", "ehbfta firmware --strategy finite_time"],
    "sweep": ["ehbfta sweep", "ehbfta sweep --plan my_plan.toml --scheduler tcp://host:8786"],
}
"""What ``ehbfta COMMAND --help`` shows under "examples"."""

DEFAULT_MODEL = {"firmware": "the actuator preset", "sweep": "the actuator preset"}
"""Commands whose default model is not the paper preset."""


def _summary(doc: str) -> str:
    """A docstring's first sentence, on one line, for argparse's command list (which
    %-formats it: a literal % is doubled)."""
    text = " ".join(doc.split("\n\n")[0].split())
    first = re.split(r"(?<!Exp)\. ", text)[0]  # "Exp. 1" does not end a sentence
    return (first.rstrip(".") + ".").replace("%", "%%")


def parser() -> argparse.ArgumentParser:
    top = _Parser(prog="ehbfta", description=__doc__, epilog="examples:\n  make run    "
                  "# what the README's quick start runs: ehbfta pipeline\n  ehbfta COMMAND "
                  "--help", formatter_class=argparse.RawDescriptionHelpFormatter)
    top.add_argument("--version", action="version", version=f"ehbfta {__version__}")
    sub = top.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (func, options) in COMMANDS.items():
        p = sub.add_parser(name, help=_summary(func.__doc__), description=func.__doc__,
                           epilog="examples:\n" + "\n".join(f"  {e}" for e in EXAMPLES[name]),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        if name in MULTI_MODEL:
            p.add_argument("--model", type=Path, action="append", default=None,
                           help="model TOML file, repeatable (default: the paper and the "
                                "actuator presets)")
        else:
            p.add_argument("--model", type=Path, default=None,
                           help="model TOML file (default: "
                                f"{DEFAULT_MODEL.get(name, 'the paper preset')})")
        default, what = DEFAULT_OUT[name]
        p.add_argument("--out", type=Path, default=Path(default),
                       help=f"{what} (default: {default})")
        options(p)
        p.set_defaults(func=func)
    return top


EXIT_USER, EXIT_INTERNAL, EXIT_INTERRUPTED = 2, 3, 130
"""Exit codes: 0 success, 1 a finding the command was asked to fail on (audit --strict),
2 bad input or an unusable environment, 3 a bug of ehbfta, 130 interrupted."""


def one_line(text: str, limit: int = 500) -> str:
    """A message as one line: its non-blank lines joined (a solver's or a compiler's error
    may span several), at most ``limit`` characters."""
    line = "; ".join(part.strip() for part in str(text).splitlines() if part.strip())
    return line if len(line) <= limit else line[:limit - 3] + "..."


DISK_FULL = {errno.ENOSPC: "no space left on device", errno.EDQUOT: "disk quota exceeded",
             errno.EROFS: "read-only file system"}
"""OSErrors of a full or read-only file system: bad environment (exit 2), not a bug."""


def _disk_full(exc: BaseException) -> tuple[str, OSError | None] | None:
    """(what, the OSError) if ``exc`` or an error it came from is a :data:`DISK_FULL` one
    (a worker's comes back through the pool with its errno; a compiler's only as text)."""
    seen: set[int] = set()
    at: BaseException | None = exc
    while at is not None and id(at) not in seen:
        seen.add(id(at))
        if isinstance(at, OSError) and at.errno in DISK_FULL:
            return DISK_FULL[at.errno], at
        for code, what in DISK_FULL.items():
            if os.strerror(code) in str(at):
                return what, None
        at = at.__cause__ or at.__context__
    return None


def _full_folder(args: argparse.Namespace | None, error: OSError | None) -> tuple[str, str]:
    """(the folder to name, the option that chose it) of a :func:`_disk_full` error: the
    --out or --build the file lies in (or beside: the staging folders), else the one of
    them with the least free space."""
    options = [(opt, Path(getattr(args, dest))) for opt, dest in (("--out", "out"),
                                                                    ("--build", "build"))
               if args is not None and getattr(args, dest, None) is not None]
    name = getattr(error, "filename", None)
    if name:
        path = Path(os.path.abspath(name))
        for opt, folder in options:
            base = Path(os.path.abspath(folder))
            if path.is_relative_to(base) or (
                    path.is_relative_to(base.parent) and
                    path.relative_to(base.parent).parts[0].startswith(f".{base.name}")):
                return str(folder), opt
        return str(path.parent), "--out/--build"
    free = []
    for opt, folder in options:
        existing = Path(os.path.abspath(folder))
        while not existing.exists() and existing != existing.parent:
            existing = existing.parent
        try:
            stat = os.statvfs(existing)
        except OSError:
            continue
        free.append((stat.f_bavail * stat.f_frsize, str(folder), opt))
    return (min(free)[1], min(free)[2]) if free else ("the output folder", "--out/--build")


def _interrupted() -> int:
    """The one interrupted path (Ctrl-C, SIGTERM): every process this run started is
    killed (pool workers, Dask's, compilers), one line, exit 130."""
    processes.kill_tree(None)
    print(processes.INTERRUPTED_LINE, file=sys.stderr, flush=True)
    return EXIT_INTERRUPTED


def main(argv: list[str] | None = None) -> int:
    import signal

    in_main_thread = threading.current_thread() is threading.main_thread()
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    if in_main_thread:
        processes.handle_interrupts()
    args = None
    try:
        args = parser().parse_args(argv)
        check_options(args)
        return args.func(args)
    except KeyboardInterrupt:
        return _interrupted()
    except Exception as exc:
        if processes.interrupted():  # a solver's or a compiler's error caused by the signal
            return _interrupted()
        full = _disk_full(exc)
        if full is not None:
            folder, option = _full_folder(args, full[1])
            print(f"ehbfta: error: {folder}: {full[0]}: free space or choose another "
                  f"{option}", file=sys.stderr)
            return EXIT_USER
        if isinstance(exc, UserError):
            print(f"ehbfta: error: {one_line(str(exc))}", file=sys.stderr)
            return EXIT_USER
        if os.environ.get("EHBFTA_DEBUG"):
            raise
        # a bug: still one line, and a code of its own
        print(f"ehbfta: internal error: {type(exc).__name__}: {one_line(str(exc), 300)} (a "
              "bug; please report it with the command)", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        if in_main_thread:
            for sig, handler in before.items():
                signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
