"""Small helpers shared by tests: running the CLI, editing the paper preset, reading a
recording back, serving one in the web viewer."""

from __future__ import annotations

import contextlib
import dataclasses
import os
import re
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ehbfta.base.cache import SHARED
from ehbfta.derivation.model import MAGNITUDE, Model, preset_path
from ehbfta.derivation.plant import Plant, build_plant, gear_train


def run_cli(*args: str | Path, cwd: Path | None = None, shared_results: bool = True,
            tmpdir: Path | None = None) -> subprocess.CompletedProcess:
    """Run ``ehbfta`` in a subprocess (as a user would) and capture its output.

    The command shares the run's result cache (``conftest.RESULTS_FOR_COMMANDS``) unless
    ``shared_results`` is False: a test of what a cold run computes must say so.
    ``tmpdir``: the command's TMPDIR (to see what it leaves there)."""
    env = dict(os.environ) | ({"TMPDIR": str(tmpdir)} if tmpdir is not None else {})
    shared = env.pop("EHBFTA_TEST_RESULT_CACHE", None)
    if shared and shared_results:
        env[SHARED] = shared
    return subprocess.run([sys.executable, "-m", "ehbfta", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, check=False, env=env)


def preset_with(tmp_path: Path, name: str = "model.toml", source: Path | None = None,
                **edits: str | None) -> Path:
    """The paper preset (or ``source``) with ``key = value`` lines replaced (``key=None``
    deletes the line).

    Keys are written ``section__key``, e.g. ``plant__J_l="0.0"``; in a file that writes
    the plant as equations, ``plant__<name>`` edits the value of parameter <name> and
    ``plant__u_max`` the input's limit.
    """
    text = (source or preset_path()).read_text()
    equations = not re.search(r"^\[plant\]", text, re.M)
    for dotted, value in edits.items():
        section, key = dotted.split("__")
        if equations and section == "plant":
            section, key = ("input", "limit") if key == "u_max" else ("parameters", key)
        block = re.search(rf"^\[{section}\]\n(.*?)(?=^\[|\Z)", text, re.M | re.S)
        assert block, section
        body = block.group(1)
        line = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M)
        if section == "parameters" and value is not None:
            new = re.sub(rf"^({re.escape(key)} = {{ value = )[^,]*", rf"\g<1>{value}", body,
                         flags=re.M)
        elif value is None:
            new = line.sub("", body)
        elif line.search(body):
            new = line.sub(f"{key} = {value}", body)
        else:
            new = f"{key} = {value}\n" + body
        text = text[:block.start(1)] + new + text[block.end(1):]
    path = tmp_path / name
    path.write_text(text)
    return path


EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
"""The shipped example model files."""

TABLES = Path(__file__).parent / "paper_tables.toml"
"""The paper preset in the paper's [plant]/[dead_zone] layout."""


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


def free_port() -> int:
    """A TCP port of 127.0.0.1 that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def served(out: Path) -> Iterator[tuple[str, int]]:
    """`ehbfta view exp1 --web` on ``out``: (the page's address, the gRPC port), once the
    web server answers; the viewer and anything it started stop afterwards."""
    web, grpc = free_port(), free_port()
    viewer = subprocess.Popen([sys.executable, "-m", "ehbfta", "view", "exp1", "--web",
                               "--out", str(out), "--web-port", str(web), "--grpc-port",
                               str(grpc)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                              text=True, start_new_session=True)
    try:
        url = viewer.stdout.readline().split("web viewer: ")[1].strip()
        assert url.startswith(f"http://localhost:{web}/")
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:  # the server is up when the port answers
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", web)) == 0:
                    break
            time.sleep(0.2)
        yield url, grpc
    finally:
        os.killpg(viewer.pid, signal.SIGTERM)
        viewer.wait(timeout=10)


def asymmetric(model: Model, alpha_l: float, alpha_r: float) -> Model:
    """``model`` (a gear train) with the asymmetric dead zone, gap (−alpha_l, alpha_r), as
    the paper's ``[dead_zone] model = "asymmetric"`` table writes it."""
    values = {k: v for k, v in model.plant_values().items() if k not in ("alpha", "u_max")}
    values |= {"alpha_l": alpha_l, "alpha_r": alpha_r}
    plant = gear_train("asymmetric", values, dict.fromkeys(values, MAGNITUDE),
                       model.plant.u_max)
    return dataclasses.replace(model, plant=plant)


TABLE_1 = {"J_l": 0.5, "J_m": 0.01, "C_l": 0.12, "C_m": 0.1, "N0": 5.0, "h": 0.2}
"""The paper's plant parameters (Table 1)."""


def gear_plant(kind: str = "unilateral") -> Plant:
    """The paper's gear train (eq. 1) with a dead zone of ``kind`` (eq. 2), derived."""
    values = TABLE_1 | ({"alpha": 0.05} if kind == "unilateral" else
                        {"alpha_l": 0.02, "alpha_r": 0.05})
    return build_plant(gear_train(kind, values, dict.fromkeys(values, MAGNITUDE)))
