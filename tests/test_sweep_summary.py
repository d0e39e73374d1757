"""The sweep's summary and plots from rows made here (no sweep run): unstable runs are
counted as unstable, never as a band."""

from __future__ import annotations

from pathlib import Path

from ehbfta.derivation.model import load_model, preset_path
from ehbfta.validate import montecarlo
from ehbfta.validate.output.figures import sweep_figures

SWEEP = montecarlo.Sweep(plants=3, sample_periods=(1e-5, 1e-2), precisions=("double",),
                         experiments=("exp1",), strategies=("saturated",))


def _rows(stable_at_slow: bool) -> list[dict]:
    """Three plants at two sample periods: all stable at 10 µs; at 10 ms all stable or
    none (an unstable run's max_e1_after is whatever the runner left, here 0)."""
    rows = []
    for period in SWEEP.sample_periods:
        for plant in range(SWEEP.plants):
            stable = period < 1e-3 or stable_at_slow
            rows.append({"experiment": "exp1", "strategy": "saturated", "precision": "double",
                         "sample_period": period, "plant": plant, "stable": stable,
                         "max_e1_after": 0.01 * (plant + 1) if stable else 0.0,
                         "mismatch_rms": 0.05 * plant, "mismatch": 0.1 * plant})
    return rows


def test_no_stable_run_has_no_median_band() -> None:
    found = montecarlo.findings(_rows(stable_at_slow=False), SWEEP)
    slow = next(c for c in found["cases"] if c["sample_period"] == 1e-2)
    fast = next(c for c in found["cases"] if c["sample_period"] == 1e-5)
    assert slow["stable"] == 0 and slow["median"] is None
    assert fast["median"] == 0.02  # the median of 0.01, 0.02, 0.03
    md = montecarlo.markdown(found, SWEEP, load_model(preset_path("actuator")), 1.0, "1 worker")
    assert "| 10 ms | 0/3 | — |" in md and "| 0.01 ms | 3/3 | 0.02 |" in md


def test_stable_runs_keep_their_median() -> None:
    found = montecarlo.findings(_rows(stable_at_slow=True), SWEEP)
    assert all(c["median"] == 0.02 for c in found["cases"])


def test_the_plots_are_written_with_unstable_runs(tmp_path: Path) -> None:
    names = sweep_figures(_rows(stable_at_slow=False), SWEEP.band, tmp_path)
    assert all((tmp_path / n).stat().st_size > 5000 for n in names)
