"""``make bench``: the speed targets of the project, measured in one run.

Every number is a median over repeats (the machine is shared and noisy);
ratios are taken within this one run.  Results go to
``bench/results.md`` (quoted in the README) and ``.json``.
"""

from __future__ import annotations

import collections
import dataclasses
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from ehbfta.base.files import write_files
from ehbfta.codegen.build import SOURCES, compiler
from ehbfta.codegen.emit import CFLAGS, FAST_FLAGS, generate
from ehbfta.codegen.functions import casadi_code
from ehbfta.codegen.library import build
from ehbfta.derivation.derive import derive
from ehbfta.derivation.model import load_model
from ehbfta.derivation.numeric import simulate
from ehbfta.derivation.plant import build_plant
from ehbfta.derivation.spec import build_spec, spec_of
from ehbfta.validate.experiments import BY_NAME
from ehbfta.validate.runner import parameter_vectors

RESULTS = Path(__file__).with_name("results.md")
BASELINE = "3eab03e"
"""The code when issue 16 (speed) was filed (the last commit before the first change made
for it): its step and its audit are timed in the same run as today's, so that the ratios
the issue sets come from one run."""


BEFORE_EQUATIONS = "55bbeed"
"""The code before issue 24 (the plant as equations in the model file): the gear train's
finite-time step generated from the equations must be no slower than the one generated
from the plant in code (<= 1.05x, timed in the same run)."""
CHAIN8 = Path(__file__).resolve().parent.parent / "examples" / "chain8.toml"


class BenchError(RuntimeError):
    """What the bench needs is missing (git history for the baseline)."""


def baseline_tree(folder: Path, commit: str = BASELINE) -> Path:
    """A commit's files (default: BASELINE) in ``folder``, importable as ``ehbfta`` with
    PYTHONPATH=folder (the stage folders linked into the package, as the install maps
    them)."""
    folder.mkdir(parents=True, exist_ok=True)
    archive = subprocess.run(["git", "archive", commit], capture_output=True,
                             cwd=Path(__file__).resolve().parent.parent, check=False)
    if archive.returncode != 0:
        raise BenchError(f"bench: the baseline (commit {commit}) needs the git history: "
                         f"{archive.stderr.decode().strip()}")
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    for stage in ("derivation", "codegen", "validate"):
        (folder / "ehbfta" / stage).symlink_to(f"../{stage}")
    return folder


