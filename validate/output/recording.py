"""Rerun recordings: one .rrd per experiment, both strategies overlaid.

The default blueprint reproduces the panels (a)-(f) of the paper's Figures 6-8
(load angle and its error, load speed and its error, ξ1, ᾱ2), and adds the
torque u, the estimates D̂1, D̂2, the dead-zone displacement θ with the gap
marked, and a 2D view of the mesh: the driving tooth moving in the gap of the
driven gear.  Where the run has a torque limit, the u panel draws it, and the
physical benchmark (the best open-loop torque history, :mod:`..optimal`) is
drawn beside the strategies in the x1, e1 and u panels.  The panels have no legends (a
strip above them, :func:`key_text`, names the colours), and each y-scale comes from the
runs that did not diverge (:func:`scales`: the others are drawn clipped).  Series are
sent with ``send_columns`` on the duration timeline ``time``, at every ``stride``-th
simulated sample (bit-exact values).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ehbfta.base.names import FINITE_TIME, SATURATED, STAR

from ..runner import Result

if TYPE_CHECKING:  # types only: importing them would import casadi, sympy
    from ehbfta.derivation.spec import PlantSpec, Spec

    from ..optimal import Trace

TIMELINE = "time"
COLORS = {FINITE_TIME: [214, 39, 40], STAR: [31, 119, 180], SATURATED: [44, 160, 44],
          "benchmark": [148, 103, 189], "reference": [40, 40, 40], "gap": [120, 120, 120]}
LABELS = {FINITE_TIME: "finite-time", STAR: "* (no power terms)",
          SATURATED: "saturation-aware", "benchmark": "benchmark (best open loop)"}

PANELS = (  # (title, signal, with the reference?)
    ("(a) load angle x1, rad", "x1", "y_r"),
    ("(b) x1 tracking error, rad", "e1", "benchmark"),
    ("(c) load speed x2, rad/s", "x2", "yd_r"),
    ("(d) x2 tracking error, rad/s", "e2", None),
    ("(e) compensation signal ξ1, rad", "xi1", None),
    ("(f) command filter output ᾱ2, rad/s", "abar2", None),
    ("motor torque u (applied; limit dashed), N m", "u", "limit"),
    ("estimate D̂1", "Dhat1", None),
    ("estimate D̂2", "Dhat2", None),
    ("dead-zone displacement θ = x3 − N0 x1, rad (gap shaded by its edges)", "theta", "gap"),
)


def plant_panels(spec: Spec) -> tuple[tuple[str, str, str | None], ...]:
    """The panels of a model: the gear train's :data:`PANELS`, or for any other plant the
    output and its error, every further state, the input, the first compensation signal
    and filter output, and each estimate, titled by the model file's descriptions."""
    if spec.plant.gear_train:
        return PANELS
    states, about = spec.plant.states, spec.plant.descriptions
    controller = spec.strategies[FINITE_TIME].states
    first = states[0].name
    panels = [(f"output {first} ({about[first]}) and y_r", first, "y_r"),
              (f"tracking error e1 = {first} − y_r", "e1", None)]
    panels += [(f"{q.name}: {about[q.name]}", q.name, None) for q in states[1:]]
    panels.append((f"input {spec.plant.input.name} (applied; limit dashed): "
                   f"{about[spec.plant.input.name]}", "u", "limit"))
    panels += [(f"controller state {q.name}", q.name, None) for q in controller
               if q.name in ("xi1", "abar2") or q.name.startswith("Dhat")]
    return tuple(panels)


def signals(r: Result, n0: float | None) -> dict[str, np.ndarray]:
    """Every recorded series of one run at t_0..t_N (u and α repeat their last value):
    ``u`` is the torque the motor applies (the command clipped to ±u_max, eq. (1) with
    the limit), ``u_c`` the controller's command; θ = x3 − N0 x1 for the gear train
    (``n0`` given)."""
    u = np.append(r.u, r.u[-1])
    n_x = r.x.shape[1]
    out = {name: r.x[:, i] for i, name in enumerate(r.state_names[:n_x])}
    out |= {"e1": r.e1, "e2": r.x[:, 1] - r.yd_r, "u": np.clip(u, -r.u_max, r.u_max), "u_c": u}
    if n0 is not None:
        out["theta"] = r.x[:, 2] - n0 * r.x[:, 0]
    return out | {name: r.column(name) for name in r.state_names[n_x:]}


