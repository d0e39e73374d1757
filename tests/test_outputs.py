"""Every command writes only what it owns (ehbfta.base.files): the record in
``.ehbfta-output``, files never replaced or deleted unless ehbfta's own and unchanged,
whole runs that replace only their own files, folders that may be links, the working
directory or its ancestors, and nothing left behind by an interrupt.

Each test here failed on the code before the record (the red team's cases, numbered as
in their report); most call ``ehbfta.base.files`` or the command line in this process, and
one runs ``validate`` end to end (marked slow)."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from ehbfta.base.files import (
    MARKER,
    RESERVED,
    STAGING,
    StagedFolder,
    check_folder,
    write_files,
)
from ehbfta.derivation.model import preset_path

from .helpers import run_cli

ROOT = Path(__file__).resolve().parents[1]


def run_main(capsys, *args: str | Path) -> subprocess.CompletedProcess:
    """The command line in this process (the same code path as the ``ehbfta`` script)."""
    from ehbfta.cli import main

    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, captured.out, captured.err)


def one_line_error(result: subprocess.CompletedProcess, *needles: str) -> str:
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("ehbfta: error:"), result.stderr[-2000:]
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def record(folder: Path) -> dict[str, dict]:
    return json.loads((folder / MARKER).read_text())["files"]


def leftovers(*folders: Path) -> list[Path]:
    """Staging folders (inside a folder, or beside it as before) and locks left behind."""
    return [p for f in folders if f.is_dir() for p in f.iterdir()
            if p.name.startswith((".ehbfta-new-", ".out-", ".-new-")) or p.name.endswith(".lock")]


def staged(out: Path, command: str = "validate") -> StagedFolder:
    """The staging of pipeline.pipeline (``command``: pipeline or validate)."""
    try:
        return StagedFolder(out, replace=True, command=command,
                            supersedes=("pipeline", "validate"))
    except TypeError:  # the code before records (to see these tests fail on it)
        return StagedFolder(out, replace=True)


def whole_run(out: Path, files: dict[str, str], command: str = "validate") -> None:
    """What pipeline.pipeline does with its outputs (the same call, without the work)."""
    with staged(out, command) as staging:
        for name, text in files.items():
            (staging / name).parent.mkdir(parents=True, exist_ok=True)
            (staging / name).write_text(text)


def write(out: Path, files: dict[str, str], command: str) -> None:
    """``write_files`` as ``command`` writes its files."""
    try:
        write_files(out, files, command=command)
    except TypeError:  # the code before records
        write_files(out, files)


# --- 3: a whole run replaces only its own files --------------------------------------


def test_a_whole_run_replaces_only_its_own_files(tmp_path: Path) -> None:
    """Before: out/ was swapped whole (firmware/, sweep/, tuned.toml, NOTES.md gone)."""
    out = tmp_path / "out"
    whole_run(out, {"report.md": "run 1\n", "paper/exp1.rrd": "rrd 1\n"})
    write(out / "firmware", {"firmware.md": "hours\n"}, "firmware")
    write(out / "sweep", {"sweep.md": "hours\n"}, "sweep")
    write(out, {"tuned.toml": "gains\n", "tuned_report.md": "how\n"}, "tune")
    (out / "NOTES.md").write_text("mine\n")
    (out / "paper" / "mine.txt").write_text("mine too\n")
    whole_run(out, {"report.md": "run 2\n", "other/exp1.rrd": "rrd 2\n"})
    assert (out / "report.md").read_text() == "run 2\n"
    assert (out / "other" / "exp1.rrd").read_text() == "rrd 2\n"
    # its own earlier file that this run did not write is gone; nothing else is
    assert not (out / "paper" / "exp1.rrd").exists()
    assert (out / "paper" / "mine.txt").read_text() == "mine too\n"
    for path, text in (("firmware/firmware.md", "hours\n"), ("sweep/sweep.md", "hours\n"),
                       ("tuned.toml", "gains\n"), ("tuned_report.md", "how\n"),
                       ("NOTES.md", "mine\n")):
        assert (out / path).read_text() == text, path
    files = record(out)
    assert files["report.md"]["command"] == "validate" and "paper/exp1.rrd" not in files
    assert files["tuned.toml"]["command"] == "tune" and "NOTES.md" not in files
    assert not leftovers(out, tmp_path)


def test_a_command_finishing_during_a_whole_run_keeps_its_results(tmp_path: Path) -> None:
    """Before: a firmware run ending while a pipeline ran both reported success, and the
    pipeline's swap deleted the firmware report; a tune ending then failed at its write
    (the lock), its hours of work lost.  Now the one writes its own folder, the other
    waits for the lock and writes its files beside the run's."""
    out = tmp_path / "out"
    done: list[object] = []

    def tune_finishes() -> None:
        try:
            write(out, {"tuned.toml": "gains\n"}, "tune")
            done.append("written")
        except BaseException as exc:  # reported by the assertion below
            done.append(exc)

    with staged(out, "pipeline") as staging:
        (staging / "report.md").write_text("report\n")
        write(out / "firmware", {"firmware.md": "matches\n"}, "firmware")
        tuner = threading.Thread(target=tune_finishes)
        tuner.start()
        tuner.join(0.5)
        assert tuner.is_alive() and not done  # waiting for the run's lock
    tuner.join(30)
    assert done == ["written"], done
    assert (out / "report.md").read_text() == "report\n"
    assert (out / "firmware" / "firmware.md").read_text() == "matches\n"
    assert (out / "tuned.toml").read_text() == "gains\n"


