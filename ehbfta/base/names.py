"""The registry of names the stages share: each is defined here once and imported.

Strategies, precisions, the transient window, the build-folder layout and the cache
keys.  Nothing here imports a stage, so the command line can list the strategies
without sympy, and a build folder or a cache entry is named the same everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

# --- strategies ----------------------------------------------------------------------

FINITE_TIME, STAR, SATURATED = "finite_time", "star", "saturated"
STRATEGIES = (FINITE_TIME, STAR, SATURATED)
"""The paper's controller, the "*" comparison of Remark 4 (no power terms) and the
saturation-aware finite-time design (u = sat(u_c), ξ_n absorbing the difference)."""
PAPER_STRATEGIES = (FINITE_TIME, STAR)
"""The two strategies the paper compares (its simulation claims are about them)."""
PLANNED = "planned"
"""The planned strategy (a planner gives the law its reference and feedforward; sampled
runs only, on a model with a torque limit): not one of :data:`STRATEGIES`, which every run
covers."""
SHORT = {FINITE_TIME: "ft", STAR: "star", SATURATED: "sat", PLANNED: "pl"}
"""C name of each strategy (``ehb_<short>_update``)."""


# --- precisions ----------------------------------------------------------------------

@dataclass(frozen=True)
class Precision:
    """One floating-point build of the generated C."""

    name: str  # what a user writes (sweep plans, the binding)
    c_type: str  # the C type of the build
    prefix: str  # function prefix of the generated code
    stem: str  # file stem of the controller source


DOUBLE = Precision("double", "double", "ehb", "ehb_controller")
FLOAT32 = Precision("float32", "float", "ehb_f32", "ehb_controller_f32")
PRECISIONS = {p.name: p for p in (DOUBLE, FLOAT32)}
"""Every precision the C is generated in, by name."""


# --- the transient window ------------------------------------------------------------

TRANSIENT_S = 0.5
"""Errors after the initial transient are taken over t >= TRANSIENT_S (s; 10 time constants
1/k): the bands of the paper's claims, the benchmark's objective, the sweep and the tuning
objectives."""
AFTER_TRANSIENT = f"t ≥ {TRANSIENT_S} s"
"""The window as report tables print it."""
AFTER_TRANSIENT_ASCII = f"t >= {TRANSIENT_S} s"
"""The same, where the text stays ASCII (JSON notes, window labels)."""


# --- the build-folder layout ---------------------------------------------------------

LIBRARY = "libehb.so"
"""The compiled shared library (both precisions, every strategy, the plant)."""
SOURCES_DIR = "generated"
"""Beside the library: the sources it was compiled from."""
STAMP = "compiled-with"
"""Beside the library: the compiler command that built it from the sources, and the
library's sha256 (checked before it is loaded)."""
CACHE_DIR = "cache"
"""Under the build folder: the result cache (:mod:`ehbfta.base.cache`)."""


@dataclass(frozen=True)
class BuildFolder:
    """``<build>/<structure key>/``: one compiled library and its sources."""

    path: Path

    @property
    def library(self) -> Path:
        return self.path / LIBRARY

    @property
    def sources(self) -> Path:
        return self.path / SOURCES_DIR

    @property
    def stamp(self) -> Path:
        return self.path / STAMP


def build_folder(build: Path, structure_key: str) -> BuildFolder:
    """The folder of the library of one structure under the build folder ``build``."""
    return BuildFolder(Path(build) / structure_key)


def cache_folder(build: Path) -> Path:
    """The result cache under the build folder ``build``."""
    return Path(build) / CACHE_DIR


# --- cache keys ----------------------------------------------------------------------

BENCHMARK, CAUSAL, FLOOR = "benchmark", "causal", "floor"
"""Cache kinds of the physical benchmark, the causal bound and the time-invariant floor."""


def benchmark_key(plant_digest: str, experiment: str, u_max: float) -> tuple[str, tuple]:
    """(kind, parts) of the physical benchmark of one experiment at one torque limit: a
    function of the plant alone, shared by the pipeline, ``limits`` and ``tune``."""
    return BENCHMARK, (plant_digest, experiment, u_max)


def causal_key(plant_digest: str, experiment: str, u_max: float) -> tuple[str, tuple]:
    """(kind, parts) of the causal bound of one experiment at one torque limit."""
    return CAUSAL, (plant_digest, experiment, u_max)


def floor_key(plant_digest: str, experiment: str, u_max: float) -> tuple[str, tuple]:
    """(kind, parts) of the time-invariant floor of one ramp at one torque limit."""
    return FLOOR, (plant_digest, experiment, u_max)