def _nanoseconds(t: np.ndarray) -> np.ndarray:
    return np.round(t * 1e9).astype(np.int64).astype("timedelta64[ns]")


FAR = 30.0
"""A run whose values leave the other curves' range by more than FAR times that range's
span (the others would be a flat line) does not set the panel's y-scale.  Runs that both
track differ by up to about 14 times (ξ1 in the paper's Exp. 3: the finite-time strategy's
is larger); a soft mesh's D̂2 winding up (the actuator's Exp. 2, * strategy), 280 times."""
MARGIN = 0.05
"""The y-scale extends this share of its span beyond the curves that set it."""
COLOR_NAMES = {FINITE_TIME: "red", STAR: "blue", SATURATED: "green", "benchmark": "purple",
               "reference": "black", "gap": "grey"}


class Scale(NamedTuple):
    """A panel's y-range (None: the viewer's automatic one) and the runs left out of it."""

    range: tuple[float, float] | None
    left_out: tuple[str, ...]


def _extent(values: np.ndarray) -> tuple[float, float] | None:
    finite = values[np.isfinite(values)]
    return (float(finite.min()), float(finite.max())) if finite.size else None


def _union(extents: Sequence[tuple[float, float] | None]) -> tuple[float, float] | None:
    found = [e for e in extents if e is not None]
    return (min(e[0] for e in found), max(e[1] for e in found)) if found else None


def scales(runs: dict[str, Result], n0: float | None, gap: tuple[float, float] | None,
           benchmark: Trace | None = None, panels: tuple = PANELS) -> dict[str, Scale]:
    """Each panel's y-scale (signal name -> :class:`Scale`), from the curves it draws except
    the runs that diverged: a :attr:`Result.lost` run, and a run whose values leave the
    other curves' range (the other runs' and the reference, benchmark, gap or limit lines)
    by more than :data:`FAR` times its span.  If every run is left out, all of them set it.
    The runs left out are still drawn, clipped by the range (the plots still zoom)."""
    first = next(iter(runs.values()))
    series = {s: signals(r, n0) for s, r in runs.items()}
    found = {}
    for _, name, extra in panels:
        lines = []  # the reference, benchmark, gap and limit lines of the panel
        if extra in ("y_r", "yd_r"):
            lines.append(_extent(getattr(first, extra)))
        if extra == "gap" and gap is not None:
            lines.append((min(gap), max(gap)))
        if extra == "limit" and np.isfinite(first.u_max):
            lines.append((-first.u_max, first.u_max))
        if benchmark is not None and name in ("x1", "e1", "u"):
            lines.append(_extent({"x1": benchmark.x1, "e1": benchmark.e1,
                                  "u": np.asarray(benchmark.u)}[name]))
        extents = {s: _extent(v[name]) for s, v in series.items()}
        kept = [s for s in runs if not runs[s].lost] or list(runs)
        far = []
        for s in kept:
            others = _union([extents[o] for o in kept if o != s] + lines)
            if (extents[s] is None or others is None
                    or others[1] - others[0] <= 1e-9 * max(map(abs, (*others, *extents[s])))):
                continue  # the others are flat (a constant): nothing to compare with
            reach = FAR * (others[1] - others[0])
            if extents[s][0] < others[0] - reach or extents[s][1] > others[1] + reach:
                far.append(s)
        kept = [s for s in kept if s not in far] or kept
        lo, hi = _union([extents[s] for s in kept] + lines) or (0.0, 0.0)
        pad = MARGIN * (hi - lo)
        found[name] = Scale((lo - pad, hi + pad) if hi > lo else None,
                            tuple(s for s in runs if s not in kept))
    return found


