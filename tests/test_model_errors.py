"""Bad model files: one line naming the field and the allowed range, exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from ehbfta.derivation.model import ModelError, load_model
from ehbfta.derivation.spec import spec_of

from .helpers import TABLES, preset_with, run_cli

BAD = {
    "malformed": ({}, "malformed TOML"),
    "unknown key": ({"plant__J_x": "1.0"}, "unknown key [plant] 'J_x'"),
    "missing key": ({"plant__J_l": None}, "missing key plant.J_l"),
    "zero inertia": ({"plant__J_m": "0.0"}, "plant.J_m = 0.0: allowed > 0"),
    "negative stiffness": ({"plant__h": "-0.2"}, "plant.h = -0.2: allowed > 0"),
    "zero filter constant": ({"controller__eps": "[0.005, 0.0, 0.005]"},
                             "controller.eps[3] = 0.0: allowed > 0"),
    "r too large": ({"controller__r": "1.0"}, "controller.r = 1.0: allowed 0 < r < 1"),
    "r zero": ({"controller__r": "0.0"}, "controller.r = 0.0: allowed 0 < r < 1"),
    "r not dyadic": ({"controller__r": '"1/3"'},
                     "controller.r = '1/3': allowed 0 < r < 1 (finite-time power): a number, "
                     'or an exact fraction "p/q" with q in {2, 4, 8, 16}'),
    "r fraction too large": ({"controller__r": '"5/4"'}, "controller.r = '5/4': allowed 0 < r"),
    "r text": ({"controller__r": '"0.5"'}, "controller.r = '0.5': allowed 0 < r < 1"),
    "2k <= l": ({"controller__l": "[0.1, 450.0, 0.1, 0.1]"},
                "controller.l[2] = 450.0: allowed l_2 < 2 k_2"),
    "text for a number": ({"plant__N0": '"five"'}, "plant.N0 = 'five': allowed a finite number"),
    "short vector": ({"controller__k": "[1.0, 2.0]"},
                     "controller.k = [1.0, 2.0]: allowed a list of 4"),
    "unknown dead zone": ({"dead_zone__model": '"sticky"'}, "dead_zone.model = 'sticky'"),
    "step beyond filter": ({"simulation__dt": "0.01"}, "simulation.dt = 0.01: allowed 0 < dt <"),
}


@pytest.mark.parametrize("case", BAD)
def test_bad_model_file(case: str, tmp_path: Path) -> None:
    edits, message = BAD[case]
    path = preset_with(tmp_path, source=TABLES, **edits)
    if case == "malformed":
        path.write_text(path.read_text().replace("[plant]", "[plant"))
    with pytest.raises(ModelError) as err:
        load_model(path)
    assert message in str(err.value)
    out = tmp_path / "out"
    result = run_cli("derive", "--model", path, "--out", out)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out-")]


def test_missing_model_file(tmp_path: Path) -> None:
    result = run_cli("derive", "--model", tmp_path / "nope.toml", "--out", tmp_path / "o")
    assert result.returncode == 2 and "cannot read model file" in result.stderr


def test_the_preset_is_accepted(paper_model) -> None:
    assert paper_model.gains.r < 1 and spec_of(paper_model).plant.gear_train == "unilateral"


def test_a_fraction_r_is_fixed_in_the_code_and_a_number_is_a_parameter(paper_model) -> None:
    """r = "1/2" (the presets) is substituted into the spec and leaves p_c; r = 0.5 written
    as a number stays a runtime parameter; the model digests differ."""
    import dataclasses
    from fractions import Fraction


    assert paper_model.gains.r == Fraction(1, 2)
    runtime = dataclasses.replace(paper_model, gains=dataclasses.replace(paper_model.gains,
                                                                         r=0.5))
    fixed, free = spec_of(paper_model), spec_of(runtime)
    assert "r" not in {p.name for p in fixed.controller_params}
    assert "r" in {p.name for p in free.controller_params}
    law = dict(fixed.strategies["finite_time"].assignments)
    assert not any(e.has(sp.Symbol("r", positive=True)) for e in law.values())
    assert fixed.values["r"] == 0.5 and paper_model.digest() != runtime.digest()
    from ehbfta.base.errors import UserError
    from ehbfta.validate.runner import parameter_vectors
    assert len(parameter_vectors(fixed, fixed.values | {"r": 0.5})[0]) == len(
        fixed.controller_params)
    with pytest.raises(UserError, match=r"r = 0\.7: fixed at 0\.5 in the generated code"):
        parameter_vectors(fixed, fixed.values | {"r": 0.7})  # the code would ignore it
    assert parameter_vectors(free, free.values | {"r": 0.7})[0][
        [p.name for p in free.controller_params].index("r")] == 0.7