def test_an_edited_ehbfta_file_is_never_replaced(tmp_path: Path) -> None:
    out = tmp_path / "out"
    whole_run(out, {"report.md": "run 1\n", "paper/exp1.rrd": "rrd\n"})
    (out / "report.md").write_text("run 1, with my notes\n")
    (out / "paper" / "exp1.rrd").write_text("my edit\n")
    from ehbfta.base.files import OutputError

    with pytest.raises(OutputError, match=r"report.md was edited since ehbfta wrote it"):
        whole_run(out, {"report.md": "run 2\n"})
    assert (out / "report.md").read_text() == "run 1, with my notes\n"
    (out / "report.md").unlink()
    whole_run(out, {"report.md": "run 2\n"})  # the edited exp1.rrd: kept, not removed
    assert (out / "paper" / "exp1.rrd").read_text() == "my edit\n"
    assert not leftovers(out, tmp_path)


def test_a_folder_from_before_records_is_taken_over(tmp_path: Path) -> None:
    """A whole-run folder of an earlier version (its marker a line of text, not a record)
    was one run's output: its files count as ehbfta's, a user's later NOTES.md is kept."""
    out = tmp_path / "out"
    (out / "paper").mkdir(parents=True)
    (out / MARKER).write_text("written by ehbfta; safe to replace\n")
    for name in ("report.md", "derivation.md", "paper/exp1.rrd"):
        (out / name).write_text("old\n")
    (out / "NOTES.md").write_text("mine\n")
    whole_run(out, {"report.md": "new\n", "paper/exp1.rrd": "new\n"})
    assert (out / "report.md").read_text() == "new\n" and (out / "NOTES.md").exists()
    assert (out / "derivation.md").read_text() == "old\n"  # not this run's to remove
    write(out, {"derivation.md": "derived\n"}, "derive")  # an earlier file, ehbfta's
    assert (out / "derivation.md").read_text() == "derived\n"


def test_limits_results_rewrites_the_checked_in_results(tmp_path: Path) -> None:
    """`limits --results` rewrites the package's checked-in results, which no record lists:
    they are adopted as its own first (before the sweep), and only they."""
    from ehbfta.base.files import OutputError, adopt

    results = tmp_path / "results"
    results.mkdir()
    for name in ("limits.json", "limits.md", "sweep.md"):
        (results / name).write_text("checked in\n")
    adopt(results, ("limits.json", "limits.md"), "limits")
    write_files(results, {"limits.json": "{}\n", "limits.md": "new\n"}, command="limits")
    assert (results / "limits.md").read_text() == "new\n"
    with pytest.raises(OutputError, match=r"sweep\.md was not written by ehbfta"):
        write_files(results, {"sweep.md": "new\n"}, command="sweep")


# --- 4: a user's files at the names a command writes ---------------------------------


