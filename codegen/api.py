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
derived parameters q_c (:mod:`derivation.prepared`) once, when the parameters change,
after checking every field against its admissible range: the C checks are generated from
:meth:`derivation.model.Model.ranges`, the table the model file loader checks, so that
one definition serves both (a field out of range: ``EHB_ERR_PARAM(EHB_PC_<NAME>)``, and q
stays invalid).  init and update return ``EHB_OK``, or an error code with u = 0 and the
state left as it was: a NULL pointer, q not from a successful prepare, an input, the state
or the result not a finite number, dt <= 0 (the contract is in ``ehb_api.h``).  Zero
torque is the safe output of a brake-by-wire motor: the hydraulic backup then takes
over, where a held or clipped torque would keep pressing on a failed loop.

``EHB_LAYOUT_VERSION`` changes whenever the order or the names of any vector
change: code written against one layout can ``#error`` on another.
"""

from __future__ import annotations

import hashlib
import re
from fractions import Fraction

import numpy as np

from ehbfta.base.names import DOUBLE, PRECISIONS, SHORT, Precision
from ehbfta.derivation.model import Range
from ehbfta.derivation.prepared import prepare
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


def param_ranges(spec: Spec) -> list[tuple[str, Range]]:
    """(name, admissible range) of every field of ``ehb_params`` (p_c), in p_c's order,
    from the model's ranges (``spec.ranges``, :meth:`derivation.model.Model.ranges`); a
    field without a range is a generator bug (its value would go unchecked)."""
    names = [p.name for p in spec.controller_params]
    missing = [n for n in names if n not in spec.ranges]
    if missing:
        raise KeyError(f"controller parameters without an admissible range: {missing}")
    return [(n, spec.ranges[n]) for n in names]


def _index_macro(name: str) -> str:
    return f"EHB_PC_{re.sub(r'[^A-Za-z0-9]', '_', name).upper()}"  # as in ehb_params.h


def _shortest(value: float, exact) -> str:
    """The shortest decimal that ``exact`` accepts for ``value``, as a C constant."""
    for digits in range(1, 18):
        text = f"{value:.{digits}g}"
        if exact(text):
            break
    return text if any(ch in text for ch in ".e") else text + ".0"


def _is_f32(text: str, f: np.float32) -> bool:
    """``text`` rounds to the float ``f`` in C (correct rounding of the exact decimal)."""
    x, here = Fraction(text), Fraction(float(f))
    neighbours = [Fraction(float(np.nextafter(f, np.float32(d)))) for d in (-np.inf, np.inf)]
    return all(abs(x - here) < abs(x - n) for n in neighbours)


def _bound(value: float, closed: bool, lower: bool, precision: Precision) -> tuple[str, str]:
    """(operator, C constant) of one end of a range in ``precision``: ``x op constant``
    holds for exactly the values of that type in the real interval.  Double compares with
    the loader's own double; float with the nearest float inside the interval (a float end
    rounded outward would admit a value the table does not)."""
    op = (">=" if closed else ">") if lower else ("<=" if closed else "<")
    if precision is DOUBLE:
        return op, _shortest(value, lambda t: float(t) == value)
    f = np.float32(value)
    inward = np.float32(np.inf if lower else -np.inf)
    if closed and (float(f) < value if lower else float(f) > value):
        f = np.nextafter(f, inward)  # the end itself is no float: the first one inside
    if not closed and (float(f) > value if lower else float(f) < value):
        f = np.nextafter(f, -inward)  # x > f then means x > the end
    return op, _shortest(float(f), lambda t: _is_f32(t, f)) + "f"


def range_checks(spec: Spec, precision: Precision) -> str:
    """The statements of ``ehb_prepare`` that refuse a field of ``p`` outside its range,
    one line per field, in p_c's order (the first field out of range is the one named)."""
    lines = []
    for name, rng in param_ranges(spec):
        v = f"p->{name}"
        lo_op, lo = _bound(rng.lo, rng.lo_closed, True, precision)
        hi_op, hi = _bound(rng.hi, rng.hi_closed, False, precision)
        test = f"!({v} {lo_op} {lo} && {v} {hi_op} {hi})"
        if rng.unlimited:
            test += f" && !(isinf({v}) && {v} > 0)"
        lines.append(f"  if ({test}) return refuse_{precision.c_type}(q, {_index_macro(name)});"
                     f"  /* {rng.text(name)} */")
    return "\n".join(lines)


def unlimited_followers(spec: Spec) -> list[int]:
    """For each derived parameter q_c[j]: the index in p_c of the parameter that may be
    +inf (``Range.unlimited``: u_max) which q_c[j] depends on, else -1.  ehb_prepare
    admits an infinite q_c[j] only when that parameter is infinite (q_c = -u_max with no
    torque limit), and refuses any other infinity as an overflow."""
    names = [p.name for p in spec.controller_params]
    unlimited = {n for n, r in param_ranges(spec) if r.unlimited}
    follows = []
    for value in prepare(spec).controller.values:
        found = sorted({s.name for s in value.free_symbols} & unlimited)
        if len(found) > 1:
            raise ValueError(f"derived parameter {value} depends on {found}: ehb_prepare "
                             "checks one unlimited parameter per derived value")
        follows.append(names.index(found[0]) if found else -1)
    return follows


