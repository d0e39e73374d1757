"""Generated C: reproducible, strict-C99 clean, stateless, and equal to the derivation."""

from __future__ import annotations

import dataclasses
import difflib
import json
import os
import re
import shlex
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ehbfta.base.files import MARKER, write_files
from ehbfta.base.names import STRATEGIES
from ehbfta.codegen.binding import Library
from ehbfta.codegen.build import SOURCES, CompilerError, compile_library, compiler
from ehbfta.codegen.compile_cache import COMPILE_CACHE
from ehbfta.codegen.emit import CFLAGS, generate
from ehbfta.derivation.numeric import closed_loop, rk4
from ehbfta.derivation.spec import Spec, build_spec, spec_of

from .helpers import asymmetric, run_cli

ROOT = Path(__file__).resolve().parent.parent


@dataclasses.dataclass(frozen=True)
class Built:
    spec: Spec
    files: dict[str, str]
    folder: Path
    double: Library
    single: Library


def _build(spec: Spec, folder: Path) -> Built:
    files = generate(spec)
    write_files(folder, files)
    lib = compile_library(folder, folder / "build")
    return Built(spec, files, folder, Library(lib, "double"), Library(lib, "float32"))


@pytest.fixture(scope="module")
def built(deriv, tmp_path_factory) -> Built:
    return _build(build_spec(deriv), tmp_path_factory.mktemp("gen"))


@pytest.fixture(scope="module")
def built_asymmetric(paper_model, tmp_path_factory) -> Built:
    model = asymmetric(paper_model, 0.02, 0.05)
    return _build(spec_of(model), tmp_path_factory.mktemp("gen_asym"))


@pytest.fixture(scope="module")
def built_runtime_r(paper_model, tmp_path_factory) -> Built:
    """r a runtime parameter (|χ|^r = exp(r log|χ|)); the preset fixes r = 1/2 (a sqrt)."""
    model = dataclasses.replace(paper_model, gains=dataclasses.replace(paper_model.gains, r=0.6))
    return _build(spec_of(model), tmp_path_factory.mktemp("gen_runtime_r"))


@pytest.fixture(scope="module")
def built_smooth(paper_model, tmp_path_factory) -> Built:
    """The smooth power term ψ_δ (controller.delta) in place of sig^r."""
    model = dataclasses.replace(paper_model, gains=dataclasses.replace(paper_model.gains,
                                                                      delta=0.01))
    return _build(spec_of(model), tmp_path_factory.mktemp("gen_smooth"))


def stale(folder: Path, files: dict[str, str]) -> list[str]:
    """Differences between a folder and freshly generated files, as readable lines."""
    present = {p.name: p.read_text() for p in folder.iterdir()
               if p.is_file() and p.name != MARKER}  # ehbfta's record of what it wrote
    problems = [f"extra file {n}" for n in sorted(set(present) - set(files))]
    problems += [f"missing file {n}" for n in sorted(set(files) - set(present))]
    for name in sorted(set(files) & set(present)):
        if present[name] != files[name]:
            problems += list(difflib.unified_diff(present[name].splitlines(),
                                                  files[name].splitlines(), f"{folder.name}/{name}",
                                                  "regenerated", lineterm="", n=1))[:40]
    return problems


def test_regenerated_equals_checked_in(built: Built) -> None:
    problems = stale(ROOT / "generated", built.files)
    assert not problems, "generated/ is stale (run `make regen`):\n" + "\n".join(problems)


def test_golden_check_catches_an_edit(built: Built, tmp_path: Path) -> None:
    folder = tmp_path / "generated"
    shutil.copytree(ROOT / "generated", folder)
    text = (folder / "ehb_controller.c").read_text()
    (folder / "ehb_controller.c").write_text(text.replace("a01=", "a01=-", 1))
    (folder / "notes.txt").write_text("hand-written\n")
    problems = stale(folder, built.files)
    assert "extra file notes.txt" in problems
    assert any(line.startswith("+") and "a01=" in line for line in problems)


