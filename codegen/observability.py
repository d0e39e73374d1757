"""Which sensors see the plant: local observability of each output set, branch by branch.

For measured states S the output is h = (x_j, j ∈ S).  The plant ẋ = F(x, u) is observable
at a point (locally, in the weak sense of Hermann and Krener, IEEE TAC 1977) when the map
of Lie derivatives O(x) = (h, L_F h, ..., L_F^{n−1} h) has rank n there.  A nonsmooth
element makes F piecewise: each branch (a dead zone's contact on either side and its gap;
a Coulomb element's sign) is its own smooth system, so the rank is taken per branch, with
every element on that branch.  The disturbances, unknown, are left out (an observer sees
the known model only); u is held at a sampled value (F is affine in it).

The rank is computed, not proved: the Jacobian of O (casadi, exact derivatives) is
evaluated at :data:`POINTS` random points of the branch and its singular values compared
with :data:`TOLERANCE` times the largest; the smallest rank found is reported.  A
structural loss of rank, such as the load side of the gear train inside its gap, where
the motor does not touch it, shows at every point.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass

import casadi as ca
import numpy as np
import sympy as sp

from ehbfta.derivation.observer import Branch, branches
from ehbfta.derivation.plant import Plant

from .sx import to_sx

POINTS = 3
TOLERANCE = 1e-9
TRIES = 2000
"""Random draws of the states (each in [−2, 2]) to find the points of a branch."""


@dataclass(frozen=True)
class Rank:
    """The rank of the Lie-derivative map of one sensor set on one branch."""

    sensors: tuple[str, ...]
    branch: str
    rank: int | None  # the smallest found over the points (None: no point found)
    n: int

    @property
    def observable(self) -> bool:
        return self.rank == self.n


def rank(plant: Plant, values: Mapping[str, float], sensors: tuple[str, ...],
         branch: Branch, seed: int = 0) -> Rank:
    """The rank of O's Jacobian for ``sensors`` on ``branch`` at the parameter ``values``."""
    n = len(plant.x)
    x, u = ca.SX.sym("x", n), ca.SX.sym("u")
    env = ({s: x[i] for i, s in enumerate(plant.x)} | {plant.u: u}
           | {p: ca.SX(values[p.name]) for p in plant.params if p.name in values})
    f = ca.vertcat(*[to_sx(r, env) for r in branch.rates])
    rows = []
    for name in sensors:
        lie = x[[s.name for s in plant.x].index(name)]
        for _ in range(n):
            rows.append(lie)
            lie = ca.jtimes(lie, x, f)  # L_F of the last row
    jac = ca.Function("lie_jacobian", [x, u], [ca.jacobian(ca.vertcat(*rows), x)])
    holds = sp.lambdify(plant.x, branch.condition.xreplace(
        {p: values[p.name] for p in plant.params if p.name in values}), "numpy")
    rng = np.random.default_rng(seed)
    found: list[int] = []
    for _ in range(TRIES):
        point = rng.uniform(-2.0, 2.0, n)
        if not bool(holds(*point)):
            continue
        singular = np.linalg.svd(np.asarray(jac(point, rng.uniform(-1.0, 1.0))),
                                 compute_uv=False)
        found.append(int(np.sum(singular > TOLERANCE * max(singular.max(), 1e-300))))
        if len(found) == POINTS:
            break
    return Rank(sensors, branch.name, min(found) if found else None, n)


def sensor_sets(plant: Plant) -> list[tuple[str, ...]]:
    """The sets the report checks: each state alone, and the output with each other."""
    names = [s.name for s in plant.x]
    return [(s,) for s in names] + [(names[0], s) for s in names[1:]]


def observability(plant: Plant, values: Mapping[str, float]) -> list[Rank]:
    """Every sensor set of :func:`sensor_sets` on every branch."""
    return [rank(plant, values, sensors, b) for sensors in sensor_sets(plant)
            for b in branches(plant)]


NOTE = (
    "Local observability from the measured states alone, by the rank of the map of Lie "
    "derivatives (h, L_F h, ..., L_F^{n−1} h) on each branch of the plant's nonsmooth "
    "elements, disturbances left out, at the model's values and random points of the "
    "branch (`codegen/observability.py`): the sensors an observer could work from.")


def lines(ranks: list[Rank]) -> list[str]:
    """One line per sensor set: observable on every branch, or where not (the rank)."""
    by_set: dict[tuple[str, ...], list[Rank]] = {}
    for r in ranks:
        by_set.setdefault(tuple(r.sensors), []).append(r)
    out = []
    for sensors, found in by_set.items():
        lost = [r for r in found if not r.observable]
        out.append(f"- {', '.join(sensors)}: " + (
            "observable on every branch" if not lost else "not observable on " + "; ".join(
                f"{r.branch} (rank {r.rank if r.rank is not None else '—'} of {r.n})"
                for r in lost)))
    return out


def section(plant: Plant, values: Mapping[str, float]) -> dict:
    """What derivation.json and derivation.md say of it: the note, the lines, the ranks."""
    ranks = observability(plant, values)
    return {"note": NOTE, "lines": lines(ranks), "ranks": [asdict(r) for r in ranks]}
