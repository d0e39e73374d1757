"""The ``ehbfta`` command line: one subcommand per pipeline stage.

Every subcommand takes ``--model FILE`` (default: the paper preset) and
``--out DIR``.  Bad input ends with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import replace as dataclass_replace
from pathlib import Path
from typing import TYPE_CHECKING

from ehbfta.base.errors import UserError
from ehbfta.base.files import check_output, write_files
from ehbfta.base.names import cache_folder
from ehbfta.base.progress import Terminal
from ehbfta.options import Checked, Options, checked, model_paths

if TYPE_CHECKING:
    from ehbfta.validate.report import Findings


def checked_out(out: Path, replace: bool = False) -> Path:
    """An output folder that can take this command's files: checked before any work."""
    check_output(out, replace)
    return out


say = Terminal()
"""Progress on the terminal (stderr, so stdout carries only results)."""


def cmd_derive(args: argparse.Namespace) -> int:
    """Derive the plant and both controllers; write derivation.md and derivation.json."""
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.report import (
        build_report,
        complexity_markdown,
        ehb_complexity,
        report_files,
    )

    model = checked(args.model).model
    out = checked_out(args.out)
    start = time.perf_counter()
    deriv = derive(model)
    say(f"derived the EHB instance in {time.perf_counter() - start:.2f} s")
    table = ehb_complexity(deriv, budget_s=args.classic_budget)
    report = build_report(deriv, table)
    paths = write_files(out, report_files(report))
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

    found = checked(args.model)
    out = checked_out(args.out)
    start = time.perf_counter()
    files = generate(found.spec)
    old = out / "ehb_manifest.json"
    if old.is_file():
        try:
            before = json.loads(old.read_text())
        except ValueError:
            before = {}
        summary = changes(before, json.loads(files["ehb_manifest.json"]))
        for line in summary or ["no change to any function or layout"]:
            say(f"codegen: {line}")
    write_files(out, files)
    say(f"generated {len(files)} files in {time.perf_counter() - start:.2f} s")
    print(f"wrote {out}/ ({', '.join(sorted(files))})")
    return 0


def cmd_audit(args: argparse.Namespace) -> int:
    """Audit the paper's stability proof step by step; write audit.md and audit.json."""
    from ehbfta.derivation.audit.report import report_files, summary
    from ehbfta.derivation.derive import derive

    from .proof import audit

    model = checked(args.model).model
    out = checked_out(args.out)
    start = time.perf_counter()
    result = audit(derive(model), args.build, say)
    paths = write_files(out, report_files(result, model.source))
    say(f"audited in {time.perf_counter() - start:.1f} s: {summary(result)}")
    for path in paths:
        print(f"wrote {path}")
    return 1 if args.strict and result.unproven else 0


def _audit_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--strict", action="store_true",
                   help="exit 1 if any step is refuted, rests on a refuted step or is not "
                        "checkable")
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
    """The run's options and its models, every one checked before any work."""
    if not (math.isfinite(args.record_dt) and 0 < args.record_dt <= 1):
        raise UserError(f"--record-dt = {args.record_dt!r}: allowed 0 < spacing <= 1 s")
    if args.jobs < 0:
        raise UserError(f"--jobs = {args.jobs}: allowed >= 0")
    options = Options(models=tuple(args.model or ()), out=args.out,
                      build=args.build, stride=1, jobs=args.jobs, audit=audit)
    models = [checked(p) for p in model_paths(options)]
    dt = min(m.model.dt for m in models)
    check_output(options.out, replace=replace_out)
    check_output(cache_folder(options.build))
    return dataclass_replace(options, stride=max(1, round(args.record_dt / dt))), models


def _finish(findings: Findings) -> int:
    """Where the outputs are; exit 1 if a reference check of the generated code failed."""
    report = findings.report
    rerun = Path(sys.executable).with_name("rerun")
    print(f"report: {report}")
    for rrd in sorted(report.parent.glob("*/*.rrd")):
        print(f"view:   {rerun} {rrd}")
    print(f"        (or: {Path(sys.executable).with_name('ehbfta')} view exp1 --web)")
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
    """Sweep the torque limit: which claims reproduce, and the benchmark, against u_max."""
    options, models = _options(args, audit=False, replace_out=False)
    from .limits import limits_command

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

    from .tune import tune_command

    found = checked(args.model)
    model, spec = found.model, found.spec
    if args.evaluations < 1:
        raise UserError(f"--evaluations = {args.evaluations}: allowed >= 1")
    out = args.out
    if out.is_dir() or out.suffix != ".toml":
        raise UserError(f"--out {out}: allowed a model file name ending in .toml (the tuned "
                        "gains), not a folder")
    check_output(out.parent, replace=False)
    start = time.perf_counter()
    setup = Setup(objective=args.objective, strategy=args.strategy,
                  evaluations=args.evaluations, seed=args.seed, workers=max(1, args.jobs))
    files = tune_command(model, spec, setup, args.build, out, say)
    paths = write_files(out.parent, files)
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
                        "causal: Exp. 1 and 2 on both references against the causal bound")
    p.add_argument("--strategy", choices=STRATEGIES, default="saturated",
                   help="the strategy the tracking objective tunes (default: saturated)")
    p.add_argument("--evaluations", type=int, default=400,
                   help="candidate gain sets to simulate (default 400)")
    p.add_argument("--seed", type=int, default=1, help="seed of the search (default 1)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")


