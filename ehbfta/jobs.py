"""The studies the pipeline and ``ehbfta limits`` share: pooled, cached jobs.

A job is a function of a model file and a build folder that returns JSON; :class:`Jobs`
looks it up in the result cache (:mod:`ehbfta.base.cache`), else runs it in a worker
process, and rather than wait for a worker computes the jobs no worker has started.
Each job rebuilds what it needs from the model file (deriving takes milliseconds) and
loads the library of its build folder, compiled there by whoever came first.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path

from ehbfta.base.cache import Cache, Items, dataclass_schema, register
from ehbfta.base.names import (
    FINITE_TIME,
    PAPER_STRATEGIES,
    build_folder,
)
from ehbfta.base.progress import Say, quiet
from ehbfta.codegen import observability
from ehbfta.codegen.binding import Library
from ehbfta.codegen.library import build, structure_key
from ehbfta.derivation.audit.report import report_files as audit_files
from ehbfta.derivation.audit.report import section as audit_section
from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import Model, load_model
from ehbfta.derivation.report import build_report, ehb_complexity, report_files
from ehbfta.derivation.spec import Spec, spec_of
from ehbfta.validate import optimal, paper
from ehbfta.validate.experiments import BY_NAME, experiments_by_name
from ehbfta.validate.paper import SIMULATION_CLAIMS, claims_at
from ehbfta.validate.reference import (
    Agreement,
    Convergence,
    convergence,
    derivation_reference,
    peer,
    plant_integration,
    single_precision,
)
from ehbfta.validate.robustness import Robustness, robustness
from ehbfta.validate.runner import run

from .options import Checked
from .proof import audit

PEER_RUNS = ("exp1",)
"""Experiments whose runs a python-control interconnection recomputes."""

LibraryRef = tuple[str, str]
"""(build folder, the model file its library is built from: the first preset of that
structure, see :func:`structure_key`)."""


def _loaded(model_path: str, library: LibraryRef) -> tuple[Spec, Library]:
    """The model's spec and the library of ``library`` (loaded once per worker process)."""
    return _spec(model_path), library_of(library)


def distinct(checked: list[Checked], say: Say = quiet) -> list[Checked]:
    """The models, each once: a model is its content (its digest), whatever the file; one
    given again (the same values, from any file) is run once, under its first file."""
    first: dict[str, Checked] = {}
    for c in checked:
        known = first.setdefault(c.model.digest(), c)
        if known is not c:
            say(f"{c.model.source}: the same model as {known.model.source} (sha256 "
                f"{c.model.digest()[:12]}): run once")
    return list(first.values())


def labels(models: list[Model]) -> dict[str, str]:
    """Model digest -> the name its results go under (its output folder, its report column),
    for models of different digests (:func:`distinct`): the file's stem, or, where
    different models share a stem, ``<stem>-<digest prefix>`` (8 hex digits, more if 8 do
    not tell them apart)."""
    stems: dict[str, set[str]] = {}
    for m in models:
        stems.setdefault(m.name, set()).add(m.digest())
    out: dict[str, str] = {}
    for stem, digests in stems.items():
        n = 8
        while len(digests) > 1 and len({d[:n] for d in digests}) < len(digests):
            n += 4
        out |= {d: stem if len(digests) == 1 else f"{stem}-{d[:n]}" for d in digests}
    if len(set(out.values())) < len(out):  # a stem that reads like another's label
        out = {d: f"{name}-{d}" for d, name in out.items()}
    return out


def library_refs(models: list[Model], specs: dict[str, Spec], build_dir: Path
                 ) -> dict[str, LibraryRef]:
    """Each model's library, by model digest (``specs``: the models' specs by digest): one
    per structure (:func:`structure_key`), built from the first model that has it; the
    others pass their values at run time."""
    owner: dict[str, str] = {}
    for m in models:
        owner.setdefault(structure_key(specs[m.digest()]), m.source)
    return {m.digest(): (str(build_folder(build_dir, structure_key(specs[m.digest()])).path),
                         owner[structure_key(specs[m.digest()])]) for m in models}


def library_of(library: LibraryRef) -> Library:
    folder, owner = library
    return _library(folder, owner, Path(owner).read_text())


@functools.cache
def _library(folder: str, owner: str, owner_text: str) -> Library:
    """:func:`build` of the owner's spec; keyed by the file's text, which fixes the sources
    (a worker's later jobs would otherwise regenerate the C only to find it unchanged)."""
    return build(_spec(owner), folder)


def _spec(model_path: str) -> Spec:
    return spec_of(load_model(model_path))


class _Replays:
    """The library of ``library`` for an optimal-control job, loaded at the job's first
    replay: the solve needs no compiled C, so the job need not wait for the compile."""

    def __init__(self, library: LibraryRef) -> None:
        self.library = library

    def plant_run(self, *args: object) -> object:
        return library_of(self.library).plant_run(*args)


# --- the jobs, each with the schema of what it returns (checked on every cache read) -----

VERDICTS = frozenset({paper.REPRODUCED, paper.DIRECTION, paper.NOT_REPRODUCED, paper.DIVERGED})
"""What :func:`ehbfta.validate.paper.judge` says of a simulation claim."""
AGREEMENT = dataclass_schema(Agreement)

# benchmark, causal and floor: registered beside their types, in ehbfta.validate.optimal


