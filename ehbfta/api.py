"""The public API: the pipeline's stages as plain functions on a model.

Each function takes a :class:`~ehbfta.derivation.model.Model` (from
:func:`load_model`) and returns the stage's result; build folders default to
``build`` in the working directory.  ``docs/api.md`` shows them in use.
"""

from __future__ import annotations

from pathlib import Path

from ehbfta.base.errors import UserError
from ehbfta.base.files import write_files
from ehbfta.base.names import STRATEGIES
from ehbfta.codegen.binding import Library
from ehbfta.codegen.emit import generate as generate_files
from ehbfta.codegen.library import build as build_library
from ehbfta.derivation.audit import Audit
from ehbfta.derivation.audit.general import GeneralAudit
from ehbfta.derivation.derive import Derivation
from ehbfta.derivation.derive import derive as derive_model
from ehbfta.derivation.model import Model
from ehbfta.derivation.model import load_model as load
from ehbfta.derivation.spec import build_spec
from ehbfta.derivation.stepsize import check_step
from ehbfta.validate.experiments import experiments_by_name
from ehbfta.validate.runner import Result, run

__all__ = ["audit", "build", "derive", "generate", "load_model", "simulate", "tune"]


def load_model(path: str | Path | None = None) -> Model:
    """Read and check a model file (default: the paper preset).

    Parameters
    ----------
    path : str | Path | None, optional
        The model file (TOML: ``[plant]``, ``[dead_zone]``, ``[controller]``,
        ``[simulation]``, optionally ``[provenance]``).  Default ``None``: the paper
        preset shipped with the package (``derivation/presets/paper.toml``).

    Returns
    -------
    Model
        The validated model; ``model.name`` is the file's stem (``"paper"`` for the
        preset) and ``model.source`` the path it was read from.

    Raises
    ------
    ModelError
        The file cannot be read, is not UTF-8 TOML, or has a missing, unknown or
        out-of-range entry (the one-line message names it and what is allowed).
    """
    return load(path)


def derive(model: Model) -> Derivation:
    """The plant (eqs. 1-8) and every controller strategy (eqs. 9-51), symbolically.

    Parameters
    ----------
    model : Model
        The model, from :func:`load_model`.  Only its dead-zone kind shapes the
        equations; the numbers stay symbols (they are runtime parameters of the code).

    Returns
    -------
    Derivation
        The sympy derivation: ``.plant`` (eqs. 1-8) and ``.controllers`` by strategy
        (``"finite_time"``, ``"star"``, ``"saturated"``), with ``.model`` the input.
    """
    return derive_model(model)


def generate(model: Model, out: str | Path | None = None) -> dict[str, str]:
    """The generated C files by name; written into ``out`` when given.

    Parameters
    ----------
    model : Model
        The model, from :func:`load_model`.
    out : str | Path | None, optional
        A folder to write the files into (created if need be; a file ehbfta wrote there
        before is replaced, atomically; any other file of the same name is refused, see
        :mod:`ehbfta.base.files`).  Default ``None``: nothing is written.

    Returns
    -------
    dict[str, str]
        File name (``"ehb_controller.c"``, ``"ehb_api.h"``, ``"CMakeLists.txt"``, ...)
        to its text: the sources, headers and build files of the C package.

    Raises
    ------
    OutputError
        ``out`` is a file, is not writable, or another ehbfta run is writing it.
    """
    files = generate_files(build_spec(derive_model(model)))
    if out is not None:
        write_files(out, files)
    return files


def build(model: Model, folder: str | Path = "build") -> Library:
    """Generate, compile and load the C (double precision) for a model.

    The sources and ``libehb.so`` go into ``folder/<model.name>``; a folder that
    already holds these sources and the library the same command compiled from them
    (its sha256, recorded when compiled) is loaded without compiling again.  Anything
    else there (another model of the same name, a library changed since) is built again.

    Parameters
    ----------
    model : Model
        The model, from :func:`load_model`.
    folder : str | Path, optional
        The build folder (default ``"build"``, relative to the working directory).

    Returns
    -------
    Library
        The loaded double-precision library, checked to hold this model's code.

    Raises
    ------
    CompilerError
        No C compiler ($CC, gcc, cc) is found, or the generated code does not compile.
    LoadError
        The library, just compiled, cannot be loaded (e.g. a folder on a file system
        mounted noexec).
    """
    return build_library(build_spec(derive_model(model)), Path(folder) / model.name)


