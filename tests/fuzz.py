"""Seeded fuzz of model files through the command line (used by the tests and `make bench`).

Each case is one random mutation of a preset (a value, a type, a key, a byte) run through
``ehbfta codegen`` in process; every outcome must be success (exit 0) or one line
``ehbfta: error: …`` with exit 2, and nothing may be written outside the case's --out.
"""

from __future__ import annotations

import io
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
