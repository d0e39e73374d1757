"""C sources for the closed loop: casadi's output, made strict-C99 clean, plus our glue.

Files (all carry a "generated, do not edit" header with the generator
versions and the source model's hash):

* ``ehb_controller.c/.h``: every casadi Function in double precision;
* ``ehb_controller_f32.c/.h``: the same in single precision, computing in
  float throughout (``expf``, ``logf``, float literals), type ``casadi_float``;
* ``ehb_params.h``: the layout of every vector and the source model's values;
* ``ehb_simulate.c/.h``: N-step loops around ``closed_loop_step``;
* ``example_main.c``, ``Makefile``, ``CMakeLists.txt``, ``README.md``.

Output is a pure function of the spec and the generator versions: the same
inputs give the same bytes.
"""

from __future__ import annotations

import hashlib
import re
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

from ehbfta.base.names import DOUBLE, FINITE_TIME, FLOAT32, PRECISIONS, SHORT
from ehbfta.base.version import __version__
from ehbfta.derivation.spec import Spec

from .api import api_sources, layout_version
from .banner import c_header, fill, hash_header, header_lines, template
from .functions import CasadiCode, Sizes, casadi_code
from .manifest import manifest
from .planner import spec_settings

CFLAGS = "-std=c99 -pedantic -Wall -Wextra -Werror -O2"
"""The flags the generated C must compile cleanly with."""

FAST_FLAGS = "-fno-math-errno"
"""Added for speed where the C is built here: the code never reads errno, and without
it tanh and pow need no errno bookkeeping."""

LIBM = ("tanh", "pow", "fabs", "sqrt", "fmax", "fmin", "exp", "log", "floor", "ceil", "sin",
        "cos", "tan", "atan")
"""The libm functions casadi's C may call: the float32 C calls each with an f suffix."""
_CALL = re.compile(r"(?<![\w.])(" + "|".join(LIBM) + r")\(")
_LITERAL = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?)(?![\w.])")
_KERNEL = re.compile(r"^(static int casadi_f\d+\(.*\) \{)$", re.M)
_RELEASE = re.compile(r"^(CASADI_SYMBOL_EXPORT void \w+_release\(int mem\) \{)$", re.M)


def strict_c99(src: str) -> str:
    """Silence casadi's unused parameters (iw, w, mem) so -Wextra -Werror passes."""
    src = _KERNEL.sub(r"\1\n  (void)iw; (void)w; (void)mem;", src)
    return _RELEASE.sub(r"\1\n  (void)mem;", src)


def float_literal(value: float) -> str:
    """A C float literal of ``value`` rounded to single precision (9 digits: exact)."""
    return f"{np.float32(value):.9e}f"


def single_precision(src: str) -> str:
    """Rewrite casadi's C to compute in float: type, libm calls, literals."""
    banner_end = src.find("*/") + 2
    banner, body = src[:banner_end], src[banner_end:]
    body = body.replace("#ifndef casadi_real\n#define casadi_real double\n#endif",
                        "#ifndef casadi_float\n#define casadi_float float\n#endif")
    body = re.sub(r"\bcasadi_real\b", "casadi_float", body)
    body = _CALL.sub(lambda m: f"{m.group(1)}f(", body)
    return banner + _LITERAL.sub(lambda m: float_literal(float(m.group(1))), body)


_SPARSITY = re.compile(r"static const casadi_int casadi_s(\d+)\[\d+\] =\s*\{([^}]*)\};")


def stable_names(src: str) -> str:
    """Name casadi's sparsity tables by their content (casadi_s_8_1_1: a dense 8-vector),
    not by the order they were first used in, so that a model change that adds or removes
    one pattern leaves every function that does not use it unchanged, byte for byte."""
    names = {}
    for number, content in _SPARSITY.findall(src):
        values = [v.strip() for v in content.split(",")]
        tag = "_".join(values) if len(values) <= 8 else hashlib.sha256(
            ",".join(values).encode()).hexdigest()[:12]
        names[number] = f"s_{tag}"
    src = re.sub(r"\bcasadi_s(\d+)\b", lambda m: f"casadi_{names[m.group(1)]}", src)
    return re.sub(r"CASADI_PREFIX\(s(\d+)\)", lambda m: f"CASADI_PREFIX({names[m.group(1)]})",
                  src)


