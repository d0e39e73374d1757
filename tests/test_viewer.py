"""The recordings in the Rerun web viewer, rendered by headless Chromium (Debian's chromium,
which `make test` installs when it is missing), and the mesh view's scale."""

from __future__ import annotations

import base64
import dataclasses
import json
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import websocket

from ehbfta.validate.output.recording import COLORS, mesh_position

from .helpers import served

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


SCALE = 0.5
"""Device pixels per CSS pixel: the viewer lays out as in a 1400 x 900 window and is drawn
at 700 x 450.  Software WebGL's time is its pixels: the legends test takes 10.2-12.4 s of
CPU at scale 1 and 8.4-9.4 s at 0.5 (run alone, twice each).  Lengths in pixels below are
scaled by it."""


class Browser:
    """Headless Chromium driven over the DevTools protocol: load a page, take screenshots
    in real time (the web viewer streams its data after the page has loaded)."""

    FLAGS = ("--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader",
             "--use-angle=swiftshader", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             "--disable-quic", "--disable-gpu-compositing", "--window-size=1400,900",
             f"--force-device-scale-factor={SCALE}", "--remote-debugging-port=0")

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


RED_PIXELS = round(1500 * SCALE ** 2)
"""Reddish pixels once the finite-time curves are drawn (about 2500 at 1400 x 900 device
pixels; the mesh view alone, drawn before the series arrive, has about 600)."""


def reddish(image: np.ndarray) -> np.ndarray:
    """Where an RGB image shows the finite-time strategy's colour, antialiased: red well
    above green and blue (a line thinner than a pixel, at :data:`SCALE` 0.5, is the colour
    mixed with the white behind it; black, grey and white have none above the others)."""
    red = np.array(COLORS["finite_time"]) / 255
    assert red[0] > 0.6 and red[0] - max(red[1], red[2]) > 0.25
    above = image[..., 0] - np.maximum(image[..., 1], image[..., 2])
    return (image[..., 0] > 0.6) & (above > 0.25)


def drawn(path: Path) -> tuple[float, int]:
    """(spread of the pixel values, reddish pixels: the finite-time strategy's colour,
    antialiased)."""
    image = matplotlib.image.imread(path)[..., :3]
    return float(image.std()), int(np.sum(reddish(image)))


@pytest.fixture(scope="module")
def exp1(deriv, tmp_path_factory) -> tuple[dict, float, tuple[float, float]]:
    """The paper's Exp. 1, both strategies: (strategy -> result, N0, the gap)."""
    from ehbfta.codegen.library import build
    from ehbfta.derivation.spec import build_spec
    from ehbfta.validate.experiments import BY_NAME
    from ehbfta.validate.runner import run

    spec = build_spec(deriv)
    lib = build(spec, tmp_path_factory.mktemp("viewer_build"))
    runs = {s: run(lib, spec, BY_NAME["exp1"], s) for s in ("finite_time", "star")}
    return runs, spec.values["N0"], (0.0, spec.values["alpha"])


def settled(browser: Browser, path: Path, unlike: int = -1, timeout: float = 120
            ) -> np.ndarray:
    """A screenshot (as an RGB array) once more than :data:`RED_PIXELS` reddish pixels are
    drawn, not ``unlike`` of them (the previous layout's), and their count stays the same
    over two seconds (the data have arrived)."""
    last, deadline = -1, time.monotonic() + timeout
    while time.monotonic() < deadline:
        time.sleep(2)
        red = drawn(browser.screenshot(path))[1]
        if RED_PIXELS < red == last != unlike:
            break
        last = red
    return matplotlib.image.imread(path)[..., :3]


