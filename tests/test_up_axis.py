"""The up axis among the stable resting poses: the file's own axis, small parts left out."""

from __future__ import annotations

import pytest
import trimesh

from asgen.relations import RelationOptions, compute_relations
from asgen.relations.frame import NATIVE_MARGIN, choose_up
from asgen.relations.io import relations_from_json, relations_to_json
from asgen.synth.arm import robot_arm


def test_arm_on_its_base_plate_stands_up() -> None:
    arm = robot_arm()
    rel = compute_relations(arm)
    choice = rel.up_choice
    assert rel.frame.up == "+z" and choice is not None and choice.rule == "native"
    # Its side faces are wider than the base plate: the paper's rule alone lies it down.
    widest, area = choice.poses[0]
    assert widest != "+z" and dict(choice.poses)["+z"] < area
    assert choice.runner_up == (widest, area)
    assert choose_up([p.mesh for p in arm.parts]).up == widest  # no native axis: the widest


@pytest.mark.parametrize("small_parts", [False, True])
def test_small_parts_do_not_turn_the_arm_over(small_parts: bool) -> None:
    arm = robot_arm(small_parts=small_parts)
    meshes = [p.mesh for p in arm.parts]
    assert choose_up(meshes, "+z").up == "+z"
    # Without the arm's gripper (small parts too) the choice is the same.
    kept = [p.mesh for p in arm.parts if not p.name.startswith(("finger", "wrist"))]
    assert choose_up(kept, "+z").up == "+z"


def test_small_parts_would_turn_it_over_if_counted() -> None:
    """The levelling foot under the plate makes the base a low pyramid in the hull."""
    meshes = [p.mesh for p in robot_arm(small_parts=True).parts]
    assert choose_up(meshes, "+z", small_part=0.0).up != "+z"
    choice = choose_up(meshes, "+z")
    assert choice.ignored >= 5 and choice.up == "+z"


def test_native_axis_only_within_the_margin() -> None:
    tall = trimesh.creation.box([40, 40, 200])  # base 1600, sides 8000: a fifth
    assert NATIVE_MARGIN > 1600 / 8000
    assert choose_up([tall], "+z").up != "+z"
    stocky = trimesh.creation.box([40, 40, 100])  # base 1600, sides 4000: 0.4
    assert choose_up([stocky], "+z").up == "+z"
    assert choose_up([stocky], None).up != "+z"


def test_up_choice_is_kept_in_relations_json() -> None:
    rel = compute_relations(robot_arm())
    back = relations_from_json(relations_to_json(rel))
    assert back.up_choice is not None and rel.up_choice is not None
    assert back.up_choice.rule == "native" and back.up_choice.up == "+z"
    assert back.up_choice.runner_up is not None
    assert back.up_choice.runner_up[0] == rel.up_choice.runner_up[0]
    given = compute_relations(robot_arm(), RelationOptions(up="+x"))
    assert given.frame.up == "+x" and given.up_choice is None
