"""Bad input and hostile folders: one line naming the field and the allowed range, exit 2,
nothing written outside --out, nothing lost — through every command that reads the input."""

from __future__ import annotations

import random
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from ehbfta.base.errors import UserError
from ehbfta.base.files import MARKER, Lock
from ehbfta.derivation.model import ModelError, load_model, parse_model, preset_path
from ehbfta.derivation.spec import spec_of

from .fuzz import fuzz_cli, mutate
from .helpers import PENDULUM, TABLES, preset_with, run_cli

COMMANDS = {  # command -> extra arguments that keep it short
    "derive": ["--classic-budget", "0.1"],
    "codegen": [],
    "audit": [],
    "validate": ["--jobs", "0"],
    "pipeline": ["--jobs", "0"],
    "tune": ["--evaluations", "1"],
    "limits": ["--jobs", "0"],
    "firmware": [],
    "sweep": ["--workers", "1"],
}


def one_line_error(result: subprocess.CompletedProcess, *needles: str) -> str:
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("ehbfta: error:"), result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def _bad_models(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    text = TABLES.read_text()  # the paper's layout; the equations layout: test_any_plant.py
    cases = {}

    def write(name: str, content: bytes | str) -> Path:
        path = tmp_path / f"{name}.toml"
        path.write_bytes(content if isinstance(content, bytes) else content.encode())
        return path

    cases["not utf-8"] = (write("latin1", text.encode() + b"\n# \xe9\xff\n"), "not UTF-8")
    cases["huge integer"] = (write("huge", text.replace("J_l = 0.5", "J_l = 1" + "0" * 400)),
                             "plant.J_l")
    cases["tiny float"] = (write("tiny", text.replace("J_m = 0.01", "J_m = 5e-324")),
                           "plant.J_m = 5e-324: allowed 1e-12 <= |value| <= 1e+12")
    cases["list for a name"] = (write("list", text.replace('model = "unilateral"',
                                                           'model = ["unilateral"]')),
                                "dead_zone.model")
    cases["step too small"] = (write("dt", text.replace("dt = 1e-5", "dt = 5e-324")),
                               "simulation.dt")
    assert 'r = "1/2"' in text
    cases["r not a root"] = (write("third", text.replace('r = "1/2"', 'r = "1/3"')),
                             "controller.r = '1/3': allowed 0 < r < 1")
    cases |= _bad_equation_models(write)
    cases["unstable gains"] = (preset_with(tmp_path, "unstable.toml",
                                           controller__k="[80.0, 80.0, 80.0, 80.0]",
                                           controller__eps="[0.02, 0.008, 0.008]",
                        controller__l="[0.05, 0.05, 0.05, 0.05]"),
                               "the linearised closed loop is unstable")
    return cases


def _bad_equation_models(write) -> dict[str, tuple[Path, str]]:
    """The bad inputs of the equations layout (issue 24), each from the pendulum example:
    the file and the start of the one line that must name what is wrong."""
    text = PENDULUM.read_text()
    eq = 'x2 = "(u + w - m*g0*L*sin(x1) - b*x2)/(m*L^2)"'
    assert eq in text

    def edit(old: str, new: str) -> str:
        assert old in text, old
        return text.replace(old, new)
    nine = "\n".join(f'x{i} = "state {i}"' for i in range(1, 10))
    return {
        "not strict-feedback": (write("sf", edit('x1 = "x2"\n', 'x1 = "x2"\n'.replace(
            '"x2"', '"x2 + u"'))), "equations.x1: depends on u (strict-feedback form allows "
                                   "x1..x2)"),
        "unknown symbol": (write("unknown", edit(eq, eq.replace("b*x2", "q*x2"))),
                           "equations.x2: unknown symbol 'q'"),
        "forbidden function": (write("import", edit(eq, 'x2 = "__import__(\'os\')"')),
                               "equations.x2: '__import__' is not an allowed function"),
        "forbidden attribute": (write("attr", edit(eq, 'x2 = "x1.real + u"')),
                                "equations.x2: attribute access 'x1.real' is not allowed"),
        "g can vanish": (write("vanish", edit('m = { value = 1.0, unit = "kg", range = [0.1, '
                                              '10.0] }', 'm = { value = 1.0, unit = "kg", '
                                              'range = [-1.0, 10.0] }')),
                         "equations.x2: g2 = 1/(L**2*m) may vanish or change sign"),
        "no range": (write("norange", edit(', range = [0.1, 2.0] }', ' }')),
                     "parameters.L: no range"),
        "range excludes the value": (write("outside", edit('range = [9.7, 9.9]',
                                                           'range = [9.0, 9.5]')),
                                     "parameters.g0.value = 9.81: allowed 9 <= g0 <= 9.5"),
        "does not parse": (write("parse", edit(eq, 'x2 = "u +* x1"')),
                           "equations.x2: 'u +* x1' does not parse"),
        "disturbance without a bound": (write("bound", edit(', bound = "W" }', ' }')),
                                        "disturbances.w = {'value': 'W*sin(3*x1)'}: allowed"),
        "nine states": (write("nine", edit('x1 = "pendulum angle, rad"\nx2 = "pendulum '
                                           'speed, rad/s"', nine)),
                        "[states] has 9 states; allowed 2 to 8"),
        "reference on another state": (write("output", edit('shape = "sine",', 'shape = '
                                                            '"sine", output = "x2",')),
                                       "experiments.swing.output = 'x2': allowed \"x1\""),
        "a parameter named as a gain": (write("gain", edit("\nW = {", "\nK1 = { value = 1.0, "
                                                           'unit = "1", range = [0.5, 2.0] }\n'
                                                           "W = {")),
                                        "parameters.K1: the name is taken in the generated C"),
    }


def run_main(capsys, *args: str | Path) -> subprocess.CompletedProcess:
    """The command line in this process (the same code path as the ``ehbfta`` script)."""
    from ehbfta.cli import main

    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, captured.out, captured.err)


