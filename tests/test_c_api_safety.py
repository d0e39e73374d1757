"""The typed C API's safety contract (red-team finding 18): ``ehb_prepare`` refuses every
parameter outside the range the model loader admits (one table, the model's ranges,
derivation/model.py Model.ranges), init and update refuse a NULL pointer, an unprepared q,
dt <= 0 and non-finite numbers with u = 0, and sat's EHB_OK means |u| <= u_max.

A C fuzz (bench/fuzz_api.c) drives the generated sources in generated/ in both precisions;
each check is shown to matter by a mutant of the generated source without it, which the
fuzz must catch.  ``make bench`` runs the same fuzz at many more iterations
(bench/bench.py api_fuzz, through the functions here).
"""

from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
import types
from pathlib import Path

import pytest
import sympy as sp

from ehbfta.base.names import DOUBLE, FLOAT32
from ehbfta.codegen.api import param_ranges, range_checks
from ehbfta.codegen.build import compiler
from ehbfta.codegen.emit import CFLAGS, FAST_FLAGS
from ehbfta.derivation.model import ModelError, load_model, parse_model

from .helpers import TABLES

ROOT = Path(__file__).resolve().parent.parent
GENERATED = ROOT / "generated"
FUZZ_SOURCE = ROOT / "bench" / "fuzz_api.c"
CONTROLLER = ("ehb_controller.c", "ehb_controller_f32.c")
API = ("ehb_api.c", "ehb_api_f32.c")
ITERATIONS = 20000  # per precision: about 0.1 s for both


# --- the harness (also used by bench/bench.py) ----------------------------------------

RANGES = load_model().ranges()
"""The paper preset's admissible ranges, by name (Model.ranges)."""


def ranges_header(names: list[str]) -> str:
    """fuzz_ranges.h: the admissible range of every p_c field from the paper preset's
    ranges (generated/ is its code; the
    fuzz's own copy of the table, independent of the generated checks), and the packing
    of a vector into the struct by field name."""
    rows = [f'  {{"{n}", {r.lo!r}, {r.hi!r}, {int(r.lo_closed)}, {int(r.hi_closed)}, '
            f'{int(r.unlimited)}}},' for n, r in ((n, RANGES[n]) for n in names)]
    index = [f"typedef char fuzz_index_{i}[EHB_PC_{re.sub(r'[^A-Za-z0-9]', '_', n).upper()} "
             f"== {i} ? 1 : -1];" for i, n in enumerate(names)]
    pack = " ".join(f"(p).{n} = (v)[{i}];" for i, n in enumerate(names))
    return "\n".join([
        "/* written by tests/test_c_api_safety.py from the paper preset's ranges */",
        "struct fuzz_range {", "  const char* name;", "  double lo, hi;",
        "  int lo_closed, hi_closed, unlimited;", "};",
        "static const struct fuzz_range RANGES[EHB_NPC] = {", *rows, "};", *index,
        f"#define FUZZ_PACK(p, v) do {{ {pack} }} while (0)", ""])


def compile_objects(names: tuple[str, ...], sources: Path, folder: Path,
                    *include: Path) -> list[Path]:
    """``sources/<name>`` compiled to ``folder/<stem>.o`` as the library is (CFLAGS), all
    at once (the casadi files are the slow part of a build)."""
    folder.mkdir(parents=True, exist_ok=True)
    jobs = [(folder / f"{Path(name).stem}.o", subprocess.Popen(
        [compiler(), *CFLAGS.split(), FAST_FLAGS, *(f"-I{i}" for i in include), "-c",
         str(sources / name), "-o", str(folder / f"{Path(name).stem}.o")],
        stderr=subprocess.PIPE, text=True)) for name in names]
    for _obj, job in jobs:
        _, err = job.communicate()
        assert job.returncode == 0, err[-3000:]
    return [obj for obj, _ in jobs]


def fuzz_objects(sources: Path, folder: Path) -> list[Path]:
    """What every build of the fuzz over ``sources`` (or a mutant of its typed API) shares:
    the casadi controller files and bench/fuzz_api.c with its fuzz_ranges.h, as objects."""
    folder.mkdir(parents=True, exist_ok=True)
    names = json.loads((sources / "ehb_manifest.json").read_text())["layouts"]["p_c"]
    (folder / "fuzz_ranges.h").write_text(ranges_header(names))
    shutil.copy(FUZZ_SOURCE, folder / "fuzz_api.c")
    return [*compile_objects(CONTROLLER, sources, folder),
            *compile_objects(("fuzz_api.c",), folder, folder, sources, folder)]