def test_codegen_refuses_a_users_makefile_and_readme(tmp_path: Path, capsys) -> None:
    """Before: replaced, exit 0 (through a symbolic link too)."""
    for name in ("Makefile", "README.md"):
        u = tmp_path / f"u-{name}"
        u.mkdir()
        (u / name).write_text("my own\n")
        link = tmp_path / f"link-{name}"
        link.symlink_to(u)
        for out in (u, link):
            one_line_error(run_main(capsys, "codegen", "--out", out),
                           f"{out / name} was not written by ehbfta")
        assert (u / name).read_text() == "my own\n"
        assert sorted(p.name for p in u.iterdir()) == [name]  # nothing else written


def test_derive_refuses_a_users_derivation_md(tmp_path: Path, capsys) -> None:
    u2 = tmp_path / "u2"
    u2.mkdir()
    (u2 / "derivation.md").write_text("my derivation\n")
    link = tmp_path / "link"
    link.symlink_to(u2)
    for out in (u2, link):
        one_line_error(run_main(capsys, "derive", "--out", out),
                       f"{out / 'derivation.md'} was not written by ehbfta")
    assert (u2 / "derivation.md").read_text() == "my derivation\n"
    assert sorted(p.name for p in u2.iterdir()) == ["derivation.md"]


def test_codegen_replaces_its_own_files_and_the_checked_in_ones(tmp_path: Path,
                                                                capsys) -> None:
    """Its own files (recorded, or with its banner: generated/ has no record) are
    replaced; the check lists every name codegen writes (WRITES is a subset of them)."""
    from ehbfta.cli import WRITES
    from ehbfta.codegen.emit import generate
    from ehbfta.options import checked

    names = set(generate(checked(None).spec))
    assert set(WRITES["codegen"]) <= names
    out = tmp_path / "generated"
    out.mkdir()
    for name in names & {p.name for p in (ROOT / "generated").iterdir()}:
        (out / name).write_text((ROOT / "generated" / name).read_text() + "\n/* older */\n")
    (out / "glue.c").write_text("my own\n")
    assert run_main(capsys, "codegen", "--out", out).returncode == 0
    assert set(record(out)) == names and (out / "glue.c").read_text() == "my own\n"


# --- 5: tune's model file, and its budget ----------------------------------------------


def test_tune_refuses_a_hand_written_model_file_and_report(tmp_path: Path, capsys) -> None:
    """Before: both overwritten after the search."""
    mine = tmp_path / "mine.toml"
    for present in ("mine.toml", "mine_report.md"):
        for p in (mine, tmp_path / "mine_report.md"):
            p.unlink(missing_ok=True)
        (tmp_path / present).write_text("hand-written\n")
        one_line_error(run_main(capsys, "tune", "--objective", "claims", "--out", mine,
                                "--build", tmp_path / "b", "--evaluations", "1"),
                       f"{tmp_path / present} was not written by ehbfta")
        assert (tmp_path / present).read_text() == "hand-written\n"
    assert not (tmp_path / "b").exists()  # refused before the work


def _count(_model, _builds, setup, values):  # the search's evaluation, counted
    from ehbfta.validate.tuning.objectives import Score

    with open(os.environ["EHBFTA_TEST_EVALUATIONS"], "a") as f:
        f.write(".")
    return Score(value=float(sum(v * v for v in values.values() if abs(v) < 1e300)),
                 reproduced=0,
                 peak_u=0.0, detail={})


def test_evaluations_is_the_most_the_search_runs(tmp_path: Path, monkeypatch) -> None:
    """Before: --evaluations 1 ran 12 (the start, then a whole first generation)."""
    from dask.distributed import Client

    from ehbfta.base.progress import quiet
    from ehbfta.options import checked
    from ehbfta.validate.tuning import search

    found = checked(None)
    monkeypatch.setattr(search, "_evaluate", _count)
    with Client(processes=False, n_workers=1, threads_per_worker=1,
                dashboard_address=":0") as client:  # in this process: the patch holds
        for n in (1, 2, 12, 30):
            counted = tmp_path / f"count-{n}"
            monkeypatch.setenv("EHBFTA_TEST_EVALUATIONS", str(counted))
            result = search.search(found.spec, found.model, tuple(found.model.gain_values()),
                                   search.Setup(objective="claims", evaluations=n), quiet,
                                   client=client)
            assert len(counted.read_text()) == result.evaluations == n


# --- 7: a symbolic link, and the folders' mode -------------------------------------------


