"""The Python API's contract: each public module says what it exports (``__all__``), and
every exported function and class, and each public method, has a numpydoc docstring whose
``Parameters`` and ``Returns`` sections match its signature (names, and types as
annotated)."""

from __future__ import annotations

import importlib
import inspect

import pytest

MODULES = ("ehbfta.api", "ehbfta.control", "ehbfta.codegen.binding")


def _annotation(annotation: object) -> str:
    """An annotation as the source writes it (they are strings under ``annotations``)."""
    return annotation if isinstance(annotation, str) else inspect.formatannotation(annotation)


def sections(doc: str) -> dict[str, list[str]]:
    """The numpydoc sections of a docstring: header -> the lines under its underline."""
    lines = inspect.cleandoc(doc).splitlines()
    found: dict[str, list[str]] = {}
    current: list[str] | None = None
    i = 0
    while i < len(lines):
        header, under = lines[i].strip(), lines[i + 1].strip() if i + 1 < len(lines) else ""
        if header and under and set(under) == {"-"} and len(under) == len(header):
            current = found.setdefault(header, [])
            i += 2
            continue
        if current is not None:
            current.append(lines[i])
        i += 1
    return found


def entries(section: list[str]) -> list[tuple[str | None, str]]:
    """(name, type) of each entry of a section: its unindented lines, ``name : type`` (or
    a bare ``type``, as a Returns section may write it)."""
    out: list[tuple[str | None, str]] = []
    for line in section:
        if line.strip() and not line[0].isspace():
            name, sep, kind = line.partition(" : ")
            out.append((name.strip(), kind.strip()) if sep else (None, line.strip()))
    return out


def _tuple_items(annotation: str) -> list[str] | None:
    """The element types of ``tuple[a, b, ...]`` (top-level commas only), else None."""
    if not (annotation.startswith("tuple[") and annotation.endswith("]")):
        return None
    items, depth, start = [], 0, len("tuple[")
    for k, ch in enumerate(annotation[start:-1], start):
        depth += {"[": 1, "]": -1}.get(ch, 0)
        if ch == "," and depth == 0:
            items.append(annotation[start:k].strip())
            start = k + 1
    return [*items, annotation[start:-1].strip()]


def _public(module_name: str) -> list[tuple[str, object]]:
    """Every name ``__all__`` exports, with each public method of an exported class."""
    module = importlib.import_module(module_name)
    found = []
    for name in getattr(module, "__all__", ()):
        obj = getattr(module, name, None)
        found.append((f"{module_name}.{name}", obj))
        if inspect.isclass(obj):
            found += [(f"{module_name}.{name}.{attr}", member)
                      for attr, member in vars(obj).items() if not attr.startswith("_")]
    return found


PUBLIC = [item for module in MODULES for item in _public(module)]


@pytest.mark.parametrize("module_name", MODULES)
def test_all_lists_exactly_the_modules_own_public_names(module_name: str) -> None:
    module = importlib.import_module(module_name)
    assert isinstance(getattr(module, "__all__", None), list | tuple), "no __all__"
    exported = list(module.__all__)
    assert all(isinstance(n, str) for n in exported)
    assert len(set(exported)) == len(exported), "a name listed twice"
    missing = [n for n in exported if not hasattr(module, n)]
    assert not missing, f"listed but not defined: {missing}"
    imported = [n for n in exported if (inspect.isfunction(getattr(module, n))
                                        or inspect.isclass(getattr(module, n)))
                and getattr(module, n).__module__ != module_name]
    assert not imported, f"listed but imported from elsewhere: {imported}"
    own = {n for n, obj in vars(module).items() if not n.startswith("_")
           and (inspect.isfunction(obj) or inspect.isclass(obj))
           and obj.__module__ == module_name}
    assert own <= set(exported), f"public but not in __all__: {sorted(own - set(exported))}"


