"""PNG figures in the layout of the paper's Figures 6-8 (simulation) and 10-11 (HIL)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from ..runner import Result
from .recording import COLORS, LABELS, PANELS, signals

SIMULATION_PANELS = PANELS[:6]  # (a)-(f) of Figures 6-8
HIL_PANELS = SIMULATION_PANELS[:2]


def _color(strategy: str) -> tuple[float, ...]:
    return tuple(c / 255 for c in COLORS[strategy])


def figure(runs: dict[str, Result], n0: float, path: Path, dpi: int = 90) -> Path:
    """One figure for one experiment: its panels with both strategies overlaid."""
    first = next(iter(runs.values()))
    panels = HIL_PANELS if first.experiment.geared_sensing else SIMULATION_PANELS
    rows = (len(panels) + 1) // 2
    fig, axes = plt.subplots(rows, 2, figsize=(11, 3 * rows), squeeze=False)
    series = {s: signals(r, n0) for s, r in runs.items()}
    # thin the lines for drawing only: 1 ms is finer than the figure's pixels
    step = max(1, round(1e-3 / first.dt))
    for ax, (title, name, reference) in zip(axes.flat, panels, strict=False):
        if reference:
            ax.plot(first.t[::step], getattr(first, reference)[::step], color="k", lw=1,
                    ls="--", label="reference")
        for strategy, values in series.items():
            ax.plot(first.t[::step], values[name][::step], color=_color(strategy), lw=1,
                    label=LABELS[strategy])
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    fig.suptitle(f"{first.experiment.title} (paper Figure {first.experiment.figure})")
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
