"""Support decided from earlier balances (asgen.planning.part_balance) equals solving each one.

Support is monotone in the placed neighbours, a balance names the neighbours that carry the
part and a failed one gives a Farkas certificate: the inferred answers must be the answers of
solving every mask, whatever order the masks are asked in, on synthetic parts whose answers
follow by hand and on the real models.
"""

from __future__ import annotations

import numpy as np
import pytest

from asgen.model.load import load_assembly
from asgen.planning.part_balance import PartBalance, PartContacts
from asgen.planning.support import SupportChecker
from asgen.relations import compute_relations
from helpers import belt_drive_relations, real_model

FLOOR = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
DOWN = np.tile([0.0, 0, -1], (4, 1))


def _part(points, normals, owner, infer: bool = True) -> PartBalance:
    contacts = PartContacts(
        np.asarray(points, float),
        np.asarray(normals, float),
        np.asarray(owner, np.int64),
        np.array([0.5, 0.5, 0.5]),
        1.0,
    )
    return PartBalance(contacts, 0.0, 0.01, 8, infer)


def test_a_supporting_balance_decides_its_supersets() -> None:
    """A block on neighbour 0 (a plate under it) beside walls 1..4: once {0} is solved,
    every mask with 0 is supported without another solve."""
    walls = [[1.0, 0.5, 0.5], [0, 0.5, 0.5], [0.5, 1, 0.5], [0.5, 0, 0.5]]
    sideways = [[1.0, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0]]
    part = _part([*FLOOR, *walls], [*DOWN, *sideways], [0, 0, 0, 0, 1, 2, 3, 4])
    assert part.supported(0b00001)
    assert all(part.supported(mask) for mask in range(1, 32, 2))
    assert part.solves == 1
    assert not any(part.supported(mask) for mask in range(0, 32, 2))  # walls cannot lift it


def test_a_failed_balance_decides_the_neighbours_against_it() -> None:
    """Walls push sideways only: the certificate of the empty mask (no lift) fails every
    mask of walls, but not one with the plate under it."""
    walls = [[1.0, 0.5, 0.5], [0, 0.5, 0.5], [0.5, 1, 0.5]]
    sideways = [[1.0, 0, 0], [-1, 0, 0], [0, 1, 0]]
    part = _part([*walls, *FLOOR], [*sideways, *DOWN], [0, 1, 2, 3, 3, 3, 3])
    assert not part.supported(0b0000)
    assert not part.supported(0b0111)
    assert part.solves == 1
    assert part.supported(0b1000)
    assert part.solves == 2


def test_a_tilted_part_fails_until_the_second_support() -> None:
    """Centre over the edge of one plate (neighbour 0) and a second plate (neighbour 1)
    beyond it: neither alone carries it, both do; a wall (neighbour 2) never helps."""
    left = FLOOR * [0.5, 1, 1]  # x in [0, 0.5]: the centre x = 0.5 lies on its edge
    right = FLOOR * [0.5, 1, 1] + [0.6, 0, 0]
    wall = [[0.5, 1.0, 0.5]]
    points = [*left, *right, *wall]
    normals = [*DOWN, *DOWN, [0.0, 1, 0]]
    owner = [0] * 4 + [1] * 4 + [2]
    part, reference = _part(points, normals, owner), _part(points, normals, owner, False)
    for mask in (0b100, 0b001, 0b101, 0b010, 0b110, 0b011, 0b111, 0b000):
        assert part.supported(mask) == reference.supported(mask), mask
    assert [reference.supported(m) for m in range(8)] == [
        False, False, False, True, False, False, False, True,
    ]  # fmt: skip
    assert part.solves < reference.solves


@pytest.mark.parametrize("name", ["wrs2020_belt_drive", "wrs2019_surprise", "gripper"])
def test_inferred_support_equals_solved_support_on_real_models(name: str) -> None:
    """Every part, random masks in a random order: inferred and solved answers agree."""
    if name == "wrs2020_belt_drive":
        rel = belt_drive_relations()
    elif name == "gripper":
        rel = compute_relations(
            load_assembly(real_model("online_robotics_gripper") / "gripper.step")
        )
    else:
        rel = compute_relations(load_assembly(real_model(name)))
    assert rel.support is not None
    fast = SupportChecker.of(rel.support, rel.kinds)
    slow = SupportChecker.of(rel.support, rel.kinds, infer=False)
    rng = np.random.default_rng(7)
    asked = 0
    for k in range(rel.n):
        degree = len(fast.neighbours(k))
        masks = rng.integers(0, 1 << degree, size=min(1 << degree, 40)) if degree else [0]
        for mask in [*masks.tolist(), (1 << degree) - 1, 0] if degree else [0]:
            assert fast._supported(k, mask) == slow._supported(k, mask), (rel.names[k], mask)
            asked += 1
    assert fast.solves <= slow.solves
    assert asked > rel.n