def striped(r, stride: int, amplitude: float = 100.0, half: int = round(40 / SCALE)):
    """``r`` with every state, estimate and torque a square wave of ±``amplitude`` flipping
    every ``half`` recorded samples: each panel's curve fills its plotted area with strokes
    a few pixels apart, in every :data:`TILE` square of it (the reference and gap lines,
    within ±1, are negligible beside it; averaged per pixel, a faster wave would draw a
    flat line)."""
    s = amplitude * (-1.0) ** (np.arange(len(r.t)) // (half * stride))
    return dataclasses.replace(r, x=np.repeat(s[:, None], r.x.shape[1], 1),
                               c=np.repeat(s[:, None], r.c.shape[1], 1), u=s[:-1].copy())


TILE = round(12 * SCALE)
"""Side of the squares a plotted area is cut into: a legend (one entry is about 100 x 25
CSS pixels) covers at least one square whole, since it spans 2 TILE - 1 pixels each way."""
EMPTY = 0.02
"""A square with fewer reddish pixels than this share is covered (the strokes of
:func:`striped` give every square of a plot 5-40 %)."""


def data_areas(image: np.ndarray) -> list[np.ndarray]:
    """The share of reddish pixels in each TILE x TILE square of each panel's plotted area
    in a screenshot of a :func:`striped` run: an area is where the strokes are, merged
    across the gaps between them (the gear mesh's tooth is too small to count)."""
    from scipy import ndimage

    red = reddish(image)
    areas = []
    for rows, cols in ndimage.find_objects(ndimage.label(  # strokes merged across their gaps
            ndimage.binary_dilation(red, np.ones((5, 5))))[0]):
        if cols.stop - cols.start > 150 * SCALE and rows.stop - rows.start > 80 * SCALE:
            area = red[rows, cols]
            h, w = (n - n % TILE for n in area.shape)
            areas.append(area[:h, :w].reshape(h // TILE, TILE, w // TILE, TILE).mean(axis=(1, 3)))
    return areas


def with_legends(bp):
    """``bp`` with each time-series panel's legend shown as before the colour key (in the
    right-hand bottom corner)."""
    import rerun.blueprint as rrb

    def walk(container) -> None:
        for item in container.contents:
            if isinstance(item, rrb.TimeSeriesView):
                item.properties["PlotLegend"] = rrb.PlotLegend(
                    rrb.components.Corner2D.RightBottom)
            elif hasattr(item, "contents"):
                walk(item)

    walk(bp.root_container)
    return bp


def test_legends_leave_the_plotted_data_visible(exp1, tmp_path: Path) -> None:
    """A run whose curves fill every plot: rendered with the recording's blueprint, no square
    of any panel's plotted area is covered; the same layout with the legends as they were
    (each panel's in its corner) covers some in every panel, so the check sees a legend."""
    import rerun as rr

    from ehbfta.validate.output import recording

    runs, n0, gap = exp1
    stride = 100
    run = {"finite_time": striped(runs["finite_time"], stride)}
    out = tmp_path / "out"
    (out / "paper").mkdir(parents=True)
    recording.write_recording(out / "paper" / "exp1.rrd", run, n0, gap, "# striped", stride)
    legends = with_legends(recording.blueprint(list(run), recording.scales(run, n0, gap),
                                               recording.mesh_bounds(run, gap, n0)))
    name = run["finite_time"].experiment.name
    shots = {}
    with served(out) as (url, grpc, _):
        browser = Browser(tmp_path / "profile")
        try:
            browser.send("Page.navigate", url=url + "&renderer=webgl")
            shots["new"] = settled(browser, tmp_path / "new.png")
            for label, bp in (("legends", legends),):
                # the same data in the open page, laid out by another blueprint
                rec = rr.RecordingStream(f"ehbfta_{name}", recording_id=f"ehbfta-{name}",
                                         send_properties=False)
                rec.connect_grpc(f"rerun+http://127.0.0.1:{grpc}/proxy")
                rec.send_blueprint(bp, make_active=True)
                rec.flush()
                rec.disconnect()
                before = int(reddish(next(reversed(shots.values()))).sum())
                shots[label] = settled(browser, tmp_path / f"{label}.png", unlike=before,
                                       timeout=60)
        finally:
            browser.close()
    from ehbfta.validate.output.recording import PANELS

    new, covered = data_areas(shots["new"]), data_areas(shots["legends"])
    assert len(new) == len(PANELS), [a.shape for a in new]  # every panel plots the run
    assert [int(np.sum(a < EMPTY)) for a in new] == [0] * len(PANELS)  # nothing covers it
    # the check sees a legend: in the same layout, each one covers squares of its panel
    assert len(covered) == len(PANELS) and all(np.sum(a < EMPTY) > 0 for a in covered)
    red = {label: int(reddish(image).sum()) for label, image in shots.items()}
    assert red["new"] > red["legends"], red


def test_a_diverging_run_does_not_set_the_y_scale(exp1, tmp_path: Path) -> None:
    """A run that lost the reference, or whose estimates are far beyond the others', is
    left out of the y-scales (it is recorded and drawn, clipped); the other runs and the
    reference lines set them.  A scale computed from every run fails the same check."""
    from ehbfta.validate.output import recording as rec
    from ehbfta.validate.output.recording import MARGIN, PANELS, Scale, scales, signals

    from .helpers import read_series

    runs, n0, gap = exp1
    first = runs["finite_time"]
    lost = dataclasses.replace(runs["star"], x=runs["star"].x * 40.0)  # |e1| up to 39
    far = dataclasses.replace(first, c=first.c * 1e3)  # tracks; ξ, ᾱ, D̂ 1000 times larger
    assert lost.lost and not far.lost and not any(r.lost for r in runs.values())
    lines = {"x1": [first.y_r], "x2": [first.yd_r], "theta": [np.array(gap)]}

    def check(found: dict[str, Scale], setting: list) -> None:
        """Each panel's range holds the curves of the runs in ``setting`` and the panel's
        reference lines, and is no wider than they are with the margin."""
        for _, name, _ in PANELS:
            curves = [signals(r, n0)[name] for r in setting] + lines.get(name, [])
            lo, hi = min(c.min() for c in curves), max(c.max() for c in curves)
            a, b = found[name].range
            assert a <= lo and b >= hi and b - a <= (1 + 2 * MARGIN) * (hi - lo) * 1.001, (
                name, (a, b), (lo, hi))

    with_lost = {**runs, "saturated": lost}
    found = scales(with_lost, n0, gap)
    check(found, list(runs.values()))
    assert all(found[name].left_out == ("saturated",) for _, name, _ in PANELS)
    with_far = {**runs, "saturated": far}
    found_far = scales(with_far, n0, gap)
    check(found_far, list(runs.values()))
    assert {name for _, name, _ in PANELS if found_far[name].left_out} == {
        "abar2", "xi1", "Dhat1", "Dhat2"}  # its x is the finite-time run's: it sets those
    # the broken input: a range from every run, the diverging one too, fails the check
    everything = {}
    for _, name, _ in PANELS:
        curves = [signals(r, n0)[name] for r in with_lost.values()] + lines.get(name, [])
        lo, hi = min(c.min() for c in curves), max(c.max() for c in curves)
        everything[name] = Scale((lo - MARGIN * (hi - lo), hi + MARGIN * (hi - lo)), ())
    with pytest.raises(AssertionError):
        check(everything, list(runs.values()))
    # when every run is lost, they all set the scale (the viewer would autoscale the same)
    assert scales({"star": lost}, n0, gap)["x1"].range[1] > lost.x[:, 0].max()

    # the blueprint carries the ranges (the plots still zoom) and no legends
    bp = rec.blueprint(list(with_lost), found)
    views = [v for v in bp.root_container.contents[1].contents if "ScalarAxis" in v.properties]
    assert len(views) == len(PANELS)
    for view, (_, name, _) in zip(views, PANELS, strict=True):
        axis = view.properties["ScalarAxis"]
        assert axis.range.as_arrow_array().to_pylist() == [list(found[name].range)]
        assert axis.zoom_lock.as_arrow_array().to_pylist() == [False]
        assert view.properties["PlotLegend"].visible.as_arrow_array().to_pylist() == [False]
    # the diverging run stays recorded, and the colour key says it is clipped
    path = tmp_path / "exp1.rrd"
    rec.write_recording(path, with_lost, n0, gap, "# Exp. 1", stride=100)
    _, values = read_series(path, "/saturated/x1")
    assert np.array_equal(values, lost.x[::100, 0])
    key = rec.key_text(with_lost, found)
    assert f"{rec.LABELS['saturated']} in every panel (it lost the reference)" in key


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
