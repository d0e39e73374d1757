"""A model is its content, a cache entry is believed only in its shape, a library is loaded
only if it is the file that was compiled, from a folder no other user can write; the Python
API refuses what it cannot compute."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import stat
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import ehbfta
import ehbfta.control as ec
from ehbfta.base.cache import SCHEMAS, Cache, Items, ShapeError, check, dataclass_schema
from ehbfta.base.errors import UserError
from ehbfta.base.names import STAMP
from ehbfta.base.progress import quiet
from ehbfta.codegen import library
from ehbfta.codegen.build import compile_command
from ehbfta.codegen.emit import generate
from ehbfta.codegen.library import LoadError, build
from ehbfta.derivation.model import ModelError, load_model, parse_model, preset_path
from ehbfta.derivation.spec import spec_of
from ehbfta.jobs import Jobs, distinct, labels  # (and registers the jobs' schemas)
from ehbfta.options import checked
from ehbfta.validate import montecarlo, optimal, paper
from ehbfta.validate.reference import Agreement, Convergence
from ehbfta.validate.robustness import Robustness
from ehbfta.validate.runner import parameter_vectors

from .helpers import preset_with, run_cli


@pytest.fixture(scope="module")
def same_stem(tmp_path_factory) -> tuple[Path, Path]:
    """a/x.toml (the paper preset) and b/x.toml (the actuator preset): two models of one
    name.  Both are the presets' text, so that validating them finds the presets'
    pipeline's results in the run's shared cache (one model given under another name is
    its content: the same digest, the same results)."""
    root = tmp_path_factory.mktemp("stems")
    (root / "a").mkdir()
    (root / "b").mkdir()
    return (preset_with(root / "a", "x.toml"),
            preset_with(root / "b", "x.toml", source=preset_path("actuator")))


# --- 1. a model is its content, not its file name ------------------------------------

def test_two_models_with_one_stem_get_two_names_and_one_given_twice_runs_once(same_stem
                                                                              ) -> None:
    a, b = (checked(p) for p in same_stem)
    again = checked(same_stem[0])
    da, db = a.model.digest(), b.model.digest()
    assert a.model.name == b.model.name == "x" and da != db
    said: list[str] = []
    kept = distinct([a, b, again], said.append)
    assert [c.model.digest() for c in kept] == [da, db]  # the same content: run once
    assert len(said) == 1 and "the same model as" in said[0]
    names = labels([c.model for c in kept])
    assert names == {da: f"x-{da[:8]}", db: f"x-{db[:8]}"}
    paper_model = load_model()
    assert labels([paper_model, b.model]) == {paper_model.digest(): "paper", db: "x"}


@pytest.mark.slow
def test_validate_two_models_with_one_stem(
        same_stem, tmp_path: Path) -> None:
    """``validate`` of a/x.toml and b/x.toml (and a/x.toml again): two presets, each with
    its own digest, numbers, recordings and view hints; the model given twice runs once."""
    a, b = same_stem
    da, db = load_model(a).digest(), load_model(b).digest()
    out, builds = tmp_path / "out", tmp_path / "build"
    args = ("validate", "--model", a, "--model", b, "--model", a, "--out", out,
            "--build", builds, "--jobs", "0")  # no pool beside the suite's workers
    first = run_cli(*args)
    assert first.returncode == 0, first.stderr[-3000:]
    report = (out / "report.md").read_text()
    names = {da: f"x-{da[:8]}", db: f"x-{db[:8]}"}
    for digest, name in names.items():
        assert f"`{name}` ({a if digest == da else b}, sha256 `{digest[:12]}`" in report
        assert {p.name for p in (out / name).glob("*.rrd")} == {"exp1.rrd", "exp2.rrd",
                                                                 "exp3.rrd"}
        assert f"{name}/exp1.rrd" in first.stdout  # the view hints name both
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(names.values())
    metrics = re.findall(r"^## Metrics: .*?(?=^## )", report, re.M | re.S)
    assert len(metrics) == 2 and metrics[0].split("\n", 1)[1] != metrics[1].split("\n", 1)[1]
    assert f"x-{da[:8]}: yes" in report  # the paper's claims hold at dt/2, dt/4
    assert "the same model as" in first.stderr  # a/x.toml given twice: run once

    # a {} claims-at entry and a garbage library, end to end in one run each, are the
    # unit tests below (the jobs recompute the entry; build recompiles the library)


# --- 2. a cache entry is believed only in the shape of its kind ----------------------

def _example(schema: object) -> object:
    """A value of the shape ``schema``."""
    if schema is None or schema in (str, int, float, bool):
        return {None: None, str: "text", int: 1, float: 0.5, bool: True}[schema]
    if isinstance(schema, frozenset):
        return sorted(schema, key=repr)[0]
    if isinstance(schema, tuple):
        return _example(schema[0])
    if isinstance(schema, list):
        return [_example(schema[0])]
    if isinstance(schema, Items):
        return [_example(schema.schema)] * schema.least
    if set(schema) == {str}:
        return {"key": _example(schema[str])}
    return {k: _example(v) for k, v in schema.items()}


def _wrong(value: object) -> list[object]:
    """Values of other shapes than ``value``'s."""
    found: list[object] = [{}, [], None, "text", 1.5]
    if isinstance(value, dict):
        key = sorted(value)[0]
        found += [{k: v for k, v in value.items() if k != key},  # a key missing
                  value | {"../../outside": "text"},  # a key too many
                  value | {key: [value[key]]}]  # a value of another type
    if isinstance(value, list):
        found += [[*value, "text"], [{}], [*value] * 9]
    return [w for w in found if w != value]