def test_a_symlinked_out_stays_a_link(tmp_path: Path) -> None:
    """Before: the link was replaced by a real folder (and its target left as it was)."""
    real = tmp_path / "real"
    real.mkdir()
    (real / "NOTES.md").write_text("mine\n")
    link = tmp_path / "out"
    link.symlink_to(real)
    whole_run(link, {"report.md": "run\n", "paper/exp1.rrd": "rrd\n"})
    write(link, {"derivation.md": "derived\n"}, "derive")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert sorted(p.name for p in real.iterdir()) == [MARKER, "NOTES.md", "derivation.md",
                                                      "paper", "report.md"]
    assert not leftovers(real, tmp_path)


def test_new_output_folders_get_the_umasks_mode(tmp_path: Path) -> None:
    """Before: 0700 (the staging folder from mkdtemp became the output)."""
    before = os.umask(0o022)
    try:
        whole_run(tmp_path / "out", {"report.md": "run\n", "paper/exp1.rrd": "rrd\n"})
        write_files(tmp_path / "new" / "deep", {"a.md": "a\n"})
    finally:
        os.umask(before)
    for folder in ("out", "out/paper", "new", "new/deep"):
        assert stat.S_IMODE((tmp_path / folder).stat().st_mode) == 0o755, folder
    assert stat.S_IMODE((tmp_path / "out" / "report.md").stat().st_mode) == 0o644


# --- 12: the working directory, or one of its ancestors, as --out ------------------------


def test_out_may_be_the_working_directory(tmp_path: Path, monkeypatch) -> None:
    """Before: the whole run completed, then `Device or resource busy: '.'`, results lost,
    `.-new-*` left."""
    here = tmp_path / "here"
    here.mkdir()
    monkeypatch.chdir(here)
    whole_run(Path("."), {"report.md": "run 1\n", "paper/exp1.rrd": "rrd\n"})
    assert (here / "report.md").read_text() == "run 1\n" and (here / "paper/exp1.rrd").exists()
    (here / "NOTES.md").write_text("mine\n")
    whole_run(Path("."), {"report.md": "run 2\n"})
    assert (here / "report.md").read_text() == "run 2\n"
    assert (here / "NOTES.md").read_text() == "mine\n"
    assert not leftovers(here, tmp_path)


def test_out_may_be_an_ancestor_of_the_working_directory(tmp_path: Path,
                                                        monkeypatch) -> None:
    """Before: the folder was moved away and replaced: the working directory (and what
    was in it) deleted."""
    out = tmp_path / "out"
    whole_run(out, {"report.md": "run 1\n"})
    (out / "sub").mkdir()
    (out / "sub" / "work.txt").write_text("mine\n")
    monkeypatch.chdir(out / "sub")
    whole_run(Path(".."), {"report.md": "run 2\n"})
    assert Path.cwd() == out / "sub" and Path("work.txt").read_text() == "mine\n"
    assert (out / "report.md").read_text() == "run 2\n"
    assert not leftovers(out, tmp_path)


# --- 13: one line, exit 2 (was exit 3) ------------------------------------------------------


def test_a_dangling_symlink_out_is_refused(tmp_path: Path, capsys) -> None:
    link = tmp_path / "out"
    link.symlink_to(tmp_path / "nowhere")
    one_line_error(run_main(capsys, "codegen", "--out", link),
                   "is a symbolic link to", "which does not exist")
    assert link.is_symlink() and not (tmp_path / "nowhere").exists()


@pytest.mark.parametrize("command", ["audit", "firmware"])
def test_a_file_as_build_folder_is_refused(command: str, tmp_path: Path, capsys) -> None:
    build = tmp_path / "notes"
    build.write_text("notes\n")
    one_line_error(run_main(capsys, command, "--build", build, "--out", tmp_path / "o"),
                   f"--build {build}: is a file")
    assert build.read_text() == "notes\n" and not (tmp_path / "o").exists()


@pytest.mark.parametrize("stem", [".ehbfta-output", "report.md"])
def test_a_model_named_as_the_runs_own_file_is_refused(stem: str, tmp_path: Path,
                                                       capsys) -> None:
    """Before: the run went on, then exit 3 (a folder .ehbfta-output or report.md where
    the run writes that file)."""
    model = tmp_path / f"{stem}.toml"
    model.write_text(preset_path().read_text())
    one_line_error(run_main(capsys, "validate", "--jobs", "0", "--model", model,
                            "--out", tmp_path / "o", "--build", tmp_path / "b"),
                   f"--model {model}", "a model file of another name")
    assert not (tmp_path / "o").exists() and not (tmp_path / "b").exists()


