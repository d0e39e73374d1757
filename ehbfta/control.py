"""python-control systems of a model, out of the box.

>>> import ehbfta, ehbfta.control as ec
>>> model = ehbfta.load_model()
>>> plant = ec.plant_nlsys(model)                 # discrete, RK4 of eq. (1), u held
>>> loop = ec.closed_loop(model, "star", build="build")   # plant + the generated C
>>> L = ec.loop_gain(model)                        # linearised, broken at the torque input
>>> gm, pm, wcg, wcp = ec.margins(L)

The plant is integrated at the model's dt unless ``dt`` is given: a finite step in the
range of ``simulation.dt``, and, where the controller is in the system, one the
linearised sampled loop is stable at (the step check of ``ehbfta.derivation.stepsize``);
any other is refused with one line naming what is allowed.  ``closed_loop`` and
``loop_gain`` take ``plant=other_model`` for a mismatched loop: the controller of
``model``, the plant of ``other_model`` (same structure, other values).  slycot is not
needed: nothing here calls the routines that use it.
"""

from __future__ import annotations

import math
import numbers
from pathlib import Path

import control as ct
import numpy as np

from ehbfta.base.errors import UserError
from ehbfta.codegen.library import build as build_library
from ehbfta.derivation.model import DT_RANGE, Model, ModelError
from ehbfta.derivation.spec import Spec, spec_of
from ehbfta.derivation.stepsize import check_step, continuous_abscissa, max_stable_step
from ehbfta.derivation.stepsize import linear_loop as linear_parts
from ehbfta.validate import systems

__all__ = ["closed_loop", "controller_nlsys", "crossings", "frequencies", "loop_gain",
           "margins", "plant_nlsys"]


def _spec(model: Model) -> Spec:
    return spec_of(model)


def _step(spec: Spec, dt: float | None, loop: bool) -> float:
    """The sample period: the model's (``dt`` None) or ``dt``, a finite number in the
    range of simulation.dt; with the controller in the system (``loop``), one the
    linearised sampled loop is stable at (:func:`~ehbfta.derivation.stepsize.check_step`).
    Anything else is a UserError (a ModelError for the step check) naming what is allowed."""
    lo, hi = DT_RANGE
    if dt is not None and (isinstance(dt, bool) or not isinstance(dt, numbers.Real)
                           or not math.isfinite(dt) or dt <= 0):
        raise UserError(f"dt = {dt!r}: allowed a finite sample period in seconds, "
                        f"{lo:g} <= dt <= {hi:g} s")
    step = float(spec.values["dt"] if dt is None else dt)
    if loop:
        try:
            check_step(spec, step)
        except ModelError as exc:  # "simulation.dt = ..." unless it is the model's own
            message = str(exc)
            if dt is not None:
                message = message.replace("simulation.dt = ", "dt = ", 1)
            raise ModelError(message) from None
    if not lo <= step <= hi:
        raise UserError(f"dt = {dt!r}: allowed a finite sample period in seconds, "
                        f"{lo:g} <= dt <= {hi:g} s")
    return step


def _strategy(spec: Spec, strategy: str) -> str:
    if strategy not in spec.strategies:
        raise UserError(f"strategy = {strategy!r}: allowed {', '.join(map(repr, spec.strategies))}")
    return strategy


def _structure(spec: Spec) -> str:
    p = spec.plant
    return (f"{p.summary}, states {', '.join(q.name for q in p.states)}, "
            f"parameters {', '.join(q.name for q in p.params)}")


