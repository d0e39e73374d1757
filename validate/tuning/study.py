"""``ehbfta tune``: optimise, check on the true controller, compare, stress, sweep u_max.

After :func:`ehbfta.validate.tuning.optimize.tune` (the smoothed surrogate at a coarse step):

* the gains run on the true generated controller at the model's step; if the
  commanded torque still exceeds u_max anywhere, the hard-constrained stage is
  repeated with the limit scaled down by the overshoot (``REFINE_ROUNDS``);
* tuned and default gains are compared on all five experiments, both
  strategies, under the same u_max;
* the tuned gains face ±20 % mismatch in J_l, J_m, C_l, C_m, h, α between
  the controller's model and the plant (Remark 3): all 64 corners and a seeded
  random sample;
* a Pareto sweep tunes afresh from the model's gains for several u_max (on
  Exp. 1 and Exp. 2) and plots the error band against u_max with the paper's
  reported bands marked.
"""

from __future__ import annotations

import io
import itertools
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ehbfta.codegen.binding import Library
from ehbfta.derivation.model import Model, parse_model
from ehbfta.derivation.spec import Spec

from .. import paper
from ..experiments import BY_NAME, EXPERIMENTS
from ..metrics import Metrics, metrics, window_band
from ..report import LABELS
from ..runner import SimulationError, run
from .optimize import BOUNDS, PENALTY_STAGES, Result, Setup, tune

STRATEGIES = ("finite_time", "star")
MISMATCHED = ("J_l", "J_m", "C_l", "C_m", "h", "alpha")
MISMATCH = 0.2
RANDOM_SAMPLES = 16
REFINE_ROUNDS = 2
PARETO_U_MAX = (5.0, 10.0, 50.0, 200.0)


def true_peak(lib: Library, spec: Spec, values: dict[str, float],
              experiments: tuple = EXPERIMENTS) -> float:
    """Largest commanded |u| of the true controller over the experiments."""
    return max(float(np.abs(run(lib, spec, e, "finite_time", values=values).u).max())
               for e in experiments)


def refine(lib: Library, spec: Spec, setup: Setup, result: Result,
           say: Callable[[str], None]) -> tuple[Result, float]:
    """Repeat the constrained stage until the true controller respects u_max.

    The result keeps the cost at the original start, and counts every iteration.
    """
    u_max = result.values["u_max"]
    experiments = setup.experiments
    peak = true_peak(lib, spec, result.values, experiments)
    for round_ in range(1, REFINE_ROUNDS + 1):
        if peak <= u_max:
            break
        margin = 1 - (1 - setup.torque_margin) * u_max / peak
        say(f"tune: true controller commands {peak:.4g} N m > u_max = {u_max:g}; refining "
            f"(round {round_}, margin {margin:.3f})")
        setup = replace(setup, torque_margin=margin)
        again = tune(spec, setup, say, start=result.values, stages=PENALTY_STAGES[-1:])
        result = replace(again, cost_start=result.cost_start,
                         iterations=result.iterations + again.iterations,
                         seconds=result.seconds + again.seconds)
        peak = true_peak(lib, spec, result.values, experiments)
    return result, peak


def compare(lib: Library, spec: Spec, default: dict[str, float],
            tuned: dict[str, float]) -> dict[tuple[str, str, str], Metrics]:
    """Metrics of both gain sets, both strategies, all experiments (true controller)."""
    return {(e.name, s, which): metrics(run(lib, spec, e, s, values=values))
            for which, values in (("default", default), ("tuned", tuned))
            for e in EXPERIMENTS for s in STRATEGIES}


@dataclass(frozen=True)
class Robustness:
    experiment: str
    variants: int
    unstable: int
    e1_rms: float  # worst over the variants
    band: float
    u_peak: float
    nominal_e1_rms: float


def mismatched_plants(values: dict[str, float], seed: int = 0) -> list[dict[str, float]]:
    """Plant values at every ±20 % corner of MISMATCHED, then a seeded random sample."""
    names = [n for n in MISMATCHED if n in values]
    plants = [values | {n: values[n] * (1 + MISMATCH * s) for n, s in zip(names, signs,
                                                                           strict=True)}
              for signs in itertools.product((-1, 1), repeat=len(names))]
    rng = np.random.default_rng(seed)
    plants += [values | {n: values[n] * rng.uniform(1 - MISMATCH, 1 + MISMATCH) for n in names}
               for _ in range(RANDOM_SAMPLES)]
    return plants