def key_text(runs: dict[str, Result], found: dict[str, Scale], benchmark: bool = False,
             panels: tuple = PANELS) -> str:
    """The colour key, shown as a strip above the panels (which have no legends of their
    own: 2-4 entries would cover a third of a panel), and the runs left out of the
    y-scales."""
    def md(text: str) -> str:
        return text.replace("*", "\\*")

    first = next(iter(runs.values()))
    entries = [(s, md(LABELS[s])) for s in runs]
    if benchmark:
        entries.append(("benchmark", LABELS["benchmark"]))
    limit = ", torque limit" if np.isfinite(first.u_max) else ""
    entries += [("reference", "reference y_r, dy_r/dt"),
                ("gap", "gap edges" + limit if panels is PANELS else limit.lstrip(", "))]
    entries = [e for e in entries if e[1]]
    text = "**Colours:** " + " · ".join(f"**{COLOR_NAMES[k]}** {label}" for k, label in entries)
    out = []
    for s, r in runs.items():
        left = [title.split(",")[0] for title, name, _ in panels
                if s in found[name].left_out]
        if left:
            out.append(f"{md(LABELS[s])} in "
                       + ("every panel" if len(left) == len(panels) else ", ".join(left))
                       + (" (it lost the reference)" if r.lost else " (far beyond the others)"))
    if out:
        text += ("  \n**Not in the y-scale**, drawn clipped (zoom out to see): "
                 + "; ".join(out))
    return text


VIEW_TITLES = {"u": "motor torque u (applied), N m", "theta": "dead-zone θ = x3 − N0 x1, rad"}
"""Shorter titles than :data:`PANELS` where a quarter of the window cuts those (the limit
and the gap edges are grey lines, as the colour key says)."""


def blueprint(strategies: Sequence[str], found: dict[str, Scale] | None = None,
              mesh: tuple[tuple[float, float], tuple[float, float]] | None = None,
              panels: tuple = PANELS) -> rrb.Blueprint:
    """The layout: a strip with the colour key (:func:`key_text`) above a grid of 4 columns
    x 3 rows: the ten panels, the gear mesh (shown over ``mesh``, (x range, y range):
    :func:`mesh_bounds`) and the run's text.  The time-series panels have no legends; each
    has its y-scale from ``found`` (:func:`scales`; without it the viewer's automatic one).
    A model other than the gear train (``panels`` not :data:`PANELS`) has its own panels
    and no mesh view.
    """
    views = []
    for title, name, extra in panels:
        contents = [f"/{s}/{name}" for s in strategies]
        if extra in ("gap", "limit"):
            contents += [f"/{extra}/**"]
        elif extra == "benchmark":
            contents.append(f"/benchmark/{name}")
        elif extra:
            contents.append(f"/reference/{extra}")
        if name in ("x1", "u"):
            contents.append(f"/benchmark/{name}")
        scale = (found or {}).get(name)
        axis = (rrb.ScalarAxis(range=scale.range, zoom_lock=False)
                if scale is not None and scale.range is not None else None)
        views.append(rrb.TimeSeriesView(name=VIEW_TITLES.get(name, title), origin="/",
                                        contents=contents, axis_y=axis,
                                        plot_legend=rrb.PlotLegend(visible=False)))
    mesh_view = rrb.Spatial2DView(  # the driven gears' labels would cover the teeth
        name="gear mesh (driving tooth in the gap)", origin="/mesh",
        visual_bounds=rrb.VisualBounds2D(x_range=mesh[0], y_range=mesh[1]) if mesh else None,
        overrides={f"/mesh/{s}/driven": rr.Boxes2D.from_fields(show_labels=False)
                   for s in strategies})
    views += [mesh_view] if panels is PANELS else []
    return rrb.Blueprint(
        rrb.Vertical(
            rrb.TextDocumentView(name="colours", origin="/key", titlebar=False),
            rrb.Grid(*views, rrb.TextDocumentView(name="run", origin="/info"),
                     grid_columns=4, name="signals"),
            row_shares=[1, 14]),
        rrb.TimePanel(timeline=TIMELINE, state="collapsed"), collapse_panels=True)


def _series(rec: rr.RecordingStream, path: str, t: np.ndarray, values: np.ndarray,
            name: str, color: list[int]) -> None:
    rec.log(path, rr.SeriesLines(names=name, colors=color, widths=1.5), static=True)
    rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=_nanoseconds(t))],
                     columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values)))