def cmd_view(args: argparse.Namespace) -> int:
    """Open a run's Rerun recording in the viewer of this installation (--web: the web viewer)."""
    out = args.out
    path = out / args.preset / f"{args.experiment}.rrd"
    if not path.is_file():
        raise UserError(f"{path}: no such recording; allowed: the experiments of an "
                        f"`ehbfta pipeline` run in {out} (exp1, exp2, exp3; --preset paper or "
                        "actuator)")
    import rerun_cli

    # the viewer binary itself (the `rerun` script would run it as a child that a signal
    # to this process does not reach)
    binary = Path(rerun_cli.__file__).with_name("rerun")
    rerun = binary if binary.is_file() else Path(sys.executable).with_name("rerun")
    command = [str(rerun), str(path)]
    if args.web:
        command += ["--web-viewer", "--web-viewer-port", str(args.web_port),
                    "--port", str(args.grpc_port)]
        print(f"web viewer: http://localhost:{args.web_port}/?url=rerun%2Bhttp%3A%2F%2F"
              f"localhost%3A{args.grpc_port}%2Fproxy", flush=True)
    elif not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise UserError("no display for the native viewer: use --web (and open the printed "
                        "address in a browser)")
    sys.stdout.flush()
    os.execv(command[0], command)  # the viewer replaces this process: a signal reaches it


def _view_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("experiment", choices=("exp1", "exp2", "exp3"))
    p.add_argument("--preset", default="paper",
                   help="the preset subfolder of the pipeline's output (default: paper)")
    p.add_argument("--web", action="store_true", help="serve the web viewer instead")
    p.add_argument("--web-port", type=int, default=9090, help="web viewer port (default 9090)")
    p.add_argument("--grpc-port", type=int, default=9876,
                   help="port of the recording's gRPC server (default 9876)")


def cmd_firmware(args: argparse.Namespace) -> int:
    """Run the float32 controller on an emulated Cortex-M4F (QEMU) through Exp. 1 and
    compare it with the host's float32 build (default model: the actuator preset); write
    firmware.md and firmware.json (default folder: out/firmware); exit 1 if they do not
    match."""
    from dataclasses import asdict

    from ehbfta.derivation.model import preset_path
    from ehbfta.validate.firmware import firmware_check, markdown

    found = checked(args.model or preset_path("actuator"))
    out = checked_out(args.out)
    start = time.perf_counter()
    say("firmware: building for the host and the Cortex-M4, running both (QEMU)")
    check = firmware_check(found.spec, args.build / "firmware", args.strategy)
    paths = write_files(out, {"firmware.md": markdown(check), "firmware.json": json.dumps(
        asdict(check) | {"matches": check.matches}, indent=1) + "\n"})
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


def cmd_sweep(args: argparse.Namespace) -> int:
    """Monte Carlo over plant mismatch, sample period (zero-order hold), precision, sensor
    quantisation and noise, on Dask (default model: the actuator preset; default sweep:
    Remark 3's ±20 %); writes sweep.parquet, sweep.md/.json, plots and worst.rrd to
    --out (default out/sweep)."""
    from ehbfta.derivation.model import preset_path
    from ehbfta.validate.montecarlo import load_sweep

    from .sweep import default_plan, sweep_command

    model = checked(args.model or preset_path("actuator")).model
    sweep = load_sweep(args.plan or default_plan(), model)
    if args.workers is not None and not 1 <= args.workers <= 512:
        raise UserError(f"--workers = {args.workers}: allowed 1 <= workers <= 512")
    if args.scheduler is not None and not args.scheduler.startswith(("tcp://", "tls://")):
        raise UserError(f"--scheduler {args.scheduler}: allowed a Dask scheduler address "
                        "tcp://HOST:PORT (or tls://)")
    out = checked_out(args.out)
    start = time.perf_counter()
    files = sweep_command(model, sweep, args.scheduler, args.workers, say)
    paths = write_files(out, files)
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


def parser() -> argparse.ArgumentParser:
    top = _Parser(prog="ehbfta", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (func, options) in COMMANDS.items():
        p = sub.add_parser(name, help=func.__doc__.splitlines()[0],
                           description=func.__doc__)
        if name in MULTI_MODEL:
            p.add_argument("--model", type=Path, action="append", default=None,
                           help="model TOML file, repeatable (default: the paper and the "
                                "actuator presets)")
        else:
            p.add_argument("--model", type=Path, default=None,
                           help="model TOML file (default: the paper preset)")
        default, what = DEFAULT_OUT[name]
        p.add_argument("--out", type=Path, default=Path(default),
                       help=f"{what} (default: {default})")
        options(p)
        p.set_defaults(func=func)
    return top


EXIT_USER, EXIT_INTERNAL, EXIT_INTERRUPTED = 2, 3, 130
"""Exit codes: 0 success, 1 a finding the command was asked to fail on (audit --strict),
2 bad input or an unusable environment, 3 a bug of ehbfta, 130 interrupted."""


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except UserError as exc:
        print(f"ehbfta: error: {exc}", file=sys.stderr)
        return EXIT_USER
    except KeyboardInterrupt:
        print("ehbfta: interrupted; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: still one line, and a code of its own
        if os.environ.get("EHBFTA_DEBUG"):
            raise
        print(f"ehbfta: internal error: {type(exc).__name__}: {str(exc)[:300]} (a bug; "
              "please report it with the command)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
