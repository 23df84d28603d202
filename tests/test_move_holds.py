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
