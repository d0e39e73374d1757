"""Python binding of the compiled generated code (ctypes, no casadi needed at run time).

The loader checks ``<file>_casadi_real_size()`` against the precision asked
for, so a single-precision build is never read as double.  The methods take the
parameter vectors p_c, p_p and prepare the derived ones (q_c, q_p) themselves, once per
distinct vector.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ehbfta.base.errors import UserError
from ehbfta.base.names import DOUBLE, FLOAT32, PRECISIONS, SHORT

__all__ = ["CONFIG", "SUMMARY", "BindingError", "Library", "Run"]


class BindingError(UserError, ValueError):
    """An array of the wrong length or type for a generated function; names the argument."""

_INT = ctypes.c_longlong  # casadi_int
_TYPES = {"double": (ctypes.c_double, np.float64, 8), "float": (ctypes.c_float, np.float32, 4)}
"""C type of a precision -> (ctypes type, numpy type, bytes)."""


SUMMARY = ("max_e1_after", "rms_e1", "peak_u", "share_at_limit", "max_e1", "status")
"""What a sampled-data run reports (EHB_NSUMMARY values, in this order)."""
CONFIG = ("every", "angle_quantum", "speed_noise", "torque_noise", "seed")
"""Per-run settings of a sampled-data run (EHB_NCFG values, in this order)."""


@dataclass(frozen=True)
class Run:
    """Output of an N-step simulation storing every stride-th sample (M = N / stride):
    states (M+1, n_s), u (M,), alpha (M, n_alpha).

    Returned by :meth:`Library.simulate`; the arrays have the library's precision.

    Parameters
    ----------
    states : np.ndarray
        Shape (M+1, n_s): row j is the stacked state s = (x, c) at t = j · stride · dt
        (x: θ_l, θ̇_l, θ_m, θ̇_m in rad and rad/s; c: the controller's states).
    u : np.ndarray
        Shape (M,): the torque in N m held from each stored sample on.
    alpha : np.ndarray
        Shape (M, n_alpha): the virtual controls α_2..α_n at the stored samples.
    status : int
        0, or k + 1 if the state became non-finite at step k (the run stopped there;
        the rows after the one holding that state are not written).
    """

    states: np.ndarray
    u: np.ndarray
    alpha: np.ndarray
    status: int  # 0, or k + 1 if the state became non-finite at step k


class Library:
    """The generated functions of one precision in a compiled shared library.

    Loaded with ctypes; each generated function is looked up on its first call, and
    every array passed to it is checked against the function's sizes (a
    :class:`BindingError` names the argument).  The methods take the parameter
    vectors p_c (the controller's: its plant model, the gains, u_max) and p_p (the
    plant's: physical parameters, dead-zone gap, u_max), in the order of the spec's
    ``controller_params`` and ``plant.params``.

    Parameters
    ----------
    path : str | Path
        The shared library (``libehb.so``, as built by :func:`ehbfta.build`).
    precision : str, optional
        The name of the precision whose functions are called, a key of
        :data:`ehbfta.base.names.PRECISIONS`: ``"double"`` (default) or
        ``"float32"``; checked against the library's ``<file>_casadi_real_size()``.
    digest : str | None, optional
        The sha256 (hex) of the model the library must hold, compared with
        :meth:`model_digest`.  Default ``None``: not checked.

    Attributes
    ----------
    path : Path
        The library's path.
    dtype : type
        The numpy type of the precision (``np.float64`` or ``np.float32``): that of
        the arrays the generated functions return.

    Raises
    ------
    OSError
        The library cannot be loaded.
    KeyError
        ``precision`` is not a known precision's name.
    TypeError
        The library computes with reals of another size than ``precision``.
    BindingError
        ``digest`` is given and the library holds the code of another model (a stale
        or foreign build).
    """

    def __init__(self, path: str | Path, precision: str = "double",
                 digest: str | None = None) -> None:
        """``digest``: the sha256 of the model the library must hold (checked when given)."""
        self.path = Path(path)
        chosen = PRECISIONS[precision]
        self.prefix, stem = chosen.prefix, chosen.stem
        self.real, self.dtype, size = _TYPES[chosen.c_type]
        self._lib = ctypes.CDLL(str(self.path.resolve()))
        self._functions: dict[str, tuple] = {}
        self._prepared: dict[tuple[str, bytes], np.ndarray] = {}
        real_size = getattr(self._lib, f"{stem}_casadi_real_size")
        real_size.restype = ctypes.c_int
        if real_size() != size:
            raise TypeError(f"{self.path}: {stem} computes with {real_size()}-byte reals, "
                            f"not {precision}")
        if digest is not None and self.model_digest() != digest:
            raise BindingError(f"{self.path} holds the code of model sha256 "
                               f"{self.model_digest()[:12]}, not {digest[:12]}: a stale or "
                               "foreign build (delete it, or build into a new folder)")

    def model_digest(self) -> str:
        """The sha256 of the model the library was generated from (EHB_MODEL_DIGEST).

        Returns
        -------
        str
            The model's sha256 as 64 hexadecimal digits.
        """
        f = self._lib.ehb_model_digest
        f.restype = ctypes.c_char_p
        return f().decode()

    def _function(self, name: str) -> tuple:
        """(function, [(input name, size)], output sizes, work sizes), looked up once."""
        if name in self._functions:
            return self._functions[name]
        full = f"{self.prefix}_{name}"
        lib = self._lib
        f = getattr(lib, full)
        n_in, n_out = (getattr(lib, f"{full}_n_{k}") for k in ("in", "out"))
        n_in.restype = n_out.restype = _INT
        name_in = getattr(lib, f"{full}_name_in")
        name_in.restype = ctypes.c_char_p

        def dense(kind: str, count: int) -> list[int]:
            sparsity = getattr(lib, f"{full}_sparsity_{kind}")
            sparsity.restype = ctypes.POINTER(_INT)
            sizes = []
            for j in range(count):
                sp = sparsity(j)
                if sp[2] != 1:  # casadi's compact form {nrow, ncol, 1} marks a dense vector
                    raise TypeError(f"{full}: {kind}put {j} is not dense")
                sizes.append(sp[0] * sp[1])
            return sizes

        inputs = list(zip((name_in(i).decode() for i in range(n_in())), dense("in", n_in()),
                          strict=True))
        work = getattr(lib, f"{full}_work")
        sz = [_INT() for _ in range(4)]
        work(*(ctypes.byref(v) for v in sz))
        self._functions[name] = (f, inputs, dense("out", n_out()), [max(v.value, 1) for v in sz])
        return self._functions[name]

    def _array(self, function: str, name: str, value: object, size: int,
               dtype: type | None = None) -> np.ndarray:
        """``value`` as a contiguous vector of this precision (or ``dtype``), exactly
        ``size`` long."""
        try:
            array = np.ascontiguousarray(np.atleast_1d(value), dtype=dtype or self.dtype).ravel()
        except (TypeError, ValueError):
            raise BindingError(f"{function}: {name} is not an array of numbers") from None
        if array.size != size:
            raise BindingError(f"{function}: {name} has {array.size} values; allowed {size}")
        return array

    def call(self, name: str, *inputs: object) -> list[np.ndarray]:
        """Call ``<prefix>_<name>`` with the inputs; returns each output as an array.

        The low-level way in: the step functions called so take the prepared vectors
        q_c, q_p (see :meth:`prepare_controller`, :meth:`prepare_plant`), which the
        other methods prepare themselves.

        Parameters
        ----------
        name : str
            The generated function without the precision's prefix, e.g.
            ``"plant_step"``, ``"controller_prepare"``, ``"ft_controller_update"``.
        *inputs : object
            One array_like per input of the function, in its order, each with exactly
            the input's number of values (a scalar for a one-value input).

        Returns
        -------
        list[np.ndarray]
            Each output of the function, in its order, as a 1-D array of the library's
            precision.

        Raises
        ------
        BindingError
            The number of inputs is wrong, or an input is not numeric or has the wrong
            number of values.
        AttributeError
            The library has no function of that name.
        RuntimeError
            The generated function reported a failure.
        """
        f, names, out_sizes, (sz_arg, sz_res, sz_iw, sz_w) = self._function(name)
        if len(inputs) != len(names):
            raise BindingError(f"{name} takes {len(names)} inputs "
                               f"({', '.join(n for n, _ in names)}), got {len(inputs)}")
        arrays = [self._array(name, n, v, size) for (n, size), v in zip(names, inputs,
                                                                          strict=True)]
        outputs = [np.zeros(n, dtype=self.dtype) for n in out_sizes]
        ptr = ctypes.POINTER(self.real)
        arg = (ptr * sz_arg)(*(a.ctypes.data_as(ptr) for a in arrays))
        res = (ptr * sz_res)(*(o.ctypes.data_as(ptr) for o in outputs))
        iw, w = (_INT * sz_iw)(), (self.real * sz_w)()
        if f(arg, res, iw, w, 0) != 0:
            raise RuntimeError(f"{name} failed")
        return outputs

    def _prepare(self, which: str, p: object) -> np.ndarray:
        """q = <which>_prepare(p) (``which``: controller or plant), kept for the last 64
        distinct vectors: a run calls the step many times with the same parameters."""
        name = f"{which}_prepare"
        _, ((p_name, size),), _, _ = self._function(name)
        p = self._array(name, p_name, p, size)
        key = (which, p.tobytes())
        if key not in self._prepared:
            if len(self._prepared) >= 64:
                self._prepared.pop(next(iter(self._prepared)))
            self._prepared[key] = self.call(name, p)[0]
        return self._prepared[key]

    def prepare_controller(self, p_c) -> np.ndarray:
        """The derived controller parameters q_c of p_c.

        Kept for the last 64 distinct vectors (of both kinds): a run calls the step
        many times with the same parameters.  The same array is returned for the same
        p_c, so it must not be modified.

        Parameters
        ----------
        p_c : array_like
            Shape (n_pc,): the controller's parameters (its plant model, the gains,
            u_max) in the order of the spec's ``controller_params``.

        Returns
        -------
        np.ndarray
            Shape (n_qc,): q_c, in the library's precision.

        Raises
        ------
        BindingError
            p_c is not numeric or has the wrong number of values.
        """
        return self._prepare("controller", p_c)

    def prepare_plant(self, p_p) -> np.ndarray:
        """The derived plant parameters q_p of p_p.

        Kept as :meth:`prepare_controller` keeps q_c: the array returned must not be
        modified.

        Parameters
        ----------
        p_p : array_like
            Shape (n_pp,): the plant's parameters (J_l, J_m, C_l, C_m, N0, h, the
            dead-zone gap, u_max) in the order of the spec's ``plant.params``.

        Returns
        -------
        np.ndarray
            Shape (n_qp,): q_p, in the library's precision.

        Raises
        ------
        BindingError
            p_p is not numeric or has the wrong number of values.
        """
        return self._prepare("plant", p_p)

    def controller_update(self, strategy: str, x, y_r, yd_r, c, p_c, dt) -> list[np.ndarray]:
        """(u, c_next, alpha) for one sample period.

        Parameters
        ----------
        strategy : str
            ``"finite_time"``, ``"star"`` or ``"saturated"``.
        x : array_like
            Shape (n_x,): the measured plant state (θ_l, θ̇_l, θ_m, θ̇_m in rad and
            rad/s).
        y_r : array_like
            The reference at this sample, one value (rad).
        yd_r : array_like
            Its time derivative, one value (rad/s).
        c : array_like
            Shape (n_c,): the controller's state (from :meth:`controller_init` at the
            first sample).
        p_c : array_like
            Shape (n_pc,): the controller's parameters (see :meth:`prepare_controller`).
        dt : array_like
            The sample period, one value (s).

        Returns
        -------
        list[np.ndarray]
            ``[u, c_next, alpha]``: the torque command, shape (1,), in N m; the
            controller's state at the next sample (one Euler step of its rates),
            shape (n_c,); the virtual controls α_2..α_n, shape (n_alpha,).

        Raises
        ------
        BindingError
            An array is not numeric or has the wrong number of values.
        KeyError
            ``strategy`` is not one of the names above.
        """
        return self.call(f"{SHORT[strategy]}_controller_update", x, y_r, yd_r, c,
                         self.prepare_controller(p_c), dt)

    def controller_init(self, strategy: str, x, y_r, yd_r, p_c) -> np.ndarray:
        """The controller's initial state c0 for the first sample.

        The command filters start at their inputs, ᾱ_i(0) = α_i(0); every other
        controller state starts at zero.

        Parameters
        ----------
        strategy : str
            ``"finite_time"``, ``"star"`` or ``"saturated"``.
        x : array_like
            Shape (n_x,): the measured plant state at t = 0 (rad, rad/s).
        y_r : array_like
            The reference at t = 0, one value (rad).
        yd_r : array_like
            Its time derivative at t = 0, one value (rad/s).
        p_c : array_like
            Shape (n_pc,): the controller's parameters (see :meth:`prepare_controller`).

        Returns
        -------
        np.ndarray
            Shape (n_c,): c0, in the library's precision.

        Raises
        ------
        BindingError
            An array is not numeric or has the wrong number of values.
        KeyError
            ``strategy`` is not one of the names above.
        """
        return self.call(f"{SHORT[strategy]}_controller_init", x, y_r, yd_r,
                         self.prepare_controller(p_c))[0]

    def plant_step(self, x, u, p_p, dt) -> np.ndarray:
        """One RK4 step of the plant, eq. (1), with the torque held over the step.

        The torque the plant receives is u clipped to ±u_max.

        Parameters
        ----------
        x : array_like
            Shape (n_x,): the plant state (θ_l, θ̇_l, θ_m, θ̇_m in rad and rad/s).
        u : array_like
            The motor torque, one value (N m).
        p_p : array_like
            Shape (n_pp,): the plant's parameters (see :meth:`prepare_plant`).
        dt : array_like
            The step, one value (s).

        Returns
        -------
        np.ndarray
            Shape (n_x,): the state after the step, in the library's precision.

        Raises
        ------
        BindingError
            An array is not numeric or has the wrong number of values.
        """
        return self.call("plant_step", x, u, self.prepare_plant(p_p), dt)[0]

    def closed_loop_step(self, strategy: str, s, y_r, yd_r, p_c, p_p, dt) -> list[np.ndarray]:
        """One sample of the closed loop: :meth:`controller_update`, then
        :meth:`plant_step` with its torque held.

        Parameters
        ----------
        strategy : str
            ``"finite_time"``, ``"star"`` or ``"saturated"``.
        s : array_like
            Shape (n_x + n_c,): the stacked state (x, c).
        y_r : array_like
            The reference at this sample, one value (rad).
        yd_r : array_like
            Its time derivative, one value (rad/s).
        p_c : array_like
            Shape (n_pc,): the controller's parameters (see :meth:`prepare_controller`).
        p_p : array_like
            Shape (n_pp,): the plant's parameters (see :meth:`prepare_plant`).
        dt : array_like
            The sample period, one value (s).

        Returns
        -------
        list[np.ndarray]
            ``[s_next, u, alpha]``: the stacked state at the next sample, shape
            (n_x + n_c,); the torque command, shape (1,), in N m; the virtual controls
            α_2..α_n, shape (n_alpha,).

        Raises
        ------
        BindingError
            An array is not numeric or has the wrong number of values.
        KeyError
            ``strategy`` is not one of the names above.
        """
        return self.call(f"{SHORT[strategy]}_closed_loop_step", s, y_r, yd_r,
                         self.prepare_controller(p_c), self.prepare_plant(p_p), dt)

    def _size(self, name: str, vector: str) -> int:
        """The length of input ``vector`` of function ``name``."""
        return dict(self._function(name)[1])[vector]

    def plant_run(self, x0, u, p_p, dt: float) -> np.ndarray:
        """The double plant alone under the torques u (one per step): x (len(u) + 1, n_x).

        Open loop, in one C call (``ehb_plant_run``, double precision whatever the
        library's precision): u[k] is held over [t_k, t_k+1), clipped to ±u_max.

        Parameters
        ----------
        x0 : array_like
            Shape (n_x,): the initial state (θ_l, θ̇_l, θ_m, θ̇_m in rad and rad/s).
        u : array_like
            Shape (n,): the motor torque in N m, one value per step.
        p_p : array_like
            Shape (n_pp,): the plant's parameters (see :meth:`prepare_plant`).
        dt : float
            The step in seconds.

        Returns
        -------
        np.ndarray
            Shape (n + 1, n_x), float64: row k is the state at t_k = k dt.  A state
            that becomes non-finite stops the run without an error: the rows after it
            are not written.

        Raises
        ------
        BindingError
            An array is not numeric or has the wrong number of values.
        RuntimeError
            The generated plant step reported a failure.
        """
        f = self._lib.ehb_plant_run
        f.restype = ctypes.c_long
        n_x = self._size("plant_step", "x")
        u = self._array("plant_run", "u", u, np.atleast_1d(u).size, np.float64)
        x0 = self._array("plant_run", "x0", x0, n_x, np.float64)
        p_p = self._array("plant_run", "p_p", p_p, self._size("plant_prepare", "p_p"),
                          np.float64)
        x = np.empty((u.size + 1, n_x))
        ptr = ctypes.POINTER(ctypes.c_double)
        status = f(x0.ctypes.data_as(ptr), u.ctypes.data_as(ptr), p_p.ctypes.data_as(ptr),
                   ctypes.c_double(dt), ctypes.c_long(u.size), x.ctypes.data_as(ptr))
        if status < 0:
            raise RuntimeError("plant_run failed")
        return x

    def sampled(self, strategy: str, single: bool, p_c, p_p, y_r, yd_r, dt: float, cfg,
                window: int, p_o=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One sampled-data run from rest (see ehb_simulate.h): (summary, x (n+1, n_x),
        u (n,)); ``single``: the float32 controller.  y_r, yd_r: n + 1 values.

        The plant is integrated in double at ``dt``; the controller runs every
        ``cfg[0]`` plant steps on the quantised, noisy measurement, its torque held in
        between (zero-order hold) and clipped by the plant to ±u_max.

        Parameters
        ----------
        strategy : str
            ``"finite_time"``, ``"star"``, ``"saturated"`` or, on a model with a torque
            limit, ``"planned"`` (whose planner holds for one sample period only).
        single : bool
            True: the float32 controller (``ehb_f32_<short>_sampled``, e.g.
            ``ehb_f32_ft_sampled``); False: the double one (``ehb_<short>_sampled``).
        p_c : array_like
            Shape (n_pc,): the controller's parameters (see :meth:`prepare_controller`).
        p_p : array_like
            Shape (n_pp,): the plant's parameters (see :meth:`prepare_plant`).
        y_r : array_like
            Shape (n + 1,), n >= 1: the reference at t_k = k dt (rad).
        yd_r : array_like
            Shape (n + 1,): its time derivative (rad/s).
        dt : float
            The plant's step in seconds.
        cfg : array_like
            Shape (5,): the run's settings in the order of :data:`CONFIG`: plant steps
            per controller period, angle quantum (rad; 0: none), speed-noise σ
            (rad/s), torque-noise σ (N m), noise seed.
        window : int
            The step from which ``max_e1_after`` (summary[0]) is taken.
        p_o : array_like, optional
            Shape (n_po,): the observer's parameters (a model with [sensors]).  Given,
            the run is output feedback (``*_of_sampled``): the controller sees only the
            measured states, the rest from the observer.

        Returns
        -------
        summary : np.ndarray
            Shape (6,): the values of :data:`SUMMARY` (max |e1| from ``window`` on
            and RMS e1 in rad, peak |u| in N m, share of steps at the limit, max |e1|,
            status: 0, or k + 1 if the state became non-finite at step k).
        x : np.ndarray
            Shape (n + 1, n_x): the plant state at t_k (rad, rad/s).
        u : np.ndarray
            Shape (n,): the torque held over each step (N m).

        Raises
        ------
        BindingError
            y_r has fewer than 2 values, or an array is not numeric or has the wrong
            number of values.
        KeyError
            ``strategy`` is not one of the names above.
        RuntimeError
            A generated function reported a failure.
        """
        f, arrays, cfg, n = self._sampled(strategy, single, "", p_c, p_p, p_o, y_r, yd_r,
                                          cfg, 1)
        summary = np.zeros(len(SUMMARY))
        x = np.empty((n + 1, self._size("plant_step", "x")))
        u = np.empty(n)
        ptr = ctypes.POINTER(ctypes.c_double)
        status = f(*(a.ctypes.data_as(ptr) for a in arrays), ctypes.c_double(dt),
                   ctypes.c_long(n), cfg.ctypes.data_as(ptr), ctypes.c_long(window),
                   *(a.ctypes.data_as(ptr) for a in (summary, x, u)))
        _check_sampled(strategy, status, dt * float(np.atleast_1d(cfg)[0]))
        return summary, x, u

    def sampled_batch(self, strategy: str, single: bool, p_c, p_p, y_r, yd_r, dt: float, cfg,
                      window: int, p_o=None) -> np.ndarray:
        """Many sampled-data runs in one C call: p_c, p_p, cfg have one row per run;
        returns the summaries (runs, EHB_NSUMMARY).

        Each run is one :meth:`sampled` run (without its trajectories); all of them
        share the reference, the step and the window.

        Parameters
        ----------
        strategy : str
            ``"finite_time"``, ``"star"`` or ``"saturated"``.
        single : bool
            True: the float32 controller; False: the double one.
        p_c : array_like
            Shape (runs, n_pc), or those rows flattened: the controller's parameters
            of each run.
        p_p : array_like
            Shape (runs, n_pp), or flattened: the plant's parameters of each run.
        y_r : array_like
            Shape (n + 1,), n >= 1: the reference at t_k = k dt (rad).
        yd_r : array_like
            Shape (n + 1,): its time derivative (rad/s).
        dt : float
            The plant's step in seconds.
        cfg : array_like
            Shape (runs, 5): each run's settings (see :data:`CONFIG`); its number of
            rows is the number of runs.
        window : int
            The step from which ``max_e1_after`` is taken.
        p_o : array_like, optional
            Shape (runs, n_po), or flattened: each run's observer parameters; given,
            the runs are output feedback (see :meth:`sampled`).

        Returns
        -------
        np.ndarray
            Shape (runs, 6): each run's summary (see :data:`SUMMARY`).

        Raises
        ------
        BindingError
            y_r has fewer than 2 values, or an array is not numeric or has the wrong
            number of values.
        KeyError
            ``strategy`` is not one of the names above.
        RuntimeError
            A generated function reported a failure.
        """
        runs = np.atleast_2d(cfg).shape[0]
        f, arrays, cfg, n = self._sampled(strategy, single, "_batch", p_c, p_p, p_o, y_r,
                                          yd_r, cfg, runs)
        summary = np.zeros((runs, len(SUMMARY)))
        ptr = ctypes.POINTER(ctypes.c_double)
        status = f(ctypes.c_long(runs), *(a.ctypes.data_as(ptr) for a in arrays),
                   ctypes.c_double(dt), ctypes.c_long(n), cfg.ctypes.data_as(ptr),
                   ctypes.c_long(window), summary.ctypes.data_as(ptr))
        _check_sampled(strategy, status, dt * float(np.atleast_1d(cfg)[0]))
        return summary

    def _sampled(self, strategy: str, single: bool, suffix: str, p_c, p_p, p_o, y_r, yd_r,
                 cfg, runs: int) -> tuple:
        """The C function, the checked double arrays before dt (p_c, p_p[, p_o], y_r,
        yd_r), cfg checked, and the number of steps of a sampled-data call."""
        of = "_of" if p_o is not None else ""
        name = (f"{(FLOAT32 if single else DOUBLE).prefix}_{SHORT[strategy]}{of}_sampled"
                f"{suffix}")
        if of and not hasattr(self._lib, name):
            raise BindingError(f"{name}: this library has no observer (its model declares no "
                               "[sensors])")
        f = getattr(self._lib, name)
        f.restype = ctypes.c_long
        n = np.atleast_1d(y_r).size - 1
        if n < 1:
            raise BindingError(f"{name}: y_r has {n + 1} values; allowed at least 2")
        sizes = {"p_c": runs * self._size("controller_prepare", "p_c"),
                 "p_p": runs * self._size("plant_prepare", "p_p")}
        values = [p_c, p_p]
        if of:
            sizes["p_o"] = runs * self._size("observer_matrices", "p_o")
            values.append(p_o)
        sizes |= {"y_r": n + 1, "yd_r": n + 1, "cfg": runs * len(CONFIG)}
        checked = [self._array(name, k, v, sizes[k], np.float64) for k, v in
                   zip(sizes, (*values, y_r, yd_r, cfg), strict=True)]
        return f, checked[:-1], checked[-1], n

    def simulate(self, strategy: str, s0, y_r, yd_r, p_c, p_p, dt: float,
                 stride: int = 1) -> Run:
        """len(y_r) closed-loop steps in one C call (y_r[k], yd_r[k] sampled at k dt),
        every ``stride``-th sample stored (``stride`` divides len(y_r)).

        Each step is :meth:`closed_loop_step` in the library's precision.  A state
        that becomes non-finite stops the run and is reported in ``Run.status``, not
        raised.

        Parameters
        ----------
        strategy : str
            ``"finite_time"``, ``"star"`` or ``"saturated"``.
        s0 : array_like
            Shape (n_x + n_c,): the initial stacked state (x0, c0), c0 as from
            :meth:`controller_init`.
        y_r : array_like
            Shape (N,): the reference at t_k = k dt (rad).
        yd_r : array_like
            Shape (N,): its time derivative (rad/s).
        p_c : array_like
            Shape (n_pc,): the controller's parameters (see :meth:`prepare_controller`).
        p_p : array_like
            Shape (n_pp,): the plant's parameters (see :meth:`prepare_plant`).
        dt : float
            The sample period in seconds.
        stride : int, optional
            Store every ``stride``-th sample (default 1: every one).

        Returns
        -------
        Run
            The stored samples (M = N / stride): states (M + 1, n_x + n_c), u (M,),
            alpha (M, n_alpha), and the status.

        Raises
        ------
        ValueError
            ``stride`` is below 1 or does not divide N.
        BindingError
            An array is not numeric or has the wrong number of values.
        KeyError
            ``strategy`` is not one of the names above.
        RuntimeError
            A generated function reported a failure.
        """
        f = getattr(self._lib, f"{self.prefix}_{SHORT[strategy]}_simulate")
        f.restype = ctypes.c_long
        _, update_in, sizes, _ = self._function(f"{SHORT[strategy]}_controller_update")
        size = dict(update_in)
        n = np.atleast_1d(y_r).size
        if stride < 1 or n % stride:
            raise ValueError(f"simulate: stride = {stride} must be >= 1 and divide the "
                             f"{n} steps")
        s0 = self._array("simulate", "s0", s0, size["x"] + size["c"])
        y_r, yd_r = (self._array("simulate", k, v, n) for k, v in (("y_r", y_r), ("yd_r", yd_r)))
        p_c = self._array("simulate", "p_c", p_c, self._size("controller_prepare", "p_c"))
        p_p = self._array("simulate", "p_p", p_p, self._size("plant_prepare", "p_p"))
        rows = n // stride
        states = np.empty((rows + 1, len(s0)), dtype=self.dtype)
        u = np.empty(rows, dtype=self.dtype)
        alpha = np.empty((rows, sizes[2]), dtype=self.dtype)
        ptr = ctypes.POINTER(self.real)
        status = f(*(a.ctypes.data_as(ptr) for a in (s0, y_r, yd_r, p_c, p_p)),
                   self.real(dt), ctypes.c_long(n), ctypes.c_long(stride),
                   *(a.ctypes.data_as(ptr) for a in (states, u, alpha)))
        if status < 0:
            raise RuntimeError(f"{strategy}_simulate failed")
        return Run(states=states, u=u, alpha=alpha, status=int(status))


def _check_sampled(strategy: str, status: int, period: float) -> None:
    """A sampled run's status: -2 is the planned strategy at a period its planner is not
    generated for, any other negative value a failed generated function."""
    if status == -2:
        raise BindingError(f"{strategy}: a sample period of {period:g} s; allowed: the one its "
                           "planner is generated for (EHB_PL_PERIOD in ehb_params.h)")
    if status < 0:
        raise RuntimeError(f"{strategy}_sampled failed")