def benchmark_job(model_path: str, library: LibraryRef, experiment: str, u_max: float) -> dict:
    """The physical benchmark of one of the model's experiments (by name) at ``u_max``."""
    return optimal.benchmark(_Replays(library), _spec(model_path),
                             experiments_by_name(load_model(model_path))[experiment],
                             u_max).to_json()


def causal_job(model_path: str, library: LibraryRef, experiment: str, u_max: float) -> dict:
    """The causal bound of one of the model's experiments (by name) at ``u_max``."""
    return optimal.causal_bound(_Replays(library), _spec(model_path),
                                experiments_by_name(load_model(model_path))[experiment],
                                u_max).to_json()


def floor_job(model_path: str, library: LibraryRef, experiment: str, u_max: float) -> dict:
    """The time-invariant floor of one of the model's ramps (by name) at ``u_max``."""
    return optimal.time_invariant_floor(
        _Replays(library), _spec(model_path),
        experiments_by_name(load_model(model_path))[experiment], u_max).to_json()


register("reference", AGREEMENT)


def reference_job(model_path: str, library: LibraryRef, experiment: str, strategy: str) -> dict:
    spec, lib = _loaded(model_path, library)
    return asdict(derivation_reference(spec, run(lib, spec, BY_NAME[experiment], strategy)))


register("robustness", dataclass_schema(Robustness))


def robustness_job(model_path: str, library: LibraryRef, experiment: str, strategy: str) -> dict:
    spec, lib = _loaded(model_path, library)
    return asdict(robustness(lib, spec, BY_NAME[experiment], strategy))


register("claims-at", {c.key: VERDICTS for c in SIMULATION_CLAIMS})  # every claim judged


def claims_job(model_path: str, library: LibraryRef, factor: float) -> dict:
    spec, lib = _loaded(model_path, library)
    return claims_at(lib, spec, factor)


register("checks", Items(AGREEMENT, 2, 2 + len(PAPER_STRATEGIES)))  # see checks_job


def checks_job(model_path: str, library: LibraryRef, experiment: str) -> list[dict]:
    """Peer, plant integration and single precision of one experiment."""
    (spec, lib), exp = _loaded(model_path, library), BY_NAME[experiment]
    r = run(lib, spec, exp, FINITE_TIME)
    checks = [plant_integration(spec, r), single_precision(lib, spec, r)]
    if experiment in PEER_RUNS:
        checks += [peer(lib, spec, run(lib, spec, exp, s)) for s in PAPER_STRATEGIES]
    return [asdict(c) for c in checks]


register("convergence", dataclass_schema(Convergence))


def convergence_job(model_path: str, library: LibraryRef, experiment: str) -> dict:
    spec, lib = _loaded(model_path, library)
    return asdict(convergence(lib, spec, BY_NAME[experiment], paper.narrowest_band(experiment)))


register("derivation", {"derivation.md": str, "derivation.json": str})  # names of files


def derivation_job(model_path: str) -> dict[str, str]:
    """derivation.md and derivation.json."""
    deriv = derive(load_model(model_path))
    seen = observability.section(deriv.plant, deriv.model.plant_values())
    return report_files(build_report(deriv, ehb_complexity(deriv, 1.0), seen))


register("audit", {"files": {"audit.md": str, "audit.json": str, "errata.md": str},
                   "section": Items(str)})


def audit_job(model_path: str, build_dir: str) -> dict:
    """audit.md/.json, errata.md and the report's section."""
    deriv = derive(load_model(model_path))
    result = audit(deriv, Path(build_dir))
    return {"files": audit_files(result, deriv.model.source), "section": audit_section(result)}


class Jobs:
    """Cached results, computed in a process pool (or inline without one)."""

    def __init__(self, cache: Cache, pool: ProcessPoolExecutor | None) -> None:
        self.cache, self.pool = cache, pool
        self.pending: dict[tuple, tuple[Future | None, Callable, tuple]] = {}

    def submit(self, kind: str, parts: tuple, func: Callable, *args: object) -> tuple:
        """Start the job ``func(*args)`` unless its result, cached under (kind, *parts), is
        stored or already submitted; returns the handle for :meth:`result`.  The kind must
        have a schema (:func:`ehbfta.base.cache.register`; else a LookupError)."""
        self.cache.schema(kind)
        handle = (kind, *parts)
        if handle in self.pending:  # the same result asked for twice: computed once
            return handle
        if self.cache.load(kind, *parts) is not None:
            self.pending[handle] = (None, func, args)
        else:
            future = self.pool.submit(func, *args) if self.pool else None
            self.pending[handle] = (future, func, args)
        return handle

    def result(self, handle: tuple) -> dict:
        """The job's result.  Rather than wait, this process computes it if no worker has
        started it yet, else computes other jobs nobody has started while it runs."""
        future, func, args = self.pending[handle]
        kind, *parts = handle

        def compute() -> dict:
            if self._take(handle):
                return func(*args)
            while not future.done() and self._help():
                pass
            return future.result()
        return self.cache.get(compute, kind, *parts)

    def _take(self, handle: tuple) -> bool:
        """Whether this process is to compute the job: it has no future, or one that no
        worker has started (cancelled here)."""
        future, func, args = self.pending[handle]
        if future is not None and not future.cancel():
            return False
        self.pending[handle] = (None, func, args)
        return True

    def _help(self) -> bool:
        """Compute and cache the last-submitted job no worker has started; False if none."""
        for handle, (future, func, args) in reversed(list(self.pending.items())):
            if future is not None and self._take(handle):
                self.cache.store(func(*args), *handle)
                return True
        return False


