"""What every generated file starts with, and the templates it is filled from.

The banner names the generator versions, the source model (its file, as a path
relative to the project, and its hash) and the exact command that regenerates
the file.
"""

from __future__ import annotations

import re
from importlib import resources

import casadi as ca
import sympy as sp

from ehbfta.base.version import __version__
from ehbfta.derivation.spec import Spec

PAPER_PRESET = "derivation/presets/paper.toml"


def regenerate_command(spec: Spec) -> str:
    if spec.model_source == PAPER_PRESET:
        return f"make regen (ehbfta codegen --model {PAPER_PRESET} --out generated)"
    return f"ehbfta codegen --model {spec.model_source} --out <this folder>"


def template(name: str) -> str:
    return resources.files("ehbfta.codegen").joinpath("templates", name).read_text()


CMAKE_PLACEHOLDERS = ("EHB_PC_TO_PREFIX", "CMAKE_INSTALL_LIBDIR", "CMAKE_INSTALL_INCLUDEDIR")
"""Left for CMake's configure_file (in the .pc templates)."""


def fill(template: str, **values: str) -> str:
    """Replace every ``@KEY@``; a placeholder left over is a generator bug."""
    for key, value in values.items():
        template = template.replace(f"@{key}@", value)
    left = [k for k in re.findall(r"@[A-Z_]+@", template) if k[1:-1] not in CMAKE_PLACEHOLDERS]
    if left:
        raise KeyError(f"unfilled template placeholders {left}")
    return template


def header_lines(spec: Spec) -> list[str]:
    """The provenance every generated file starts with."""
    return [
        f"GENERATED FILE - DO NOT EDIT. Regenerate with `{regenerate_command(spec)}`.",
        f"Generator: ehbfta {__version__}, casadi {ca.__version__}, sympy {sp.__version__}.",
        f"Source model: {spec.model_source}, sha256 {spec.model_digest}.",
    ]


def c_header(spec: Spec) -> str:
    lines = header_lines(spec)
    return "/* " + "\n * ".join(lines) + "\n */"


def hash_header(spec: Spec) -> str:
    return "\n".join(f"# {line}" for line in header_lines(spec))
