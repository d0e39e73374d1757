"""The typed C API beside casadi's raw one: ``ehb_api.h`` / ``ehb_api.c``.

For each strategy s (``ft``, ``star``, ``sat``) and precision (double, and
``f32`` for single)::

    int ehb_prepare(const ehb_params *p, ehb_prepared *q);
    int ehb_<s>_init(const ehb_prepared *q, const double x[EHB_NX], double y_r,
                     double yd_r, ehb_state *c);
    int ehb_<s>_update(const ehb_prepared *q, const double x[EHB_NX], double y_r,
                       double yd_r, double dt, ehb_state *c, double *u);

with named struct fields for the parameters (the p_c vector) and the controller
state (c), so that the header alone explains the call; ``ehb_prepare`` computes the
derived parameters q_c (:mod:`derivation.prepared`) once, when the parameters change.
init and update return ``EHB_OK``, or ``EHB_ERR_NONFINITE`` when an input, the state or
the result is not a finite number: then u = 0 and the state is left as it was.  Zero
torque is the safe output of a brake-by-wire motor: the hydraulic backup then takes
over, where a held or clipped torque would keep pressing on a failed loop.

``EHB_LAYOUT_VERSION`` changes whenever the order or the names of any vector
change: code written against one layout can ``#error`` on another.
"""

from __future__ import annotations

import hashlib

from ehbfta.base.names import DOUBLE, PRECISIONS, SHORT
from ehbfta.derivation.spec import Spec

from .banner import c_header, fill, template


def layout_version(spec: Spec) -> int:
    """A number that changes with the order or names of p_c, p_p, c and x."""
    names = [[p.name for p in spec.controller_params], [p.name for p in spec.plant.params],
             [q.name for q in next(iter(spec.strategies.values())).states],
             [q.name for q in spec.plant.states]]
    return int(hashlib.sha256(repr(names).encode()).hexdigest()[:7], 16)


def _struct(name: str, real: str, fields: list[str], what: str) -> list[str]:
    return [f"/* {what} */", "typedef struct {", *(f"  {real} {f};" for f in fields),
            f"}} {name};", ""]


DIGEST_FUNCTION = """
const char* ehb_model_digest(void)
{
  return EHB_MODEL_DIGEST;
}
"""


def api_sources(spec: Spec) -> dict[str, str]:
    params = [p.name for p in spec.controller_params]
    states = [q.name for q in next(iter(spec.strategies.values())).states]
    head = c_header(spec)
    decls, files = [], {}
    for precision in PRECISIONS.values():
        prefix, stem, double = precision.prefix, precision.stem, precision is DOUBLE
        kind = "" if double else "f32_"
        names = {"PREFIX": prefix, "REAL": precision.c_type,
                 "CREAL": "casadi_real" if double else "casadi_float",
                 "PARAMS": f"ehb_{kind}params", "STATE": f"ehb_{kind}state",
                 "PREPARED": f"ehb_{kind}prepared", "PREPARE": f"ehb_{kind}prepare"}
        real = names["REAL"]
        decls += _struct(names["PARAMS"], real, params,
                         "controller parameters p_c: the plant model, the gains, the torque "
                         "limit (INFINITY: none)")
        decls += _struct(names["PREPARED"], real, ["q[EHB_NQC]"],
                         f"derived parameters q_c (1/J_m, -k1, ...): {names['PREPARE']}(&p, &q) "
                         "once, and again whenever p changes")
        decls += _struct(names["STATE"], real, states, "controller state c: filter "
                         "outputs abar, compensation signals xi, estimates Dhat")
        decls.append(f"/* q from p: EHB_OK, or EHB_ERR_NONFINITE if a parameter is NaN */\n"
                     f"int {names['PREPARE']}(const {names['PARAMS']}* p, "
                     f"{names['PREPARED']}* q);\n")
        functions = []
        for strategy in spec.strategies:
            short = SHORT[strategy]
            values = names | {
                "S": f"{prefix}_{short}", "NAME": f"ehb_{kind}{short}", "STRATEGY": strategy,
                "PACK_C": "\n".join(f"  cc[{i}] = c->{n};" for i, n in enumerate(states)),
                "UNPACK_C": "\n".join(f"  c->{n} = next[{i}];" for i, n in enumerate(states))}
            decls.append(fill(template("api_function.h.in"), **values))
            functions.append(fill(template("api_function.c.in"), **values))
        name = stem.replace("controller", "api")  # ehb_api.c, ehb_api_f32.c
        files[f"{name}.c"] = fill(
            template("api.c.in"), HEADER=head, STEM=stem, **names,
            DIGEST_FUNCTION=DIGEST_FUNCTION if double else "",  # defined once per library
            PACK_P="\n".join(f"  pc[{i}] = p->{n};" for i, n in enumerate(params)),
            FUNCTIONS="".join(functions))
    files["ehb_api.h"] = fill(template("api.h.in"), HEADER=head, DIGEST=spec.model_digest,
                              LAYOUT=str(layout_version(spec)), DECLARATIONS="\n".join(decls))
    return files
