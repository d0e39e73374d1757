"""Progress: lines always, a bar only on a terminal, nothing for library callers."""

from __future__ import annotations

import io

from ehbfta.base.progress import Terminal, counter, quiet


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _stage(say) -> None:
    step = counter(say, "stage", 3)
    for i in range(3):
        say(f"part {i}")
        step()


def test_a_terminal_gets_lines_and_a_bar() -> None:
    stream = _Tty()
    _stage(Terminal(stream))
    text = stream.getvalue()
    assert all(f"[ehbfta] part {i}" in text for i in range(3))
    assert "stage:" in text and "/3 [" in text  # tqdm: "stage:  33%|###3 | 1/3 [..."


def test_a_pipe_gets_the_lines_only() -> None:
    stream = io.StringIO()
    _stage(Terminal(stream))
    assert stream.getvalue().splitlines() == [f"[ehbfta] part {i}" for i in range(3)]


def test_library_callers_see_nothing(capsys) -> None:
    _stage(quiet)
    assert capsys.readouterr() == ("", "")
