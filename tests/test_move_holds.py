"""Holds of single-part moves from the plan's own prefix sets (asgen.planning.move_holds).

Each move's count must equal the count of the moved order itself (``SupportChecker.holds``),
for every move of random orders, on the real models (the gripper stands on a few plates, the
WRS units on their base) and on a synthetic tower, and stability must be a function of the
placed set alone (the same set in any order gives the same answer).
"""

from __future__ import annotations

import numpy as np
import pytest

from asgen.model.load import load_assembly
from asgen.planning.holds import support_checker
from asgen.planning.move_holds import move_holds
from asgen.relations import compute_relations
from helpers import belt_drive_relations, real_model


def _relations(name: str):
    if name == "wrs2020_belt_drive":
        return belt_drive_relations()
    if name == "gripper":
        return compute_relations(
            load_assembly(real_model("online_robotics_gripper") / "gripper.step")
        )
    return compute_relations(load_assembly(real_model(name)))


@pytest.fixture(scope="module", params=["wrs2020_belt_drive", "wrs2019_surprise", "gripper"])
def checker(request: pytest.FixtureRequest):
    found = support_checker(_relations(request.param))
    assert found is not None
    return found


def _moved(order: np.ndarray, i: int, j: int) -> np.ndarray:
    return np.insert(np.delete(order, i), j, order[i])


def test_every_move_counts_the_holds_of_its_moved_order(checker) -> None:
    n = checker.n
    rng = np.random.default_rng(3)
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    for order in (np.arange(n), rng.permutation(n), rng.permutation(n)):
        moved = np.array([_moved(order, a, b) for a, b in zip(i.tolist(), j.tolist(), strict=True)])
        expected = checker.holds(moved).holds
        assert np.array_equal(move_holds(checker, order, i, j), expected)
        assert len(np.unique(expected)) > 1 or n < 20  # the orders tell moves apart


def test_stability_is_a_function_of_the_placed_set(checker) -> None:
    """Shuffling the parts placed before a step leaves that step's stability as it is."""
    n = checker.n
    rng = np.random.default_rng(5)
    order = rng.permutation(n)
    stable = checker.holds(order[None]).stable[0]
    for step in rng.integers(1, n, size=10).tolist():
        shuffled = order.copy()
        shuffled[: step + 1] = rng.permutation(order[: step + 1])
        assert checker.holds(shuffled[None]).stable[0, step] == stable[step]


def test_a_part_with_more_neighbours_than_a_mask_holds() -> None:
    """A plate on the table, 70 blocks on it and a plate on them (70 neighbours each: past
    the 62 bits of an integer mask): the top plate stands once blocks under both of its
    ends are placed. Counted part by part, still exact."""
    from asgen.planning.support import SupportChecker
    from asgen.relations.support import ContactSummary, SupportGeometry

    cubes = 70
    square = np.array([[0.0, 0, 0], [10, 0, 0], [10, 100, 0], [0, 100, 0]])  # 10 x 100
    up = np.tile([0.0, 0, 1], (4, 1))
    plate = square * [cubes, 1, 1]
    lows = [[10.0 * k, 0.0, 10.0] for k in range(cubes)]
    size = np.array([10.0, 100, 10])
    top = cubes + 1
    geometry = SupportGeometry(
        mass=[float(cubes)] + [1.0] * cubes + [float(cubes)],
        centre=[[5.0 * cubes, 50, 5]]
        + [np.add(low, size / 2).tolist() for low in lows]
        + [[5.0 * cubes, 50, 25]],
        bounds=[[[0, 0, 0], [10 * cubes, 100, 10]]]
        + [[low, np.add(low, size)] for low in lows]
        + [[[0, 0, 20], [10 * cubes, 100, 30]]],
        mass_source=("solid",) * (cubes + 2),
        table_height=0.0,
        table_parts=[0],
        table_contacts=(ContactSummary(plate, -up, -up),),
        pairs=[[0, k + 1] for k in range(cubes)] + [[k + 1, top] for k in range(cubes)],
        contacts=tuple(ContactSummary(square + low, up, up) for low in lows)
        + tuple(ContactSummary(square + np.add(low, [0, 0, 10]), up, up) for low in lows),
    )
    checker = SupportChecker.of(geometry)
    assert len(checker.neighbours(0)) == len(checker.neighbours(top)) == cubes > 62
    n = checker.n
    rng = np.random.default_rng(11)
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    ends = np.array([0, 1, cubes, top, *range(2, cubes)])  # the top on its two end blocks
    for order in (np.arange(n), rng.permutation(n), ends):
        pairs = zip(i.tolist(), j.tolist(), strict=True)
        moved = np.array([_moved(order, a, b) for a, b in pairs])
        expected = checker.holds(moved).holds
        assert np.array_equal(move_holds(checker, order, i, j), expected)
        assert len(np.unique(expected)) > 1