def test_the_package_re_exports_the_api() -> None:
    """ehbfta.<name> is api.<name>, also once every module of the application layer is
    imported: a submodule named like an API function (ehbfta/tune.py beside
    ehbfta.tune) would replace the function on the package when first imported."""
    import pkgutil

    import ehbfta
    from ehbfta import api

    assert set(ehbfta.__all__) - {"__version__"} == set(api.__all__)
    for module in pkgutil.iter_modules(ehbfta.__path__):
        if module.name != "__main__":  # (that one runs the command line)
            importlib.import_module(f"ehbfta.{module.name}")
    assert all(getattr(ehbfta, n) is getattr(api, n) for n in api.__all__)


def _signature(obj: object) -> tuple[list[inspect.Parameter], object] | None:
    """The parameters to document (self dropped) and the return annotation; for a class,
    its own Python ``__init__``'s (None: it has none to document, as an exception)."""
    if inspect.isclass(obj):
        init = obj.__init__
        if not inspect.isfunction(init):
            return None
        return list(inspect.signature(init).parameters.values())[1:], None
    if isinstance(obj, staticmethod | classmethod):
        func = obj.__func__
        params = list(inspect.signature(func).parameters.values())
        return params[isinstance(obj, classmethod):], inspect.signature(func).return_annotation
    signature = inspect.signature(obj)
    params = list(signature.parameters.values())
    if params and params[0].name in ("self", "cls"):
        params = params[1:]
    return params, signature.return_annotation


def _documented_name(p: inspect.Parameter) -> str:
    return {p.VAR_POSITIONAL: "*", p.VAR_KEYWORD: "**"}.get(p.kind, "") + p.name


@pytest.mark.parametrize(("name", "obj"), [item for item in PUBLIC if callable(item[1])
                                          or isinstance(item[1], property)],
                         ids=[name for name, obj in PUBLIC if callable(obj)
                              or isinstance(obj, property)])
def test_numpydoc_docstring_matches_the_signature(name: str, obj: object) -> None:
    doc = (obj.__func__ if isinstance(obj, staticmethod | classmethod) else obj).__doc__
    assert doc and doc.strip().splitlines()[0].strip(), f"{name}: no one-line summary"
    if isinstance(obj, property):
        return  # a property needs only its summary
    found = sections(doc)
    parts = _signature(obj)
    if parts is None:
        return
    params, returns = parts
    if params:
        assert "Parameters" in found, f"{name}: no Parameters section"
        documented = dict(entries(found["Parameters"]))
        expected = [_documented_name(p) for p in params]
        assert sorted(documented) == sorted(expected), \
            f"{name}: Parameters documents {sorted(documented)}, the signature has {expected}"
        for p in params:
            kind = documented[_documented_name(p)]
            base, optional = kind.removesuffix(", optional"), kind.endswith(", optional")
            if p.annotation is not p.empty:
                assert base == _annotation(p.annotation), \
                    f"{name}: {p.name} documented as {base!r}, annotated {p.annotation!r}"
            assert optional == (p.default is not p.empty), \
                f"{name}: {p.name} is {'' if optional else 'not '}documented as optional"
    if inspect.isclass(obj) or returns in ("None", None):
        return
    assert "Returns" in found, f"{name}: no Returns section"
    kinds = [kind for _, kind in entries(found["Returns"])]
    assert kinds, f"{name}: an empty Returns section"
    if returns is not inspect.Signature.empty:
        annotation = _annotation(returns)
        expected_kinds = _tuple_items(annotation) or [annotation]
        assert kinds == expected_kinds, \
            f"{name}: Returns documents {kinds}, the annotation is {annotation!r}"


def test_the_checks_see_a_missing_section() -> None:
    """The parser the checks rest on: sections, their entries, a tuple's items."""
    doc = "Summary.\n\n    Returns\n    -------\n    int\n        A number.\n    "
    assert sections(doc) == {"Returns": ["int", "    A number."]}
    assert entries(sections(doc)["Returns"]) == [(None, "int")]
    assert _tuple_items("tuple[float, dict[str, int]]") == ["float", "dict[str, int]"]