def mesh_position(theta: np.ndarray, gap: tuple[float, float]) -> np.ndarray:
    """Where the mesh view draws the driving tooth: θ itself inside the gap; beyond a flank
    the mesh compression on a log scale, so that θ of ±4-30 rad (a soft mesh wound up)
    moves the tooth visibly instead of pinning it at the flank."""
    lower, upper = gap
    width = max(upper - lower, 1e-3)
    center, half = (lower + upper) / 2, (upper - lower) / 2
    d = theta - center
    beyond = np.maximum(np.abs(d) - half, 0.0)
    return center + np.sign(d) * (np.minimum(np.abs(d), half) + width * np.log1p(beyond / width))


def _mesh_reach(r: Result, gap: tuple[float, float], n0: float, frames: int
                ) -> tuple[np.ndarray, np.ndarray, float]:
    """The frames' sample indices, the tooth's positions there and their reach."""
    lower, upper = gap
    index = np.linspace(0, len(r.t) - 1, frames).astype(int)
    shown = mesh_position(r.x[index, 2] - n0 * r.x[index, 0], gap)
    reach = max(float(np.max(np.abs(shown - (lower + upper) / 2))), max(upper - lower, 1e-3))
    return index, shown, reach


def mesh_bounds(runs: dict[str, Result], gap: tuple[float, float], n0: float,
                frames: int = 500) -> tuple[tuple[float, float], tuple[float, float]]:
    """The mesh view's (x range, y range): every row of :func:`_mesh` (the view's y axis
    points down: the first row is at the bottom) with the teeth's labels below it."""
    lower, upper = gap
    width = max(upper - lower, 1e-3)
    reach = max(_mesh_reach(r, gap, n0, frames)[2] for r in runs.values())
    return ((lower - reach - 1.2 * width, upper + reach + 1.2 * width),
            (-1.5 * (len(runs) - 1) - 0.7, 1.3))


def _mesh(rec: rr.RecordingStream, runs: dict[str, Result], gap: tuple[float, float],
          n0: float, frames: int = 500) -> None:
    """The driving tooth at θ between the driven gear's flanks at −α_l and α_r
    (:func:`mesh_position`)."""
    lower, upper = gap
    width = max(upper - lower, 1e-3)
    for row, (strategy, r) in enumerate(runs.items()):
        y = -1.5 * row
        index, shown, reach = _mesh_reach(r, gap, n0, frames)
        rec.log(f"/mesh/{strategy}/driven", rr.Boxes2D(
            mins=[[lower - reach - width, y - 0.5], [upper, y - 0.5]],
            sizes=[[reach + width, 1.0]] * 2, colors=COLORS["gap"],
            labels=["driven (beyond the flank: log scale)", "driven"]), static=True)
        centers = np.stack([shown - 0.25 * width, np.full(frames, y)], axis=1)
        rec.log(f"/mesh/{strategy}/driving", rr.Boxes2D.from_fields(
            colors=COLORS[strategy], labels=[LABELS[strategy]]), static=True)
        rec.send_columns(
            f"/mesh/{strategy}/driving",
            indexes=[rr.TimeColumn(TIMELINE, duration=_nanoseconds(r.t[index]))],
            columns=rr.Boxes2D.columns(centers=centers,
                                       half_sizes=np.full((frames, 2), [0.25 * width, 0.3])))