def test_a_model_named_report_has_its_own_folder(tmp_path: Path) -> None:
    """`report.toml` is a preset folder `report/` beside report.md: allowed (the slow
    test below runs it)."""
    from ehbfta.cli import run_writes
    from ehbfta.options import checked

    model = tmp_path / "report.toml"
    model.write_text(preset_path().read_text())
    writes = run_writes([checked(model)], audit=True)
    assert "report.md" in writes and "report/exp1.rrd" in writes


def test_an_unbalanced_quote_in_cc_is_one_line(tmp_path: Path, capsys, monkeypatch) -> None:
    monkeypatch.setenv("CC", 'gcc "')
    one_line_error(run_main(capsys, "audit", "--build", tmp_path / "b", "--out", tmp_path / "o"),
                   "CC = 'gcc \"': not a command line")
    assert not (tmp_path / "b").exists() and not (tmp_path / "o").exists()


# --- 17: derive, then validate, into a fresh folder -------------------------------------------


def test_validate_accepts_a_folder_derive_wrote(tmp_path: Path, capsys) -> None:
    """Before: refused, "holds files ehbfta did not write" (ehbfta wrote them)."""
    from ehbfta.cli import _options, parser

    out = tmp_path / "fresh"
    assert run_main(capsys, "derive", "--classic-budget", "0.1", "--out", out).returncode == 0
    args = parser().parse_args(["validate", "--model", str(preset_path()), "--out", str(out),
                                "--build", str(tmp_path / "b")])
    options, _ = _options(args, audit=False)  # every check validate makes before its work
    assert options.out == out and set(record(out)) == {"derivation.md", "derivation.json"}


# --- interrupts and kills --------------------------------------------------------------------