def _plant_spec(spec: Spec, plant: Model | None) -> Spec:
    """The true plant's spec: ``spec`` itself (``plant`` None), or that of ``plant``, which
    must be a Model whose plant has the structure of ``spec``'s (the same states, parameters
    and equations, the dead-zone model among them): only its values may differ."""
    if plant is None:
        return spec
    if not isinstance(plant, Model):
        raise UserError(f"plant = {plant!r:.60}: allowed a Model (ehbfta.load_model) or None")
    other = _spec(plant)
    if other.plant != spec.plant:
        raise UserError(f"plant = {other.model_source!r} ({_structure(other)}): not the "
                        f"structure of the controller's model {spec.model_source!r} "
                        f"({_structure(spec)}); allowed: a model with the same states, "
                        "parameters and dead-zone model, other values")
    return other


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
        The sample period in seconds, finite and in the range of ``simulation.dt``
        (1e-7 to 1e-2).  Default ``None``: the model's ``simulation.dt``.

    Returns
    -------
    ct.NonlinearIOSystem
        The system ``"plant"``, sampled at ``dt``: input ``u`` (the motor torque,
        N m); states and outputs ``x1..x4`` = (θ_l, θ̇_l, θ_m, θ̇_m), the load's and
        the motor's angle (rad) and speed (rad/s).

    Raises
    ------
    UserError
        ``dt`` is not a finite number in that range (0, nan and inf are refused).
    """
    spec = _spec(model)
    return systems.plant_system(spec, _step(spec, dt, loop=False))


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
        The sample period in seconds: finite, in the range of ``simulation.dt`` (1e-7
        to 1e-2) and stable for the linearised sampled loop.  Default ``None``: the
        model's ``simulation.dt`` (checked the same way).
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
    UserError
        ``strategy`` is not one of the names above, or ``dt`` is not a finite number
        in that range.
    ModelError
        The linearised sampled loop is unstable at ``dt`` (the one-line message says
        which steps are allowed), or at any step.
    CompilerError
        No C compiler is found, or the generated code does not compile.
    """
    spec = _spec(model)
    strategy, step = _strategy(spec, strategy), _step(spec, dt, loop=True)
    return systems.controller_system(spec, build_library(spec, build), strategy, step)


def closed_loop(model: Model, strategy: str = "finite_time", dt: float | None = None,
                build: str | Path = "build", plant: Model | None = None
                ) -> ct.InterconnectedSystem:
    """Plant and generated controller interconnected: inputs y_r, yd_r; outputs x, u.

    :func:`plant_nlsys` and :func:`controller_nlsys` closed through the measured
    state and the torque, for ``control.input_output_response`` (initial state: the
    plant's, then the controller's).  With ``plant``, the loop is mismatched: the
    controller is built from ``model``, the plant from ``plant`` (what
    ``ehbfta.validate.runner.run(..., plant_values=...)`` simulates in C).

    Parameters
    ----------
    model : Model
        The model, from :func:`ehbfta.load_model`: the controller's (and, without
        ``plant``, the plant's).
    strategy : str, optional
        ``"finite_time"`` (default), ``"star"`` or ``"saturated"``.
    dt : float | None, optional
        The sample period in seconds: finite, in the range of ``simulation.dt`` (1e-7
        to 1e-2) and stable for the linearised sampled loop.  Default ``None``: the
        model's ``simulation.dt`` (checked the same way).
    build : str | Path, optional
        The build folder of the controller's C, as for :func:`controller_nlsys`
        (default ``"build"``).
    plant : Model | None, optional
        The true plant: a model of the same structure as ``model`` (the same states,
        parameters and dead-zone model; its values, such as J_l, may differ), whose
        plant parameters are used and nothing else (not its gains nor its dt).
        Default ``None``: ``model``'s plant (``plant=model`` gives the same loop).

    Returns
    -------
    ct.InterconnectedSystem
        The system ``"loop"``, sampled at ``dt``: inputs ``y_r`` (rad) and ``yd_r``
        (rad/s); outputs ``x1..x4`` (rad, rad/s) and ``u`` (N m).

    Raises
    ------
    UserError
        ``strategy`` is not one of the names above, ``dt`` is not a finite number in
        that range, or ``plant`` is not a Model of ``model``'s structure (the one-line
        message names both model files).
    ModelError
        The linearised sampled loop of ``model`` is unstable at ``dt`` (the one-line
        message says which steps are allowed), or at any step.  A mismatched loop is
        not checked: it may be simulated unstable.
    CompilerError
        No C compiler is found, or the generated code does not compile.
    """
    spec = _spec(model)
    strategy, true = _strategy(spec, strategy), _plant_spec(spec, plant)
    step = _step(spec, dt, loop=True)
    lib = build_library(spec, build)
    if true is spec:
        return systems.loop_system(spec, lib, strategy, step)
    return ct.interconnect([systems.plant_system(true, step),
                            systems.controller_system(spec, lib, strategy, step)],
                           inputs=["y_r", "yd_r"],
                           outputs=[*(q.name for q in spec.plant.states), "u"], name="loop")


