"""The gain search's parts: its space, its objectives, the model file it writes."""

from __future__ import annotations

import math
import tomllib
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from ehbfta.derivation.model import ModelError, load_model, parse_model, preset_path
from ehbfta.derivation.spec import build_spec, spec_of
from ehbfta.validate import paper
from ehbfta.validate.torque_limits import smallest_limit
from ehbfta.validate.tuning import modelfile
from ehbfta.validate.tuning.objectives import CLAIM_WEIGHT, claims, shortfall
from ehbfta.validate.tuning.search import search_space

from .helpers import preset_with, run_cli


@pytest.fixture(scope="module")
def space(deriv):
    return search_space(build_spec(deriv), tuple(deriv.model.gain_values()))


def test_every_point_of_the_space_is_a_valid_model(space, paper_model) -> None:
    rng = np.random.default_rng(0)
    source = preset_path().read_text()
    for z in rng.uniform(space.lower - 1, space.upper + 1, (200, len(space.names))):
        values = space.decode(z)
        assert all(2 * values[f"k{i}"] > values[f"l{i}"] for i in range(1, 5))
        assert min(values[f"eps{i}"] for i in (2, 3, 4)) >= 20 * paper_model.dt * (1 - 1e-12)
        modelfile.rewrite(source, values, "test", {"seed": 0})  # loads, or raises


def test_coordinates_round_trip(space, paper_model) -> None:
    values = paper_model.gain_values()
    back = space.decode(space.encode(values))
    assert all(back[n] == pytest.approx(values[n], rel=1e-12) for n in space.names)


def test_rewrite_keeps_a_fixed_r_and_writes_a_searched_one(paper_model) -> None:
    """The preset's r = "1/2" is not searched and stays a fraction; a number r is written."""
    source = preset_path().read_text()
    values = paper_model.gain_values() | {"r": 0.7}
    kept = parse_model(tomllib.loads(modelfile.rewrite(source, values, "c", {})))
    assert kept.gains.r == Fraction(1, 2)
    numeric = source.replace('r = "1/2"', "r = 0.6")
    written = parse_model(tomllib.loads(modelfile.rewrite(numeric, values, "c", {})))
    assert written.gains.r == 0.7 and isinstance(written.gains.r, float)


def test_the_smooth_power_term_is_kept_and_not_searched(paper_model, tmp_path) -> None:
    """A model with controller.delta keeps it through the tuner: δ is not a coordinate of
    the search, and the rewritten file still has it (the design would change otherwise)."""
    smooth = load_model(preset_with(tmp_path, controller__delta="0.01"))
    spec = spec_of(smooth)
    assert "delta" not in search_space(spec, tuple(smooth.gain_values())).names
    text = modelfile.rewrite(Path(smooth.source).read_text(), smooth.gain_values(), "c", {})
    assert parse_model(tomllib.loads(text)).gains.delta == 0.01


def test_rewrite_keeps_the_rest_of_the_file_and_records_provenance(paper_model) -> None:
    source = preset_path().read_text()
    values = paper_model.gain_values() | {"k1": 7.25, "l1": 0.125}
    text = modelfile.rewrite(source, values, "found by a test", {"command": "ehbfta tune"})
    model = parse_model(tomllib.loads(text))
    assert model.gains.k[0] == 7.25 and model.gains.l[0] == 0.125
    assert model.provenance == {"command": "ehbfta tune"}
    assert model.plant == paper_model.plant and "Table 1" in text
    assert text.splitlines().count("[provenance]") == 1 and "# found by a test" in text
    with pytest.raises(ModelError, match=r"controller.l\[1\]"):  # 2 k1 > l1 broken
        modelfile.rewrite(source, values | {"l1": 20.0}, "bad", {})


def test_the_paper_preset_reproduces_what_its_provenance_says(deriv, tmp_path: Path) -> None:
    from ehbfta.codegen.library import build
    spec = build_spec(deriv)
    score = claims(build(spec, tmp_path), spec, spec.values)
    assert score.reproduced == deriv.model.provenance["claims_reproduced"] == 6
    assert math.isclose(score.peak_u, deriv.model.provenance["peak_u"], rel_tol=1e-9)
    assert score.value < CLAIM_WEIGHT  # no claim fails


def test_shortfall_is_zero_exactly_for_a_reproduced_claim() -> None:
    band = next(c for c in paper.CLAIMS if c.key == "exp1 band finite_time")
    ok = paper.Verdict(band, "", paper.REPRODUCED, 1.5)
    near = paper.Verdict(band, "", paper.NOT_REPRODUCED, 2.5)
    far = paper.Verdict(band, "", paper.NOT_REPRODUCED, 100.0)
    assert shortfall(ok, {}) == 0 and 0 < shortfall(near, {}) < shortfall(far, {}) <= 1


def test_smallest_limit_is_the_start_of_the_last_reproducing_run() -> None:
    rows = [{"u_max": u, "claims": {"c": v}} for u, v in
            ((1, paper.REPRODUCED), (10, paper.NOT_REPRODUCED), (100, paper.REPRODUCED),
             (1000, paper.REPRODUCED))]
    assert smallest_limit({"rows": rows}, "c") == 100
    rows[-1]["claims"]["c"] = paper.DIVERGED
    assert smallest_limit({"rows": rows}, "c") is None


def test_tune_refuses_bad_options(tmp_path: Path) -> None:
    out = tmp_path / "t.toml"
    result = run_cli("tune", "--evaluations", "0", "--out", out)
    assert result.returncode == 2 and "--evaluations = 0: allowed 1 <= evaluations" in result.stderr
    result = run_cli("tune", "--objective", "tracking", "--out", out, "--build", tmp_path / "b")
    assert result.returncode == 2 and "plant.u_max is absent" in result.stderr
    assert not out.exists() and load_model().provenance["objective"] == "claims"


def test_the_registry_lists_the_derived_strategies() -> None:
    from ehbfta.base.names import STRATEGIES
    from ehbfta.derivation.derive import derive
    assert tuple(derive(load_model()).controllers) == STRATEGIES


def test_codegen_warns_when_the_gains_were_tuned_for_another_plant(tmp_path: Path) -> None:
    """The presets record the plant their gains were tuned for; J_l doubled is named in a
    warning (the command still works: the gains may still be usable)."""
    from .helpers import preset_with, run_cli

    same = run_cli("codegen", "--out", tmp_path / "a")
    assert same.returncode == 0 and "warning" not in same.stderr
    heavy = preset_with(tmp_path, "heavy.toml", plant__J_l="1.0")
    result = run_cli("codegen", "--model", heavy, "--out", tmp_path / "b")
    assert result.returncode == 0, result.stderr
    warning = next(line for line in result.stderr.splitlines() if "warning" in line)
    assert "tuned for another plant (J_l 0.5 -> 1.0)" in warning and "re-tune" in warning