def link_fuzz(sources: Path, folder: Path, shared: list[Path]) -> Path:
    """The fuzz executable: the typed API files of ``sources`` with ``shared``
    (:func:`fuzz_objects`)."""
    objects = compile_objects(API, sources, folder, sources)
    exe = folder / "fuzz_api"
    result = subprocess.run([compiler(), *map(str, shared), *map(str, objects), "-lm", "-o",
                             str(exe)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr[-3000:]
    return exe


def run_fuzz(exe: Path, iterations: int, seed: int = 1, timeout: float = 120
             ) -> tuple[int, dict[str, dict[str, int]], str]:
    """(exit status, counters by precision, stderr) of one fuzz run."""
    result = subprocess.run([str(exe), str(iterations), str(seed)], capture_output=True,
                            text=True, timeout=timeout)
    counts: dict[str, dict[str, int]] = {}
    for line in result.stdout.splitlines():
        precision, key, value = line.split()
        counts.setdefault(precision, {})[key] = int(value)
    return result.returncode, counts, result.stderr


# --- the table: one definition for the loader and the C -------------------------------

def test_every_api_parameter_has_the_loaders_range() -> None:
    names = json.loads((GENERATED / "ehb_manifest.json").read_text())["layouts"]["p_c"]
    assert {n for n in names} <= set(RANGES)
    for name in API:
        text = (GENERATED / name).read_text()
        checked = re.findall(r"return refuse_\w+\(q, (EHB_PC_\w+)\);", text)
        assert len(checked) == len(names) == len(set(checked)), name


def _edit(data: dict, name: str, value: float) -> dict:
    data = json.loads(json.dumps(data))
    params, ctl = data["parameters"], data["controller"]
    if name == "u_max":
        data["input"]["limit"] = value
    elif name in params:
        params[name]["value"] = value
    elif name[:-1] in ("k", "l", "s", "eps"):
        key, i = name[:-1], int(name[-1]) - (2 if name.startswith("eps") else 1)
        ctl[key][i] = value
    else:
        ctl[name] = value
    return data


def test_the_loader_refuses_what_the_table_refuses() -> None:
    """Just beyond each end of each p_c range (and at an open end) the loader refuses
    the model file too: the table is what the loader admits, not a looser copy."""
    data = load_model().canonical()
    for name, rng in param_ranges(types.SimpleNamespace(ranges=RANGES, controller_params=tuple(
            sp.Symbol(n) for n in json.loads((GENERATED / "ehb_manifest.json").read_text())[
                "layouts"]["p_c"]))):
        beyond = [rng.lo if not rng.lo_closed else math.nextafter(rng.lo, -math.inf),
                  rng.hi if not rng.hi_closed else math.nextafter(rng.hi, math.inf), -1.0, 0.0]
        for value in beyond:
            assert not rng.admits(value)
            with pytest.raises(ModelError):
                parse_model(_edit(data, name, value))
        if name == "u_max":
            assert rng.admits(math.inf)  # absent in the file: no limit


def test_float_bounds_are_rounded_inward() -> None:
    """A float end is the nearest float inside the real interval: 1e-12 is no float and
    the nearest one lies below it; r < 1 stays strict."""
    spec = types.SimpleNamespace(controller_params=(sp.Symbol("J_m"), sp.Symbol("r"),
                                                    sp.Symbol("u_max")),
                                 ranges=load_model(TABLES).ranges())
    single, double = range_checks(spec, FLOAT32), range_checks(spec, DOUBLE)
    assert "p->J_m >= 1.0000001e-12f && p->J_m <= 1e+12f" in single
    assert "p->r >= 1.0000001e-12f && p->r < 1.0f" in single
    assert "p->J_m >= 1e-12 && p->J_m <= 1e+12" in double and "p->r < 1.0)" in double
    assert "!(isinf(p->u_max) && p->u_max > 0)" in double


# --- the fuzz and its mutants ---------------------------------------------------------

@pytest.fixture(scope="module")
def shared(tmp_path_factory) -> list[Path]:
    return fuzz_objects(GENERATED, tmp_path_factory.mktemp("fuzz"))


def test_fuzz_finds_no_contract_violation(shared: list[Path], tmp_path: Path) -> None:
    exe = link_fuzz(GENERATED, tmp_path, shared)
    code, counts, err = run_fuzz(exe, ITERATIONS)
    assert code == 0, err
    for precision in ("double", "float32"):
        c = counts[precision]
        assert c["violations"] == 0, (precision, c, err)
        # the fuzz reached every kind of call and refusal it checks
        for key in ("prepare_ok", "prepare_refused_param", "prepare_refused_nan", "init_ok",
                    "update_ok", "update_sat_ok", "update_sat_at_limit", "null_calls",
                    "unprepared_refused", "dt_refused"):
            assert c[key] > 0, (precision, key, c)


MUTANTS = {
    # name: (pattern removed from ehb_api.c and ehb_api_f32.c, counter the fuzz must raise)
    "u_max range": (r"^.*refuse_\w+\(q, EHB_PC_U_MAX\);.*\n", "ok_u_beyond_u_max"),
    "J_m range": (r"^.*refuse_\w+\(q, EHB_PC_J_M\);.*\n", "ok_with_param_out_of_range.J_m"),
    "dt > 0": (r"^  if \(!\(dt > 0\)\) return EHB_ERR_DT;\n", "ok_bad_dt"),
    "valid flag": (r"^  if \(q->valid != EHB_PREPARED_VALID\) return EHB_ERR_UNPREPARED;\n",
                   "ok_unprepared"),
    "u = 0 first": (r"^  \*u = 0;\n", "u_nonzero_on_error"),
    "NULL": (r"^  if \(!q \|\| !x \|\| !c\) return EHB_ERR_NULL;\n", None),  # crashes
}


@pytest.mark.parametrize("mutant", MUTANTS)
def test_fuzz_catches_a_source_without_the_check(mutant: str, shared: list[Path],
                                                 tmp_path: Path) -> None:
    pattern, counter = MUTANTS[mutant]
    sources = tmp_path / "generated"
    shutil.copytree(GENERATED, sources)
    for name in API:
        text = (sources / name).read_text()
        mutated, n = re.subn(pattern, "", text, flags=re.M)
        assert n > 0, (mutant, name)  # the check is there, and the mutant lacks it
        (sources / name).write_text(mutated)
    code, counts, err = run_fuzz(link_fuzz(sources, tmp_path, shared), ITERATIONS)
    assert code != 0, f"the fuzz missed the mutant without the {mutant} check"
    if counter is None:
        assert code < 0 or any(c.get("null_not_refused") for c in counts.values()), (code, err)
        return
    for precision in ("double", "float32"):
        assert counts[precision].get(counter, 0) > 0, (precision, counts[precision], err)
        assert counts[precision]["violations"] > 0