def median_time(func: Callable[[], object], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _cli(args: list[str], cwd: Path, env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ehbfta", *args], cwd=cwd, check=True,
                   capture_output=True, env=env)
    return time.perf_counter() - start


def cli_time(args: list[str], repeats: int, cwd: Path, fresh: Path | None = None) -> float:
    """Median wall time of an ehbfta command; ``fresh`` is deleted before each run."""
    times = []
    for _ in range(repeats):
        if fresh is not None:
            shutil.rmtree(fresh, ignore_errors=True)
        times.append(_cli(args, cwd))
    return statistics.median(times)


def cli_against_baseline(args: list[str], repeats: int, cwd: Path, baseline: Path,
                         fresh: str | None = None) -> tuple[float, float, float]:
    """(median today, median baseline, median of the per-repeat ratios) of an ehbfta
    command, today's and the baseline's runs alternating; "{tag}" in ``args`` (and in
    ``fresh``, a folder deleted before each run) becomes "now" or "then", so that each
    keeps its own build folder."""
    env = os.environ | {"PYTHONPATH": str(baseline)}
    now, then = [], []
    for _ in range(repeats):
        for tag, times, where, environment in (("now", now, cwd, None),
                                               ("then", then, baseline, env)):
            if fresh is not None:
                shutil.rmtree(fresh.format(tag=tag), ignore_errors=True)
            times.append(_cli([a.format(tag=tag) for a in args], where, environment))
    return (statistics.median(now), statistics.median(then),
            statistics.median(a / b for a, b in zip(now, then, strict=True)))


def op_counts(f: ca.Function) -> dict[str, int]:
    """Elementary operations of a casadi Function, and its exp, log and division ops."""
    names = {getattr(ca, k): k for k in dir(ca) if k.startswith("OP_")}
    ops = collections.Counter(names[f.instruction_id(k)] for k in range(f.n_instructions()))
    skip = {"OP_INPUT", "OP_OUTPUT", "OP_CONST", "OP_PARAMETER"}
    return {"ops": sum(v for k, v in ops.items() if k not in skip), "exp": ops["OP_EXP"],
            "log": ops["OP_LOG"], "sqrt": ops["OP_SQRT"], "div": ops["OP_DIV"]}


def _renamed(source: str, prefix: str) -> str:
    """The generated controller's C with its functions and header guard renamed."""
    return source.replace("ehb_", f"{prefix}_").replace("EHB_CONTROLLER_H",
                                                        f"{prefix.upper()}_CONTROLLER_H")


def _defaults(params_h: str, prefix: str) -> str:
    """The sizes and default parameter vectors of an ehb_params.h, renamed PREFIX_*."""
    lines = re.findall(r"^#define EHB_(?:NPC|NQC|NQP|PC_DEFAULT|PP_DEFAULT) .*$", params_h, re.M)
    return "\n".join(line.replace("EHB_", f"{prefix.upper()}_", 1) for line in lines) + "\n"


RUNTIME_R = 0.6
"""r of the runtime-r variant: the preset with r written as a number (exp(r log|χ|))."""


def c_benchmarks(folder: Path, baseline: Path, runtime: dict[str, str],
                 prepared: bool = False) -> tuple[dict[str, float], int]:
    """bench_step.c's medians, and the static instruction count of the finite-time step.
    ``folder`` holds the generated C; ``baseline`` the BASELINE tree; ``runtime`` the C
    generated today with r a runtime parameter (RUNTIME_R).  ``prepared``: the baseline's
    step takes derived parameters q from its own prepare functions (a baseline after issue
    16, such as BEFORE_EQUATIONS), else the parameters p themselves."""
    variants = ""
    for prefix, files in (("base", {n: (baseline / "generated" / n).read_text()
                                    for n in ("ehb_controller.c", "ehb_controller.h",
                                              "ehb_params.h")}),
                          ("rt", runtime)):
        for stem in ("ehb_controller.c", "ehb_controller.h"):
            (folder / _renamed(stem, prefix)).write_text(_renamed(files[stem], prefix))
        variants += _defaults(files["ehb_params.h"], prefix)
    (folder / "variants.h").write_text(variants)
    source = (Path(__file__).with_name("bench_step.c")).read_text()
    (folder / "bench_step.c").write_text(source)
    exe = folder / "bench_step"
    subprocess.run([compiler(), *CFLAGS.split(), FAST_FLAGS,
                    *(["-DBASE_PREPARED"] if prepared else []), "-o", str(exe),
                    str(folder / "bench_step.c"), *(str(folder / s) for s in SOURCES),
                    str(folder / "base_controller.c"), str(folder / "rt_controller.c"),
                    "-lm"], check=True)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    listing = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(exe)],
                             capture_output=True, text=True, check=True).stdout
    body = listing.split("<ehb_ft_closed_loop_step>:\n", 1)[1].split("\n\n", 1)[0]
    return ({name: float(value) for name, value in (line.split() for line in out.splitlines())},
            len(body.splitlines()))