def robustness(lib: Library, spec: Spec, tuned: dict[str, float]) -> list[Robustness]:
    """Worst case of the tuned finite-time controller over mismatched plants."""
    plants = mismatched_plants(tuned)
    rows = []
    for e in EXPERIMENTS:
        worst = {"e1_rms": 0.0, "band": 0.0, "u_peak": 0.0}
        unstable = 0
        for plant in plants:
            try:
                m = metrics(run(lib, spec, e, "finite_time", values=tuned, plant_values=plant))
            except SimulationError:
                unstable += 1
                continue
            worst = {k: max(v, getattr(m, k)) for k, v in worst.items()}
        nominal = metrics(run(lib, spec, e, "finite_time", values=tuned))
        rows.append(Robustness(e.name, len(plants), unstable, worst["e1_rms"], worst["band"],
                               worst["u_peak"], nominal.e1_rms))
    return rows


def pareto(lib: Library, spec: Spec, base: Result, setup: Setup,
           say: Callable[[str], None]) -> list[tuple[float, float, float, float]]:
    """(u_max, Exp. 1 band, Exp. 2 near-zero band, true peak |u|) for re-tuned gains."""
    points = []
    sweep = sorted({base.values["u_max"], *PARETO_U_MAX})
    pareto_setup = replace(setup, experiments=(BY_NAME["exp1"], BY_NAME["exp2"]))
    for u_max in sweep:
        if u_max == base.values["u_max"]:
            values = base.values
        else:  # an independent tuning from the model's gains, as for the main result
            say(f"tune: Pareto point u_max = {u_max:g} N m")
            point_setup = replace(pareto_setup, u_max=u_max)
            start = {"u_max": u_max}
            values = refine(lib, spec, point_setup, tune(spec, point_setup, say, start=start),
                            say)[0].values
        r1 = run(lib, spec, BY_NAME["exp1"], "finite_time", values=values)
        r2 = run(lib, spec, BY_NAME["exp2"], "finite_time", values=values)
        lo1, hi1 = window_band(r1, paper.after_transient(r1))
        lo2, hi2 = window_band(r2, paper.near_zero(r2))
        points.append((u_max, hi1 - lo1, hi2 - lo2,
                       float(max(np.abs(r1.u).max(), np.abs(r2.u).max()))))
    return points