def test_generation_is_deterministic(built: Built) -> None:
    assert generate(built.spec) == built.files


def test_headers_state_provenance(built: Built) -> None:
    import casadi
    import sympy
    for name, text in built.files.items():
        head = "\n".join(text.splitlines()[:4])  # the JSON manifest: its first key
        assert "GENERATED FILE - DO NOT EDIT" in head, name
        assert f"casadi {casadi.__version__}" in head and f"sympy {sympy.__version__}" in head
        assert built.spec.model_digest in head, name
        assert "derivation/presets/paper.toml" in head and "make regen" in head, name
    assert "generated/** linguist-generated=true" in (ROOT / ".gitattributes").read_text()


def writable_symbols(source: Path, tmp_path: Path) -> list[str]:
    """Symbols of an object file in .bss/.data/common: mutable static state."""
    obj = tmp_path / f"{source.name}.o"
    subprocess.run([compiler(), *CFLAGS.split(), "-c", str(source), "-o", str(obj)], check=True)
    listing = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True)
    return [line for line in listing.stdout.splitlines()
            if len(line.split()) >= 2 and line.split()[-2] in {"B", "b", "D", "d", "C"}]


def test_no_heap_and_no_mutable_static_state(built: Built, tmp_path: Path) -> None:
    for name in SOURCES:
        text = built.files[name]
        assert not any(f in text for f in ("malloc(", "calloc(", "realloc(", "free(")), name
        assert writable_symbols(built.folder / name, tmp_path) == [], name


def test_static_state_check_catches_a_counter(tmp_path: Path) -> None:
    source = tmp_path / "stateful.c"
    source.write_text("static int calls;\nint step(void) { return ++calls; }\n")
    assert len(writable_symbols(source, tmp_path)) == 1


def test_the_float32_functions_are_the_double_expressions_renamed() -> None:
    """The controllers are converted from sympy once (casadi_code): ``renamed`` gives an SX
    function of the double build the float32 prefix, with its names and its expressions;
    a function of nested functions (the observer's), which it would inline (other C),
    is refused."""
    import casadi as ca

    from ehbfta.codegen.functions import renamed

    x = ca.SX.sym("x", 2)
    f = ca.Function("ehb_square", [x], [x * x], ["x"], ["y"])
    g = renamed(f, "ehb_f32")
    assert (g.name(), g.name_in(), g.name_out()) == ("ehb_f32_square", ["x"], ["y"])
    assert np.array_equal(np.asarray(g([2.0, 3.0])), np.asarray(f([2.0, 3.0])))
    assert renamed(f, "ehb") is f
    m = ca.MX.sym("m", 2)
    with pytest.raises(ValueError, match="not an SX function"):
        renamed(ca.Function("ehb_nested", [m], [f(m)]), "ehb_f32")


def test_single_precision_really_is_single(built: Built, tmp_path: Path) -> None:
    src = built.folder / "ehb_controller_f32.c"
    obj = tmp_path / "f32.o"
    subprocess.run([compiler(), *CFLAGS.split(), "-Wdouble-promotion", "-c", str(src), "-o",
                    str(obj)], check=True)
    undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True,
                               check=True).stdout.split()
    assert "expf" in undefined and "sqrtf" in undefined  # tanh, |x|^(1/2) (r = "1/2")
    assert not {"tanh", "pow", "exp", "log", "sqrt", "fabs"} & set(undefined)


def test_loader_refuses_a_float_build_read_as_double(built: Built, tmp_path: Path,
                                                     monkeypatch) -> None:
    """Building the double sources with -Dcasadi_real=float is caught at load time."""
    import ehbfta.codegen.binding as binding

    lib = compile_library(built.folder, tmp_path, cflags=CFLAGS + " -Dcasadi_real=float",
                          sources=("ehb_controller.c", "ehb_controller_f32.c"))
    with pytest.raises(TypeError, match="4-byte reals, not double"):
        Library(lib, "double")
    double_files = dataclasses.replace(binding.PRECISIONS["float32"], prefix="ehb",
                                       stem="ehb_controller")
    monkeypatch.setitem(binding.PRECISIONS, "float32", double_files)
    with pytest.raises(TypeError, match="8-byte reals, not float32"):
        Library(built.double.path, "float32")


