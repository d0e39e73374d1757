"""The derivation of one model: plant, both controller strategies, their checks.

This is the single entry point later stages use (directly or through
``derivation.json``, see :mod:`derivation.report`).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .backstepping import Controller, design
from .model import Model
from .plant import Plant, build_plant

STRATEGIES = {"finite_time": True, "star": False}
"""The paper's controller and the "*" comparison of Remark 4 (no power terms)."""


@dataclass(frozen=True)
class Derivation:
    """Everything derived for a model."""

    model: Model
    plant: Plant
    controllers: dict[str, Controller]

    @property
    def plant_params(self) -> tuple[sp.Symbol, ...]:
        """Runtime parameters of the true plant: J_l J_m C_l C_m N0 h and the gap."""
        return self.plant.params

    @property
    def controller_params(self) -> tuple[sp.Symbol, ...]:
        """Runtime parameters of the controller: its plant model (J_l..h), then the gains.

        The same vector serves both strategies; "*" ignores s_i and r.
        """
        gains = self.controllers["finite_time"].gains
        order = [f"{p}{i}" for p in "kls" for i in range(1, 5)]
        order += ["r", "c2", "c4", "gamma", "lambda1", "lambda2", "eps2", "eps3", "eps4"]
        return (*self.plant.params[:6], *(gains[name] for name in order))

    def physical(self, expr: sp.Expr) -> sp.Expr:
        """Replace a1..a3, b1..b4 by their expressions in J_l, J_m, C_l, C_m, N0, h."""
        return expr.xreplace({sp.Symbol(k, real=True): v
                              for k, v in self.plant.coefficients.items()})

    def values(self) -> dict[sp.Symbol, float]:
        """Numeric value of every parameter symbol, from the model file."""
        by_name = self.model.plant_values() | self.model.gain_values()
        symbols = (*self.plant_params, *self.controller_params)
        return {s: by_name[s.name] for s in symbols}


def derive(model: Model) -> Derivation:
    """Derive the plant (eqs. 1-8) and both controllers (eqs. 9-51) for a model."""
    plant = build_plant(model.dead_zone.model)
    controllers = {name: design(plant.system, finite_time=ft)
                   for name, ft in STRATEGIES.items()}
    return Derivation(model=model, plant=plant, controllers=controllers)