@pytest.mark.parametrize("command", COMMANDS)
def test_every_command_refuses_every_bad_model(command: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    for case, (path, needle) in _bad_models(tmp_path).items():
        target = out / "tuned.toml" if command == "tune" else out
        build = () if command in ("derive", "codegen", "sweep") else ("--build", tmp_path / "b")
        result = run_main(capsys, command, "--model", path, "--out", target, *build,
                          *COMMANDS[command])
        one_line_error(result, needle)
        assert not out.exists() and not (tmp_path / "b").exists(), case
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out-")], case


@pytest.mark.parametrize("command", ["derive", "pipeline", "codegen", "audit"])
def test_an_existing_file_as_out_is_refused_and_kept(command: str, tmp_path: Path) -> None:
    notes = tmp_path / "f"
    notes.write_text("notes\n")
    build = () if command in ("derive", "codegen") else ("--build", tmp_path / "b")
    one_line_error(run_cli(command, "--out", notes, *build), "is a file")
    assert notes.read_text() == "notes\n"


def test_a_folder_of_other_files_is_not_replaced(tmp_path: Path) -> None:
    """A file of the user's at a name the run writes is refused before the work (files at
    other names are left alone: tests/test_outputs.py)."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("years of work\n")
    one_line_error(run_cli("pipeline", "--out", out, "--build", tmp_path / "b"),
                   f"{out / 'report.md'} was not written by ehbfta")
    assert (out / "report.md").read_text() == "years of work\n"
    assert not (tmp_path / "b").exists()


def test_an_immutable_folder_is_found_before_the_work(tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / MARKER).write_text("")
    assert subprocess.run(["chattr", "+i", str(out)], capture_output=True).returncode == 0, \
        "chattr +i failed: the test needs a file system with immutable folders (ext4)"
    try:
        one_line_error(run_cli("pipeline", "--out", out, "--build", tmp_path / "b"),
                       "cannot write there")
        assert not (tmp_path / "b").exists()  # refused before any work
    finally:
        subprocess.run(["chattr", "-i", str(out)], check=True)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out-")]


def test_a_second_run_into_the_same_folder_fails_at_once(tmp_path: Path) -> None:
    out = tmp_path / "out"
    with Lock(out):  # a run in progress
        line = one_line_error(run_cli("derive", "--out", out), "another ehbfta run")
    assert ".out.lock" in line and not out.exists()


def test_a_stale_staging_folder_of_a_dead_run_is_removed(tmp_path: Path) -> None:
    stale = tmp_path / ".out-new-abc123"
    stale.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (stale / ".pid").write_text(dead)
    foreign = tmp_path / ".out-new-notours"
    foreign.mkdir()  # no .pid: not ehbfta's, left alone
    assert run_cli("derive", "--out", tmp_path / "out", "--classic-budget", "0.1").returncode == 0
    assert not stale.exists() and foreign.exists()


def test_options_are_checked_before_the_work(tmp_path: Path) -> None:
    for value in ("nan", "inf", "0", "-1"):
        one_line_error(run_cli("validate", "--record-dt", value, "--out", tmp_path / "o",
                               "--build", tmp_path / "b"), "--record-dt")
    one_line_error(run_cli("tune", "--out", tmp_path, "--build", tmp_path / "b"),
                   "allowed a model file name ending in .toml")
    assert not (tmp_path / "b").exists() and not (tmp_path / "o").exists()


def test_an_internal_error_is_one_line_with_its_own_code(tmp_path: Path) -> None:
    code = ("import sys, ehbfta.cli as c\n"
            "def boom(_args):\n"
            "    \"\"\"Broken.\"\"\"\n"
            "    raise RuntimeError('deliberately broken')\n"
            "c.COMMANDS['derive'] = (boom, c.COMMANDS['derive'][1])\n"
            "sys.exit(c.main(['derive', '--out', sys.argv[1]]))\n")
    result = subprocess.run([sys.executable, "-c", code, str(tmp_path / "o")],
                            capture_output=True, text=True)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 3 and len(lines) == 1 and "internal error" in lines[0]
    assert "RuntimeError: deliberately broken" in lines[0]


FUZZ_CASES = 300


def test_fuzzed_model_files_load_or_give_one_clear_error() -> None:
    """A seeded fuzz: every mutant either loads or raises one ModelError line."""
    rng = random.Random(0)
    text = preset_path().read_text()
    outcomes = {"loaded": 0, "refused": 0}
    for _ in range(FUZZ_CASES):
        mutant = mutate(text, rng)
        try:
            parse_model(tomllib.loads(mutant))
            outcomes["loaded"] += 1
        except tomllib.TOMLDecodeError:
            outcomes["refused"] += 1
        except ModelError as exc:
            assert "\n" not in str(exc) and len(str(exc)) < 400
            outcomes["refused"] += 1
    assert outcomes["refused"] > FUZZ_CASES / 2 and outcomes["loaded"] > 0


def test_fuzzed_sweep_plans_load_or_give_one_clear_error(tmp_path: Path) -> None:
    """The same fuzz on the default sweep plan: every mutant loads or is refused in one
    line (a UserError; never another exception)."""
    from ehbfta.validate.montecarlo import default_plan, load_sweep

    rng = random.Random(3)
    text, model = default_plan().read_text(), load_model(preset_path("actuator"))
    outcomes = {"loaded": 0, "refused": 0}
    for k in range(FUZZ_CASES):
        path = tmp_path / f"plan{k}.toml"
        path.write_text(mutate(text, rng))
        try:
            load_sweep(path, model)
            outcomes["loaded"] += 1
        except UserError as exc:
            assert "\n" not in str(exc) and len(str(exc)) < 600, str(exc)
            outcomes["refused"] += 1
    assert outcomes["refused"] > FUZZ_CASES / 3 and outcomes["loaded"] > 0, outcomes


def test_fuzzed_model_files_through_the_command_line(tmp_path: Path) -> None:
    """Fewer cases than the parse-level fuzz: each loaded one generates the C (`make bench`
    runs 2,000)."""
    outcomes = fuzz_cli(60, seed=1, folder=tmp_path)
    assert outcomes["refused"] > 0 and outcomes["generated"] > 0


def test_the_binding_checks_every_array(paper_model, tmp_path: Path) -> None:
    from ehbfta.codegen.library import build
    from ehbfta.validate.runner import parameter_vectors

    spec = spec_of(paper_model)
    lib = build(spec, tmp_path)
    p_c, p_p = parameter_vectors(spec)
    with pytest.raises(UserError, match=r"plant_step: x has 1 values; allowed 4"):
        lib.plant_step(np.zeros(1), 0.0, p_p, 1e-5)
    s0 = np.zeros(13)
    with pytest.raises(UserError, match=r"simulate: yd_r has 5 values; allowed 10"):
        lib.simulate("star", s0, np.zeros(10), np.zeros(5), p_c, p_p, 1e-5)
    with pytest.raises(UserError, match=r"simulate: p_c has 3 values"):
        lib.simulate("star", s0, np.zeros(10), np.zeros(10), p_c[:3], p_p, 1e-5)


def test_a_failed_compile_leaves_the_last_good_build(paper_model, tmp_path: Path,
                                                      monkeypatch) -> None:
    from ehbfta.codegen.binding import BindingError, Library
    from ehbfta.codegen.build import CompilerError
    from ehbfta.codegen.library import build
    from ehbfta.derivation.model import load_model

    paper = spec_of(paper_model)
    lib = build(paper, tmp_path)
    assert lib.model_digest() == paper.model_digest
    before = {p.name: p.read_bytes() for p in (tmp_path / "generated").iterdir()}
    library = lib.path.read_bytes()
    other = spec_of(load_model(preset_path("actuator")))
    assert other.model_digest != paper.model_digest
    monkeypatch.setenv("CC", "false")  # a compiler that fails
    with pytest.raises(CompilerError, match="failed"):
        build(other, tmp_path)
    assert {p.name: p.read_bytes() for p in (tmp_path / "generated").iterdir()} == before
    assert lib.path.read_bytes() == library
    assert not list(tmp_path.glob(".generated.*"))
    # the library says which model it holds: a loader expecting another refuses it
    with pytest.raises(BindingError, match="stale or foreign build"):
        Library(lib.path, "double", digest=other.model_digest)


def test_an_up_to_date_build_is_loaded_not_compiled_again(paper_model, tmp_path: Path
                                                          ) -> None:
    from ehbfta.base.names import STAMP
    from ehbfta.codegen.library import build

    spec = spec_of(paper_model)
    first = build(spec, tmp_path).path.stat()
    again = build(spec, tmp_path).path.stat()
    assert (again.st_ino, again.st_mtime_ns) == (first.st_ino, first.st_mtime_ns)
    # a source that differs from what the model generates, or another compiler command,
    # is compiled again (the library is replaced: a new file)
    for edit in (tmp_path / "generated" / "ehb_simulate.c", tmp_path / STAMP):
        edit.write_text(edit.read_text() + " ")
        before = build(spec, tmp_path).path.stat().st_ino
        assert before != first.st_ino
        first = build(spec, tmp_path).path.stat()
        assert first.st_ino == before


def test_the_lock_excludes_and_leaves_nothing_behind(tmp_path: Path) -> None:
    import multiprocessing

    from .lock_counter import count_under_lock

    with Lock(tmp_path / "out"):
        assert (tmp_path / ".out.lock").exists()
    assert not (tmp_path / ".out.lock").exists()
    # four processes, read-modify-write under the lock: no update may be lost although
    # every release unlinks the file the others are waiting on
    ctx = multiprocessing.get_context("spawn")
    workers = [ctx.Process(target=count_under_lock, args=(str(tmp_path), 100))
               for _ in range(4)]
    for w in workers:
        w.start()
    for w in workers:
        w.join(60)
    assert [w.exitcode for w in workers] == [0] * 4
    assert (tmp_path / "count").read_text() == "400"
    assert not (tmp_path / ".build.lock").exists()
