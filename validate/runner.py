"""Running the compiled generated code on an experiment.

``run`` drives one experiment with one strategy through ``<strategy>_simulate`` of a
library that :func:`ehbfta.codegen.library.build` compiled.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from ehbfta.base.errors import UserError
from ehbfta.base.names import SATURATED
from ehbfta.codegen.binding import Library
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec

from .experiments import Experiment
from .metrics import Metrics, metrics


class SimulationError(UserError):
    """A run whose state became non-finite."""


@dataclass(frozen=True)
class Result:
    """One simulated run, sampled at t_k = k dt."""

    experiment: Experiment
    strategy: str
    dt: float  # spacing of t: the integration step (times the stride, see run)
    t: np.ndarray  # (N+1,)
    y_r: np.ndarray  # (N+1,) reference at every t_k
    yd_r: np.ndarray
    x: np.ndarray  # (N+1, 4) true plant state
    c: np.ndarray  # (N+1, 9) controller state
    u: np.ndarray  # (N,) torque held over [t_k, t_k+1)
    alpha: np.ndarray  # (N, 3) virtual controls α_2..α_4 at t_k
    state_names: tuple[str, ...]
    u_max: float  # the plant's torque limit (inf: none)

    @cached_property
    def e1(self) -> np.ndarray:
        """Tracking error of the load angle, x1 − y_r (the paper's z1)."""
        return self.x[:, 0] - self.y_r

    @cached_property
    def metrics(self) -> Metrics:
        """The run's :func:`~.metrics.metrics`, computed once."""
        return metrics(self)

    @property
    def lost(self) -> bool:
        """The run lost the reference: somewhere |e1| exceeds twice the reference's range
        (right after a step |e1| is the step, up to the whole range).

        Such a run stayed finite but diverged; no claim is judged on it.
        """
        return bool(np.max(np.abs(self.e1)) > 2 * np.ptp(self.y_r))

    def column(self, name: str) -> np.ndarray:
        """A state by name (x1..x4, abar2.., xi1.., Dhat1..)."""
        i, n = self.state_names.index(name), self.x.shape[1]
        return self.x[:, i] if i < n else self.c[:, i - n]


def observer_vector(spec: Spec) -> np.ndarray:
    """p_o of a model with [sensors] at its values: the plant's parameters as the observer
    knows them (the nominal ones), then the gains L (``ehb_params.h``: EHB_PO_*)."""
    if spec.observer is None:
        raise ValueError("the model declares no [sensors]: it has no observer")
    return np.array([spec.values[p.name] for p in spec.observer.params])


def parameter_vectors(spec: Spec, values: Mapping[str, float] | None = None,
                      plant_values: Mapping[str, float] | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
    """p_c and p_p: the controller's and the true plant's parameters (default: the model).
    A value given for a constant the code fixes (r written as a fraction) must be the
    model's: the code would ignore any other."""
    values = spec.values if values is None else values
    plant_values = values if plant_values is None else plant_values
    parameters = {p.name for p in (*spec.controller_params, *spec.plant.params)} | {"dt"}
    for name in sorted(set(spec.values) - parameters):
        if name in values and values[name] != spec.values[name]:
            raise UserError(f"{name} = {values[name]!r}: fixed at {spec.values[name]!r} in "
                            "the generated code (the model file writes it as a fraction); "
                            "regenerate from a model with the new value to change it")
    return (np.array([values[p.name] for p in spec.controller_params]),
            np.array([plant_values[p.name] for p in spec.plant.params]))


def run(lib: Library, spec: Spec, experiment: Experiment, strategy: str,
        dt: float | None = None, values: Mapping[str, float] | None = None,
        plant_values: Mapping[str, float] | None = None, stride: int = 1) -> Result:
    """Simulate one experiment from rest through the compiled ``<strategy>_simulate``.

    Parameters
    ----------
    lib : Library
        The compiled library of ``spec``'s structure.
    spec : Spec
        The model's spec.
    experiment : Experiment
        The reference and the duration.
    strategy : str
        A strategy of :data:`ehbfta.base.names.STRATEGIES`.
    dt : float | None, optional
        The integration step, s (default: the model's).
    values : Mapping[str, float] | None, optional
        The controller's parameter values (default: the model's).
    plant_values : Mapping[str, float] | None, optional
        The true plant's parameter values (default: ``values``): a mismatched plant.
    stride : int, optional
        Keep every ``stride``-th sample; the result's dt is then dt · stride.

    Returns
    -------
    Result
        The run, sampled at t_k = k · dt · stride.

    Raises
    ------
    SimulationError
        The state became non-finite.
    """
    dt = spec.values["dt"] if dt is None else dt
    p_c, p_p = parameter_vectors(spec, values, plant_values)
    t = experiment.times(dt)
    y_all, yd_all = experiment.reference(t)
    y_r, yd_r = y_all[:-1], yd_all[:-1]  # what the controller sees: t_0..t_{N-1}
    x0 = np.zeros(len(spec.plant.states))
    c0 = lib.controller_init(strategy, x0, y_r[0], yd_r[0], p_c)
    out = lib.simulate(strategy, np.concatenate([x0, c0]), y_r, yd_r, p_c, p_p, dt, stride)
    names = (*(q.name for q in spec.plant.states),
             *(q.name for q in spec.strategies[strategy].states))
    if out.status:
        k = out.status
        row = out.states[-(-k // stride)]
        bad = names[int(np.flatnonzero(~np.isfinite(row))[0])]
        raise SimulationError(
            f"{experiment.name} ({strategy}): the state became non-finite at t = {k * dt:.6g} s "
            f"({bad}); the loop is unstable for these gains or dt = {dt:g} is too large")
    x = out.states[:, :len(x0)]
    return Result(
        experiment=experiment, strategy=strategy, dt=dt * stride, t=t[::stride],
        y_r=y_all[::stride], yd_r=yd_all[::stride], x=x,
        c=out.states[:, len(x0):], u=out.u, alpha=out.alpha, state_names=names,
        u_max=float(p_p[[p.name for p in spec.plant.params].index("u_max")]))


def try_run(lib: Library, spec: Spec, experiment: Experiment, strategy: str,
            **options: Any) -> Result | None:
    """:func:`run`, or None where the run blows up (:class:`SimulationError`)."""
    try:
        return run(lib, spec, experiment, strategy, **options)
    except SimulationError:
        return None


def run_each(lib: Library, spec: Spec, experiment: Experiment, strategies: Iterable[str],
             **options: Any) -> dict[str, Result | None]:
    """:func:`try_run` of every strategy on one experiment (strategy -> result or None)."""
    return {s: try_run(lib, spec, experiment, s, **options) for s in strategies}


def strategies(model: Model, spec: Spec) -> tuple[str, ...]:
    """The strategies run on a model: the saturation-aware one only where there is a
    limit (without one it is the finite-time strategy, step for step)."""
    return tuple(s for s in spec.strategies if s != SATURATED or model.plant.limited)