def casadi_sources(spec: Spec, code: CasadiCode) -> dict[str, str]:
    """``ehb_controller[_f32].c/.h`` from casadi, post-processed."""
    files = {}
    for precision in PRECISIONS.values():
        stem = precision.stem
        gen = ca.CodeGenerator(stem, {"with_header": True, "static_aux": True, "indent": 2})
        for f in code.functions[precision.name]:
            gen.add(f)
        c_src, h_src = _casadi_files(gen)
        c_src = stable_names(strict_c99(c_src.replace("#include <math.h>",
                                         f'#include <math.h>\n#include "{stem}.h"', 1)))
        guard = f"{stem.upper()}_H"
        h_src = f"#ifndef {guard}\n#define {guard}\n{h_src}\n#endif /* {guard} */\n"
        if precision is not DOUBLE:
            c_src, h_src = single_precision(c_src), single_precision(h_src)
        files[f"{stem}.c"] = f"{c_header(spec)}\n{c_src}"
        files[f"{stem}.h"] = f"{c_header(spec)}\n{h_src}"
    return files


def _casadi_files(gen: ca.CodeGenerator) -> tuple[str, str]:
    """casadi writes the header only to disk: generate into a scratch folder and read both."""
    with tempfile.TemporaryDirectory() as tmp:
        c_file = Path(tmp) / gen.generate(f"{tmp}/")
        return c_file.read_text(), c_file.with_suffix(".h").read_text()


def _define_block(title: str, prefix: str, names: list[str]) -> list[str]:
    """A comment and one index macro per name, then a blank line."""
    return [f"/* {title} */",
            *(f"#define {prefix}_{re.sub(r'[^A-Za-z0-9]', '_', n).upper()} {i}"
              for i, n in enumerate(names)), ""]


def _c_number(v: float) -> str:
    """A C99 constant for v (INFINITY from math.h for an absent limit)."""
    return "INFINITY" if v == float("inf") else repr(float(v))


def _initializer(values: list[float]) -> str:
    return "{ " + ", ".join(_c_number(v) for v in values) + " }"


def _state_names(spec: Spec) -> str:
    """The plant state in the header's comment: names, and for the gear train what they are."""
    if spec.plant.gear_train:
        return "x1 load angle, x2 load speed, x3 motor angle, x4 motor speed"
    return ", ".join(q.name for q in spec.plant.states)


def params_header(spec: Spec, z: Sizes) -> str:
    """Vector layouts (index macros) and the source model's values."""
    s = spec.strategies[FINITE_TIME]
    pc = [p.name for p in spec.controller_params]
    pp = [p.name for p in spec.plant.params]
    lines = [c_header(spec), "#ifndef EHB_PARAMS_H", "#define EHB_PARAMS_H", "",
             "#include <math.h> /* INFINITY: a parameter without a limit */", "",
             f"#define EHB_NX {z.n_x}    /* plant state x = ({_state_names(spec)}) */",
             f"#define EHB_NC {z.n_c}    /* controller state c */",
             f"#define EHB_NS {z.n_x + z.n_c}   /* closed-loop state s = (x, c) */",
             f"#define EHB_NALPHA {z.n_alpha} /* virtual controls alpha_2..alpha_{z.n_x} */",
             f"#define EHB_NPC {z.n_pc}  /* controller parameters p_c */",
             f"#define EHB_NPP {z.n_pp}   /* plant parameters p_p */",
             f"#define EHB_NQC {z.n_qc}  /* derived controller parameters q_c = "
             "ehb_controller_prepare(p_c) */",
             f"#define EHB_NQP {z.n_qp}  /* derived plant parameters q_p = "
             "ehb_plant_prepare(p_p) */", ""]
    lines += _define_block(f"controller state c ({', '.join(q.name for q in s.states)})",
                           "EHB_C", [q.name for q in s.states])
    symbols = "Table 1 symbols" if spec.plant.gear_train else "the model file's parameters"
    lines += _define_block(f"controller parameters p_c: the controller's plant model "
                           f"({symbols}), then the gains; the \"*\" strategy ignores "
                           f"s1..s{z.n_x} and r", "EHB_PC", pc)
    lines += _define_block(f"plant parameters p_p ({spec.plant.summary})",
                           "EHB_PP", pp)
    if spec.observer is not None:
        lines += _observer_block(spec)
    if spec.planned is not None:
        lines += _planned_block(spec)
    lines += ["/* The source model's values, as initializers: double p_c[EHB_NPC] = "
              "EHB_PC_DEFAULT; */",
              f"#define EHB_PC_DEFAULT {_initializer(spec.vector(spec.controller_params))}",
              f"#define EHB_PP_DEFAULT {_initializer(spec.vector(spec.plant.params))}",
              f"#define EHB_DT_DEFAULT {spec.values['dt']!r}",
              "/* the same as an ehb_params initializer (ehb_api.h): the fields are p_c's */",
              "#define EHB_PARAMS_DEFAULT EHB_PC_DEFAULT", "",
              "#endif /* EHB_PARAMS_H */", ""]
    return "\n".join(lines)


