"""The ``ehbfta`` command line: one subcommand per pipeline stage.

Every subcommand takes ``--model FILE`` (default: the paper preset) and
``--out DIR``.  Bad input ends with one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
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

    from .pipeline import audit_along_ramp

    model = load_model(args.model)
    start = time.perf_counter()
    audit = audit_along_ramp(derive(model), model.dt)
    paths = write_files(args.out or Path("out"), report_files(audit, model.source))
    say(f"audited in {time.perf_counter() - start:.1f} s: {summary(audit)}")
    for path in paths:
        print(f"wrote {path}")
    return 1 if args.strict and audit.unproven else 0


def _audit_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--strict", action="store_true",
                   help="exit 1 if any step is refuted or not checkable")


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the generated C and the compiled library (default: build)")
    p.add_argument("--record-dt", type=float, default=1e-3, metavar="SECONDS",
                   help="sample spacing of the Rerun recordings (default 0.001; the step "
                        "itself records every sample)")
    p.add_argument("--jobs", type=int, default=2,
                   help="worker processes for the reference recomputations (0: none)")


def _options(args: argparse.Namespace, dt: float) -> Options:
    from .pipeline import Options

    return Options(model_path=args.model, out=args.out or Path("out"), build=args.build,
                   stride=max(1, round(args.record_dt / dt)), jobs=max(0, args.jobs))


def _finish(report: Path) -> int:
    print(f"report: {report}")
    for rrd in sorted(report.parent.glob("*.rrd")):
        print(f"view:   rerun {rrd}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    """Generate, compile and validate against references and the paper; record to Rerun."""
    from .pipeline import validate_command

    model = load_model(args.model)
    return _finish(validate_command(_options(args, model.dt), say=say))


def cmd_pipeline(args: argparse.Namespace) -> int:
    """The main job: derive, audit, codegen, compile, validate, report (what make run runs)."""
    from .pipeline import pipeline

    model = load_model(args.model)
    return _finish(pipeline(_options(args, model.dt), say=say))


def cmd_tune(args: argparse.Namespace) -> int:
    """Tune the gains (casadi + IPOPT) under the torque limit; write a model file."""
    from ehbfta.derivation.derive import derive
    from ehbfta.derivation.spec import build_spec
    from ehbfta.derivation.stepsize import check_step
    from ehbfta.validate.runner import build
    from ehbfta.validate.tuning.optimize import Setup
    from ehbfta.validate.tuning.study import tune_command

    model = load_model(args.model)
    spec = build_spec(derive(model))
    check_step(spec)
    out = args.out or Path("out/tuned.toml")
    start = time.perf_counter()
    lib = build(spec, args.build)
    files = tune_command(model, spec, lib, out, Setup(max_iter=args.max_iter), say)
    paths = write_files(out.parent, files)
    say(f"tuned in {time.perf_counter() - start:.0f} s")
    for path in paths:
        print(f"wrote {path}")
    return 0


def _tune_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--build", type=Path, default=Path("build"),
                   help="folder for the generated C and the compiled library (default: build)")
    p.add_argument("--max-iter", type=int, default=30,
                   help="IPOPT iterations per penalty stage, three times that for the last "
                        "(default 30)")


COMMANDS: dict[str, tuple[Callable[[argparse.Namespace], int], Callable]] = {
    "derive": (cmd_derive, _derive_options),
    "audit": (cmd_audit, _audit_options),
    "codegen": (cmd_codegen, lambda p: None),
    "validate": (cmd_validate, _run_options),
    "pipeline": (cmd_pipeline, _run_options),
    "tune": (cmd_tune, _tune_options),
}


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="ehbfta", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True)
    for name, (func, options) in COMMANDS.items():
        p = sub.add_parser(name, help=func.__doc__.splitlines()[0],
                           description=func.__doc__)
        p.add_argument("--model", type=Path, default=None,
                       help="model TOML file (default: the paper preset)")
        p.add_argument("--out", type=Path, default=None,
                       help="output folder (default: out; build/generated for codegen); "
                            "for tune, the gains file (default: out/tuned.toml)")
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