def sweep_throughput() -> tuple[list[tuple[str, float, str, str]], str]:
    """2,000 five-second runs of the actuator preset (saturation-aware, double, controller
    at every step, mismatched plants) through ``ehbfta sweep``'s Dask path, against the
    single-core throughput of the same batched C loop measured here."""
    from ehbfta.derivation.model import preset_path
    from ehbfta.validate import montecarlo as sw

    model = load_model(preset_path("actuator"))
    spec = spec_of(model)
    one = sw.Sweep(plants=2000, sample_periods=(spec.values["dt"],), precisions=("double",),
                   experiments=("exp1",), strategies=("saturated",), chunk=50,
                   mismatch=dict.fromkeys(sw.mismatchable_parameters(model), sw.MISMATCH))
    with tempfile.TemporaryDirectory() as builds:
        lib = build(spec, Path(builds) / "single")
        p_c, p_p = parameter_vectors(spec)
        y, yd = BY_NAME["exp1"].reference(np.arange(500001) * spec.values["dt"])
        cfg = np.tile([1.0, 0.0, 0.0, 0.0, 1.0], (20, 1))
        per_run = median_time(lambda: lib.sampled_batch(
            "saturated", False, np.tile(p_c, (20, 1)), np.tile(p_p, (20, 1)), y, yd,
            spec.values["dt"], cfg, 50000), 3) / 20
        sw.run_sweep(model, sw.Sweep(plants=4, sample_periods=one.sample_periods,
                                     precisions=one.precisions, experiments=one.experiments,
                                     strategies=one.strategies), builds)  # build once
        start = time.perf_counter()
        rows = sw.run_sweep(model, one, builds)
        wall = time.perf_counter() - start
    cores = os.cpu_count() or 1
    efficiency = one.runs * per_run / (cores * wall)
    assert len(rows) == one.runs
    return ([("one sampled-data 5-s run, batched C, single core", per_run * 1e3, "ms", ""),
             ("`ehbfta sweep`: 2,000 five-second runs on a LocalCluster", wall, "s", ""),
             ("sweep throughput / (cores × single-core C throughput)", efficiency, "×",
              ">= 0.8 ×")],
            f"Sweep: 2,000 runs in {wall:.0f} s on {cores} workers, {efficiency:.0%} of "
            f"{cores} × the single-core C rate; 10,000 runs take about {5 * wall:.0f} s here "
            "(five times the measured 2,000).  Rows are small (about 30 numbers each) and "
            "held until the table is written; no trajectory is kept.")


def planned_sample() -> tuple[list[tuple[str, float, str, str]], str]:
    """One controller sample of the planned strategy (planner and law) against one of the
    saturation-aware strategy, both at 1 kHz in the generated sampled loop (actuator
    preset, double, Exp. 1): each run's time less the plant's alone (``ehb_plant_run``
    under the same torques), per sample."""
    from ehbfta.derivation.model import preset_path

    spec = spec_of(load_model(preset_path("actuator")))
    dt, every = spec.values["dt"], 100
    y, yd = BY_NAME["exp1"].reference(np.arange(500001) * dt)
    p_c, p_p = parameter_vectors(spec)
    cfg = np.array([every, 0.0, 0.0, 0.0, 1.0])
    samples = 500000 // every
    with tempfile.TemporaryDirectory() as builds:
        lib = build(spec, Path(builds))
        per = {}
        for strategy in ("saturated", "planned"):
            _, _, u = lib.sampled(strategy, False, p_c, p_p, y, yd, dt, cfg, 50000)
            plant = median_time(lambda u=u: lib.plant_run(np.zeros(4), u, p_p, dt), 7)
            loop = median_time(lambda s=strategy: lib.sampled(s, False, p_c, p_p, y, yd, dt,
                                                              cfg, 50000), 7)
            per[strategy] = max(loop - plant, 0.0) / samples
    ratio = per["planned"] / per["saturated"]
    return ([("planned strategy: one 1 kHz sample (planner + law), host C",
              per["planned"] * 1e6, "µs", ""),
             ("same / one saturation-aware sample", ratio, "×", "")],
            f"Planned strategy: one sample (20 FISTA steps of a 12-block plan, 2 RK4 steps "
            f"of the model, then the law) takes {per['planned'] * 1e6:.2f} µs here, "
            f"{ratio:.0f}× a saturation-aware sample; on the emulated Cortex-M4 it is "
            "counted in instructions by `ehbfta firmware` (docs/firmware.md).")


