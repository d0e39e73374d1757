"""The ``ehbfta`` command line: one subcommand per pipeline stage.

Every subcommand takes ``--model FILE`` (default: the paper preset) and
``--out DIR``.  Bad input ends with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from ehbfta.derivation.errors import UserError
from ehbfta.derivation.files import write_files
from ehbfta.derivation.model import load_model

if TYPE_CHECKING:
    from .pipeline import Options


def say(message: str) -> None:
    """Progress on the terminal (stderr, so stdout carries only results)."""
    print(f"[ehbfta] {message}", file=sys.stderr, flush=True)


def cmd_derive(args: argparse.Namespace) -> int:
    """Derive the plant and both controllers; write derivation.md and derivation.json."""
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.report import (
        build_report,
        complexity_markdown,
        ehb_complexity,
        report_files,
    )

    model = load_model(args.model)
    start = time.perf_counter()
    deriv = derive(model)
    say(f"derived the EHB instance in {time.perf_counter() - start:.2f} s")
    table = ehb_complexity(deriv, budget_s=args.classic_budget)
    report = build_report(deriv, table)
    paths = write_files(args.out or Path("out"), report_files(report))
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
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.spec import build_spec

    model = load_model(args.model)
    start = time.perf_counter()
    files = generate(build_spec(derive(model)))
    out = args.out if args.out is not None else Path("build/generated")
    write_files(out, files)
    say(f"generated {len(files)} files in {time.perf_counter() - start:.2f} s")
    print(f"wrote {out}/ ({', '.join(sorted(files))})")
    return 0


def cmd_audit(args: argparse.Namespace) -> int:
    """Audit the paper's stability proof step by step; write audit.md and audit.json."""
    from ehbfta.derivation.audit.report import report_files, summary
    from ehbfta.derivation.derive import derive

    from .pipeline import audit

    model = load_model(args.model)
    start = time.perf_counter()
    result = audit(derive(model), args.build, say)
    paths = write_files(args.out or Path("out"), report_files(result, model.source))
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


def _options(args: argparse.Namespace, audit: bool) -> Options:
    from .pipeline import Options, model_paths

    options = Options(models=tuple(args.model or ()), out=args.out or Path("out"),
                      build=args.build, stride=1, jobs=max(0, args.jobs), audit=audit)
    dt = min(load_model(p).dt for p in model_paths(options))
    if not (math.isfinite(args.record_dt) and args.record_dt > 0):
        raise UserError(f"--record-dt = {args.record_dt!r}: allowed a spacing > 0 s")
    return replace(options, stride=max(1, round(args.record_dt / dt)))


def _finish(report: Path) -> int:
    rerun = Path(sys.executable).with_name("rerun")
    print(f"report: {report}")
    for rrd in sorted(report.parent.glob("*/*.rrd")):
        print(f"view:   {rerun} {rrd}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """Generate, compile and validate every preset against references, the paper and the
    physical benchmark; record to Rerun."""
    from .pipeline import pipeline

    return _finish(pipeline(_options(args, audit=False), say=say))


def cmd_pipeline(args: argparse.Namespace) -> int:
    """The main job: derive, audit, codegen, compile, validate both presets, report."""
    from .pipeline import pipeline

    return _finish(pipeline(_options(args, audit=True), say=say))


def cmd_limits(args: argparse.Namespace) -> int:
    """Sweep the torque limit: which claims reproduce, and the benchmark, against u_max."""
    from .limits import limits_command

    paths = limits_command(_options(args, audit=False), say)
    for path in paths:
        print(f"wrote {path}")
    return 0


def cmd_tune(args: argparse.Namespace) -> int:
    """Search the gains on the compiled controller (CMA-ES); write them as a model file."""
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.spec import build_spec
    from ehbfta.derivation.stepsize import check_step
    from ehbfta.validate.tuning.search import Setup

    from .tune import tune_command

    model = load_model(args.model)
    spec = build_spec(derive(model))
    check_step(spec)
    if args.evaluations < 1:
        raise UserError(f"--evaluations = {args.evaluations}: allowed >= 1")
    out = args.out or Path("out/tuned.toml")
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
    from ehbfta.derivation.derive import STRATEGIES
    from ehbfta.validate.tuning.search import OBJECTIVES

    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the generated C, the library and the cache (default: build)")
    p.add_argument("--objective", choices=OBJECTIVES, default="tracking",
                   help="claims: the paper's claims, then the least torque; tracking: the "
                        "error against the physical benchmark under the limit (default)")
    p.add_argument("--strategy", choices=tuple(STRATEGIES), default="saturated",
                   help="the strategy the tracking objective tunes (default: saturated)")
    p.add_argument("--evaluations", type=int, default=400,
                   help="candidate gain sets to simulate (default 400)")
    p.add_argument("--seed", type=int, default=1, help="seed of the search (default 1)")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")


COMMANDS: dict[str, tuple[Callable[[argparse.Namespace], int], Callable]] = {
    "derive": (cmd_derive, _derive_options),
    "audit": (cmd_audit, _audit_options),
    "codegen": (cmd_codegen, lambda p: None),
    "validate": (cmd_validate, _run_options),
    "pipeline": (cmd_pipeline, _run_options),
    "tune": (cmd_tune, _tune_options),
    "limits": (cmd_limits, _run_options),
}


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="ehbfta", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True)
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
        p.add_argument("--out", type=Path, default=None,
                       help="output folder (default: out; build/generated for codegen; "
                            "validate/results for limits); for tune, the gains file "
                            "(default: out/tuned.toml)")
        options(p)
        p.set_defaults(func=func)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.func(args)
    except UserError as exc:
        print(f"ehbfta: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