def pareto_figure(points: list[tuple[float, float, float, float]]) -> bytes:
    """The Pareto PNG, as bytes."""
    u, band1, band2, _ = np.array(points).T
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.loglog(u, band1, "o-", label="Exp. 1 error band (t >= 0.5 s)")
    ax.loglog(u, band2, "s-", label="Exp. 2 error band near x1 = 0")
    for claim in paper.CLAIMS:
        if claim.kind == "band" and claim.strategy == "finite_time" and \
                claim.experiment in ("exp1", "exp2"):
            width = claim.band[1] - claim.band[0]
            ax.axhline(width, color="k", ls=":", lw=1)
            ax.text(u.min(), width, f" paper, {claim.experiment}: {width:g} rad",
                    va="bottom", fontsize=8)
    ax.set_xlabel("u_max (N m)")
    ax.set_ylabel("x1 error band width (rad)")
    ax.set_title("Tuned finite-time controller: error band against the torque limit",
                 fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    plt.close(fig)
    return buffer.getvalue()


def model_toml(model: Model, values: dict[str, float], header: list[str]) -> str:
    """A model file with the tuned controller constants, accepted by every command."""
    data = model.canonical()
    ctl = data["controller"]
    for key in ("k", "l", "s"):
        ctl[key] = [values[f"{key}{i}"] for i in range(1, 5)]
    ctl["eps"] = [values[f"eps{i}"] for i in range(2, 5)]
    for key in ("r", "c2", "c4", "gamma", "lambda1", "lambda2"):
        ctl[key] = values[key]
    lines = [f"# {line}" for line in header]
    for section, table in data.items():
        lines += ["", f"[{section}]"]
        for key, value in table.items():
            if isinstance(value, list):
                text = "[" + ", ".join(repr(float(v)) for v in value) + "]"
            elif isinstance(value, str):
                text = f'"{value}"'
            else:
                text = repr(float(value))
            lines.append(f"{key} = {text}")
    text = "\n".join(lines) + "\n"
    parse_model(tomllib.loads(text), source="tuned")  # the file must load as it is
    return text


def markdown(result: Result, peak: float, table: dict, robust: list[Robustness],
             points: list, setup: Setup, model: Model, pareto_png: str) -> str:
    u_max = result.values["u_max"]
    lines = [
        "# Gain tuning", "",
        f"Model `{model.source}`; objective and method: see `validate/tune.py`.  Surrogate "
        f"step {setup.dt:g} s over "
        f"{'all' if setup.horizon is None else f'the first {setup.horizon:g} s'} of each "
        "experiment; "
        f"smoothing δ = {setup.smooth:g}.", "",
        f"- cost (Σ mean((e1/range)²) over the experiments, surrogate): "
        f"{result.cost_start:.4g} at the defaults → {result.cost:.4g} tuned "
        f"({result.iterations} IPOPT iterations, last status {result.status}, "
        f"{result.seconds:.0f} s)",
        "- constraint margins at the solution (surrogate): "
        + ", ".join(f"{k} {v:.4g}" for k, v in result.constraints.items()),
        f"- true controller at dt = {model.dt:g} s: peak commanded |u| = {peak:.4g} N m "
        f"(u_max = {u_max:g} N m): {'within' if peak <= u_max else '**exceeds**'} the limit",
        "", "| constant | default | tuned | bounds |", "|---|---|---|---|"]
    default = model.gain_values()
    lines += [f"| {n} | {default[n]:.4g} | {result.values[n]:.4g} | {lo:g} … {hi:g} |"
              for n, (lo, hi) in BOUNDS.items()]
    lines += ["", f"## Tuned against default gains (true controller, u_max = {u_max:g} N m)", "",
              "| run | strategy | gains | e1 band, t ≥ 0.5 s (rad) | RMS e1 | peak abs(u) "
              "(N m) | time at ±u_max |", "|---|---|---|---|---|---|---|"]
    for (exp, s, which), m in table.items():
        lines.append(f"| {exp} | {LABELS[s]} | {which} | {m.e1_min:+.4f} … {m.e1_max:+.4f} | "
                     f"{m.e1_rms:.4f} | {m.u_peak:.4g} | {100 * m.saturated:.1f} % |")
    lines += ["", "## Robustness of the tuned gains (finite-time strategy)", "",
              f"Plant J_l, J_m, C_l, C_m, h, α each ×(1 ± {MISMATCH:g}) against the "
              f"controller's nominal model: {robust[0].variants} plants (the 64 corners and "
              f"{RANDOM_SAMPLES} seeded random).", "",
              "| run | worst RMS e1 | nominal RMS e1 | worst band (rad) | worst peak abs(u) | "
              "unstable plants |", "|---|---|---|---|---|---|"]
    lines += [f"| {r.experiment} | {r.e1_rms:.4f} | {r.nominal_e1_rms:.4f} | {r.band:.4f} | "
              f"{r.u_peak:.4g} | {r.unstable} |" for r in robust]
    lines += ["", "## Pareto: error band against u_max", "",
              "Re-tuned on Exp. 1 and Exp. 2 for each limit (and refined until the true "
              "controller respects it), evaluated on the true controller.",
              "", "| u_max (N m) | Exp. 1 band (rad) | Exp. 2 band near x1 = 0 (rad) | "
              "true peak abs(u) (N m) |", "|---|---|---|---|"]
    lines += [f"| {u:g} | {b1:.4g} | {b2:.4g} | {pk:.4g} |" for u, b1, b2, pk in points]
    lines += ["", f"![Pareto]({pareto_png})", ""]
    return "\n".join(lines)


def tune_command(model: Model, spec: Spec, lib: Library, out: Path, setup: Setup,
                 say: Callable[[str], None]) -> dict[str, str | bytes]:
    """Everything ``ehbfta tune`` writes, by file name (relative to out's folder)."""
    result = tune(spec, setup, say)
    result, peak = refine(lib, spec, setup, result, say)
    say("tune: comparing tuned and default gains")
    table = compare(lib, spec, spec.values, result.values)
    say("tune: robustness to ±20 % plant mismatch")
    robust = robustness(lib, spec, result.values)
    points = pareto(lib, spec, result, setup, say)
    stem = out.stem
    png = f"{stem}_pareto.png"
    header = [f"Tuned by `ehbfta tune` from {model.source} (sha256 {model.digest()}).",
              f"Surrogate cost {result.cost_start:.4g} -> {result.cost:.4g}; true peak |u| "
              f"{peak:.4g} N m for u_max = {result.values['u_max']:g} N m.",
              f"Report: {stem}_report.md"]
    return {out.name: model_toml(model, result.values, header),
            f"{stem}_report.md": markdown(result, peak, table, robust, points, setup, model,
                                          png),
            png: pareto_figure(points)}
