"""The generated C as a package: consumed four ways (add_subdirectory, find_package after
an install, pkg-config, the plain Makefile), from C and C++, through the typed API; and
what a model change reports."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from ehbfta.base.files import write_files
from ehbfta.codegen.banner import header_lines
from ehbfta.codegen.emit import generate
from ehbfta.codegen.manifest import changes
from ehbfta.derivation.spec import build_spec, spec_of

from .helpers import asymmetric

pytestmark = pytest.mark.slow  # tens of seconds: `make test` runs it, `make quick` skips it

CONSUMER = Path(__file__).with_name("consumer")


def sh(*args: str | Path, cwd: Path | None = None, env: dict | None = None) -> str:
    result = subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True,
                            text=True)
    assert result.returncode == 0, (args, result.stdout[-2000:], result.stderr[-2000:])
    return result.stdout


@pytest.fixture(scope="module")
def folder(deriv, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("package") / "generated"
    write_files(out, generate(build_spec(deriv)))
    return out


def _runs_within_the_limit(exe: Path) -> None:
    assert sh(exe).strip() == "u = 20"  # the sat strategy's first step, at its limit


def test_add_subdirectory(folder: Path, tmp_path: Path) -> None:
    sh("cmake", "-S", CONSUMER, "-B", tmp_path, f"-DEHB_SOURCE={folder}",
       "-DCMAKE_EXPORT_COMPILE_COMMANDS=ON")
    sh("cmake", "--build", tmp_path, "-j2")
    _runs_within_the_limit(tmp_path / "consumer_c")
    _runs_within_the_limit(tmp_path / "consumer_cpp")
    # the package's warnings never fail a consumer's build: -Werror only if asked for
    commands = json.loads((tmp_path / "compile_commands.json").read_text())
    ours = [c["command"] for c in commands if Path(c["file"]).parent == folder]
    assert ours and not any("-Werror" in c for c in ours) and all("-Wall" in c for c in ours)


@pytest.fixture(scope="module")
def installed(folder: Path, tmp_path_factory) -> Path:
    """Configured with CMake's default prefix, installed elsewhere by --prefix, as the
    generated README says (the .pc files must follow the files)."""
    build, prefix = (tmp_path_factory.mktemp(n) for n in ("pkg_build", "prefix"))
    sh("cmake", "-S", folder, "-B", build)
    sh("cmake", "--build", build, "-j2")
    sh("cmake", "--install", build, "--prefix", prefix)
    return prefix


def test_find_package_after_install(installed: Path, tmp_path: Path) -> None:
    assert (installed / "include" / "ehb" / "ehb_api.h").is_file()
    sh("cmake", "-S", CONSUMER, "-B", tmp_path, f"-DCMAKE_PREFIX_PATH={installed}",
       "-DEHB_VERSION=0.2")
    sh("cmake", "--build", tmp_path, "-j2")
    _runs_within_the_limit(tmp_path / "consumer_c")
    _runs_within_the_limit(tmp_path / "consumer_cpp")


def test_find_package_refuses_another_version(installed: Path, tmp_path: Path) -> None:
    """The version file is real: a consumer asking for 9.0 is told no."""
    result = subprocess.run(["cmake", "-S", str(CONSUMER), "-B", str(tmp_path),
                             f"-DCMAKE_PREFIX_PATH={installed}", "-DEHB_VERSION=9.0"],
                            capture_output=True, text=True)
    assert result.returncode != 0 and "9.0" in result.stderr


@pytest.mark.parametrize(("package", "source", "library"), [
    ("ehb", "main.c", "-lehb_controller"), ("ehb_f32", "main_f32.c", "-lehb_controller_f32")])
def test_pkg_config(installed: Path, tmp_path: Path, package: str, source: str,
                    library: str) -> None:
    """Either precision alone links from the --prefix install with plain --libs (no
    --static): the paths, -lm and the model digest all come with it."""
    env = {"PKG_CONFIG_PATH": str(installed / "lib" / "pkgconfig"), "PATH": "/usr/bin:/bin"}
    flags = sh("pkg-config", "--cflags", "--libs", package, env=env).split()
    assert library in flags and "-lm" in flags
    include = next(f[2:] for f in flags if f.startswith("-I"))
    assert Path(include).resolve() == (installed / "include" / "ehb").resolve()
    exe = tmp_path / "consumer"
    sh("cc", "-std=c99", "-Wall", "-Werror", CONSUMER / source, "-o", exe, *flags)
    _runs_within_the_limit(exe)


def test_plain_makefile(folder: Path, tmp_path: Path) -> None:
    sh("make", "-s", "-C", folder, "libehb_controller.a")
    exe = tmp_path / "consumer"
    sh("cc", "-std=c99", "-Wall", "-Werror", f"-I{folder}", CONSUMER / "main.c",
       folder / "libehb_controller.a", "-lm", "-o", exe)
    _runs_within_the_limit(exe)


def test_headers_have_include_guards(folder: Path) -> None:
    for header in folder.glob("*.h"):
        text = header.read_text()
        guard = header.stem.upper() + "_H"
        assert f"#ifndef {guard}" in text and f"#define {guard}" in text, header.name
        if header.name != "ehb_params.h":  # the others declare functions: for C++ too
            assert 'extern "C"' in text, header.name


def test_a_model_change_reports_what_changed_and_what_breaks(deriv, paper_model) -> None:
    old = json.loads(generate(build_spec(deriv))["ehb_manifest.json"])
    asym = asymmetric(paper_model, 0.02, 0.05)
    new = json.loads(generate(spec_of(asym))["ehb_manifest.json"])
    lines = changes(old, new)
    changed = {line.split(": ")[1] for line in lines if line.startswith("function changed")}
    assert "ehb_plant_step" in changed and "ehb_ft_controller_update" not in changed
    assert "BREAKING: p_p: u_max moved from index 7 to 8" in lines
    assert any(line.startswith("BREAKING: EHB_LAYOUT_VERSION") for line in lines)
    assert changes(old, old) == []
    assert header_lines(build_spec(deriv))[0].endswith("--out generated)`.")


def test_a_parameter_change_lists_the_changed_defaults(deriv, paper_model) -> None:
    """J_l doubled changes no function and no layout, only EHB_PARAMS_DEFAULT: ehbfta codegen
    says which values changed, so that a user sees the model change took effect."""
    old = json.loads(generate(build_spec(deriv))["ehb_manifest.json"])
    heavy = paper_model.with_plant(J_l=1.0)
    lines = changes(old, json.loads(generate(spec_of(heavy))["ehb_manifest.json"]))
    assert lines == ["default changed: p_c J_l 0.5 -> 1", "default changed: p_p J_l 0.5 -> 1"]
    limited = paper_model.with_plant(u_max=60.0)
    lines = changes(old, json.loads(generate(spec_of(limited))["ehb_manifest.json"]))
    assert "default changed: p_c u_max inf -> 60" in lines
