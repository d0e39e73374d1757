"""Progress reports: what every long stage tells the user as it goes.

A stage reports through a ``Say``: called with a one-line message, and, for a stage of
known length, asked for a counter with :func:`counter`.  Library callers pass
:func:`quiet` and see nothing; the command line passes a :class:`Terminal`, which prints
the messages on stderr and, when stderr is a terminal, draws a tqdm bar for each counted
stage (no bar when the output goes to a file or a pipe: only the lines).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TextIO

Say = Callable[[str], None]
Step = Callable[[], None]


def quiet(_message: str) -> None:
    """No progress output (the default for library callers)."""


def counter(say: Say, desc: str, total: int) -> Step:
    """One call per finished step of a stage of ``total`` steps: a bar where ``say`` draws
    one, nothing otherwise."""
    make = getattr(say, "counter", None)
    return make(desc, total) if make is not None else _no_step


def _no_step() -> None:
    """A step nobody counts."""


class Terminal:
    """Messages on ``stream`` as ``[ehbfta] …`` lines; bars only on an interactive one."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream
        self._bar = None

    @property
    def stream(self) -> TextIO:
        """The given stream, or whatever ``sys.stderr`` is at the time of the call."""
        return self._stream or sys.stderr

    def __call__(self, message: str) -> None:
        line = f"[ehbfta] {message}"
        if self._bar is not None:
            self._bar.write(line, file=self.stream)
        else:
            print(line, file=self.stream, flush=True)

    def counter(self, desc: str, total: int) -> Step:
        """A tqdm bar of ``total`` steps that closes itself at the last one."""
        if not self.stream.isatty() or total <= 0:
            return _no_step
        from tqdm import tqdm

        if self._bar is not None:
            self._bar.close()
        bar = tqdm(total=total, desc=desc, file=self.stream, leave=False, unit="step",
                   dynamic_ncols=True)
        self._bar = bar

        def step() -> None:
            bar.update(1)
            if bar.n >= total:
                bar.close()
                if self._bar is bar:
                    self._bar = None

        return step
