"""The derivation of one model: plant, the controller strategies, the planned design.

This is the single entry point later stages use (directly or through
``derivation.json``, see :mod:`derivation.report`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ehbfta.base.names import FINITE_TIME, SATURATED, STAR

from .backstepping import U_MAX, Controller, design
from .model import Model
from .observer import Observer
from .observer import design as observer_design
from .plant import Plant, build_plant

DESIGN_OPTIONS = {FINITE_TIME: {"finite_time": True},
                  STAR: {"finite_time": False},
                  SATURATED: {"finite_time": True, "saturation": True}}
"""The design options of each strategy of :data:`ehbfta.base.names.STRATEGIES`."""


@dataclass(frozen=True)
class Derivation:
    """Everything derived for a model."""

    model: Model
    plant: Plant
    controllers: dict[str, Controller]
    observer: Observer | None = None  # the model's [sensors]: the output-feedback case
    planned: Controller | None = None  # the planned design (a model with a torque limit)

    @property
    def controller_params(self) -> tuple[sp.Symbol, ...]:
        """Runtime parameters of the controller: its plant model (the physical parameters
        its coefficients a_i, b_i are made of), the gains in the model file's order, and
        the torque limit.  The same vector serves every strategy: "*" ignores s_i and r,
        only the saturation-aware strategy reads u_max."""
        system = self.plant.system
        physical = set().union(*(c.free_symbols for c in self.plant.coefficients.values()),
                               *(e.free_symbols for e in (*system.f, *system.g)))
        model = tuple(p for p in self.plant.params if p in physical)
        return (*model, *self.controllers["finite_time"].gains.values(), U_MAX)


def derive(model: Model) -> Derivation:
    """Derive the plant (eqs. 1-8), the controllers (eqs. 9-51), for a model with a torque
    limit the planned design, and for a model with [sensors] the observer
    (derivation/observer.py)."""
    plant = build_plant(model.plant)
    smooth = model.gains.delta is not None
    controllers = {name: design(plant.system, **options, smooth=smooth)
                   for name, options in DESIGN_OPTIONS.items()}
    sensors = model.sensors
    observer = (observer_design(plant, sensors.measured, sensors.bandwidth,
                                model.plant_values()) if sensors is not None else None)
    planned = (design(plant.system, finite_time=True, saturation=True, smooth=smooth,
                      planned=True) if model.plant.limited else None)
    return Derivation(model=model, plant=plant, controllers=controllers, observer=observer,
                      planned=planned)