def simulate(model: Model, experiment: str | None = None, strategy: str = "finite_time",
             folder: str | Path = "build") -> Result:
    """One experiment of the model (the gear train's: exp1, exp2, exp3) with one strategy
    (finite_time, star, saturated) through the compiled C, from rest.  The result holds
    t, y_r, x, u, e1 and every state by name (``result.column("xi1")``).

    The model's step ``simulation.dt`` is checked first (the linearised sampled loop
    must be stable), then the library is built as by :func:`build` and the
    experiment run at that step.

    Parameters
    ----------
    model : Model
        The model, from :func:`load_model`: plant, gains, torque limit and step dt.
    experiment : str | None, optional
        The name of one of the model file's ``[experiments]`` (default: its first);
        without them (the paper's gear train) ``"exp1"`` (default; ramp to 1 rad in
        1 s, held), ``"exp2"`` (|2 sin 2.5t| rad) or ``"exp3"`` (steps 0 / 0.2 / 0.1
        rad, period 1.5 s); each lasts 5 s.
    strategy : str, optional
        ``"finite_time"`` (default), ``"star"`` or ``"saturated"``.
    folder : str | Path, optional
        The build folder, as for :func:`build` (default ``"build"``).

    Returns
    -------
    Result
        The run sampled at t_k = k dt, N = duration / dt: ``t``, ``y_r``, ``yd_r``
        (N+1,), ``x`` (N+1, n) (the gear train's θ_l, θ̇_l, θ_m, θ̇_m in rad and
        rad/s), ``c`` (N+1, n_c), ``u`` (N,), ``alpha`` (N, n − 1), ``e1`` = x1 − y_r.

    Raises
    ------
    ModelError
        The step dt is unstable for the model's gains (or the linearised loop is
        unstable at any step).
    SimulationError
        The state became non-finite during the run.
    CompilerError
        No C compiler is found, or the generated code does not compile.
    UserError
        ``experiment`` or ``strategy`` is not one of the names above (checked before
        anything is built; the message names the allowed ones).
    """
    runs = experiments_by_name(model)
    experiment = next(iter(runs)) if experiment is None else experiment
    if experiment not in runs:
        raise UserError(f"experiment = {experiment!r}: allowed "
                        f"{', '.join(map(repr, runs))}")
    if strategy not in STRATEGIES:
        raise UserError(f"strategy = {strategy!r}: allowed {', '.join(map(repr, STRATEGIES))}")
    spec = build_spec(derive_model(model))
    check_step(spec)
    return run(build(model, folder), spec, runs[experiment], strategy)


def audit(model: Model, folder: str | Path = "build") -> Audit | GeneralAudit:
    """The proof audit with its along-run checks (see ``ehbfta audit``).

    For the paper's gear train, the printed proof step by step; the along-run checks
    use the compiled C: Exp. 1 with the finite-time strategy and no torque limit
    (what the proof assumes), and the saturation-aware strategy on Exp. 2 under the
    model's limit (the actuator preset's where the model has none).  For any other
    plant, the audit of its own design: its Lyapunov identities and the corrected
    theorem's conditions at its gains, along its first experiment.

    Parameters
    ----------
    model : Model
        The model, from :func:`load_model`.
    folder : str | Path, optional
        The build folder (default ``"build"``); each library is compiled into a
        subfolder named by the structure of its generated code.

    Returns
    -------
    Audit | GeneralAudit
        The gear train's audit: ``.items`` (each with ``.id`` and ``.verdict``),
        ``.item("56c")`` to look one up, ``.unproven`` when anything is refuted, rests
        on a refutation or is not checkable.  Another plant's: ``.identities``,
        ``.conditions`` (each with ``.holds`` and ``.margin``), ``.constants`` and
        ``.failures`` (what fails at the gains; empty when the theorem covers them).

    Raises
    ------
    SimulationError
        An along-run simulation became non-finite.
    CompilerError
        No C compiler is found, or the generated code does not compile.
    """
    from ehbfta.proof import audit as audit_stage
    from ehbfta.proof import general_audit

    deriv = derive_model(model)
    if not build_spec(deriv).plant.gear_train:
        return general_audit(deriv, Path(folder))
    return audit_stage(deriv, Path(folder))


def tune(model: Model, objective: str = "tracking", strategy: str = "saturated",
         evaluations: int = 400, seed: int = 1, folder: str | Path = "build") -> str:
    """Search the gains (see ``ehbfta tune``); returns the tuned model file's text.

    CMA-ES over the gains, each evaluation a run of the compiled C (in worker
    processes).  Nothing is written but the build folder: the text is the model's
    source file with its ``[controller]`` table replaced and a ``[provenance]``
    table added, for the caller to save (``ehbfta tune`` writes it as
    ``<model.name>_tuned.toml``).

    Parameters
    ----------
    model : Model
        The starting model, from :func:`load_model`; ``model.source`` must be a
        readable model file.
    objective : str, optional
        ``"tracking"`` (default; the error after the transient under the model's
        torque limit, in units of the physical benchmark), ``"causal"`` (as
        tracking, against the causal bound) or ``"claims"`` (the paper's simulation
        claims reproduced, then the least peak torque).
    strategy : str, optional
        The strategy the tracking and causal objectives tune (default
        ``"saturated"``; ignored by ``"claims"``).
    evaluations : int, optional
        The search's budget of objective evaluations (default 400).
    seed : int, optional
        The seed of the search (default 1).
    folder : str | Path, optional
        The build folder for the library and the benchmarks' cache (default
        ``"build"``).

    Returns
    -------
    str
        The tuned model file (TOML text).

    Raises
    ------
    UserError
        ``objective`` is not ``"claims"`` and the model has no torque limit
        (``plant.u_max`` absent).
    CompilerError
        No C compiler is found, or the generated code does not compile.
    """
    from ehbfta.tuner import tune_command
    from ehbfta.validate.tuning.search import Setup

    out = Path(f"{model.name}_tuned.toml")
    setup = Setup(objective=objective, strategy=strategy, evaluations=evaluations, seed=seed)
    files = tune_command(model, build_spec(derive_model(model)), setup, Path(folder), out,
                         lambda _message: None)
    return files[out.name]