def loop_gain(model: Model, dt: float | None = None, plant: Model | None = None
              ) -> ct.StateSpace:
    """L(z) of the sampled loop linearised at rest, broken at the torque input.

    The linearisation is that of the "*" strategy with l_i = 0 and the mesh in
    contact (the smooth part of the loop, as the step-size check uses); the plant is
    sampled by RK4 with the torque held.  L is for negative feedback, u = −L u: its
    input is the torque entering the plant, its output the torque commanded.

    The controller's model is also, by default, the plant's, and the matched loop's
    margins do not see a plant that differs from it.  With ``plant``, L is that of
    the mismatched loop: the controller built from ``model``, the plant's rows from
    ``plant``.  Both are linearised at the same point, rest (x = 0, controller state
    0, y_r = 0, u = 0): it is the controller's and every such plant's equilibrium,
    whatever the values (at θ = 0 the mesh transmits no torque).

    Parameters
    ----------
    model : Model
        The model, from :func:`ehbfta.load_model`: the controller's (and, without
        ``plant``, the plant's).
    dt : float | None, optional
        The sample period in seconds: finite, in the range of ``simulation.dt`` (1e-7
        to 1e-2) and stable for the linearised sampled loop (of ``model``, and with
        ``plant`` the mismatched one too).  Default ``None``: ``model``'s
        ``simulation.dt`` (checked the same way).
    plant : Model | None, optional
        The true plant, as for :func:`closed_loop`: a model of ``model``'s structure
        whose plant parameters are used.  Default ``None``: ``model``'s plant
        (``plant=model`` gives the same L, number for number).

    Returns
    -------
    ct.StateSpace
        The discrete SISO loop gain L(z), sampled at ``dt`` (states: the plant's,
        then the controller's); for :func:`margins`, :func:`crossings` or a Bode plot.
        Only for a step the loop is stable at: margins of a loop that cannot take its
        step would be meaningless (python-control reports infinite ones).

    Raises
    ------
    UserError
        ``dt`` is not a finite number in that range, or ``plant`` is not a Model of
        ``model``'s structure (the one-line message names both model files).
    ModelError
        The linearised sampled loop, of ``model`` or the mismatched one, is unstable at
        ``dt`` (the one-line message says which steps are allowed), or at any step.
    """
    spec = _spec(model)
    true = _plant_spec(spec, plant)
    step = _step(spec, dt, loop=True)
    matched = systems.linear_loop(spec, step)
    if true is spec:
        return matched
    # the state is (x, c): the plant's rows [P 0] and B = [Q; 0] depend on the plant only,
    # the controller's rows [dt F_x, I + dt F_c] and C = −K on the controller only
    n = len(spec.plant.states)
    own = systems.linear_loop(true, step)
    a = np.vstack([np.asarray(own.A)[:n], np.asarray(matched.A)[n:]])
    loop = ct.ss(a, np.asarray(own.B), np.asarray(matched.C), np.asarray(matched.D), step)
    radius = float(np.max(np.abs(np.linalg.eigvals(a - np.asarray(own.B) @ loop.C))))
    if radius >= 1:
        A, B, _, _ = linear_parts(true)
        _, _, K, F = linear_parts(spec)
        abscissa = continuous_abscissa((A, B, K, F))
        allowed = (f"any step: an eigenvalue has real part {abscissa:+.3g} 1/s; allowed: a "
                   "plant the gains stabilise" if abscissa >= 0 else
                   f"dt = {step!r} (spectral radius {radius:.6g}); allowed 0 < dt < "
                   f"{max_stable_step((A, B, K, F), step):.3g}")
        raise ModelError(f"plant = {true.model_source!r}: the linearised loop of this plant "
                         f"with the controller of {spec.model_source!r} is unstable at "
                         f"{allowed}")
    return loop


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
        The discrete SISO loop gain L(z), as from :func:`loop_gain` (which refuses a
        step the sampled loop is unstable at: the margins of such a loop, often
        ``(inf, inf, nan, nan)``, would say nothing).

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
