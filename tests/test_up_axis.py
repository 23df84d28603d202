"""The up axis among the stable resting poses: the file's own axis, small parts left out."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from asgen.relations import RelationOptions, compute_relations
from asgen.relations.frame import NATIVE_MARGIN, choose_up
from asgen.relations.io import relations_from_json, relations_to_json
from asgen.synth.arm import robot_arm


def test_arm_on_its_base_plate_stands_up() -> None:
    """Its side faces of the hull are wider than the base plate, but tilted in their axis
    frame: lying on its side it would touch the table at the plate's edge and the arm's top
    only, and tip over. Only the poses that stand on the horizontal table count."""
    arm = robot_arm()
    rel = compute_relations(arm)
    choice = rel.up_choice
    assert rel.frame.up == "+z" and choice is not None and choice.rule == "widest"
    assert choice.poses[0][0] == "+z" and {up for up, _ in choice.poses} <= {"+z", "-z"}
    assert choose_up([p.mesh for p in arm.parts]).up == "+z"  # no native axis: the same
    # the hull's widest face, tilted, is a side: the rule without the table lies it down
    sides = [p.mesh for p in arm.parts]
    hull = trimesh.convex.convex_hull(trimesh.util.concatenate(sides).vertices)
    widest = max(hull.facets_area)
    assert widest > dict(choice.poses)["+z"]
    assert rel.support is not None and len(rel.support.table_parts) >= 1


def test_a_tilted_hull_face_is_not_a_pose() -> None:
    """A wedge: a 100 x 40 base (z = 0), a 57.7 x 40 back (x = 0), a 115.5 x 40 slope
    rising 30 degrees and two 2887 mm^2 triangles (y = 0, 40). The slope is the widest
    face and the centre projects into it, and its normal (0.5, 0, 0.87) snaps to z: resting
    on it is "-z up". But in the -z frame the horizontal table touches the wedge along its
    top edge only, a line: it does not stand. The pose it stands in is its base, +z up."""
    length, depth = 100.0, 40.0
    rise = length * np.tan(np.radians(30.0))
    corners = [(0, 0, 0), (length, 0, 0), (0, 0, rise)]
    points = [(x, y, z) for x, _, z in corners for y in (0.0, depth)]
    wedge = trimesh.convex.convex_hull(np.array(points, float))
    choice = choose_up([wedge])
    assert choice.up == "+z" and choice.rule == "widest"
    assert dict(choice.poses)["+z"] == pytest.approx(length * depth)
    assert "-z" not in dict(choice.poses)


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
    assert back.up_choice.rule == rel.up_choice.rule == "widest" and back.up_choice.up == "+z"
    assert back.up_choice.runner_up is not None
    assert back.up_choice.runner_up[0] == rel.up_choice.runner_up[0]
    given = compute_relations(robot_arm(), RelationOptions(up="+x"))
    assert given.frame.up == "+x" and given.up_choice is None
