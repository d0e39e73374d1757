"""``ehb_manifest.json``: what a build system or a firmware check needs to know about the
generated code without parsing C — versions, the source model, every vector's layout by
name, the layout version, and per function its work-array sizes and operation count."""

from __future__ import annotations

import hashlib
import json
import math

import casadi as ca
import sympy as sp

from ehbfta.base.names import PRECISIONS
from ehbfta.base.version import __version__
from ehbfta.derivation.spec import Spec

from .api import layout_version
from .banner import header_lines
from .functions import CasadiCode


def manifest(spec: Spec, code: CasadiCode) -> str:
    strategy = next(iter(spec.strategies.values()))
    functions = {}
    for precision in PRECISIONS.values():
        for f in code.functions[precision.name]:
            functions[f.name()] = {
                "precision": precision.c_type,
                "inputs": {f.name_in(i): f.numel_in(i) for i in range(f.n_in())},
                "outputs": {f.name_out(i): f.numel_out(i) for i in range(f.n_out())},
                "work": {"arg": f.sz_arg(), "res": f.sz_res(), "iw": f.sz_iw(),
                         "w": f.sz_w()},
                "instructions": f.n_instructions(),
                # the math: a change of this is a change of what the function computes
                "digest": hashlib.sha256(f.serialize().encode()).hexdigest()[:16]}
    data = {
        "__generated__": " ".join(header_lines(spec)),
        "format": "ehbfta-manifest/1",
        "generator": {"ehbfta": __version__, "casadi": ca.__version__, "sympy": sp.__version__},
        "model": {"source": spec.model_source, "sha256": spec.model_digest,
                  **({"dead_zone": spec.plant.gear_train} if spec.plant.gear_train
                     else {"plant": spec.plant.summary})},
        "layout_version": layout_version(spec),
        "layouts": {"x": [q.name for q in spec.plant.states],
                    "c": [q.name for q in strategy.states],
                    "p_c": [p.name for p in spec.controller_params],
                    "p_p": [p.name for p in spec.plant.params],
                    "alpha": [a.name for a in strategy.virtual]},
        "defaults": {"p_c": {p.name: _json_value(spec.values[p.name])
                             for p in spec.controller_params},
                     "p_p": {p.name: _json_value(spec.values[p.name])
                             for p in spec.plant.params},
                     "dt": spec.values["dt"]},
        "strategies": {name: {"states": [q.name for q in s.states]}
                       for name, s in spec.strategies.items()},
        "functions": functions,
    }
    return json.dumps(data, indent=1, sort_keys=True) + "\n"


def _json_value(v: float) -> float | None:
    """A default value as JSON has it: null for infinity (u_max: no limit)."""
    return v if math.isfinite(v) else None


def _shown(v: float | None) -> str:
    return "inf" if v is None else f"{v:g}"


def changes(old: dict, new: dict) -> list[str]:
    """What a regeneration changes, one line each: functions whose math changed, vector
    entries added, removed or moved (moved or removed ones break code written against
    the old index macros: they are marked BREAKING), and default values (EHB_PARAMS_DEFAULT,
    the model's values) that changed."""
    lines = []
    for name, f in new["functions"].items():
        before = old.get("functions", {}).get(name)
        if before is None:
            lines.append(f"function added: {name}")
        elif before.get("digest") != f["digest"]:
            lines.append(f"function changed: {name}")
    lines += [f"function removed: {name}" for name in old.get("functions", {})
              if name not in new["functions"]]
    for vector, names in new["layouts"].items():
        was = old.get("layouts", {}).get(vector, [])
        for i, n in enumerate(names):
            if n not in was:
                lines.append(f"{vector}: {n} added at index {i}")
            elif was.index(n) != i:
                lines.append(f"BREAKING: {vector}: {n} moved from index {was.index(n)} to {i}")
        lines += [f"BREAKING: {vector}: {n} removed (was index {was.index(n)})"
                  for n in was if n not in names]
    for vector, values in new.get("defaults", {}).items():
        was = old.get("defaults", {}).get(vector, {})
        if not isinstance(values, dict):
            values, was = {vector: values}, {vector: was} if was != {} else {}
        lines += [f"default changed: {vector} {n} {_shown(was[n])} -> {_shown(v)}"
                  for n, v in values.items() if n in was and was[n] != v]
    if old.get("layout_version") not in (None, new["layout_version"]):
        lines.append(f"BREAKING: EHB_LAYOUT_VERSION {old['layout_version']} -> "
                     f"{new['layout_version']}")
    return lines
