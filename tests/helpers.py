"""Small helpers shared by tests: running the CLI, editing the paper preset, reading a
recording back."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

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


def read_series(path: str | Path, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(time in s, values) of one scalar series of a recording, in time order."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    from ehbfta.validate.output.recording import TIMELINE

    chunks = RrdReader(str(path)).stream().filter(
        content=entity, has_timeline=TIMELINE, components="Scalars:scalars").to_chunks()
    times, values = [], []
    for chunk in chunks:
        batch = chunk.to_record_batch()
        times.append(batch.column(TIMELINE).cast(pa.int64()).to_numpy())
        values.append(batch.column("Scalars:scalars").flatten().to_numpy())
    t, v = np.concatenate(times), np.concatenate(values)
    order = np.argsort(t, kind="stable")
    return t[order] / 1e9, v[order]


def read_table(path: Path) -> list[dict]:
    """The rows of a sweep's parquet table."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()
