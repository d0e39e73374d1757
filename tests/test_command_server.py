"""The tests' command server (tests/cli_server.py) gives what a fresh ``python -m ehbfta``
gives: the same exit status, output and files, in the command's working folder and
environment."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from .helpers import run_cli

CASES = {
    "the version, exit 0": ("--version",),
    "a bad option, exit 2": ("tune", "--objective", "bogus"),
    # relative folders (the working folder) and CC=false (the environment): exit 2
    "a compiler that fails": ("validate", "--out", "o", "--build", "b"),
}


def _seen(result, cwd: Path) -> tuple:
    """What a user sees of a run: exit status, output (the folder and the seconds it took
    left out) and the files it left."""
    def plain(text: str) -> str:
        return re.sub(r"\d+(\.\d+)? s\b", "N s", text.replace(str(cwd), "CWD"))
    return (result.returncode, plain(result.stdout), plain(result.stderr),
            sorted(str(p.relative_to(cwd)) for p in cwd.rglob("*")))


@pytest.mark.parametrize("case", CASES)
def test_a_forked_command_is_a_fresh_one(case: str, tmp_path: Path) -> None:
    seen = {}
    for fresh in (True, False):
        cwd = tmp_path / ("fresh" if fresh else "forked")
        cwd.mkdir()
        seen[fresh] = _seen(run_cli(*CASES[case], cwd=cwd, env={"CC": "false"}, fresh=fresh),
                            cwd)
    assert seen[True] == seen[False]
    assert seen[True][0] == (0 if case.endswith("exit 0") else 2), seen[True]