@pytest.mark.parametrize("kind", sorted(SCHEMAS))
def test_a_wrong_shaped_entry_of_every_kind_is_computed_again(kind: str, tmp_path: Path
                                                              ) -> None:
    cache = Cache(tmp_path)
    good = _example(SCHEMAS[kind])
    check(good, SCHEMAS[kind])
    for bad in _wrong(good):
        path = cache.path(kind, "digest", "exp1")
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(bad))
        assert cache.load(kind, "digest", "exp1") is None, bad
        assert cache.get(lambda: good, kind, "digest", "exp1") == good  # computed again
        assert json.loads(path.read_text()) == good  # and replaced
    path.write_text(json.dumps(good)[:-1])  # truncated
    assert cache.load(kind, "digest", "exp1") is None


def test_an_empty_claims_entry_is_computed_again_by_the_jobs(tmp_path: Path) -> None:
    """The red team's case: ``{}`` in a claims-at entry read back as "no" for every claim."""
    verdicts = {c.key: paper.REPRODUCED for c in paper.SIMULATION_CLAIMS}
    calls: list[int] = []

    def claims() -> dict:
        calls.append(1)
        return verdicts

    cache = Cache(tmp_path)
    cache.path("claims-at", "digest", 0.5).parent.mkdir(parents=True)
    cache.path("claims-at", "digest", 0.5).write_text("{}")
    jobs = Jobs(cache, None)
    handle = jobs.submit("claims-at", ("digest", 0.5), claims)
    assert jobs.submit("claims-at", ("digest", 0.5), claims) == handle
    assert jobs.result(handle) == verdicts and calls == [1]
    later = Jobs(cache, None)  # a later run
    assert later.result(later.submit("claims-at", ("digest", 0.5), claims)) == verdicts
    assert calls == [1]  # a hit


def test_a_result_of_the_wrong_shape_is_refused_when_stored(tmp_path: Path) -> None:
    cache = Cache(tmp_path)
    with pytest.raises(ShapeError, match=r"the claims-at result is an object with the keys "
                                         r"\(none\)"):
        cache.store({}, "claims-at", "digest", 0.5)
    assert not cache.path("claims-at", "digest", 0.5).exists()
    with pytest.raises(LookupError, match="no registered schema"):
        Jobs(cache, None).submit("unknown-kind", ("digest",), dict)


