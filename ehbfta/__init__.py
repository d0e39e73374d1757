"""ehbfta: derivation, proof audit, C generation and validation of the finite-time
adaptive command-filtered backstepping controller of Cao et al. (Machines 2024, 12, 698).

The stages are subpackages, each importable on its own, data flowing one way:

* :mod:`ehbfta.derivation` — the model file, the plant (eqs. 1-8), the design
  (eqs. 9-51), the Lyapunov identities (53-54) and the proof audit;
* :mod:`ehbfta.codegen` — the casadi functions, the C emitter, building, the binding;
* :mod:`ehbfta.validate` — experiments, runs of the compiled C, metrics, the
  paper's claims, references, recordings, figures, tuning;
* :mod:`ehbfta.cli` and :mod:`ehbfta.pipeline` — the application layer.
"""

from ehbfta.version import __version__

__all__ = ["__version__"]
