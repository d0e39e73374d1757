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

from ehbfta.codegen.library import build as build_library
from ehbfta.derivation.model import Model
from ehbfta.derivation.spec import Spec, spec_of
from ehbfta.validate import systems

__all__ = ["closed_loop", "controller_nlsys", "crossings", "frequencies", "loop_gain",
           "margins", "plant_nlsys"]


def _spec(model: Model) -> Spec:
    return spec_of(model)


def plant_nlsys(model: Model, dt: float | None = None) -> ct.NonlinearIOSystem:
    """The plant as a discrete-time nlsys (input u, outputs and states x1..x4).

    Each sample is one RK4 step of the sympy equations of eq. (1), with the dead zone
    and the torque limit, u held over the step: not the generated C, so a loop built
    from it checks the C independently.

    Parameters
    ----------
    model : Model
        The model, from :func:`ehbfta.load_model`: the plant's parameters.
    dt : float | None, optional
        The sample period in seconds.  Default ``None``: the model's
        ``simulation.dt``.

    Returns
    -------
    ct.NonlinearIOSystem
        The system ``"plant"``, sampled at ``dt``: input ``u`` (the motor torque,
        N m); states and outputs ``x1..x4`` = (θ_l, θ̇_l, θ_m, θ̇_m), the load's and
        the motor's angle (rad) and speed (rad/s).
    """
    spec = _spec(model)
    return systems.plant_system(spec, dt or spec.values["dt"])


def controller_nlsys(model: Model, strategy: str = "finite_time", dt: float | None = None,
                     build: str | Path = "build") -> ct.NonlinearIOSystem:
    """The generated C controller as a discrete-time nlsys (inputs x1..x4, y_r, yd_r).

    Each sample calls the compiled ``<strategy>_controller_update`` once, with the
    model's controller parameters.

    Parameters
    ----------
    model : Model
        The model, from :func:`ehbfta.load_model`: plant model, gains, torque limit.
    strategy : str, optional
        ``"finite_time"`` (default), ``"star"`` or ``"saturated"``.
    dt : float | None, optional
        The sample period in seconds.  Default ``None``: the model's
        ``simulation.dt``.
    build : str | Path, optional
        The build folder the C is generated and compiled in (default ``"build"``);
        a folder already holding the same sources is loaded without compiling.

    Returns
    -------
    ct.NonlinearIOSystem
        The system ``"controller"``, sampled at ``dt``: inputs ``x1..x4`` (rad,
        rad/s), ``y_r`` (rad) and ``yd_r`` (rad/s); the strategy's controller states
        (``abar2..``, ``xi1..``, ``Dhat1..``); output ``u`` (N m).

    Raises
    ------
    CompilerError
        No C compiler is found, or the generated code does not compile.
    KeyError
        ``strategy`` is not one of the names above.
    """
    spec = _spec(model)
    return systems.controller_system(spec, build_library(spec, build), strategy,
                                     dt or spec.values["dt"])


def closed_loop(model: Model, strategy: str = "finite_time", dt: float | None = None,
                build: str | Path = "build") -> ct.InterconnectedSystem:
    """Plant and generated controller interconnected: inputs y_r, yd_r; outputs x, u.

    :func:`plant_nlsys` and :func:`controller_nlsys` closed through the measured
    state and the torque, for ``control.input_output_response`` (initial state: the
    plant's, then the controller's).

    Parameters
    ----------
    model : Model
        The model, from :func:`ehbfta.load_model`.
    strategy : str, optional
        ``"finite_time"`` (default), ``"star"`` or ``"saturated"``.
    dt : float | None, optional
        The sample period in seconds.  Default ``None``: the model's
        ``simulation.dt``.
    build : str | Path, optional
        The build folder of the controller's C, as for :func:`controller_nlsys`
        (default ``"build"``).

    Returns
    -------
    ct.InterconnectedSystem
        The system ``"loop"``, sampled at ``dt``: inputs ``y_r`` (rad) and ``yd_r``
        (rad/s); outputs ``x1..x4`` (rad, rad/s) and ``u`` (N m).

    Raises
    ------
    CompilerError
        No C compiler is found, or the generated code does not compile.
    KeyError
        ``strategy`` is not one of the names above.
    """
    spec = _spec(model)
    return systems.loop_system(spec, build_library(spec, build), strategy,
                               dt or spec.values["dt"])


