"""The spec's JSON form (``derivation.json`` under ``spec``) reads back as the same spec."""

from __future__ import annotations

import json

import pytest

from ehbfta.derivation.derive import Derivation
from ehbfta.derivation.spec import FORMAT, Spec, build_spec, from_json, to_json


@pytest.fixture(scope="module")
def spec(deriv: Derivation) -> Spec:
    """The paper preset's spec."""
    return build_spec(deriv)


def test_round_trip(spec: Spec) -> None:
    data = json.loads(json.dumps(to_json(spec)))  # through the text a file holds
    back = from_json(data)
    assert to_json(back) == to_json(spec)
    assert back.model_digest == spec.model_digest
    assert back.model_source == spec.model_source
    assert back.model_values == spec.model_values
    assert back.values == spec.values
    assert back.plant == spec.plant
    assert back.controller_params == spec.controller_params
    assert list(back.strategies) == list(spec.strategies)
    assert {"finite_time", "star"} <= set(spec.strategies)
    for name, s in spec.strategies.items():
        b = back.strategies[name]
        assert b.assignments == s.assignments
        assert b.output == s.output and b.rates == s.rates and b.init == s.init
        # the symbols keep their assumptions (a Symbol("x", real=True) is not Symbol("x"))
        assert [x.assumptions0 for x in b.inputs] == [x.assumptions0 for x in s.inputs]
    assert back == spec


def test_other_format_refused(spec: Spec) -> None:
    data = to_json(spec) | {"format": FORMAT + "-other"}
    with pytest.raises(ValueError, match="not a"):
        from_json(data)


def test_a_model_outside_the_project_is_named_by_its_full_path(tmp_path) -> None:
    """The banner's regenerate command must find the file from anywhere: a user's model
    is recorded with its absolute path, a preset relative to the project."""
    from ehbfta.codegen.banner import header_lines
    from ehbfta.derivation.model import load_model, preset_path
    from ehbfta.derivation.spec import spec_of

    mine = tmp_path / "sub" / "mine.toml"
    mine.parent.mkdir()
    mine.write_text(preset_path().read_text())
    lines = header_lines(spec_of(load_model(mine)))
    assert f"--model {mine.resolve().as_posix()} --out" in lines[0]
    assert f"Source model: {mine.resolve().as_posix()}, sha256" in lines[2]
    assert "Source model: derivation/presets/paper.toml," in header_lines(
        spec_of(load_model()))[2]