def test_sigterm_leaves_no_staging_folder(tmp_path: Path) -> None:
    """Before: SIGTERM printed nothing and left `.out-new-*`.  Now it takes Ctrl-C's path
    (one line, exit 130: the command line's handler) and what the run staged is removed, so
    is the new, empty out/.  (With that handler alone, the staging was still left when the
    signal came between its making and the run's block: StagedFolder.__enter__ was not
    guarded; it is now.)"""
    out = tmp_path / "out"
    run = subprocess.Popen([sys.executable, "-m", "ehbfta", "validate", "--jobs", "0",
                            "--model", str(preset_path()), "--out", str(out),
                            "--build", str(tmp_path / "b")],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not [*out.glob(".ehbfta-new-*"), *tmp_path.glob(".out-new-*")]:
        assert run.poll() is None and time.monotonic() < deadline, run.communicate()
        time.sleep(0.02)
    run.send_signal(signal.SIGTERM)
    _, err = run.communicate(timeout=60)
    assert run.returncode == 130, err[-2000:]
    assert err.strip().splitlines()[-1] == "ehbfta: interrupted; nothing was written"
    assert "Traceback" not in err
    assert not out.exists() and not leftovers(tmp_path)


@pytest.mark.parametrize("made", ["out", "the staging folder"])
def test_an_interrupt_right_after_a_folder_is_made_leaves_nothing(made: str, tmp_path: Path,
                                                                 monkeypatch) -> None:
    """The signal of the test above can land just after a folder is made and before the
    code that removes it on the way out knows of it (seen once in a loaded suite: out/ was
    left, the staging folder in it).  Interrupted as soon as out/, or the staging folder in
    it, exists, a staged run leaves neither."""
    real = os.mkdir

    def mkdir(path, *args, **kwargs) -> None:
        real(path, *args, **kwargs)
        name = Path(path).name
        if (name == "out") if made == "out" else name.startswith(STAGING):
            raise KeyboardInterrupt

    monkeypatch.setattr(os, "mkdir", mkdir)
    with pytest.raises(KeyboardInterrupt), StagedFolder(tmp_path / "out"):
        pass
    assert not (tmp_path / "out").exists() and not leftovers(tmp_path)


def test_an_interrupt_right_after_the_write_probe_is_made_leaves_nothing(
        tmp_path: Path, monkeypatch) -> None:
    """The same for the file that tries whether a folder can be written: interrupted as
    soon as it exists, it is deleted (tempfile.mkstemp, as it was made, left it)."""
    real = os.open

    def open_(path, *args, **kwargs) -> int:
        fd = real(path, *args, **kwargs)
        if Path(path).name.startswith(f"{RESERVED}probe-"):
            os.close(fd)
            raise KeyboardInterrupt
        return fd

    monkeypatch.setattr(os, "open", open_)
    with pytest.raises(KeyboardInterrupt):
        check_folder(tmp_path / "new")
    assert list(tmp_path.iterdir()) == []


def test_an_interrupt_while_files_move_leaves_every_file_whole(tmp_path: Path,
                                                              monkeypatch) -> None:
    """Ctrl-C or SIGTERM (the command line's one interrupted path) as a run's files move
    into place: held back until the last one is in place, then delivered, the staging
    folder removed.  Before: out/ was half swapped (moved aside into `.out-old-*`, the new
    one not yet in place: the earlier results hidden, the new ones lost)."""
    out = tmp_path / "out"
    whole_run(out, {"report.md": "run 1\n", "paper/exp1.rrd": "rrd 1\n"})
    moves: list[object] = []
    real = os.replace

    def replace(src, dst):
        moves.append(dst)
        if len(moves) == 1:
            signal.raise_signal(signal.SIGINT)  # as the first file moves
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(KeyboardInterrupt):
        whole_run(out, {"report.md": "run 2\n", "paper/exp1.rrd": "rrd 2\n"})
    monkeypatch.undo()
    assert (out / "report.md").read_text() == "run 2\n"
    assert (out / "paper" / "exp1.rrd").read_text() == "rrd 2\n"
    assert not leftovers(out, tmp_path)
    whole_run(out, {"report.md": "run 3\n"})  # the record says what is ehbfta's
    assert (out / "report.md").read_text() == "run 3\n" and not (out / "paper").exists()


def test_a_killed_builds_staging_is_removed(tmp_path: Path, paper_model, monkeypatch) -> None:
    """Before: SIGKILL during a compile left `.generated.<pid>` (and `.libehb.so.<pid>`,
    `.objects.<pid>`) for good.  The next build of the folder removes them (whatever its
    compile does); a failed compile leaves no objects of its own."""
    from ehbfta.codegen.build import CompilerError
    from ehbfta.codegen.library import build
    from ehbfta.derivation.spec import spec_of

    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    (tmp_path / f".generated.{dead}").mkdir()
    (tmp_path / f".generated.{dead}" / "ehb_api.c").write_text("half\n")
    (tmp_path / f".libehb.so.{dead}").write_text("half\n")
    (tmp_path / f".objects.{dead}").mkdir()
    (tmp_path / f".objects.{dead}" / "ehb_api.o").write_text("half\n")
    (tmp_path / ".generated.notapid").mkdir()  # not of this form: left alone
    monkeypatch.setenv("CC", "false")  # a compiler that fails at once: no need to compile
    with pytest.raises(CompilerError):
        build(spec_of(paper_model), tmp_path)
    assert not (tmp_path / f".generated.{dead}").exists()
    assert not (tmp_path / f".libehb.so.{dead}").exists()
    assert not list(tmp_path.glob(".objects.*"))
    assert (tmp_path / ".generated.notapid").exists()


# --- the whole of it, once --------------------------------------------------------------------


def test_a_bad_provenance_value_names_its_key(tmp_path: Path) -> None:
    """Not the whole [provenance] table: the key whose value is wrong."""
    from .helpers import preset_with

    bad = preset_with(tmp_path, "bad.toml", provenance__seed="true")
    result = run_cli("codegen", "--model", bad, "--out", tmp_path / "o")
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2 and len(lines) == 1
    assert "provenance.seed = True: allowed a string or a number" in lines[0]
    assert "command" not in lines[0]  # the other keys are not shown


def test_a_failing_compiler_names_the_build_folder(tmp_path: Path) -> None:
    """CC=false: the message names the build folder the user chose, not a staging folder
    that is gone by the time it is read."""
    result = run_cli("validate", "--out", tmp_path / "o", "--build", tmp_path / "b",
                     env={"CC": "false"})
    line = result.stderr.strip().splitlines()[-1]
    assert result.returncode == 2 and str(tmp_path / "b") in line, result.stderr[-1000:]
    assert ".generated." not in line
