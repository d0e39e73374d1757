"""Small helpers shared by tests: running the CLI, editing the paper preset."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from ehbfta.derivation.model import preset_path


def run_cli(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``ehbfta`` in a subprocess (as a user would) and capture its output."""
    return subprocess.run([sys.executable, "-m", "ehbfta", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, check=False)


def preset_with(tmp_path: Path, name: str = "model.toml", **edits: str) -> Path:
    """The paper preset with ``key = value`` lines replaced (``key=None`` deletes the line).

    Keys are written ``section__key``, e.g. ``plant__J_l="0.0"``.
    """
    text = preset_path().read_text()
    for dotted, value in edits.items():
        section, key = dotted.split("__")
        block = re.search(rf"^\[{section}\]\n(.*?)(?=^\[|\Z)", text, re.M | re.S)
        assert block, section
        body = block.group(1)
        line = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M)
        if value is None:
            new = line.sub("", body)
        elif line.search(body):
            new = line.sub(f"{key} = {value}", body)
        else:
            new = f"{key} = {value}\n" + body
        text = text[:block.start(1)] + new + text[block.end(1):]
    path = tmp_path / name
    path.write_text(text)
    return path
