"""Small helpers shared by tests: running the CLI, editing the paper preset, reading a
recording back, serving one in the web viewer."""

from __future__ import annotations

import atexit
import contextlib
import dataclasses
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from ehbfta.base.cache import SHARED
from ehbfta.derivation.model import MAGNITUDE, Model, preset_path
from ehbfta.derivation.plant import Plant, build_plant, gear_train


def run_cli(*args: str | Path, cwd: Path | None = None, shared_results: bool = True,
            tmpdir: Path | None = None, env: dict[str, str] | None = None,
            fresh: bool = False) -> subprocess.CompletedProcess:
    """Run ``ehbfta`` in a subprocess (as a user would) and capture its output.

    The subprocess is forked by this worker's command server (:mod:`tests.cli_server`)
    from a Python that has imported ``ehbfta.cli``: the same ``main()``, argv,
    environment, working folder, streams and exit status as ``python -m ehbfta``, without
    the second of CPU each fresh interpreter spends on its imports (test_command_server.py
    compares the two).  ``fresh``: a new ``python -m ehbfta`` (the main job's fixtures,
    conftest.py).

    The command shares the run's result cache (``conftest.RESULTS_FOR_COMMANDS``) unless
    ``shared_results`` is False: a test of what a cold run computes must say so.
    ``tmpdir``: the command's TMPDIR (to see what it leaves there); ``env``: other
    variables set for it."""
    env = dict(os.environ) | (env or {}) | ({"TMPDIR": str(tmpdir)} if tmpdir else {})
    shared = env.pop("EHBFTA_TEST_RESULT_CACHE", None)
    if shared and shared_results:
        env[SHARED] = shared
    argv = [str(a) for a in args]
    command = [sys.executable, "-m", "ehbfta", *argv]
    if fresh:
        return subprocess.run(command, capture_output=True, text=True, cwd=cwd, check=False,
                              env=env)
    return _COMMANDS.run(command, argv, Path(cwd or os.getcwd()).absolute(), env)


class _CommandServer:
    """This process's :mod:`tests.cli_server`, started at the first command; it ends
    with its input, when this process does.  One command at a time (a thread's waits for
    another's)."""

    def __init__(self) -> None:
        self._server: subprocess.Popen | None = None
        self._folder: Path | None = None
        self._lock = threading.Lock()

    def run(self, command: list[str], argv: list[str], cwd: Path, env: dict[str, str]
            ) -> subprocess.CompletedProcess:
        with self._lock:
            return self._run(command, argv, cwd, env)

    def _run(self, command: list[str], argv: list[str], cwd: Path, env: dict[str, str]
             ) -> subprocess.CompletedProcess:
        if self._server is None or self._server.poll() is not None:
            self._folder = Path(tempfile.mkdtemp(prefix="ehbfta-test-commands-"))
            atexit.register(shutil.rmtree, self._folder, ignore_errors=True)
            self._server = subprocess.Popen(
                [sys.executable, str(Path(__file__).with_name("cli_server.py"))],
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        assert self._server.stdin and self._server.stdout and self._folder
        streams = {name: self._folder / name for name in ("stdout", "stderr")}
        request = {"argv": argv, "cwd": str(cwd), "env": env} | {
            name: str(path) for name, path in streams.items()}
        self._server.stdin.write(json.dumps(request) + "\n")
        self._server.stdin.flush()
        reply = self._server.stdout.readline()
        assert reply, f"the command server ended (exit {self._server.wait()})"
        out, err = (path.read_bytes().decode().replace("\r\n", "\n")
                    for path in streams.values())
        return subprocess.CompletedProcess(
            command, os.waitstatus_to_exitcode(json.loads(reply)["status"]), out, err)


_COMMANDS = _CommandServer()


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
PENDULUM = EXAMPLES / "pendulum.toml"
"""The example with a sine in its equations, a sensor list and no input limit."""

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
def served(out: Path) -> Iterator[tuple[str, int, int]]:
    """`ehbfta view exp1 --web` on ``out``: (the page's address, the gRPC port, the viewer's
    pid), once the web server answers; the viewer and anything it started stop afterwards."""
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
        yield url, grpc, viewer.pid
    finally:
        with contextlib.suppress(ProcessLookupError):  # a test may have ended them all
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