def loop_gain(model: Model, dt: float | None = None) -> ct.StateSpace:
    """L(z) of the sampled loop linearised at rest, broken at the torque input.

    The linearisation is that of the "*" strategy with l_i = 0 and the mesh in
    contact (the smooth part of the loop, as the step-size check uses); the plant is
    sampled by RK4 with the torque held.  L is for negative feedback, u = −L u: its
    input is the torque entering the plant, its output the torque commanded.

    Parameters
    ----------
    model : Model
        The model, from :func:`ehbfta.load_model`.
    dt : float | None, optional
        The sample period in seconds.  Default ``None``: the model's
        ``simulation.dt``.

    Returns
    -------
    ct.StateSpace
        The discrete SISO loop gain L(z), sampled at ``dt`` (states: the plant's,
        then the controller's); for :func:`margins`, :func:`crossings` or a Bode plot.
    """
    spec = _spec(model)
    return systems.linear_loop(spec, dt or spec.values["dt"])


def frequencies(loop: ct.StateSpace, n: int = 20000) -> np.ndarray:
    """A log grid from 1e-3 rad/s up to just below the Nyquist frequency π/dt.

    Parameters
    ----------
    loop : ct.StateSpace
        A discrete-time system; only its sample period ``loop.dt`` (seconds) is used.
    n : int, optional
        The number of frequencies (default 20000).

    Returns
    -------
    np.ndarray
        Shape (n,): logarithmically spaced frequencies in rad/s, from 1e-3 up to
        10^(−1e-6) π/dt (a relative 2.3e-6 below the Nyquist frequency).
    """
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

    Parameters
    ----------
    loop : ct.StateSpace
        The discrete SISO loop gain L(z), as from :func:`loop_gain`.

    Returns
    -------
    gm : float
        The gain margin, as a factor (not in dB); where L crosses −180° more than
        once, the one closest to 1.  ``inf`` if the phase never crosses −180°.
    pm : float
        The phase margin in degrees, the smallest in magnitude; ``inf`` if |L|
        never crosses 1.
    wpc : float
        The phase-crossover frequency of ``gm`` in rad/s (``nan`` if none).
    wgc : float
        The gain-crossover frequency of ``pm`` in rad/s (``nan`` if none).
    """
    w = frequencies(loop)
    frd = ct.frd(ct.frequency_response(loop, w).complex.ravel(), w, dt=loop.dt)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(frd, returnall=False)
    return float(gm), float(pm), float(wpc), float(wgc)


def crossings(loop: ct.StateSpace, omega: np.ndarray | None = None) -> dict[str, list]:
    """Gain and phase crossovers of L(e^{jωT}) on a dense grid, by direct evaluation of
    C (zI − A)^{-1} B + D (independent of python-control's margin code).

    A crossover is reported at the grid point just below it (no interpolation), so
    the grid's spacing bounds its accuracy.

    Parameters
    ----------
    loop : ct.StateSpace
        The discrete SISO loop gain L(z), as from :func:`loop_gain`.
    omega : np.ndarray | None, optional
        The grid, shape (n,), in rad/s, increasing and below π/dt.  Default
        ``None``: :func:`frequencies` of ``loop``.

    Returns
    -------
    dict[str, list]
        ``"gain crossovers (rad/s, phase margin deg)"``: a list of (ω, phase
        margin in degrees) tuples, one per crossing of |L| = 1; ``"phase
        crossovers (rad/s, gain margin)"``: a list of (ω, 1/|L|) tuples, one per
        crossing of the phase through −180° (modulo 360°).
    """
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
