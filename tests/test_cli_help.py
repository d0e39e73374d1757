"""What the command line says of itself: a version, examples, each command's own defaults."""

from __future__ import annotations

import argparse

import pytest

from ehbfta.base.version import __version__
from ehbfta.cli import COMMANDS, DEFAULT_OUT, main, parser

from .helpers import run_cli


def _sub(name: str) -> argparse.ArgumentParser:
    actions = [a for a in parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return actions[0].choices[name]


def test_version() -> None:
    result = run_cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"ehbfta {__version__}"


def test_the_top_level_help_is_plain_text() -> None:
    text = parser().format_help()
    assert "``" not in text and ":mod:" not in text and "both controllers" not in text
    assert "three controller strategies" in text


@pytest.mark.parametrize("name", list(COMMANDS))
def test_every_command_has_examples_and_its_own_defaults(name: str) -> None:
    text = " ".join(_sub(name).format_help().split())
    assert "examples: ehbfta " in text or "examples: make " in text
    default, _ = DEFAULT_OUT[name]
    assert f"(default: {default})" in text
    # another command's default output is not listed as this one's
    others = {d for n, (d, _) in DEFAULT_OUT.items() if d != default}
    assert not any(f"(default: {d})" in text for d in others), name


@pytest.mark.parametrize(("name", "model"), [("sweep", "actuator"), ("firmware", "actuator"),
                                             ("codegen", "paper"), ("audit", "paper")])
def test_the_default_model_is_the_one_that_runs(name: str, model: str) -> None:
    text = " ".join(_sub(name).format_help().split())
    assert f"model TOML file (default: the {model} preset)" in text


def test_a_summary_keeps_a_whole_sentence() -> None:
    """The command list shows the first sentence whole (Exp. 1 does not end it)."""
    text = " ".join(parser().format_help().split())
    assert "(the gear train's: Exp. 1) and compare it with the host's float32 build" in text


def test_help_exits_zero(capsys) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "--help"])
    assert stop.value.code == 0 and "examples:" in capsys.readouterr().out
