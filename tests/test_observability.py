"""Which sensors see the plant (codegen/observability.py): the rank of the Lie-derivative
map, branch by branch, against what the structure of each plant implies."""

from __future__ import annotations

from pathlib import Path

from ehbfta.codegen import observability as ob
from ehbfta.derivation.model import load_model, preset_path
from ehbfta.derivation.plant import build_plant

from .helpers import EXAMPLES


def _ranks(path: Path, values: dict | None = None) -> dict[tuple, dict[str, int | None]]:
    model = load_model(path)
    plant = build_plant(model.plant)
    found: dict[tuple, dict[str, int | None]] = {}
    for r in ob.observability(plant, model.plant_values() | (values or {})):
        found.setdefault(tuple(r.sensors), {})[r.branch] = r.rank
    return found


def test_the_motor_encoder_alone_cannot_see_the_load_inside_the_gap() -> None:
    """Inside the backlash gap D = 0: load and motor decouple, so the motor's angle sees
    (x3, x4) only, rank 2; in contact it sees all four; the load angle with the motor
    angle sees all four on every branch.  Speeds alone never give the angles of a plant
    whose forces do not depend on them (rank 3 in contact)."""
    ranks = _ranks(preset_path("actuator"))
    gap = next(b for b in ranks[("x3",)] if "0 < " in b)
    assert ranks[("x3",)][gap] == 2 and ranks[("x1",)][gap] == 2
    assert all(v == 4 for b, v in ranks[("x3",)].items() if b != gap)
    assert set(ranks[("x1", "x3")].values()) == {4}
    assert set(ranks[("x2",)].values()) == {1, 3}


def test_a_chain_is_seen_from_its_output_and_each_state_sees_what_follows_it() -> None:
    """In the order-8 chain ẋ_k = x_{k+1} + a sin x_k, the derivatives of x_k involve
    x_k..x_8 only: x_k alone gives rank 9 − k, the output x1 all eight."""
    ranks = _ranks(EXAMPLES / "chain8.toml")
    for k in range(1, 9):
        assert list(ranks[(f"x{k}",)].values()) == [9 - k], k


def test_a_spring_set_to_zero_decouples_the_flexible_joint() -> None:
    """The flexible joint: its spring couples link and motor, so every single sensor
    sees all four states on both signs of the friction; with k = 0 the motor angle sees
    only the motor (rank 2): the check sees the coupling, not a fixed answer."""
    coupled = _ranks(EXAMPLES / "flexible_joint.toml")
    assert all(set(v.values()) == {4} for v in coupled.values())
    loose = _ranks(EXAMPLES / "flexible_joint.toml", {"k": 0.0})
    assert set(loose[("x3",)].values()) == {2} and set(loose[("x1", "x3")].values()) == {4}