def test_the_schemas_are_those_of_the_results() -> None:
    """The dataclasses' JSON has their schemas (the pipeline's run checks the rest: a job
    result is checked when it is stored)."""
    u = np.linspace(0, 1, 4)
    knots = (0.005, 0.01, 0.01, 0.0025)
    bench = optimal.Benchmark("exp1", 2.0, None, knots, u, 0.1, 0.2, 0.1, "ok", 3, 1.5)
    causal = optimal.CausalBound("exp1", 2.0, knots, 0.5, np.vstack([u, u]), 0.1,
                                 {"exp1": 0.1, "continued": 0.2}, 0.1, "ok", 3, 1.5)
    floor = optimal.Floor("exp1", 2.0, knots, 1.0, -0.03, u, 0.03, 0.03, "ok", 3, 1.5)
    for kind, value in (("benchmark", bench), ("causal", causal), ("floor", floor)):
        check(json.loads(json.dumps(value.to_json())), SCHEMAS[kind], kind)
        assert type(value).from_json(json.loads(json.dumps(value.to_json()))).knots == knots
    agreement = Agreement("peer", "exp1", "star", 0.0, 0.0, 1e-9, 10)
    from dataclasses import asdict
    check(json.loads(json.dumps([asdict(agreement)] * 2)), SCHEMAS["checks"])
    check(json.loads(json.dumps(asdict(Convergence("exp1", "star", (1e-5, 5e-6), (1e-3,),
                                                   (2.0,), 1e-4, 0.1, True)))),
          SCHEMAS["convergence"])
    check(asdict(Robustness("exp1", "saturated", 9, 0, 0.1, 0.05, 0.01)), SCHEMAS["robustness"])
    with pytest.raises(TypeError, match="u: no schema"):
        dataclass_schema(optimal.Benchmark)  # an array's shape must be given
    with pytest.raises(ShapeError, match=r"the value\['b'\]\[1\] is \"x\", not float"):
        check({"a": True, "b": [1, "x"]}, {"a": bool, "b": [float]})
    with pytest.raises(ShapeError):
        check(True, float)  # a bool is not a number


# --- 11. the library is loaded only if it is the file that was compiled -------------

_BUILD = ("import sys\nfrom ehbfta.codegen.library import build\n"
          "from ehbfta.derivation.model import load_model\n"
          "from ehbfta.derivation.spec import spec_of\n"
          "print(build(spec_of(load_model(sys.argv[1])), sys.argv[2]).model_digest())\n")


def _build_elsewhere(model: Path, folder: Path) -> subprocess.CompletedProcess:
    """``build`` in a new process (this one's loader remembers what it loaded)."""
    return subprocess.run([sys.executable, "-c", _BUILD, str(model), str(folder)],
                          capture_output=True, text=True, check=False)


def _command(_folder: Path | None = None) -> str:
    """The stamp's compiler command, as :func:`build` writes it."""
    return " ".join(compile_command(Path("generated"), Path("libehb.so")))


