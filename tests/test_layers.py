"""The layers import one way: base <- derivation <- codegen <- validate <- the application.

The ground floor (``ehbfta.base``) imports no stage; no stage imports the application
layer (the modules of ``ehbfta/`` outside ``base``); no command module imports another.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
FOLDERS = {"ehbfta.base": ROOT / "ehbfta" / "base", "ehbfta.derivation": ROOT / "derivation",
           "ehbfta.codegen": ROOT / "codegen", "ehbfta.validate": ROOT / "validate"}
ORDER = ("ehbfta.base", "ehbfta.derivation", "ehbfta.codegen", "ehbfta.validate")
"""Each layer may import the ones before it."""
COMMANDS = ("ehbfta.pipeline", "ehbfta.limits", "ehbfta.sweep", "ehbfta.tuner")
"""Application modules that implement one command each."""


def imports(path: Path, package: str) -> set[str]:
    """Absolute names of the ehbfta modules ``path`` imports (relative imports resolved
    against ``package``, the dotted package the file belongs to)."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")
            if node.level:
                base = base[:len(base) - node.level + 1]
                name = ".".join([*base, node.module] if node.module else base)
            else:
                name = node.module or ""
            found |= {name} | {f"{name}.{a.name}" for a in node.names}
    return {n for n in found if n == "ehbfta" or n.startswith("ehbfta.")}


def layer_of(name: str) -> str:
    """The layer a module name belongs to ('app' for the application layer)."""
    return next((layer for layer in ORDER if name == layer or name.startswith(layer + ".")),
                "app")


def violations(folders: dict[str, Path]) -> list[str]:
    """Every import that goes against :data:`ORDER`, as 'module imports name'."""
    bad = []
    for layer, folder in folders.items():
        for path in sorted(folder.rglob("*.py")):
            rel = path.relative_to(folder).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            package = ".".join([layer, *rel.parts[:-1]]) if path.name != "__init__.py" else (
                ".".join([layer, *parts]))
            module = ".".join([layer, *parts])
            allowed = ORDER[:ORDER.index(layer) + 1]
            for name in imports(path, package):
                if name == "ehbfta" and layer == "ehbfta.base":
                    continue  # "from ehbfta.base import x" names the package ehbfta too
                target = layer_of(name)
                if name == "ehbfta" or target not in allowed:
                    bad.append(f"{module} imports {name}")
    return bad


def test_no_layer_imports_a_later_one() -> None:
    assert violations(FOLDERS) == []


def test_no_command_imports_another() -> None:
    bad = []
    for command in COMMANDS:
        path = (ROOT / "ehbfta" / command.split(".")[1]).with_suffix(".py")
        bad += [f"{command} imports {n}" for n in imports(path, "ehbfta")
                if any(n == c or n.startswith(c + ".") for c in COMMANDS if c != command)]
    assert bad == []


@pytest.mark.parametrize("line", ["from ehbfta.pipeline import pipeline",
                                  "from ehbfta.base.version import __version__\n"
                                  "from ehbfta.validate.runner import run",
                                  "from ... import api"])
def test_the_check_finds_an_upward_import(tmp_path: Path, line: str) -> None:
    """A codegen module that imports the application (or validate) is caught."""
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "bad.py").write_text(line + "\n")
    assert violations({"ehbfta.codegen": tmp_path}) != []


def test_the_check_passes_a_downward_import(tmp_path: Path) -> None:
    (tmp_path / "ok.py").write_text("from ehbfta.base.names import STRATEGIES\n"
                                    "from ehbfta.derivation.spec import Spec\nfrom . import sx\n")
    assert violations({"ehbfta.codegen": tmp_path}) == []
