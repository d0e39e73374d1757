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
from .recording import COLORS, LABELS, PANELS, signals

if TYPE_CHECKING:  # a type only: importing it would import casadi
    from ..optimal import Trace

FIGURE_PANELS = PANELS[:6]  # (a)-(f) of Figures 6-8


def _color(strategy: str) -> tuple[float, ...]:
    return tuple(c / 255 for c in COLORS[strategy])


def figure(runs: dict[str, Result], n0: float, path: Path, benchmark: Trace | None = None,
           dpi: int = 90) -> Path:
    """One figure for one experiment: its panels with every strategy overlaid.

    The legend sits below the panels, off the data (the first second holds the
    transients the paper zooms into).
    """
    first = next(iter(runs.values()))
    rows = (len(FIGURE_PANELS) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(11, 3 * rows + 0.6), squeeze=False)
    series = {s: signals(r, n0) for s, r in runs.items()}
    # thin the lines for drawing only: 1 ms is finer than the figure's pixels
    step = max(1, round(1e-3 / first.dt))
    for ax, (title, name, reference) in zip(axes.flat, FIGURE_PANELS, strict=False):
        if reference and reference in ("y_r", "yd_r"):
            ax.plot(first.t[::step], getattr(first, reference)[::step], color="k", lw=1,
                    ls="--", label="reference")
        for strategy, values in series.items():
            ax.plot(first.t[::step], values[name][::step], color=_color(strategy), lw=1,
                    label=LABELS[strategy])
        if benchmark is not None and name in ("x1", "e1"):
            ax.plot(benchmark.t[::step], getattr(benchmark, name)[::step], lw=1.2, ls="--",
                    color=_color("benchmark"), label=LABELS["benchmark"])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    handles, labels = [], []
    for ax in axes.flat:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8,
               frameon=False)
    fig.suptitle(f"{first.experiment.title} (paper Figure {first.experiment.figure})")
    # fixed margins (no y labels, one-line titles): tight_layout is slow on every figure
    fig.subplots_adjust(left=0.06, right=0.985, top=1 - 0.75 / fig.get_figheight(),
                        bottom=1.0 / fig.get_figheight(), hspace=0.5, wspace=0.15)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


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
    fig, axes = panels()
    for i, e in enumerate(experiments):
        for j, (s, precision) in enumerate(combos):
            ax, mine = axes[i][j], cell(e, s, precision)
            for label, color in kinds:
                pts = [r for r in mine if (not r["stable"]) == (label == "unstable") and (
                    label == "unstable" or (r["max_e1_after"] <= bands[e]) ==
                    (label == "within the band"))]
                ax.scatter([r["sample_period"] * 1e3 for r in pts],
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