def _observer_block(spec: Spec) -> list[str]:
    """The output-feedback case's sizes, layouts and default observer parameters."""
    o = spec.observer
    assert o is not None
    names = [spec.plant.states[i].name for i in o.measured]
    return [f"#define EHB_NY {len(o.output)}    /* measured states y = ({', '.join(names)}) */",
            f"#define EHB_NPO {len(o.params)}  /* observer parameters p_o: the plant's, then "
            "the gains L (by row) */",
            f"#define EHB_NQO {2 * len(o.estimate) ** 2}  /* q_o = ehb_observer_matrices(p_o, "
            "T): Phi, Gamma by columns */",
            *[f"#define EHB_Y_{n.upper()} {k}" for k, n in enumerate(names)],
            f"#define EHB_Y_STATES {{ {', '.join(map(str, o.measured))} }}  /* the index in x "
            "of each y */", "",
            *_define_block("observer parameters p_o", "EHB_PO", [p.name for p in o.params]),
            f"#define EHB_PO_DEFAULT {_initializer(spec.vector(o.params))}", ""]


def _planned_block(spec: Spec) -> list[str]:
    """The planned strategy's sizes and the period its planner is generated for."""
    assert spec.planned is not None
    c = spec_settings(spec)
    states = ", ".join(q.name for q in spec.planned.law.states)
    return [f"#define EHB_PL_NC {len(spec.planned.law.states)}  /* the planned strategy's "
            f"state c = ({states}) */",
            f"#define EHB_PL_NW {c.blocks}  /* its plan w: one torque per block of "
            f"{c.block:g} s */",
            f"#define EHB_PL_PERIOD {c.period!r}  /* s: the sample period its planner is "
            "generated for */", ""]


def _measurements(n_x: int, real: str) -> str:
    """The sampled loop's measurement of each state: x1, x3, ... quantised to the encoder
    step q, x2, x4, ... with Gaussian noise (the gear train's angles and speeds; the
    sweep's sensor model)."""
    quantised = "      xm[{i}] = ({real})(q > 0 ? q * floor(x[{i}] / q + 0.5) : x[{i}]);\n"
    noisy = ("      xm[{i}] = ({real})(x[{i}] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) "
             ": 0.0));\n")
    return "".join((noisy if i % 2 else quantised).format(i=i, real=real) for i in range(n_x))


def _prototypes(block: str) -> list[str]:
    """The declarations of the functions defined in a C block."""
    return [m.strip() + ";" for m in re.findall(r"\n(long [^{;]*?\))\n\{", block)]


_OBSERVED = dict(PO_ARG="", PO_ROW="", OBS_DECL="", OBS_PREPARE="", OBS_UPDATE="")
"""The full-state sampled loop: every observer placeholder empty."""


def _observed_loop(spec: Spec, prefix: str, real: str) -> dict[str, str]:
    """The output-feedback sampled loop's parts: the controller sees the measured states
    (quantised or noisy as :func:`_measurements` makes them) and the observer's estimate
    of the rest; the observer takes the same measurement and the commanded u."""
    o = spec.observer
    assert o is not None
    prep, upd = f"{prefix}_observer_matrices", f"{prefix}_observer_step"
    decl = (f"  const {real}* oarg[MAX2({upd}_SZ_ARG, {prep}_SZ_ARG)];\n"
            f"  {real}* ores[MAX2({upd}_SZ_RES, {prep}_SZ_RES)];\n"
            f"  casadi_int oiw[MAX2(MAX2({upd}_SZ_IW, {prep}_SZ_IW), 1)];\n"
            f"  {real} ow[MAX2(MAX2({upd}_SZ_W, {prep}_SZ_W), 1)];\n"
            f"  {real} po[EHB_NPO], q_o[EHB_NQO], xh[EHB_NX] = {{0}}, xh_next[EHB_NX], "
            "ym[EHB_NY], to;\n")
    prepare = ("  for (i = 0; i < EHB_NPO; ++i) po[i] = (" + real + ")p_o[i];\n"
               "  to = dtc;\n  oarg[0] = po; oarg[1] = &to; ores[0] = q_o;\n"
               f"  if ({prep}(oarg, ores, oiw, ow, 0)) return -1;\n")
    update = ("      oarg[0] = xh; oarg[1] = ym; oarg[2] = &uc; oarg[3] = po; oarg[4] = q_o;\n"
              f"      ores[0] = xh_next;\n      if ({upd}(oarg, ores, oiw, ow, 0)) return -1;\n"
              "      for (i = 0; i < EHB_NX; ++i) xh[i] = xh_next[i];\n")
    return dict(PO_ARG=" const double* p_o,", PO_ROW=" p_o + r * EHB_NPO,", OBS_DECL=decl,
                OBS_PREPARE=prepare, OBS_UPDATE=update)