@pytest.mark.slow
def test_makefile_builds_and_example_is_clean_under_sanitizers(built: Built,
                                                               tmp_path: Path) -> None:
    folder = tmp_path / "src"
    shutil.copytree(built.folder, folder, ignore=shutil.ignore_patterns("build"))
    subprocess.run(["make", "-s", "-C", str(folder)], check=True, capture_output=True)
    # the libraries CMake builds, under CMake's names (one library, one name)
    for lib in ("libehb_controller", "libehb_controller_f32", "libehb_simulate"):
        assert (folder / f"{lib}.a").exists() and (folder / f"{lib}.so").exists(), lib
    out = subprocess.run([str(folder / "example_main")], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    assert out[0] == "t,y_r,x1,x2,x3,x4,u" and len(out) == 501
    assert all(np.isfinite([float(v) for v in line.split(",")]).all() for line in out[1:])
    sanitized = tmp_path / "example_asan"
    # at -O1, AddressSanitizer's documented level: 8 s to compile here against 13 s at -O2
    build = subprocess.run(
        [compiler(), *CFLAGS.split(), "-O1", "-g", "-fsanitize=address,undefined",
         "-fno-sanitize-recover=all", "-o", str(sanitized), str(folder / "example_main.c"),
         *(str(folder / s) for s in SOURCES), "-lm"], capture_output=True, text=True)
    assert build.returncode == 0, "the C compiler must support -fsanitize=address,undefined " \
        f"(gcc does): {build.stderr[-500:]}"
    run = subprocess.run([str(sanitized)], capture_output=True, text=True)
    assert run.returncode == 0 and run.stderr == "", run.stderr[-2000:]


def test_cmake_build(built: Built, tmp_path: Path) -> None:
    assert shutil.which("cmake"), "cmake is missing: install it (apt-get install cmake)"
    subprocess.run(["cmake", "-S", str(built.folder), "-B", str(tmp_path)], check=True,
                   capture_output=True)
    subprocess.run(["cmake", "--build", str(tmp_path)], check=True, capture_output=True)
    assert (tmp_path / "example_main").exists()


def _random_cases(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 9), *rng.uniform(-2, 2, 2), \
            rng.uniform(-5, 5)


def relative_error(got: np.ndarray, want: np.ndarray) -> float:
    """max |got - want| / |want|, where want == 0 counts |got| (so 0 must be exact)."""
    err = np.abs(got - want)
    nonzero = want != 0
    err[nonzero] /= np.abs(want[nonzero])
    return float(err.max())


MODERATE_GAINS = {**{f"k{i}": k for i, k in enumerate((4.0, 4.0, 40.0, 40.0), 1)},
                  **{f"l{i}": 0.05 for i in range(1, 5)},
                  **{f"s{i}": s for i, s in enumerate((0.4, 0.4, 4.0, 4.0), 1)},
                  "r": 0.5, "c2": 0.01, "c4": 0.01, "gamma": 1.0, "lambda1": 1.0,
                  "lambda2": 1.0, "eps2": 0.02, "eps3": 0.008, "eps4": 0.008, "u_max": 20.0}
"""Gains of moderate size for the agreement checks: they test the code, not a preset's
conditioning (the paper preset's k4 s1 products cancel ~1e4-fold in u)."""


def _agreement(b: Built) -> None:
    spec = b.spec
    p_c = np.array([MODERATE_GAINS.get(p.name, spec.values[p.name])
                    for p in spec.controller_params])
    p_p = np.array(spec.vector(spec.plant.params))
    dt = 1e-3
    for strategy in STRATEGIES:
        ref = closed_loop(spec, strategy)
        worst = 0.0
        for x, c, y_r, yd_r, u_in in _random_cases(500, seed=3):
            u, c_next, alpha = b.double.controller_update(strategy, x, y_r, yd_r, c, p_c, dt)
            u2, c2, a2 = ref.controller(tuple(x), y_r, yd_r, tuple(c), p_c, dt)
            x_next = b.double.plant_step(x, u_in, p_p, dt)
            x2 = rk4(ref.plant_rate, tuple(x), u_in, p_p, dt=dt)
            c0 = b.double.controller_init(strategy, x, y_r, yd_r, p_c)
            c02 = ref.init(tuple(x), y_r, yd_r, p_c)
            s_next, u3, _ = b.double.closed_loop_step(strategy, np.concatenate([x, c]), y_r,
                                                      yd_r, p_c, p_p, dt)
            got = np.concatenate([u, c_next, alpha, x_next, c0, s_next, u3])
            want = np.concatenate([[u2], c2, a2, x2, c02,
                                   rk4(ref.plant_rate, tuple(x), u2, p_p, dt=dt), c2, [u2]])
            worst = max(worst, relative_error(got, want))
        assert worst <= 1e-12, f"{strategy}: relative deviation {worst:.2e}"


def test_compiled_equals_derivation(built: Built) -> None:
    _agreement(built)


def test_agreement_check_catches_a_sign_flip(built: Built, tmp_path: Path) -> None:
    """C generated from a spec with one flipped term is caught by the same comparison."""
    s = built.spec.strategies["star"]
    target, law = s.assignments[-2]  # α4
    assert target.name == "alpha4"
    k3 = next(p for p in s.params if p.name == "k3")
    flipped = law - 2 * k3 * law.coeff(k3)  # -k3 z3 -> +k3 z3
    bad = dataclasses.replace(s, assignments=(*s.assignments[:-2], (target, flipped),
                                              s.assignments[-1]))
    spec = dataclasses.replace(built.spec, strategies={**built.spec.strategies, "star": bad})
    wrong = _build(spec, tmp_path / "bad")
    with pytest.raises(AssertionError, match="star: relative deviation"):
        _agreement(Built(built.spec, wrong.files, wrong.folder, wrong.double, wrong.single))


def test_the_smooth_power_term_gives_code_that_passes(built: Built,
                                                       built_smooth: Built) -> None:
    """δ is a runtime parameter of the finite-time strategies, and their C agrees with the
    sympy laws as the paper's does; with the preset's r = 1/2, (χ² + δ²)^(−1/4) is two
    square roots and a division, no libm pow/exp/log."""
    assert "EHB_PC_DELTA " in built_smooth.files["ehb_params.h"]
    assert "log(" not in built_smooth.files["ehb_controller.c"]
    assert "EHB_PC_DELTA " not in built.files["ehb_params.h"]
    _agreement(built_smooth)


def test_runtime_r_gives_exp_log_code_that_passes(built: Built,
                                                  built_runtime_r: Built) -> None:
    """r = "1/2" is part of the code (a sqrt, no r in p_c); r = 0.6 is a parameter."""
    assert "EHB_PC_R " not in built.files["ehb_params.h"]
    assert "EHB_PC_R " in built_runtime_r.files["ehb_params.h"]
    assert "log(" not in built.files["ehb_controller.c"]
    assert "log(" in built_runtime_r.files["ehb_controller.c"]
    _agreement(built_runtime_r)


def test_asymmetric_backlash_gives_different_code_that_passes(built: Built,
                                                              built_asymmetric: Built,
                                                              tmp_path: Path) -> None:
    assert built_asymmetric.files["ehb_controller.c"] != built.files["ehb_controller.c"]
    assert "EHB_PP_ALPHA_L" in built_asymmetric.files["ehb_params.h"]
    _agreement(built_asymmetric)
    for name in SOURCES:
        assert "malloc(" not in built_asymmetric.files[name]
        assert writable_symbols(built_asymmetric.folder / name, tmp_path) == [], name
    # the agreement check is not vacuous: the unilateral plant differs from the asymmetric one
    x = np.array([0.1, 0.0, 0.4, 0.0])  # θ = -0.1 < -alpha_l: contact on the far flank
    p = np.array(built_asymmetric.spec.vector(built_asymmetric.spec.plant.params))
    assert not np.allclose(built_asymmetric.double.plant_step(x, 0.0, p, 1e-3),
                           built.double.plant_step(x, 0.0, np.delete(p, 6), 1e-3))


def interleaving_matters(update, cases: list) -> bool:
    """Step two controller instances alone, then interleaved: do the results differ?"""
    def run(order: list[int]) -> dict[int, list[np.ndarray]]:
        state = {0: cases[0][1], 1: cases[1][1]}
        outs: dict[int, list[np.ndarray]] = {0: [], 1: []}
        steps = {0: iter(cases[0::2]), 1: iter(cases[1::2])}
        for who in order:
            x, _, y_r, yd_r, _ = next(steps[who])
            u, state[who] = update(x, y_r, yd_r, state[who])
            outs[who].append(np.concatenate([u, state[who]]))
        return outs

    half = len(cases) // 2
    alone = run([0] * half + [1] * half)
    mixed = run([0, 1] * half)
    return not all(np.array_equal(p, q) for who in (0, 1)
                   for p, q in zip(alone[who], mixed[who], strict=True))


def test_two_instances_interleaved_equal_each_alone(built: Built) -> None:
    spec = built.spec
    p_c = np.array(spec.vector(spec.strategies["finite_time"].params))

    def update(x, y_r, yd_r, c):
        u, c_next, _ = built.double.controller_update("finite_time", x, y_r, yd_r, c, p_c, 1e-4)
        return u, c_next

    assert not interleaving_matters(update, list(_random_cases(40, seed=5)))


def test_interleaving_check_catches_hidden_state() -> None:
    hidden = {"calls": 0}

    def update(x, y_r, yd_r, c):
        hidden["calls"] += 1
        return np.array([y_r + hidden["calls"]]), c + x[0]

    assert interleaving_matters(update, list(_random_cases(40, seed=5)))


def test_simulate_equals_stepping(built: Built) -> None:
    spec = built.spec
    p_c = np.array(spec.vector(spec.strategies["finite_time"].params))
    p_p = np.array(spec.vector(spec.plant.params))
    y = np.linspace(0, 0.05, 200)
    yd = np.full(200, 1.0)
    c0 = built.double.controller_init("finite_time", np.zeros(4), y[0], yd[0], p_c)
    s = np.concatenate([np.zeros(4), c0])
    run = built.double.simulate("finite_time", s, y, yd, p_c, p_p, 1e-4)
    assert run.status == 0
    for k in range(200):
        s, u, _ = built.double.closed_loop_step("finite_time", s, y[k], yd[k], p_c, p_p, 1e-4)
        assert np.array_equal(s, run.states[k + 1]) and u[0] == run.u[k]


def test_simulate_reports_the_step_that_blew_up(built: Built) -> None:
    spec = built.spec
    p_c = np.array(spec.vector(spec.strategies["finite_time"].params))
    p_p = np.array(spec.vector(spec.plant.params))
    y = np.zeros(50)
    y[10] = np.inf
    s = np.concatenate([np.zeros(4), built.double.controller_init("finite_time", np.zeros(4),
                                                                  0.0, 0.0, p_c)])
    assert built.double.simulate("finite_time", s, y, np.zeros(50), p_c, p_p, 1e-4).status == 11


@pytest.mark.parametrize("stride", [2, 5, 200])
def test_simulate_stride_keeps_every_stride_th_sample(built: Built, stride: int) -> None:
    spec = built.spec
    p_c = np.array(spec.vector(spec.strategies["finite_time"].params))
    p_p = np.array(spec.vector(spec.plant.params))
    y, yd = np.linspace(0, 0.05, 200), np.full(200, 1.0)
    s = np.concatenate([np.zeros(4), built.double.controller_init("finite_time", np.zeros(4),
                                                                  y[0], yd[0], p_c)])
    every = built.double.simulate("finite_time", s, y, yd, p_c, p_p, 1e-4)
    kept = built.double.simulate("finite_time", s, y, yd, p_c, p_p, 1e-4, stride)
    assert kept.status == 0 and kept.states.shape == (200 // stride + 1, len(s))
    assert np.array_equal(kept.states, every.states[::stride])
    assert np.array_equal(kept.u, every.u[::stride])
    assert np.array_equal(kept.alpha, every.alpha[::stride])


def test_simulate_stride_blow_up_and_bad_stride(built: Built) -> None:
    spec = built.spec
    p_c = np.array(spec.vector(spec.strategies["finite_time"].params))
    p_p = np.array(spec.vector(spec.plant.params))
    y = np.zeros(50)
    y[10] = np.inf  # the state after step 10 (t_11) is non-finite: row ceil(11 / 5) = 3
    s = np.concatenate([np.zeros(4), built.double.controller_init("finite_time", np.zeros(4),
                                                                  0.0, 0.0, p_c)])
    run = built.double.simulate("finite_time", s, y, np.zeros(50), p_c, p_p, 1e-4, 5)
    assert run.status == 11
    assert np.isfinite(run.states[2]).all() and not np.isfinite(run.states[3]).all()
    for stride in (0, 3):  # 3 does not divide 50
        with pytest.raises(ValueError, match="stride"):
            built.double.simulate("finite_time", s, y, np.zeros(50), p_c, p_p, 1e-4, stride)


def largest_torque(lib: Library, spec: Spec, strategy: str, u_max: float) -> float:
    """max |u| of controller_update over random, huge and non-finite inputs (NaN: inf)."""
    names = [p.name for p in spec.controller_params]
    p_c = np.array(spec.vector(spec.controller_params))
    p_c[names.index("u_max")] = u_max
    rng = np.random.default_rng(11)
    bad = (np.nan, np.inf, -np.inf, 1e300)
    worst = 0.0
    for k, (x, c, y_r, yd_r, _) in enumerate(_random_cases(400, seed=13)):
        x, c = x * 10.0 ** rng.integers(0, 7), c * 10.0 ** rng.integers(0, 7)
        if k % 4 == 0:  # one adversarial entry somewhere in the inputs
            where = rng.integers(0, 15)
            value = bad[k // 4 % len(bad)]
            if where < 4:
                x[where] = value
            elif where < 13:
                c[where - 4] = value
            else:
                y_r, yd_r = (value, yd_r) if where == 13 else (y_r, value)
        u = float(lib.controller_update(strategy, x, y_r, yd_r, c, p_c, 1e-5)[0][0])
        worst = max(worst, abs(u) if np.isfinite(u) else np.inf)
    return worst


@pytest.mark.filterwarnings("ignore:overflow encountered in cast")  # 1e300 as float32
def test_saturated_controller_never_exceeds_the_limit(built: Built) -> None:
    for lib in (built.double, built.single):
        assert largest_torque(lib, built.spec, "saturated", 20.0) <= 20.0


def test_torque_bound_check_catches_an_unlimited_controller(built: Built) -> None:
    assert largest_torque(built.double, built.spec, "finite_time", 20.0) > 20.0


def test_float_build_deviates_from_double_by_single_precision(built: Built) -> None:
    spec = built.spec
    p_c = np.array(spec.vector(spec.strategies["finite_time"].params))
    worst = 0.0
    for x, c, y_r, yd_r, _ in _random_cases(200, seed=7):
        u_d = built.double.controller_update("finite_time", x, y_r, yd_r, c, p_c, 1e-3)[0]
        u_f = built.single.controller_update("finite_time", x, y_r, yd_r, c, p_c, 1e-3)[0]
        worst = max(worst, abs(float(u_f[0]) - float(u_d[0])) / abs(float(u_d[0])))
    assert 1e-9 < worst < 1e-3


def test_missing_compiler_is_one_clear_error(monkeypatch, tmp_path: Path) -> None:
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(CompilerError, match=r"no C compiler found .*install gcc or set CC"):
        compile_library(tmp_path)


def test_missing_compiler_from_the_command_line(tmp_path: Path) -> None:
    result = run_cli("validate", "--out", tmp_path / "out", "--build", tmp_path / "b",
                     env={"CC": "/nonexistent/cc"})
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].startswith("ehbfta: error: no C compiler")
    assert "Traceback" not in result.stderr and not (tmp_path / "out").exists()


def test_compile_error_is_reported(tmp_path: Path) -> None:
    for name in SOURCES:
        (tmp_path / name).write_text("int broken(void) { return }\n")
    with pytest.raises(CompilerError, match="failed"):
        compile_library(tmp_path)
    assert os.environ.get("CC") != "/nonexistent/cc"


def _sections(src: str, functions: list[str]) -> dict[str, str]:
    """The C source cut into the parts that belong to each generated function (its body
    and its exported wrappers), and "shared" for the rest (includes, helpers, tables)."""
    parts: dict[str, list[str]] = {}
    owner = "shared"
    by_length = sorted(functions, key=len, reverse=True)
    for line in src.splitlines()[1:]:  # the banner's first line names the model
        name = re.match(r"/\* (\w+):\(", line) or re.match(
            r"CASADI_SYMBOL_EXPORT [^(]*?\b(\w+)\(", line)
        if name:
            owner = next((f for f in by_length if name.group(1).startswith(f)), "shared")
        parts.setdefault(owner, []).append(line)
    return {k: "\n".join(v) for k, v in parts.items()}


def test_a_model_change_touches_only_the_functions_whose_math_changed(
        built: Built, built_asymmetric: Built) -> None:
    old, new = (json.loads(b.files["ehb_manifest.json"])["functions"]
                for b in (built, built_asymmetric))
    changed = {f for f in new if new[f]["digest"] != old[f]["digest"]}
    # the dead zone is in the plant: its parameters (two widths), its step and the closed
    # loops that embed it change; nothing of the controller does
    assert changed == {f"ehb{p}_{s}" for p in ("", "_f32")
                       for s in ("plant_prepare", "plant_step", "ft_closed_loop_step",
                                 "star_closed_loop_step", "sat_closed_loop_step")}
    for name in ("ehb_controller.c", "ehb_controller_f32.c"):
        a, b = (_sections(x.files[name], list(new)) for x in (built, built_asymmetric))
        touched = {f for f in set(a) | set(b) if a.get(f) != b.get(f)}
        assert touched - {"shared"} == changed & set(a), (name, touched)
        shared = [line for line in difflib.unified_diff(a["shared"].splitlines(),
                                                         b["shared"].splitlines(), n=0)
                  if line[:1] in "+-" and line[:3] not in ("+++", "---")]
        # the banner hash, and the sparsity tables of p_p and q_p (one entry longer each:
        # define and array, old and new), one of which moves past the table of c: 2 + 8 + 2
        assert len(shared) <= 12, shared


def test_the_compile_cache_copies_only_what_the_same_command_compiled(tmp_path: Path,
                                                                      monkeypatch) -> None:
    """A second compile of the same code is a copy, also from sources that differ only in
    their comments (a generated file's header names the model's path); a changed source
    compiles alone (the other's object is a copy) and the library links both; a changed
    header or flag compiles again; a cache folder others can write to is not used."""
    import ctypes

    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    monkeypatch.setenv(COMPILE_CACHE, str(cache))
    compiled: list[str] = []  # the sources each compile (not a preprocessing) was given
    real_popen = subprocess.Popen  # subprocess.run starts one too

    def popen(command: list[str], **kwargs) -> subprocess.Popen:
        if "-E" not in command:
            compiled.extend(Path(a).name for a in command if a.endswith(".c"))
        return real_popen(command, **kwargs)

    monkeypatch.setattr(subprocess, "Popen", popen)
    src = tmp_path / "src"
    src.mkdir()
    (src / "a.h").write_text("#define ONE 1\n")
    (src / "a.c").write_text('/* from /home/x.toml */\n#include "a.h"\n'
                             "int f(void) { return ONE; }\n")
    (src / "b.c").write_text("int g(void) { return 10; }\n")

    def built(folder: str, cflags: str = "-O2") -> Path:
        compiled.clear()
        return compile_library(src, tmp_path / folder, cflags=cflags, sources=("a.c", "b.c"))

    first = built("b1")
    assert sorted(compiled) == ["a.c", "b.c"] and len(list(cache.glob("*.so"))) == 1
    (src / "a.c").write_text('/* from /tmp/y.toml */\n#include "a.h"\n'
                             "int f(void) { return ONE; }\n")
    assert built("b2").read_bytes() == first.read_bytes() and compiled == []
    (src / "b.c").write_text("int g(void) { return 20; }\n")
    third = ctypes.CDLL(str(built("b3")))
    assert compiled == ["b.c"] and (third.f(), third.g()) == (1, 20)
    (src / "a.h").write_text("#define ONE 2\n")
    built("b4")
    assert compiled == ["a.c"]
    built("b5", "-O0")
    assert sorted(compiled) == ["a.c", "b.c"] and len(list(cache.glob("*.so"))) == 4
    kept = sorted(cache.iterdir())
    cache.chmod(0o777)
    built("b6", "-O1")
    assert sorted(compiled) == ["a.c", "b.c"] and sorted(cache.iterdir()) == kept
    assert not [p for p in tmp_path.glob("b*/.*")]  # no objects or partial library left


def test_the_compiler_wrapper_copies_what_the_same_command_compiled(tmp_path: Path,
                                                                    monkeypatch) -> None:
    """``python -m ehbfta.codegen.compile_cache CC ...`` (the benchmark's knots are
    compiled through it): the same code under another file name is a copy; other code,
    or another flag, compiles; a failing compile stores nothing and keeps its exit code."""
    from ehbfta.codegen import compile_cache

    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    monkeypatch.setenv(COMPILE_CACHE, str(cache))
    cc = shlex.split(compiler())

    def compiled(name: str, text: str, *flags: str) -> int:
        (tmp_path / f"{name}.c").write_text(text)
        return compile_cache.main([*cc, *flags, "-fPIC", "-c", str(tmp_path / f"{name}.c"),
                                   "-o", str(tmp_path / f"{name}.o")])

    assert compiled("a", "int f(void) { return 1; }\n", "-O1") == 0
    assert len(list(cache.glob("*.o"))) == 1
    real_run = subprocess.run

    def preprocess_only(command: list[str], **kwargs):
        assert "-E" in command, "compiled again"
        return real_run(command, **kwargs)

    monkeypatch.setattr(subprocess, "run", preprocess_only)
    assert compiled("b", "/* b.c, from b.toml */\nint f(void) { return 1; }\n", "-O1") == 0
    assert (tmp_path / "b.o").read_bytes() == (tmp_path / "a.o").read_bytes()
    monkeypatch.setattr(subprocess, "run", real_run)
    assert compiled("c", "int f(void) { return 2; }\n", "-O1") == 0
    assert compiled("d", "int f(void) { return 1; }\n", "-O0") == 0
    assert len(list(cache.glob("*.o"))) == 3
    assert compiled("e", "int f(void) { return }\n", "-O1") != 0
    assert len(list(cache.glob("*.o"))) == 3 and not (tmp_path / "e.o").exists()
