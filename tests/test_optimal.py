"""The physical benchmark: the optimiser respects the limit, its replay on the true plant
agrees with what it predicted, and a wrong plant model is caught by the replay."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ehbfta.derivation.derive import derive
from ehbfta.derivation.spec import build_spec
from ehbfta.validate import optimal
from ehbfta.validate.experiments import Experiment, ramp
from ehbfta.validate.runner import build, run

SHORT = Experiment("short", "ramp to 1 rad in 1 s, 1.2 s long", "-", ramp, 1.2)
U_MAX = 20.0


@pytest.fixture(scope="module")
def limited(paper_model):
    model = dataclasses.replace(paper_model, plant=dataclasses.replace(paper_model.plant,
                                                                        u_max=U_MAX))
    return build_spec(derive(model))


@pytest.fixture(scope="module")
def best(limited) -> optimal.Benchmark:
    return optimal.benchmark(limited, SHORT, U_MAX)


def test_benchmark_respects_the_limit_and_replays_as_predicted(best) -> None:
    assert best.window is None  # a custom experiment: ∫ e1² only
    assert np.abs(best.u).max() <= U_MAX * (1 + 1e-6)
    assert best.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    # the optimiser's peak error on its grid and the replay's on the true plant agree
    assert best.max_e1 == pytest.approx(best.optimiser_max_e1, rel=0.05)



def test_benchmark_beats_the_feedback_controller(limited, best, tmp_path) -> None:
    """With full preview and the same limit, the best torque history tracks better than
    the saturation-aware controller (which is one torque history within the limit)."""
    lib = build(limited, tmp_path)
    r = run(lib, limited, SHORT, "saturated")
    assert np.abs(r.u).max() <= U_MAX
    assert best.rms_e1 < float(np.sqrt(np.mean(r.e1 ** 2)))


def test_replay_catches_a_wrong_plant_model(limited, best) -> None:
    """Optimised for a plant with a doubled load inertia, the torques miss on the true one."""
    wrong = dataclasses.replace(limited, values=limited.values | {"J_l": 2 * limited.values["J_l"]})
    sol = optimal.optimise(wrong, SHORT, U_MAX)
    predicted = sol.bound
    x = optimal.replay(limited, SHORT, sol.u, limited.values["dt"])
    t = np.arange(len(x)) * limited.values["dt"]
    replayed = float(np.abs(x[:, 0] - SHORT.reference(t)[0]).max())
    assert replayed > 3 * predicted