def _measured(spec: Spec) -> str:
    assert spec.observer is not None
    return ", ".join(spec.plant.states[i].name for i in spec.observer.measured)


def _seed(spec: Spec) -> str:
    """observer_init's statements: x^ = y on the measured states."""
    assert spec.observer is not None
    return "\n".join(f"  o->xh[{i}] = y[{k}];" for k, i in enumerate(spec.observer.measured))


def _compose(spec: Spec) -> str:
    """The controller's input from y (measured states) and x^ (the rest)."""
    o = spec.observer
    assert o is not None
    return "\n".join(f"  x[{i}] = y[{o.measured.index(i)}];" if i in o.measured else
                     f"  x[{i}] = o->xh[{i}];" for i in range(len(spec.plant.states)))


DIGEST_SOURCE = """
/* ehb_model_digest, in its own file: each precision's library holds a copy, and a
 * program that links both static libraries takes one. */
#include "ehb_api.h"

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
    q_follows = ", ".join(map(str, unlimited_followers(spec)))
    for precision in PRECISIONS.values():
        prefix, stem, double = precision.prefix, precision.stem, precision is DOUBLE
        kind = "" if double else "f32_"
        names = {"PREFIX": prefix, "REAL": precision.c_type,
                 "CREAL": "casadi_real" if double else "casadi_float",
                 "PARAMS": f"ehb_{kind}params", "STATE": f"ehb_{kind}state",
                 "PREPARED": f"ehb_{kind}prepared", "PREPARE": f"ehb_{kind}prepare",
                 "OBSERVER": f"ehb_{kind}observer"}
        real = names["REAL"]
        decls += _struct(names["PARAMS"], real, params,
                         "controller parameters p_c: the plant model, the gains, the torque "
                         "limit (INFINITY: none)")
        decls += ["/* derived parameters q_c (1/J_m, -k1, ...): "
                  f"{names['PREPARE']}(&p, &q) once, and again whenever p changes */",
                  "typedef struct {", f"  {real} q[EHB_NQC];",
                  "  int valid; /* EHB_PREPARED_VALID after a successful prepare, else not */",
                  "  int param; /* after a refused parameter: its index EHB_PC_<NAME>, else -1 */",
                  f"}} {names['PREPARED']};", ""]
        decls += _struct(names["STATE"], real, states, "controller state c: filter "
                         "outputs abar, compensation signals xi, estimates Dhat")
        decls.append("/* q from p: EHB_OK; EHB_ERR_NULL, EHB_ERR_NONFINITE (a field is NaN) or "
                     "EHB_ERR_PARAM(i)\n * (field i out of its range), and q is then invalid "
                     "(the contract above) */\n"
                     f"int {names['PREPARE']}(const {names['PARAMS']}* p, "
                     f"{names['PREPARED']}* q);\n")
        functions = []
        observer = spec.observer is not None
        if observer:
            decls.append(fill(template("api_observer.h.in"), **names,
                              MEASURED=_measured(spec)))
            functions.append(fill(template("api_observer.c.in"), **names,
                                  SEED=_seed(spec), COMPOSE=_compose(spec)))
        for strategy in spec.strategies:
            short = SHORT[strategy]
            values = names | {
                "S": f"{prefix}_{short}", "NAME": f"ehb_{kind}{short}", "STRATEGY": strategy,
                "PACK_C": "\n".join(f"  cc[{i}] = c->{n};" for i, n in enumerate(states)),
                "UNPACK_C": "\n".join(f"  c->{n} = next[{i}];" for i, n in enumerate(states))}
            decls.append(fill(template("api_function.h.in"), **values))
            functions.append(fill(template("api_function.c.in"), **values))
            if observer:
                decls.append(fill(template("api_measure.h.in"), **values))
                functions.append(fill(template("api_measure.c.in"), **values))
        name = stem.replace("controller", "api")  # ehb_api.c, ehb_api_f32.c
        files[f"{name}.c"] = fill(
            template("api.c.in"), HEADER=head, STEM=stem, **names,
            PACK_P="\n".join(f"  pc[{i}] = p->{n};" for i, n in enumerate(params)),
            CHECK_P=range_checks(spec, precision), Q_FOLLOWS=q_follows,
            FUNCTIONS="".join(functions))
    files["ehb_digest.c"] = head + DIGEST_SOURCE
    ranges = param_ranges(spec)
    width = max(len(_index_macro(n)) for n, _ in ranges)
    files["ehb_api.h"] = fill(
        template("api.h.in"), HEADER=head, DIGEST=spec.model_digest,
        LAYOUT=str(layout_version(spec)), DECLARATIONS="\n".join(decls),
        RANGES="\n".join(f" *   {_index_macro(n):<{width}}  {r.text(n)}" for n, r in ranges),
        PARAM_NAMES="\n".join(f'    "{n}",' for n, _ in ranges),
        PARAM_TEXTS="\n".join(f'    "parameter {n} out of its range: {r.text(n)}",'
                               for n, r in ranges))
    return files
