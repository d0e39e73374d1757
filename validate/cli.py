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

from derivation.errors import UserError
from derivation.files import write_files
from derivation.model import load_model


def _progress(message: str) -> None:
    print(f"[ehbfta] {message}", file=sys.stderr, flush=True)


def cmd_derive(args: argparse.Namespace) -> int:
    """Derive the plant and both controllers; write derivation.md and derivation.json."""
    from derivation.derive import derive
    from derivation.report import build_report, complexity_markdown, ehb_complexity, report_files

    model = load_model(args.model)
    start = time.perf_counter()
    deriv = derive(model)
    _progress(f"derived the EHB instance in {time.perf_counter() - start:.2f} s")
    table = ehb_complexity(deriv, budget_s=args.classic_budget)
    report = build_report(deriv, table)
    paths = write_files(args.out or Path("out"), report_files(report))
    print(complexity_markdown(table))
    for path in paths:
        print(f"wrote {path}")
    return 0


def cmd_codegen(args: argparse.Namespace) -> int:
    """Generate the controller and integrator C code (default folder: build/generated)."""
    from codegen.emit import generate
    from derivation.derive import derive
    from derivation.spec import build_spec

    model = load_model(args.model)
    start = time.perf_counter()
    files = generate(build_spec(derive(model)))
    out = args.out if args.out is not None else Path("build/generated")
    write_files(out, files)
    _progress(f"generated {len(files)} files in {time.perf_counter() - start:.2f} s")
    print(f"wrote {out}/ ({', '.join(sorted(files))})")
    return 0


COMMANDS: dict[str, tuple[Callable[[argparse.Namespace], int], Callable]] = {}


def _derive_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--classic-budget", type=float, default=3.0, metavar="SECONDS",
                   help="time allowed for the next order of the classic (unfiltered) "
                        "design in the complexity table (default 3)")


COMMANDS["derive"] = (cmd_derive, _derive_options)
COMMANDS["codegen"] = (cmd_codegen, lambda p: None)


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="ehbfta", description=__doc__.splitlines()[0])
    sub = top.add_subparsers(dest="command", required=True)
    for name, (func, options) in COMMANDS.items():
        p = sub.add_parser(name, help=func.__doc__.splitlines()[0],
                           description=func.__doc__)
        p.add_argument("--model", type=Path, default=None,
                       help="model TOML file (default: the paper preset)")
        p.add_argument("--out", type=Path, default=None,
                       help="output folder (default: out; build/generated for codegen)")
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
