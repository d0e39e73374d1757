"""python-control systems of a model, out of the box.

>>> import ehbfta, ehbfta.control as ec
>>> model = ehbfta.load_model()
>>> plant = ec.plant_nlsys(model)                 # discrete, RK4 of eq. (1), u held
>>> loop = ec.closed_loop(model, "star", build="build")   # plant + the generated C
>>> L = ec.loop_gain(model)                        # linearised, broken at the torque input
>>> gm, pm, wcg, wcp = ec.margins(L)

The plant is integrated at the model's dt unless ``dt`` is given.  slycot is not
needed: nothing here calls the routines that use it.
"""

from __future__ import annotations

from pathlib import Path

import control as ct
import numpy as np

from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec, build_spec
from ehbfta.validate import systems
from ehbfta.validate.runner import build as build_library


def _spec(model: Model) -> Spec:
    return build_spec(derive(model))


def plant_nlsys(model: Model, dt: float | None = None) -> ct.NonlinearIOSystem:
    """The plant as a discrete-time nlsys (input u, outputs and states x1..x4)."""
    spec = _spec(model)
    return systems.plant_system(spec, dt or spec.values["dt"])


def controller_nlsys(model: Model, strategy: str = "finite_time", dt: float | None = None,
                     build: str | Path = "build") -> ct.NonlinearIOSystem:
    """The generated C controller as a discrete-time nlsys (inputs x1..x4, y_r, yd_r)."""
    spec = _spec(model)
    return systems.controller_system(spec, build_library(spec, build), strategy,
                                     dt or spec.values["dt"])


def closed_loop(model: Model, strategy: str = "finite_time", dt: float | None = None,
                build: str | Path = "build") -> ct.InterconnectedSystem:
    """Plant and generated controller interconnected: inputs y_r, yd_r; outputs x, u."""
    spec = _spec(model)
    return systems.loop_system(spec, build_library(spec, build), strategy,
                               dt or spec.values["dt"])


def loop_gain(model: Model, dt: float | None = None) -> ct.StateSpace:
    """L(z) of the sampled loop linearised at rest, broken at the torque input."""
    spec = _spec(model)
    return systems.linear_loop(spec, dt or spec.values["dt"])


def frequencies(loop: ct.StateSpace, n: int = 20000) -> np.ndarray:
    """A log grid from 1e-3 rad/s up to just below the Nyquist frequency π/dt."""
    return np.logspace(-3, np.log10(np.pi / loop.dt) - 1e-6, n)


def margins(loop: ct.StateSpace) -> tuple[float, float, float, float]:
    """(gain margin, phase margin in degrees, phase-crossover and gain-crossover frequency
    in rad/s) of L for negative feedback.

    Computed by ``ct.stability_margins`` on L's frequency response (an FRD on
    :func:`frequencies`), not on the state-space form: there python-control works
    with the transfer function's polynomials, whose roots are ill-conditioned for a
    17-state discrete loop with poles clustered at z = 1 (the plant's rigid mode
    integrates the angles; the filters are slow at this dt), and it reports
    crossovers where |L| is far from 1 — and, for a pole at z = 1 itself, a phase
    crossover at ω = 0 with gain margin 1/|L(1)| ≈ 1e-16, which is no margin at all.
    :func:`crossings` checks these numbers by direct evaluation.
    """
    w = frequencies(loop)
    frd = ct.frd(ct.frequency_response(loop, w).complex.ravel(), w, dt=loop.dt)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(frd, returnall=False)
    return float(gm), float(pm), float(wpc), float(wgc)


def crossings(loop: ct.StateSpace, omega: np.ndarray | None = None) -> dict[str, list]:
    """Gain and phase crossovers of L(e^{jωT}) on a dense grid, by direct evaluation of
    C (zI − A)^{-1} B + D (independent of python-control's margin code)."""
    dt = loop.dt
    omega = frequencies(loop) if omega is None else omega
    a, b, c, d = (np.asarray(m) for m in (loop.A, loop.B, loop.C, loop.D))
    eye = np.eye(a.shape[0])
    values = np.array([(c @ np.linalg.solve(np.exp(1j * w * dt) * eye - a, b) + d)[0, 0]
                       for w in omega])
    mag, phase = np.abs(values), np.unwrap(np.angle(values))
    gain = [(float(omega[k]), float(np.degrees(phase[k]) % 360 - 180))
            for k in np.flatnonzero(np.diff(np.sign(mag - 1)))]
    wrapped = (np.degrees(phase) + 180) % 360 - 180
    phase_x = [(float(omega[k]), float(1 / mag[k]))
               for k in np.flatnonzero(np.diff(np.sign(wrapped)) != 0)
               if abs(wrapped[k]) > 90]
    return {"gain crossovers (rad/s, phase margin deg)": gain,
            "phase crossovers (rad/s, gain margin)": phase_x}