def write_recording(path: str | Path, runs: dict[str, Result], n0: float | None,
                    gap: tuple[float, float] | None, info: str, stride: int,
                    benchmark: Trace | None = None, panels: tuple = PANELS) -> None:
    """Write ``runs`` (strategy -> result of one experiment) to ``path``; ``n0`` and ``gap``
    (the gear train's) draw θ and the mesh, ``panels`` (:func:`plant_panels`) the rest."""
    first = next(iter(runs.values()))
    rec = rr.RecordingStream(f"ehbfta_{first.experiment.name}",
                             recording_id=f"ehbfta-{first.experiment.name}")
    found = scales(runs, n0, gap, benchmark, panels)
    mesh = mesh_bounds(runs, gap, n0) if n0 is not None and gap is not None else None
    rec.save(str(path), default_blueprint=blueprint(list(runs), found, mesh, panels))
    t = first.t[::stride]
    _series(rec, "/reference/y_r", t, first.y_r[::stride], "y_r", COLORS["reference"])
    _series(rec, "/reference/yd_r", t, first.yd_r[::stride], "dy_r/dt", COLORS["reference"])
    for edge, value in zip(("lower", "upper"), gap or (None, None), strict=True):
        if value is None:
            continue
        _series(rec, f"/gap/{edge}", first.t[[0, -1]], np.array([value, value]),
                f"gap {edge} edge", COLORS["gap"])
    if np.isfinite(first.u_max):
        for edge, value in (("upper", first.u_max), ("lower", -first.u_max)):
            _series(rec, f"/limit/{edge}", first.t[[0, -1]], np.array([value, value]),
                    f"torque limit {value:+g} N m", COLORS["gap"])
    for strategy, r in runs.items():
        for name, values in signals(r, n0).items():
            _series(rec, f"/{strategy}/{name}", t, values[::stride],
                    f"{name} {LABELS[strategy]}", COLORS[strategy])
    if benchmark is not None:
        u = np.append(benchmark.u, benchmark.u[-1])
        for name, values in (("x1", benchmark.x1), ("e1", benchmark.e1), ("u", u)):
            _series(rec, f"/benchmark/{name}", benchmark.t[::stride], values[::stride],
                    f"{name} {LABELS['benchmark']}", COLORS["benchmark"])
    if mesh is not None:
        _mesh(rec, runs, gap, n0)
    rec.log("/info", rr.TextDocument(info, media_type=rr.MediaType.MARKDOWN), static=True)
    key = key_text(runs, found, benchmark is not None, panels)
    rec.log("/key", rr.TextDocument(key, media_type=rr.MediaType.MARKDOWN), static=True)
    rec.disconnect()  # writes the footer


def write_cases(path: str | Path, cases: list[tuple[str, np.ndarray, np.ndarray,
                                                    np.ndarray, np.ndarray]],
                info: str, stride: int, plant: PlantSpec) -> None:
    """Replayed sweep runs, one entity each: (label, t, y_r, x (N+1, n), u (N,)), titled
    by the model's names and descriptions of its output and input."""
    rec = rr.RecordingStream("ehbfta_sweep", recording_id="ehbfta-sweep")
    about, y, u = plant.descriptions, plant.states[0].name, plant.input.name
    views = [rrb.TimeSeriesView(name=title, origin="/", contents=[
        f"/{k}/{name}" for k in range(len(cases)) for name in names])
             for title, names in ((f"output {y} ({about[y]}) and y_r", ("x1", "y_r")),
                                  (f"tracking error e1 = {y} − y_r", ("e1",)),
                                  (f"applied input {u} ({about[u]})", ("u",)))]
    rec.save(str(path), default_blueprint=rrb.Blueprint(rrb.Horizontal(
        rrb.Vertical(*views), rrb.TextDocumentView(name="runs", origin="/info"),
        column_shares=[3, 1]), collapse_panels=True))
    palette = [[214, 39, 40], [31, 119, 180], [44, 160, 44], [148, 103, 189], [255, 127, 14]]
    for k, (label, t, y_r, x, u) in enumerate(cases):
        color = palette[k % len(palette)]
        ts = t[::stride]
        _series(rec, f"/{k}/x1", ts, x[::stride, 0], f"x1 {label}", color)
        _series(rec, f"/{k}/y_r", ts, y_r[::stride], f"y_r {label}", COLORS["reference"])
        _series(rec, f"/{k}/e1", ts, (x[:, 0] - y_r)[::stride], f"e1 {label}", color)
        _series(rec, f"/{k}/u", ts, np.append(u, u[-1])[::stride], f"u {label}", color)
    rec.log("/info", rr.TextDocument(info, media_type=rr.MediaType.MARKDOWN), static=True)
    rec.disconnect()