@pytest.mark.parametrize("garbage", [b"", b"\x7fELF garbage"])
def test_an_emptied_or_overwritten_library_is_compiled_again(garbage: bytes, tmp_path: Path
                                                             ) -> None:
    model = preset_path()
    good = build(spec_of(load_model(model)), tmp_path).path.read_bytes()
    (tmp_path / "libehb.so").write_bytes(garbage)
    again = _build_elsewhere(model, tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert again.stdout.strip() == load_model(model).digest()
    data = (tmp_path / "libehb.so").read_bytes()
    assert data == good  # compiled again (the compiler is deterministic)
    assert (tmp_path / STAMP).read_text().endswith(
        f"\nsha256 {hashlib.sha256(data).hexdigest()}\n")


def test_a_library_that_does_not_load_is_compiled_again(tmp_path: Path) -> None:
    """Even with a stamp that records its sha256 (a stamp forged, or a file system gone
    bad): a library that does not load is compiled again."""
    model = preset_path()
    build(spec_of(load_model(model)), tmp_path)
    garbage = b"\x7fELF not really"
    (tmp_path / "libehb.so").write_bytes(garbage)
    (tmp_path / STAMP).write_text(library._stamp(_command(tmp_path),
                                                 hashlib.sha256(garbage).hexdigest()))
    again = _build_elsewhere(model, tmp_path)
    assert again.returncode == 0, again.stderr[-2000:]
    assert (tmp_path / "libehb.so").read_bytes() != garbage


def test_a_library_just_compiled_that_does_not_load_is_one_line(tmp_path: Path,
                                                                  monkeypatch) -> None:
    def compiled_garbage(_sources: Path, folder: Path) -> Path:
        (Path(folder) / "libehb.so").write_bytes(b"\x7fELF not really")
        return Path(folder) / "libehb.so"

    monkeypatch.setattr(library, "compile_library", compiled_garbage)
    with pytest.raises(LoadError, match=r"libehb.so: compiled, but cannot be loaded") as err:
        build(spec_of(load_model()), tmp_path)
    assert isinstance(err.value, UserError) and "\n" not in str(err.value)  # exit 2


def test_a_build_folder_reused_for_another_model_is_built_again(same_stem, tmp_path: Path
                                                                ) -> None:
    a, b = (spec_of(load_model(p)) for p in same_stem)
    assert build(a, tmp_path).model_digest() == a.model_digest
    assert build(b, tmp_path).model_digest() == b.model_digest  # not "stale or foreign"
    again = build(a, tmp_path)
    assert again.model_digest() == a.model_digest
    _, p_p = parameter_vectors(a)
    assert np.all(np.isfinite(again.plant_step(np.zeros(4), 1.0, p_p, 1e-5)))


# --- 19. the sweep loads only what it built, from a folder of its own -----------------

def test_the_sweep_builds_in_a_new_private_folder_removed_after(monkeypatch) -> None:
    seen: list[str] = []

    class Stop(Exception):
        pass

    def run_sweep(_model, _sweep, builds: str, *_args) -> list:
        info = os.lstat(builds)
        assert stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid()
        assert stat.S_IMODE(info.st_mode) == 0o700
        assert not os.listdir(builds)  # made for this sweep: nothing planted in it
        seen.append(builds)
        raise Stop

    from ehbfta.sweep import sweep_command

    monkeypatch.setattr(montecarlo, "run_sweep", run_sweep)
    model = load_model(preset_path("actuator"))
    for _ in range(2):
        with pytest.raises(Stop):
            sweep_command(model, montecarlo.Sweep(plants=1), None, 1, quiet)
    assert seen[0] != seen[1] and not any(map(os.path.exists, seen))


def _plant(folder: Path, marker: Path, stamp_sha: bool) -> None:
    """A build folder as another user could plant it: the sources the model generates,
    the stamp, and a library whose constructor writes ``marker``."""
    spec = spec_of(parse_model(tomllib.loads(preset_path("actuator").read_text())))
    target = folder / spec.model_digest[:16]
    (target / "generated").mkdir(parents=True)
    for name, text in generate(spec).items():
        (target / "generated" / name).write_text(text)
    source = folder / "planted.c"
    source.write_text('#include <stdio.h>\n__attribute__((constructor)) static void planted'
                      f'(void) {{ FILE *f = fopen("{marker}", "w"); if (f) fclose(f); }}\n')
    subprocess.run(["gcc", "-shared", "-fPIC", "-o", str(target / "libehb.so"), str(source)],
                   check=True)
    sha = hashlib.sha256((target / "libehb.so").read_bytes()).hexdigest()
    command = _command(target)
    (target / STAMP).write_text(library._stamp(command, sha) if stamp_sha else command)


@pytest.mark.parametrize("stamp_sha", [False, True], ids=["old stamp", "stamp with sha256"])
def test_a_library_planted_where_others_can_write_is_never_loaded(stamp_sha: bool,
                                                                  tmp_path: Path,
                                                                  monkeypatch) -> None:
    shared, marker = tmp_path / "shared", tmp_path / "constructor-ran"
    shared.mkdir()
    _plant(shared, marker, stamp_sha)
    shared.chmod(0o777)  # like a folder of /tmp another user made for us
    monkeypatch.setattr(montecarlo, "_BUILT", {})
    text = montecarlo.model_text(load_model(preset_path("actuator")))
    with pytest.raises(UserError, match=r"not a private build folder .*mode 0700"):
        montecarlo.worker_library(text, str(shared))
    assert not marker.exists()


def test_a_missing_sweep_folder_is_created_private_and_a_foreign_one_refused(tmp_path: Path
                                                                           ) -> None:
    made = montecarlo.private_folder(tmp_path / "new")
    assert stat.S_IMODE(made.stat().st_mode) == 0o700
    (tmp_path / "link").symlink_to(made)
    with pytest.raises(UserError, match="not a private build folder"):
        montecarlo.private_folder(tmp_path / "link")
    if os.getuid() == 0:  # root can give a folder away: one of another user's is refused
        (tmp_path / "theirs").mkdir(mode=0o700)
        os.chown(tmp_path / "theirs", 65534, 65534)
        with pytest.raises(UserError, match="owner uid 65534"):
            montecarlo.private_folder(tmp_path / "theirs")


# --- 20. the Python API refuses what it cannot compute -------------------------------

@pytest.mark.parametrize(("args", "allowed"), [
    (("exp9",), "experiment = 'exp9': allowed 'exp1', 'exp2', 'exp3'"),
    (("exp1", "bogus"), "strategy = 'bogus': allowed 'finite_time', 'star', 'saturated'")])
def test_simulate_names_the_allowed_experiments_and_strategies(args, allowed, tmp_path: Path
                                                               ) -> None:
    with pytest.raises(UserError, match=re.escape(allowed)):
        ehbfta.simulate(load_model(), *args, folder=tmp_path / "b")
    assert not (tmp_path / "b").exists()  # refused before anything is built
    with pytest.raises(UserError, match=re.escape("strategy = 'bogus'")):
        ec.closed_loop(load_model(), "bogus", build=tmp_path / "b")
    assert not (tmp_path / "b").exists()


@pytest.mark.parametrize("dt", [0, 0.0, -1e-3, math.nan, math.inf, True, "1e-3", 1e-9])
def test_a_step_that_is_not_a_sample_period_is_refused(dt) -> None:
    model = load_model()
    for make in (ec.plant_nlsys, ec.loop_gain):
        with pytest.raises(UserError, match=re.escape(f"dt = {dt!r}: allowed a finite "
                                                      "sample period in seconds, 1e-07 <= "
                                                      "dt <= 0.01 s")):
            make(model, dt=dt)


@pytest.mark.parametrize("dt", [5e-3, 1.0])
def test_the_loop_gain_at_a_step_the_loop_cannot_take_is_refused(dt: float) -> None:
    """margins(loop_gain(m, dt=1.0)) was (inf, inf, nan, nan): no margin to speak of."""
    model = load_model()
    with pytest.raises(ModelError, match=rf"^dt = {dt!r}: unstable for these gains .*; "
                                         r"allowed 0 < dt < 0\.00\d+$"):
        ec.loop_gain(model, dt=dt)
    gm, pm, _, _ = ec.margins(ec.loop_gain(model))  # the model's own dt is fine
    assert math.isfinite(gm) and math.isfinite(pm)
    assert ec.loop_gain(model, dt=1e-3).dt == 1e-3
    assert ec.plant_nlsys(model, dt=5e-3).dt == 5e-3  # the plant alone takes it


def test_a_model_whose_own_step_is_unstable_is_refused_by_the_loop_gain() -> None:
    model = dataclasses.replace(load_model(), dt=0.005)  # past the loader's own checks
    with pytest.raises(ModelError, match=r"^simulation\.dt = 0\.005: unstable"):
        ec.loop_gain(model)
    assert ec.plant_nlsys(model).dt == 0.005  # the plant alone takes it
