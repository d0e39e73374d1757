"""Seeded fuzz of model files through the command line (used by the tests and `make bench`).

Each case is one random mutation of a preset (a value, a type, a key, a byte) run through
``ehbfta codegen`` in process; every outcome must be success (exit 0) or one line
``ehbfta: error: …`` with exit 2, and nothing may be written outside the case's --out.
"""

from __future__ import annotations

import io
import math
import os
import random
from collections import Counter
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

from ehbfta import cli
from ehbfta.derivation.model import preset_path


def mutate(text: str, rng: random.Random) -> str:
    """One random mutation of a model file: a value, a key, a type, a byte."""
    lines = text.splitlines()
    value_lines = [i for i, line in enumerate(lines) if "=" in line and not line.startswith("#")]
    i = rng.choice(value_lines)
    key, _, _ = lines[i].partition("=")
    kind = rng.randrange(6)
    if kind == 0:
        lines[i] = f"{key}= {rng.choice(['0', '-1', '1e400', '1e-400', 'nan', 'inf', '1e13'])}"
    elif kind == 1:
        lines[i] = key + "= " + rng.choice(["true", '"x"', "[]", "{}", "[1, 2]", "[[1]]"])
    elif kind == 2:
        lines[i] = f"{key.strip()}_typo = 1.0"
    elif kind == 3:
        del lines[i]
    elif kind == 4:
        lines[i] = f"{key}= {rng.uniform(-10, 10) * 10 ** rng.randint(-15, 15)!r}"
    else:
        pos = rng.randrange(len(lines[i]) + 1)
        lines[i] = lines[i][:pos] + rng.choice(["[", "]", "=", "\"", "\\", "é"]) + lines[i][pos:]
    return "\n".join(lines) + "\n"


def fuzz_cli(cases: int, seed: int, folder: Path) -> Counter:
    """Run ``cases`` mutants through ``ehbfta codegen``; raise AssertionError on the first
    outcome that breaks the promise; return the count of "generated" and "refused"."""
    rng = random.Random(seed)
    text = preset_path().read_text()
    outcomes: Counter = Counter()
    here = Path.cwd()
    for k in range(cases):
        case = folder / f"case{k}"
        case.mkdir()
        (case / "model.toml").write_text(mutate(text, rng), encoding="utf-8")
        err = io.StringIO()
        os.chdir(case)  # anything written outside --out would land here
        try:
            with redirect_stderr(err), redirect_stdout(io.StringIO()):
                code = cli.main(["codegen", "--model", "model.toml", "--out", "out"])
        finally:
            os.chdir(here)
        lines = err.getvalue().strip().splitlines()
        left = sorted(p.name for p in case.iterdir())
        if code == 0:
            assert left == ["model.toml", "out"], (k, left)
            outcomes["generated"] += 1
        else:
            assert code == cli.EXIT_USER, (k, code, err.getvalue()[-2000:])
            assert len(lines) == 1 and lines[0].startswith("ehbfta: error:"), (k, lines)
            assert len(lines[0]) < 600, (k, lines[0][:200])
            assert left == ["model.toml"], (k, left)
            outcomes["refused"] += 1
    return outcomes


OPTION_VALUES = ("nan", "-nan", "inf", "-inf", "1e400", "-1e400", "-5", "-1", "0", "-0",
                 "0.0", "1e-320", "1", "2", "64", "65", "600", "601", "65535", "65536",
                 "99999", "1e6", "4294967296", "1" + "0" * 40, "-" + "9" * 30, "0x10", "",
                 "1e", "五", "3.5")
"""Values tried for every numeric option: NaN, infinities, negatives, huge, at and just
past every bound of :data:`ehbfta.cli.BOUNDS`, and not numbers at all."""


def numeric_options() -> dict[str, list[str]]:
    """Every command's options that take a number (int or float), by command."""
    import argparse

    found: dict[str, list[str]] = {}
    sub = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))
    for name, p in sub.choices.items():
        found[name] = [a.option_strings[0] for a in p._actions
                       if a.type in (int, float) and a.option_strings]
    return found


def _types(command: str, option: str) -> set[type]:
    """The type a command's option converts its value with, as a set."""
    import argparse

    sub = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {a.type for a in sub.choices[command]._actions if option in a.option_strings}


def fuzz_options(cases: int, seed: int, folder: Path) -> Counter:
    """Run ``cases`` random (command, numeric option, value) triples in process, with a
    model file that does not exist: a value the option's bounds refuse must be named in
    one line (exit 2) before anything else is looked at, any other must get as far as the
    model file's error (exit 2 too); never exit 3, never a traceback, nothing written."""
    rng = random.Random(seed)
    commands = {c: opts for c, opts in numeric_options().items() if opts}
    outcomes: Counter = Counter()
    missing = folder / "no-such-model.toml"
    for k in range(cases):
        command = rng.choice(sorted(commands))
        option = rng.choice(commands[command])
        value = rng.choice((*OPTION_VALUES, repr(rng.uniform(-1e3, 1e3)),
                            str(rng.randint(-10 ** 6, 10 ** 6))))
        out = folder / f"out{k}" / ("tuned.toml" if command == "tune" else "")
        extra = ["exp1"] if command == "view" else []
        err = io.StringIO()
        with redirect_stderr(err), redirect_stdout(io.StringIO()):
            try:
                code = cli.main([command, *extra, f"{option}={value}", "--model", str(missing),
                                 "--out", str(out)])
            except SystemExit as exc:  # argparse: not a number at all
                code = exc.code
        lines = err.getvalue().strip().splitlines()
        assert code == cli.EXIT_USER, (command, option, value, code, err.getvalue()[-1500:])
        assert len(lines) == 1 and lines[0].startswith("ehbfta: error:"), (
            command, option, value, lines)
        assert "Traceback" not in err.getvalue()
        assert not (folder / f"out{k}").exists(), (command, option, value)
        kind = _types(command, option).pop()
        try:
            number = kind(value)
        except ValueError:
            number = None  # argparse refuses it, naming the option
        low, high, open_low, _ = cli.BOUNDS[option]
        inside = number is not None and (kind is int or math.isfinite(number)) and (
            low < number if open_low else low <= number) and number <= high
        if number is not None and (number != number or abs(number) == math.inf
                                   or number < 0):
            inside = False  # no count, size, time or port is negative, infinite or NaN
        if not inside:
            assert option in lines[0], (command, option, value, lines[0])
            outcomes["refused"] += 1
        else:  # in bounds: it got as far as the next check (the model file, or view's file)
            assert "no-such-model.toml" in lines[0] or "no such recording" in lines[0], (
                command, option, value, lines[0])
            outcomes["accepted"] += 1
    return outcomes
