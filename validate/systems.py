"""The plant and the generated controller as python-control systems.

* :func:`plant_system`: the plant (eq. 1 with the dead zone) as a discrete-time
  ``nlsys``, one RK4 step of the sympy equations per sample with u held — not the
  generated C, so a loop built from it checks the C independently;
* :func:`controller_system`: the compiled ``<strategy>_controller_update`` as a
  discrete-time ``nlsys`` (inputs x, y_r, ẏ_r; states c; output u);
* :func:`loop_system`: the two interconnected (inputs y_r, ẏ_r; outputs x, u);
* :func:`linear_loop`: the loop broken at the torque input, linearised at rest
  (the "*" strategy with l_i = 0 and the mesh in contact, the smooth part that
  :mod:`ehbfta.derivation.stepsize` also uses), as a discrete ``StateSpace``
  L(z) for negative feedback: margins and Bode plots of the sampled loop.
"""

from __future__ import annotations

import control as ct
import numpy as np

from ehbfta.codegen.binding import Library
from ehbfta.derivation.numeric import closed_loop
from ehbfta.derivation.spec import Spec
from ehbfta.derivation.stepsize import linear_loop as linear_parts

from .runner import parameter_vectors


def plant_system(spec: Spec, dt: float) -> ct.NonlinearIOSystem:
    loop = closed_loop(spec, "star", spec.values, dt)
    names = [q.name for q in spec.plant.states]

    def update(_t, x, u, _params):
        k1 = np.array(loop.plant_rate(tuple(x), u[0]))
        k2 = np.array(loop.plant_rate(tuple(x + dt / 2 * k1), u[0]))
        k3 = np.array(loop.plant_rate(tuple(x + dt / 2 * k2), u[0]))
        k4 = np.array(loop.plant_rate(tuple(x + dt * k3), u[0]))
        return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

    return ct.nlsys(update, None, inputs=["u"], outputs=names, states=names, dt=dt,
                    name="plant")


def controller_system(spec: Spec, lib: Library, strategy: str, dt: float
                      ) -> ct.NonlinearIOSystem:
    p_c, _ = parameter_vectors(spec)
    n_x = len(spec.plant.states)
    names = [q.name for q in spec.plant.states]
    last: dict = {}

    def sample(c, inputs) -> list[np.ndarray]:
        """controller_update once per sample (python-control asks for output and update)."""
        key = (c.tobytes(), inputs.tobytes())
        if key not in last:
            last.clear()
            x, y_r, yd_r = inputs[:n_x], inputs[n_x], inputs[n_x + 1]
            last[key] = lib.controller_update(strategy, x, y_r, yd_r, c, p_c, dt)
        return last[key]

    return ct.nlsys(lambda _t, c, inputs, _p: sample(c, inputs)[1],
                    lambda _t, c, inputs, _p: sample(c, inputs)[0],
                    inputs=[*names, "y_r", "yd_r"], outputs=["u"],
                    states=[q.name for q in spec.strategies[strategy].states], dt=dt,
                    name="controller")


def loop_system(spec: Spec, lib: Library, strategy: str, dt: float) -> ct.InterconnectedSystem:
    names = [q.name for q in spec.plant.states]
    return ct.interconnect([plant_system(spec, dt), controller_system(spec, lib, strategy, dt)],
                           inputs=["y_r", "yd_r"], outputs=[*names, "u"], name="loop")


def linear_loop(spec: Spec, dt: float) -> ct.StateSpace:
    """L(z), the loop gain at the plant's torque input, for negative feedback u = −L u."""
    A, B, K, F = linear_parts(spec)
    n, m = A.shape[0], F.shape[0]
    hA = dt * A
    P = np.eye(n) + hA + hA @ hA / 2 + hA @ hA @ hA / 6 + hA @ hA @ hA @ hA / 24
    Q = dt * (np.eye(n) + hA / 2 + hA @ hA / 6 + hA @ hA @ hA / 24) @ B
    # state (x, c); input: the torque entering the plant; output: the torque commanded
    a = np.block([[P, np.zeros((n, m))], [dt * F[:, :n], np.eye(m) + dt * F[:, n:]]])
    b = np.vstack([Q, np.zeros((m, 1))])
    return ct.ss(a, b, -K, np.zeros((1, 1)), dt)
