"""PNG figures in the layout of the paper's Figures 6-8 (panels (a)-(f)), every strategy
overlaid, and the physical benchmark dashed in (a) and (b) where there is one."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

from ehbfta.base.names import AFTER_TRANSIENT

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..runner import Result
from .recording import COLORS, LABELS, PANELS, plant_panels, signals

if TYPE_CHECKING:  # types only: importing them would import casadi, sympy
    from ehbfta.derivation.spec import Spec

    from ..optimal import Trace

FIGURE_PANELS = (*PANELS[:6], PANELS[6])
"""(a)-(f) of Figures 6-8, and the torque: what a reviewer asks for under a limit."""


def panels_of(spec: Spec) -> tuple:
    """The figure's panels for a model: :data:`FIGURE_PANELS` for the gear train, else the
    output, its error, the second state, the input, ξ1 and ᾱ2 (:func:`plant_panels`)."""
    if spec.plant.gear_train:
        return FIGURE_PANELS
    second = spec.plant.states[1].name
    return tuple(p for p in plant_panels(spec)
                 if p[1] in (spec.plant.states[0].name, "e1", second, "u", "xi1", "abar2"))


def same_runs(runs: dict[str, Result]) -> dict[str, str]:
    """Strategy -> the earlier strategy whose run it repeats sample for sample (the
    saturation-aware strategy where the limit never acts is the finite-time one)."""
    same: dict[str, str] = {}
    for i, (s, r) in enumerate(runs.items()):
        for earlier, q in list(runs.items())[:i]:
            if earlier not in same and np.array_equal(r.x, q.x) and np.array_equal(r.u, q.u):
                same[s] = earlier
                break
    return same


def _color(strategy: str) -> tuple[float, ...]:
    return tuple(c / 255 for c in COLORS[strategy])


def figure(runs: dict[str, Result], n0: float | None, path: Path, benchmark: Trace | None = None,
           panels: tuple = FIGURE_PANELS, dpi: int = 90) -> Path:
    """One figure for one experiment (:func:`draw`), saved to ``path``."""
    fig = draw(runs, n0, benchmark, panels)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def draw(runs: dict[str, Result], n0: float | None, benchmark: Trace | None = None,
         panels: tuple = FIGURE_PANELS) -> plt.Figure:
    """One experiment's panels (:data:`FIGURE_PANELS`, or another model's :func:`panels_of`)
    with every strategy overlaid.

    The legend sits below the panels, off the data (the first second holds the
    transients the paper zooms into).  A strategy whose run repeats another's is drawn
    dotted and says so in the legend.
    """
    first = next(iter(runs.values()))
    rows = (len(panels) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(11, 3 * rows + 0.6), squeeze=False)
    series = {s: signals(r, n0) for s, r in runs.items()}
    same = same_runs(runs)
    labels_of = {s: LABELS[s] + (f" (the same run as {LABELS[same[s]]})" if s in same else "")
                 for s in runs}
    # thin the lines for drawing only: 1 ms is finer than the figure's pixels
    step = max(1, round(1e-3 / first.dt))
    for ax, (title, name, reference) in zip(axes.flat, panels, strict=False):
        if reference and reference in ("y_r", "yd_r"):
            ax.plot(first.t[::step], getattr(first, reference)[::step], color="k", lw=1,
                    ls="--", label="reference")
        for strategy, values in series.items():
            ax.plot(first.t[::step], values[name][::step], color=_color(strategy), lw=1,
                    ls=":" if strategy in same else "-", label=labels_of[strategy])
        if reference == "limit" and np.isfinite(first.u_max):
            for sign in (1, -1):
                ax.axhline(sign * first.u_max, color="k", lw=0.8, ls="--",
                           label=f"limit ±{first.u_max:g} N m")
        if benchmark is not None and name in ("x1", "e1"):
            ax.plot(benchmark.t[::step], getattr(benchmark, name)[::step], lw=1.2, ls="--",
                    color=_color("benchmark"), label=LABELS["benchmark"])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    handles, labels = [], []
    for ax in axes.flat:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    figure_no = first.experiment.figure
    fig.suptitle(first.experiment.title + (f" (paper Figure {figure_no})" if figure_no else ""))
    # fixed margins (no y labels, one-line titles): tight_layout is slow on every figure
    fig.subplots_adjust(left=0.06, right=0.985, top=1 - 0.75 / fig.get_figheight(),
                        bottom=1.0 / fig.get_figheight(), hspace=0.5, wspace=0.15)
    return fig


def sweep_figures(rows: list[dict], bands: dict[str, float], folder: Path) -> list[str]:
    """``sweep_bands.png`` (the band's distribution per case) and ``sweep_stability.png``
    (sample period × mismatch, each run marked stable within its experiment's band, stable
    beyond it, or unstable): a row of panels per experiment, a column per strategy and
    precision; returns the file names."""
    experiments = sorted({r["experiment"] for r in rows})
    combos = sorted({(r["strategy"], r["precision"]) for r in rows})
    periods = sorted({r["sample_period"] for r in rows})

    def panels() -> tuple[plt.Figure, np.ndarray]:
        return plt.subplots(len(experiments), len(combos), squeeze=False, sharex=True,
                            figsize=(3.6 * len(combos), 3.0 * len(experiments)))

    def cell(e: str, s: str, precision: str) -> list[dict]:
        return [r for r in rows if (r["experiment"], r["strategy"], r["precision"]) ==
                (e, s, precision)]

    fig, axes = panels()
    for i, e in enumerate(experiments):
        for j, (s, precision) in enumerate(combos):
            ax, mine = axes[i][j], cell(e, s, precision)
            data = [[r["max_e1_after"] for r in mine if r["sample_period"] == p and r["stable"]]
                    or [np.nan] for p in periods]
            ax.boxplot(data, tick_labels=[f"{p * 1e3:g}" for p in periods])
            for k, p in enumerate(periods, start=1):  # a box leaves out the unstable runs
                lost = sum(not r["stable"] for r in mine if r["sample_period"] == p)
                if lost:
                    ax.annotate(f"{lost} unstable", (k, 1), xycoords=("data", "axes fraction"),
                                xytext=(0, -2), textcoords="offset points", ha="center",
                                va="top", rotation=90, fontsize=6, color="tab:red")
            ax.axhline(bands[e], color="0.4", linestyle="--", linewidth=1,
                       label=f"band {bands[e]:g} rad")
            ax.set_yscale("log")
            ax.set_title(f"{e}: {LABELS.get(s, s)}, {precision}", fontsize=8)
        axes[i][0].set_ylabel(f"max abs(e1), {AFTER_TRANSIENT}, rad", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("sample period, ms")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(folder / "sweep_bands.png", dpi=110)
    plt.close(fig)

    kinds = (("within the band", "tab:green"), ("beyond the band", "tab:orange"),
             ("unstable", "tab:red"))
    plants = max((r["plant"] for r in rows), default=0) + 1

    def spread(r: dict) -> float:
        """Each plant a little apart on the log axis (within ±15 % of its period), so that
        the runs of one period do not pile into one column; the same offset for a plant in
        every panel."""
        return 10 ** (0.12 * (r["plant"] / max(plants - 1, 1) - 0.5))
    fig, axes = panels()
    for i, e in enumerate(experiments):
        for j, (s, precision) in enumerate(combos):
            ax, mine = axes[i][j], cell(e, s, precision)
            for label, color in kinds:
                pts = [r for r in mine if (not r["stable"]) == (label == "unstable") and (
                    label == "unstable" or (r["max_e1_after"] <= bands[e]) ==
                    (label == "within the band"))]
                ax.scatter([r["sample_period"] * 1e3 * spread(r) for r in pts],
                           [100 * r["mismatch_rms"] for r in pts], s=8, color=color,
                           label=f"{label} ({len(pts)})", alpha=0.7)
            ax.set_xscale("log")
            ax.set_title(f"{e}: {LABELS.get(s, s)}, {precision}", fontsize=8)
            ax.legend(fontsize=6)
        axes[i][0].set_ylabel("RMS parameter mismatch, %", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("sample period, ms")
    fig.tight_layout()
    fig.savefig(folder / "sweep_stability.png", dpi=110)
    plt.close(fig)
    return ["sweep_bands.png", "sweep_stability.png"]
