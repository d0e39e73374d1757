"""Python binding of the compiled generated code (ctypes, no casadi needed at run time).

The loader checks ``<file>_casadi_real_size()`` against the precision asked
for, so a single-precision build is never read as double.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .emit import PRECISIONS
from .functions import SHORT

_INT = ctypes.c_longlong  # casadi_int
_TYPES = {"double": (ctypes.c_double, np.float64, 8), "float": (ctypes.c_float, np.float32, 4)}


@dataclass(frozen=True)
class Run:
    """Output of an N-step simulation: states (N+1, n_s), u (N,), alpha (N, n_alpha)."""

    states: np.ndarray
    u: np.ndarray
    alpha: np.ndarray
    status: int  # 0, or k + 1 if the state became non-finite at step k


class Library:
    """The generated functions of one precision in a compiled shared library."""

    def __init__(self, path: str | Path, precision: str = "double") -> None:
        self.path = Path(path)
        self.prefix, stem = PRECISIONS[precision]
        self.real, self.dtype, size = _TYPES[precision]
        self._lib = ctypes.CDLL(str(self.path.resolve()))
        real_size = getattr(self._lib, f"{stem}_casadi_real_size")
        real_size.restype = ctypes.c_int
        if real_size() != size:
            raise TypeError(f"{self.path}: {stem} computes with {real_size()}-byte reals, "
                            f"not {precision}")

    def _function(self, name: str) -> tuple:
        full = f"{self.prefix}_{name}"
        lib = self._lib
        f = getattr(lib, full)
        n_in, n_out = (getattr(lib, f"{full}_n_{k}") for k in ("in", "out"))
        n_in.restype = n_out.restype = _INT
        sparsity = getattr(lib, f"{full}_sparsity_out")
        sparsity.restype = ctypes.POINTER(_INT)
        sizes = []
        for j in range(n_out()):
            sp = sparsity(j)
            if sp[2] != 1:  # casadi's compact form {nrow, ncol, 1} marks a dense output
                raise TypeError(f"{full}: output {j} is not dense")
            sizes.append(sp[0] * sp[1])
        work = getattr(lib, f"{full}_work")
        sz = [_INT() for _ in range(4)]
        work(*(ctypes.byref(v) for v in sz))
        return f, n_in(), sizes, [max(v.value, 1) for v in sz]

    def call(self, name: str, *inputs: object) -> list[np.ndarray]:
        """Call ``<prefix>_<name>`` with the inputs; returns each output as an array."""
        f, n_in, out_sizes, (sz_arg, sz_res, sz_iw, sz_w) = self._function(name)
        if len(inputs) != n_in:
            raise TypeError(f"{name} takes {n_in} inputs, got {len(inputs)}")
        arrays = [np.ascontiguousarray(np.atleast_1d(v), dtype=self.dtype) for v in inputs]
        outputs = [np.zeros(n, dtype=self.dtype) for n in out_sizes]
        ptr = ctypes.POINTER(self.real)
        arg = (ptr * sz_arg)(*(a.ctypes.data_as(ptr) for a in arrays))
        res = (ptr * sz_res)(*(o.ctypes.data_as(ptr) for o in outputs))
        iw, w = (_INT * sz_iw)(), (self.real * sz_w)()
        if f(arg, res, iw, w, 0) != 0:
            raise RuntimeError(f"{name} failed")
        return outputs

    def controller_update(self, strategy: str, x, y_r, yd_r, c, p_c, dt) -> list[np.ndarray]:
        """(u, c_next, alpha) for one sample period."""
        return self.call(f"{SHORT[strategy]}_controller_update", x, y_r, yd_r, c, p_c, dt)

    def controller_init(self, strategy: str, x, y_r, yd_r, p_c) -> np.ndarray:
        return self.call(f"{SHORT[strategy]}_controller_init", x, y_r, yd_r, p_c)[0]

    def plant_step(self, x, u, p_p, dt) -> np.ndarray:
        return self.call("plant_step", x, u, p_p, dt)[0]

    def closed_loop_step(self, strategy: str, s, y_r, yd_r, p_c, p_p, dt) -> list[np.ndarray]:
        return self.call(f"{SHORT[strategy]}_closed_loop_step", s, y_r, yd_r, p_c, p_p, dt)

    def simulate(self, strategy: str, s0, y_r, yd_r, p_c, p_p, dt: float) -> Run:
        """len(y_r) closed-loop steps in one C call (y_r[k], yd_r[k] sampled at k dt)."""
        f = getattr(self._lib, f"{self.prefix}_{SHORT[strategy]}_simulate")
        f.restype = ctypes.c_long
        s0 = np.ascontiguousarray(s0, dtype=self.dtype)
        y_r, yd_r, p_c, p_p = (np.ascontiguousarray(v, dtype=self.dtype)
                               for v in (y_r, yd_r, p_c, p_p))
        n = len(y_r)
        _, _, sizes, _ = self._function(f"{SHORT[strategy]}_controller_update")
        states = np.empty((n + 1, len(s0)), dtype=self.dtype)
        u = np.empty(n, dtype=self.dtype)
        alpha = np.empty((n, sizes[2]), dtype=self.dtype)
        ptr = ctypes.POINTER(self.real)
        status = f(*(a.ctypes.data_as(ptr) for a in (s0, y_r, yd_r, p_c, p_p)),
                   self.real(dt), ctypes.c_long(n),
                   *(a.ctypes.data_as(ptr) for a in (states, u, alpha)))
        if status < 0:
            raise RuntimeError(f"{strategy}_simulate failed")
        return Run(states=states, u=u, alpha=alpha, status=int(status))