def _observed_measurements(spec: Spec, real: str) -> str:
    """y from the sensors (as :func:`_measurements` measures each state), x̂ = y on the
    measured states at the first sample, and the controller's input: y where measured,
    x̂ elsewhere."""
    o = spec.observer
    assert o is not None
    sensed = _measurements(len(spec.plant.states), real).splitlines(keepends=True)
    lines = [sensed[i].replace(f"xm[{i}] =", f"ym[{k}] =") for k, i in enumerate(o.measured)]
    lines += ["      (void)sigma_speed; /* used only where a speed is measured */\n",
              "      if (k == 0) {\n"]
    lines += [f"        xh[{i}] = ym[{k}];\n" for k, i in enumerate(o.measured)]
    lines += ["      }\n"]
    for i in range(len(spec.plant.states)):
        source = f"ym[{o.measured.index(i)}]" if i in o.measured else f"xh[{i}]"
        lines.append(f"      xm[{i}] = {source};\n")
    return "".join(lines)


def _filtered_controller(name: str, real: str) -> dict[str, str]:
    """The sampled loop's controller of a command-filtered strategy: c from
    ``controller_init`` at the first sample, then ``controller_update`` every sample."""
    update, init = f"{name}_controller_update", f"{name}_controller_init"
    return dict(
        F1=update, F2=init,
        STATE_DECL=f"  {real} c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];\n",
        UPDATE_BLOCK=("      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;\n"
                      "      if (k == 0) {\n"
                      "        carg[3] = q_c;\n"
                      "        cres[0] = c;\n"
                      f"        if ({init}(carg, cres, ciw, cw, 0)) return -1;\n"
                      "      }\n"
                      "      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;\n"
                      "      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;\n"
                      f"      if ({update}(carg, cres, ciw, cw, 0)) return -1;\n"
                      "      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];\n"))


def _planned_controller(prefix: str, real: str) -> dict[str, str]:
    """The sampled loop's controller of the planned strategy: the plan starts at the
    measured state (ξ = D̂ = 0, no plan, no lag); every sample ``pl_plan`` gives v and
    moves the plan, then ``pl_update`` gives u at the plan's state before the move.
    The planner's constants hold for one period: any other returns -2."""
    plan, update = f"{prefix}_pl_plan", f"{prefix}_pl_update"
    return dict(
        F1=plan, F2=update,
        STATE_DECL=(f"  {real} c[EHB_PL_NC] = {{0}}, c_next[EHB_PL_NC], m[EHB_NX], "
                    "m_next[EHB_NX], w[EHB_PL_NW] = {0}, w_next[EHB_PL_NW], ell = 0, "
                    "ell_next, v;\n"),
        UPDATE_BLOCK=("      if (k == 0) {\n"
                      "        if (fabs(dt * (double)every - EHB_PL_PERIOD) > "
                      "1e-9 * EHB_PL_PERIOD) return -2;\n"
                      "        for (i = 0; i < EHB_NX; ++i) m[i] = xm[i];\n"
                      "      }\n"
                      "      carg[0] = m; carg[1] = w; carg[2] = &ell; carg[3] = &yk; "
                      "carg[4] = &ydk;\n"
                      "      cres[0] = &v; cres[1] = m_next; cres[2] = w_next; "
                      "cres[3] = &ell_next;\n"
                      f"      if ({plan}(carg, cres, ciw, cw, 0)) return -1;\n"
                      "      carg[0] = xm; carg[1] = m; carg[2] = &v; carg[3] = c; "
                      "carg[4] = pc; carg[5] = &dtc;\n"
                      "      cres[0] = &uc; cres[1] = c_next;\n"
                      f"      if ({update}(carg, cres, ciw, cw, 0)) return -1;\n"
                      "      for (i = 0; i < EHB_PL_NC; ++i) c[i] = c_next[i];\n"
                      "      for (i = 0; i < EHB_NX; ++i) m[i] = m_next[i];\n"
                      "      for (i = 0; i < EHB_PL_NW; ++i) w[i] = w_next[i];\n"
                      "      ell = ell_next;\n"))