def tune_throughput() -> tuple[list[tuple[str, float, str, str]], str]:
    """``ehbfta tune``'s evaluation rate on a LocalCluster of one worker per core against
    the same search on a cluster of one worker (the same seed, so the same candidates):
    the causal objective of the actuator preset (the saturation-aware strategy on Exp. 1-3
    and the two continuations, what issue 28's tune runs; the scores' normalisers set to
    1, which changes no run), three generations after a warm-up that builds each
    worker's C."""
    from dask.distributed import Client

    from ehbfta.base.progress import quiet
    from ehbfta.derivation.model import preset_path
    from ehbfta.validate.montecarlo import local_cluster
    from ehbfta.validate.tuning import search

    model = load_model(preset_path("actuator"))
    spec = spec_of(model)
    cores = os.cpu_count() or 1
    ones = {e: (1.0, 1.0) for e in ("exp1", "exp2", "exp3")}
    setup = search.Setup(objective="causal", strategy="saturated", seed=1, benchmarks=ones)
    gains = tuple(model.gain_values())
    popsize = 4 + int(3 * np.log(len(search.search_space(spec, gains).lower)))  # CMA-ES's
    walls = {}
    for workers in (1, cores):
        with local_cluster(workers) as cluster, Client(cluster) as client:
            search.search(spec, model, gains, dataclasses.replace(
                setup, evaluations=1 + workers), quiet, client=client)  # each worker's C
            start = time.perf_counter()
            result = search.search(spec, model, gains, dataclasses.replace(
                setup, evaluations=1 + 3 * popsize), quiet, client=client)
            walls[workers] = time.perf_counter() - start
    efficiency = walls[1] / (cores * walls[cores])
    return ([(f"`ehbfta tune`: {result.evaluations} evaluations (actuator, causal), one "
              "worker", walls[1], "s", ""),
             (f"same on {cores} workers", walls[cores], "s", ""),
             ("tune throughput / (cores × one worker's)", efficiency, "×", ">= 0.8 ×")],
            f"Tune: {result.evaluations} evaluations of the causal objective (the start and "
            f"three generations of {popsize}) in {walls[cores]:.1f} s on {cores} Dask "
            f"workers against {walls[1]:.1f} s on one: {efficiency:.0%} of {cores} × its "
            f"rate ({walls[1] / result.evaluations:.2f} s per evaluation); each generation "
            f"is split into {search.SHARES} tasks per worker and waits for the last.")


API_FUZZ_ITERATIONS = 1_000_000
"""Parameter draws per precision of the typed C API's fuzz (tests/test_c_api_safety.py runs
20,000): each is a prepare, an init and 1-6 updates, about 5 calls."""


def api_fuzz(iterations: int = API_FUZZ_ITERATIONS) -> list[tuple[str, float, str, str]]:
    """bench/fuzz_api.c over the checked-in generated/ (finding 18: the typed API refuses
    out-of-range parameters, NULL pointers, unprepared q and dt <= 0 with u = 0, and sat
    keeps |u| <= u_max): its call counts in both precisions, and its contract violations
    (target 0)."""
    print("[bench] fuzz: the typed C API, both precisions", file=sys.stderr, flush=True)
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from tests.test_c_api_safety import GENERATED, fuzz_objects, link_fuzz, run_fuzz

    with tempfile.TemporaryDirectory() as tmp:
        exe = link_fuzz(GENERATED, Path(tmp), fuzz_objects(GENERATED, Path(tmp)))
        start = time.perf_counter()
        code, counts, err = run_fuzz(exe, iterations, seed=18, timeout=300)
        wall = time.perf_counter() - start
    if code != 0 and not counts:
        raise BenchError(f"bench: the C API fuzz failed (exit {code}): {err[-500:]}")
    rows = []
    for precision in ("double", "float32"):
        c = counts[precision]
        rows += [(f"C API fuzz, {precision}: calls ({iterations:,} parameter draws)",
                  c["calls"], "calls", ""),
                 (f"C API fuzz, {precision}: EHB_OK calls", c["ok"], "calls", ""),
                 (f"C API fuzz, {precision}: prepares refused for a parameter out of range",
                  c["prepare_refused_param"], "calls", ""),
                 (f"C API fuzz, {precision}: sat updates EHB_OK (at the limit: "
                  f"{c['update_sat_at_limit']:,})", c["update_sat_ok"], "calls", ""),
                 (f"C API fuzz, {precision}: contract violations (EHB_OK with a parameter out "
                  "of range, |u| > u_max, u != 0 on error, ...)", c["violations"], "", "<= 0")]
    rows.append(("C API fuzz, both precisions (one run)", wall, "s", ""))
    return rows


