"""ehbfta: derivation, proof audit, C generation and validation of the finite-time
adaptive command-filtered backstepping controller of Cao et al. (Machines 2024, 12, 698).

The stages are subpackages, each importable on its own, data flowing one way:

* :mod:`ehbfta.derivation` — the model file, the plant (eqs. 1-8), the design
  (eqs. 9-51), the Lyapunov identities (53-54) and the proof audit;
* :mod:`ehbfta.codegen` — the casadi functions, the C emitter, building, the binding;
* :mod:`ehbfta.validate` — experiments, runs of the compiled C, metrics, the
  paper's claims, the physical benchmark, references, recordings, figures, tuning;
* :mod:`ehbfta.cli`, :mod:`ehbfta.pipeline` — the application layer;
  :mod:`ehbfta.api` (re-exported here) and :mod:`ehbfta.control` — the Python API.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ehbfta.base.version import __version__

if TYPE_CHECKING:
    from ehbfta.api import audit, build, derive, generate, load_model, simulate, tune

__all__ = ["__version__", "audit", "build", "derive", "generate", "load_model", "simulate",
           "tune"]


def __getattr__(name: str) -> Any:
    """The API functions, imported on first use (``import ehbfta.derivation`` stays light)."""
    if name in __all__:
        from ehbfta import api

        return getattr(api, name)
    raise AttributeError(f"module 'ehbfta' has no attribute {name!r}")