def simulate_sources(spec: Spec) -> dict[str, str]:
    functions, prototypes, sampled = [], [], []
    for precision in PRECISIONS.values():
        prefix = precision.prefix
        real = "casadi_real" if precision is DOUBLE else "casadi_float"
        for strategy in spec.strategies:
            name = f"{prefix}_{SHORT[strategy]}"
            block = fill(template("simulate_function.c.in"), NAME=name, REAL=real,
                         UPDATE=f"{name}_controller_update", PLANT=f"{prefix}_plant_step",
                         PREFIX=prefix)
            # sampled-data runs: the controller in this precision, the plant in double;
            # with [sensors], also on the measured states and the observer (output feedback)
            loops = [(f"{name}_sampled", _OBSERVED,
                      _measurements(len(spec.plant.states), real))]
            if spec.observer is not None:
                loops.append((f"{name}_of_sampled", _observed_loop(spec, prefix, real),
                              _observed_measurements(spec, real)))
            functions.append(block)
            prototypes += _prototypes(block)
            for loop_name, parts, measure in loops:
                loop = fill(template("sampled_function.c.in"), LOOP=loop_name, REAL=real,
                            PREFIX=prefix, PLANT="ehb_plant_step", MEASURE=measure,
                            **_filtered_controller(name, real), **parts)
                functions.append(loop)
                sampled += _prototypes(loop)
        if spec.planned is not None:  # the planned strategy: sampled runs, full state
            loop = fill(template("sampled_function.c.in"), LOOP=f"{prefix}_pl_sampled",
                        REAL=real, PREFIX=prefix, PLANT="ehb_plant_step",
                        MEASURE=_measurements(len(spec.plant.states), real),
                        **_planned_controller(prefix, real), **_OBSERVED)
            functions.append(loop)
            sampled += _prototypes(loop)
    head = c_header(spec)
    return {
        "ehb_simulate.c": fill(template("simulate.c.in"), HEADER=head,
                               FUNCTIONS="".join(functions)),
        "ehb_simulate.h": fill(template("simulate.h.in"), HEADER=head,
                               PROTOTYPES="\n".join(prototypes), SAMPLED="\n".join(sampled)),
    }


def _exponent_note(spec: Spec) -> str:
    """What the generated README says about the finite-time exponent r."""
    if any(p.name == "r" for p in spec.controller_params):
        return "The exponent r of the power terms is a parameter (`p.r`)."
    return (f"The exponent r = {spec.model_values['controller']['r']} of the power terms is "
            "part of this code (the model file writes it as a fraction, so |x|^r is a "
            "square-root chain): changing it needs regeneration.")


def generate(spec: Spec) -> dict[str, str]:
    """Every file of the generated folder, by name."""
    code = casadi_code(spec)
    files = casadi_sources(spec, code)
    files["ehb_params.h"] = params_header(spec, code.sizes)
    files |= simulate_sources(spec)
    files |= api_sources(spec)
    files["ehb_manifest.json"] = manifest(spec, code)
    files["example_main.c"] = fill(template("example_main.c.in"), HEADER=c_header(spec),
                                   LAYOUT=str(layout_version(spec)))
    files["Makefile"] = fill(template("Makefile.in"), HEADER=hash_header(spec),
                             CFLAGS=f"{CFLAGS} {FAST_FLAGS}")
    files["CMakeLists.txt"] = fill(template("CMakeLists.txt.in"), HEADER=hash_header(spec),
                                   VERSION=__version__)
    for precision, what in ((DOUBLE, "double precision"), (FLOAT32, "single precision")):
        files[f"{precision.prefix}.pc.in"] = fill(
            template("pc.in"), HEADER=hash_header(spec), NAME=precision.prefix,
            LIBRARY=precision.stem, VERSION=__version__,
                                      DESCRIPTION=f"EHB gear-train controller, {what}")
    files["README.md"] = fill(template("README.md.in"),
                              HEADER="<!-- " + " ".join(header_lines(spec)) + " -->",
                              EXPONENT=_exponent_note(spec))
    return files