def main() -> int:
    root = Path.cwd()
    model = load_model()
    rows: list[tuple[str, float, str, str]] = []  # (measurement, value, unit, target)

    def say(text: str) -> None:
        print(f"[bench] {text}", file=sys.stderr, flush=True)

    say("derive")
    rows.append(("derive the EHB instance (both strategies)",
                 median_time(lambda: derive(model), 5), "s", "< 5 s"))
    deriv = derive(model)
    spec = build_spec(deriv)
    say("codegen")
    rows.append(("generate the C (in process)",
                 median_time(lambda: generate(spec_of(model)), 5), "s", ""))
    base_dir = tempfile.TemporaryDirectory()
    baseline = baseline_tree(Path(base_dir.name))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        rows.append(("`ehbfta codegen` on the paper model",
                     cli_time(["codegen", "--out", str(tmp / "gen")], 3, root), "s", "< 10 s"))
        say("C benchmarks")
        write_files(tmp / "c", generate(spec))
        runtime = spec_of(dataclasses.replace(
            model, gains=dataclasses.replace(model.gains, r=RUNTIME_R)))
        c, instructions = c_benchmarks(tmp / "c", baseline, generate(runtime))
        say(f"C benchmarks against {BEFORE_EQUATIONS} (the plant in code)")
        write_files(tmp / "c2", generate(spec))
        before = baseline_tree(Path(base_dir.name) / "before", BEFORE_EQUATIONS)
        c_before, _ = c_benchmarks(tmp / "c2", before, generate(runtime), prepared=True)
        say("the order-8 chain: derive + codegen + compile (3 runs)")
        def chain8_build() -> None:  # from the file: the plant's derivation not cached
            build_plant.cache_clear()
            build(spec_of(load_model(CHAIN8)), Path(tempfile.mkdtemp(dir=tmp)))
        chain8 = median_time(chain8_build, 3)
        lib = build(spec, tmp / "lib")
        p_c, p_p = parameter_vectors(spec)
        _t, y, yd = BY_NAME["exp1"].samples(spec.values["dt"])
        s0 = np.concatenate([np.zeros(4), lib.controller_init("finite_time", np.zeros(4), y[0],
                                                              yd[0], p_c)])
        binding_sim = median_time(lambda: lib.simulate("finite_time", s0, y, yd, p_c, p_p,
                                                       spec.values["dt"]), 5)
        x, cst = np.zeros(4), s0[4:]
        per_call = median_time(lambda: [lib.controller_update("finite_time", x, 0.1, 1.0, cst,
                                                              p_c, 1e-5) for _ in range(2000)],
                               5) / 2000
    double = {f.name(): f for f in casadi_code(spec).functions["double"]}
    step, star = double["ehb_ft_closed_loop_step"], double["ehb_star_closed_loop_step"]
    counts, counts_star = op_counts(step), op_counts(star)
    counts_rt = op_counts(next(f for f in casadi_code(runtime).functions["double"]
                               if f.name() == "ehb_ft_closed_loop_step"))
    say("casadi VM (the whole 5e5 steps)")
    n_vm = len(y)
    vm = step.mapaccum("vm", n_vm)
    q_c, q_p = lib.prepare_controller(p_c), lib.prepare_plant(p_p)
    vm_time = median_time(lambda: vm(s0, y.reshape(1, -1), yd.reshape(1, -1),
                                     q_c, q_p, spec.values["dt"]), 3) / n_vm
    say("Python reference")
    n_py = 50000
    py_time = median_time(lambda: simulate(spec, "finite_time", y[:n_py], yd[:n_py],
                                           spec.values["dt"]), 3) / n_py
    rows += [
        ("finite-time `closed_loop_step` in a C loop", c["ft_closed_loop_step"] * 1e9, "ns",
         "<= 150 ns"),
        (f"same, as generated at {BASELINE} (before issue 16)",
         c["base_ft_closed_loop_step"] * 1e9, "ns", ""),
        ("finite-time step / the baseline's (median of per-repeat ratios)",
         c["ft_over_base"], "×", "<= 0.55 ×"),
        (f"finite-time step / as generated at {BEFORE_EQUATIONS} (the plant in code, before "
         "issue 24; median of per-repeat ratios)", c_before["ft_over_base"], "×", "<= 1.05 ×"),
        ("order-8 chain (examples/chain8.toml): derive + codegen + compile", chain8, "s",
         "<= 30 s"),
        ("\"*\" `closed_loop_step` in a C loop", c["star_closed_loop_step"] * 1e9, "ns", ""),
        (f"same, as generated at {BASELINE}", c["base_star_closed_loop_step"] * 1e9, "ns", ""),
        ("\"*\" step / the baseline's (median of per-repeat ratios)", c["star_over_base"], "×",
         "<= 0.7 ×"),
        (f"finite-time step generated with r a runtime parameter (r = {RUNTIME_R}: exp(r "
         "log|χ|))", c["rt_ft_closed_loop_step"] * 1e9, "ns", ""),
        ("same / the baseline's (median of per-repeat ratios)", c["rt_over_base"], "×", ""),
        ("finite-time step, 4 independent states stepped in turn, per step",
         c["ft_closed_loop_step_lanes"] * 1e9, "ns", ""),
        ("saturation-aware `closed_loop_step` in a C loop, / finite-time step",
         c["sat_over_ft"], "×", "<= 1.3 ×"),
        ("5-s experiment (5e5 steps) in one `simulate` call, C", c["ft_simulate_5s"] * 1e3,
         "ms", "<= 100 ms"),
        ("same through the Python binding (ctypes)", binding_sim * 1e3, "ms", ""),
        ("same in the casadi VM (mapaccum over the 5e5 steps)", vm_time * n_vm * 1e3, "ms", ""),
        ("same in the Python reference (derivation.numeric, per step x 5e5)",
         py_time * 5e5 * 1e3, "ms", ""),
        ("one `controller_update` call from Python (ctypes)", per_call * 1e6, "µs", ""),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        say(f"audit (5 runs, alternating with the audit of {BASELINE})")
        audit_now, audit_then, audit_ratio = cli_against_baseline(
            ["audit", "--out", f"{tmp}/a-{{tag}}", "--build", f"{tmp}/b-{{tag}}"], 5, root,
            baseline)
        rows += [("`ehbfta audit` (with the along-run checks)", audit_now, "s", "< 20 s"),
                 (f"same at {BASELINE}", audit_then, "s", ""),
                 ("`ehbfta audit` / the baseline's (median of per-repeat ratios)", audit_ratio,
                  "×", "<= 0.5 ×")]
        say(f"pipeline, cold (3 runs, empty cache each, alternating with {BEFORE_EQUATIONS}'s)")
        cold, cold_then, cold_ratio = cli_against_baseline(
            ["pipeline", "--out", f"{tmp}/out-{{tag}}", "--build", f"{tmp}/cold-{{tag}}"], 3,
            root, before, fresh=f"{tmp}/cold-{{tag}}")
        rows += [("`ehbfta pipeline` (make run), cold: empty cache", cold, "s", "< 35 s"),
                 (f"same at {BEFORE_EQUATIONS} (the plant in code)", cold_then, "s", ""),
                 ("cold pipeline / the same at the code before issue 24 (median of per-repeat "
                  "ratios)", cold_ratio, "×", "")]
        say("pipeline, warm (3 runs)")
        rows.append(("`ehbfta pipeline` (make run), warm: cached studies",
                     cli_time(["pipeline", "--out", f"{tmp}/out", "--build", f"{tmp}/b"], 3,
                              root), "s", "< 20 s"))
    say("sweep: 2,000 five-second runs on a local Dask cluster")
    sweep_rows, sweep_note = sweep_throughput()
    rows += sweep_rows
    say("planned strategy: one 1 kHz sample against a saturation-aware one")
    planned_rows, planned_note = planned_sample()
    rows += planned_rows
    say("tune: three CMA-ES generations on a local Dask cluster, against one worker")
    tune_rows, tune_note = tune_throughput()
    rows += tune_rows
    say("fuzz: 2,000 mutated model files through `ehbfta codegen`")
    sys.path.insert(0, str(root))
    from tests.fuzz import fuzz_cli

    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        fuzz = fuzz_cli(2000, seed=2, folder=Path(tmp))
        rows.append(("fuzz: 2,000 mutated model files through `ehbfta codegen` (one run)",
                     time.perf_counter() - start, "s", ""))
    rows += api_fuzz()
    base_dir.cleanup()
    ns_c, ghz = c["ft_closed_loop_step"] * 1e9, c["clock_hz"] / 1e9
    notes = [
        f"Operation count of `ehb_ft_closed_loop_step` (casadi, after CSE): {counts['ops']} "
        f"elementary operations, {counts['sqrt']} sqrt, {counts['exp']} exp, {counts['log']} "
        f"log, {counts['div']} divisions; with r a runtime parameter: {counts_rt['ops']} "
        f"operations, {counts_rt['exp']} exp, {counts_rt['log']} log; \"*\": "
        f"{counts_star['ops']} operations, {counts_star['exp']} exp.  The presets fix r = "
        "1/2 in the model file (r = \"1/2\"), so each |χ|^r is one sqrt; a number r is "
        "exp(r log|χ|).  Each tanh is one exp; every parameter-only subexpression comes from "
        "the prepare functions.",
        f"Clock measured here (a chain of dependent integer multiplies): {ghz:.2f} GHz.  The "
        f"finite-time step is {instructions} x86 instructions (static count: both sides of "
        f"every branch) and takes {ns_c:.0f} ns = {ns_c * ghz:.0f} cycles.  With r a "
        f"runtime parameter it takes {c['rt_ft_closed_loop_step'] * 1e9:.0f} ns: its eight "
        "libm calls for the four powers cost more than their work (they clobber every vector "
        "register, so the values live across them are spilled).  Four independent states "
        f"stepped in turn take {c['ft_closed_loop_step_lanes'] * 1e9:.0f} ns per step: "
        "independent steps barely overlap (one step is longer than the core's reorder "
        "window).",
        f"Ratios in this run: C simulate vs casadi VM {vm_time * n_vm / c['ft_simulate_5s']:.0f}x, "
        f"vs Python reference {py_time * 5e5 / c['ft_simulate_5s']:.0f}x; Python binding "
        f"overhead on the 5-s run {binding_sim / c['ft_simulate_5s']:.2f}x.",
    ]
    notes += [sweep_note, planned_note, tune_note]
    notes.append(f"Fuzz: of 2,000 mutants of the paper preset, {fuzz['generated']} generated "
                 f"the C (exit 0) and {fuzz['refused']} were refused with one line and exit 2; "
                 "none wrote outside its --out.")
    write(rows, notes)
    return 0


def write(rows: list[tuple[str, float, str, str]], notes: list[str]) -> None:
    def met(value: float, unit: str, target: str) -> str:
        if not target:
            return ""
        sign, limit = target.split()[0], float(target.split()[1])
        ok = value >= limit if sign.startswith(">") else value <= limit
        return "yes" if ok else "**no**"

    lines = ["# Benchmark results", "",
             f"`make bench` on {platform.machine()}, {os.cpu_count()} cores, "
             f"{platform.python_implementation()} {platform.python_version()}, "
             f"{time.strftime('%Y-%m-%d')}.  Medians over repeats within one run.", "",
             "| measurement | median | target | met |", "|---|---|---|---|"]
    lines += [f"| {name} | {value:.3g} {unit} | {target} | {met(value, unit, target)} |"
              for name, value, unit, target in rows]
    lines += ["", *[f"- {n}" for n in notes], ""]
    RESULTS.write_text("\n".join(lines))
    RESULTS.with_suffix(".json").write_text(json.dumps(
        {"rows": [{"measurement": n, "median": v, "unit": u, "target": t}
                  for n, v, u, t in rows], "notes": notes}, indent=1) + "\n")
    print(RESULTS.read_text())


if __name__ == "__main__":
    sys.exit(main())
