"""The recordings in the Rerun web viewer, rendered by headless Chromium (Debian's chromium,
which `make test` installs when it is missing), and the mesh view's scale."""

from __future__ import annotations

import base64
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import websocket

from ehbfta.validate.output.recording import COLORS, mesh_position

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Browser:
    """Headless Chromium driven over the DevTools protocol: load a page, take screenshots
    in real time (the web viewer streams its data after the page has loaded)."""

    FLAGS = ("--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader",
             "--use-angle=swiftshader", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             "--disable-quic", "--window-size=1400,900", "--remote-debugging-port=0")

    def __init__(self, profile: Path) -> None:
        assert CHROMIUM, "chromium is missing: `make test` installs it (apt-get install chromium)"
        self.process = subprocess.Popen([CHROMIUM, *self.FLAGS, f"--user-data-dir={profile}",
                                         "about:blank"], stdout=subprocess.DEVNULL,
                                        stderr=subprocess.PIPE, text=True)
        for line in self.process.stderr:  # "DevTools listening on ws://127.0.0.1:PORT/..."
            if "DevTools listening on" in line:
                port = int(line.split("ws://127.0.0.1:")[1].split("/")[0])
                break
        pages = json.loads(urllib.request.urlopen(f"http://127.0.0.1:{port}/json").read())
        page = next(p for p in pages if p["type"] == "page")
        self.ws = websocket.create_connection(page["webSocketDebuggerUrl"], timeout=60)
        self.next_id = 0

    def send(self, method: str, **params: object) -> dict:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            message = json.loads(self.ws.recv())
            if message.get("id") == self.next_id:
                return message.get("result", {})

    def screenshot(self, path: Path) -> Path:
        path.write_bytes(base64.b64decode(self.send("Page.captureScreenshot")["data"]))
        return path

    def close(self) -> None:
        self.ws.close()
        self.process.terminate()
        self.process.wait(timeout=10)


RED_PIXELS = 1500
"""Reddish pixels once the finite-time curves are drawn (about 2500 at 1400 x 900; the mesh
view alone, drawn before the series arrive, has about 600)."""


def drawn(path: Path) -> tuple[float, int]:
    """(spread of the pixel values, reddish pixels: the finite-time strategy's colour,
    antialiased)."""
    image = matplotlib.image.imread(path)[..., :3]
    red = np.array(COLORS["finite_time"]) / 255
    assert red[0] > 0.6 > 0.35 > max(red[1], red[2])
    reddish = (image[..., 0] > 0.6) & (image[..., 1] < 0.35) & (image[..., 2] < 0.35)
    return float(image.std()), int(np.sum(reddish))


@pytest.fixture(scope="module")
def recorded(deriv, tmp_path_factory) -> Path:
    """An output folder holding paper/exp1.rrd as the pipeline writes it (both strategies)."""
    from ehbfta.codegen.library import build
    from ehbfta.derivation.spec import build_spec
    from ehbfta.validate.experiments import BY_NAME
    from ehbfta.validate.output.recording import write_recording
    from ehbfta.validate.runner import run

    root = tmp_path_factory.mktemp("viewer")
    spec = build_spec(deriv)
    lib = build(spec, root / "build")
    runs = {s: run(lib, spec, BY_NAME["exp1"], s) for s in ("finite_time", "star")}
    (root / "out" / "paper").mkdir(parents=True)
    write_recording(root / "out" / "paper" / "exp1.rrd", runs, spec.values["N0"],
                    (0.0, spec.values["alpha"]), "# Exp. 1", stride=100)
    return root / "out"


def test_web_viewer_renders_a_recording(recorded: Path, tmp_path: Path) -> None:
    out = recorded
    web, grpc = _free_port(), _free_port()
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
        browser = Browser(tmp_path / "profile")
        try:
            browser.send("Page.navigate", url=url + "&renderer=webgl")
            shot = tmp_path / "shot.png"
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:  # until the curves are drawn
                time.sleep(3)
                spread, red = drawn(browser.screenshot(shot))
                if red > RED_PIXELS:
                    break
            browser.send("Page.navigate", url=f"http://localhost:{_free_port()}/")
            time.sleep(2)
            blank = browser.screenshot(tmp_path / "blank.png")
        finally:
            browser.close()
    finally:
        os.killpg(viewer.pid, signal.SIGTERM)  # the viewer and anything it started
        viewer.wait(timeout=10)
    assert spread > 0.1 and red > RED_PIXELS, (spread, red)  # panels, text and the red curves
    # the same check on a page with no viewer behind it (chromium's error page) fails
    blank_spread, blank_red = drawn(blank)
    assert blank_red == 0 and blank_spread < spread / 2


def test_view_refuses_a_missing_recording(tmp_path: Path) -> None:
    from .helpers import run_cli
    result = run_cli("view", "exp1", "--out", tmp_path)
    assert result.returncode == 2 and "no such recording" in result.stderr


@pytest.mark.parametrize("theta", [4.0, 30.0, -4.0, -30.0])
def test_mesh_view_is_not_pinned_at_a_flank(theta: float) -> None:
    gap = (0.0, 0.05)
    shown = mesh_position(np.array([theta, 1.1 * theta, 0.02]), gap)
    assert shown[2] == pytest.approx(0.02)  # inside the gap: θ itself
    assert abs(shown[1]) > abs(shown[0]) > 0.05  # beyond the flank it still moves
