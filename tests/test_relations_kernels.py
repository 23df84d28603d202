"""The pair kernels on their own: contact, sweep, motions, frame, erosion."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from asgen.model import Assembly, Part
from asgen.relations import compute_relations
from asgen.relations.contact import find_contact
from asgen.relations.frame import find_up_axis
from asgen.relations.free import translation_free
from asgen.relations.geometry import prepare_part
from asgen.relations.motions import constraint_free
from asgen.synth.rigid import pin_in_plate, stacked_boxes


def test_find_contact_of_stacked_boxes() -> None:
    bottom, top = (p.mesh for p in stacked_boxes().parts)
    patch = find_contact(top, bottom, tol=0.05)
    assert patch is not None and patch.depth == 0.0
    np.testing.assert_allclose(patch.points[:, 2], 10.0, atol=1e-6)
    np.testing.assert_allclose(
        patch.normals[patch.facing], [[0, 0, -1]] * patch.facing.sum(), atol=1e-9
    )
    assert patch.from_a.any() and (~patch.from_a).any()
    reverse = patch.reversed()
    assert (reverse.normals == -patch.normals).all()
    assert constraint_free(patch, np.eye(3)).sum() == 7
    assert (
        constraint_free(reverse, np.eye(3)) == constraint_free(patch, np.eye(3))[np.arange(12) ^ 1]
    ).all()


def test_find_contact_respects_the_tolerance() -> None:
    bottom, top = (p.mesh for p in stacked_boxes().parts)
    lifted = top.copy()
    lifted.apply_translation([0, 0, 0.2])
    assert find_contact(lifted, bottom, tol=0.1) is None
    patch = find_contact(lifted, bottom, tol=0.3)
    assert patch is not None and patch.gap == pytest.approx(0.2, abs=1e-4)


def test_overlap_depth_and_added_penetration() -> None:
    bottom, top = (p.mesh for p in stacked_boxes(overlap=0.5).parts)
    patch = find_contact(top, bottom, tol=0.05)
    assert patch is not None and patch.depth == pytest.approx(0.5, abs=1e-4)
    # Sliding off sideways adds no penetration once the tolerance covers the overlap ...
    assert translation_free(top, bottom, [1, 0, 0], tol=0.55)
    # ... but with a tolerance below it, the existing overlap would block the slide.
    assert not translation_free(top, bottom, [1, 0, 0], tol=0.05)
    assert not translation_free(top, bottom, [0, 0, -1], tol=0.55)
    assert translation_free(top, bottom, [0, 0, 1], tol=0.55)


def test_translation_free_pin() -> None:
    plate, pin = (p.mesh for p in pin_in_plate(blind=True).parts)
    assert translation_free(pin, plate, [0, 0, 1], tol=0.03)
    assert not translation_free(pin, plate, [0, 0, -1], tol=0.03)
    assert not translation_free(pin, plate, [1, 0, 0], tol=0.03)
    assert translation_free(plate, pin, [0, 0, -1], tol=0.03)


def test_erosion_shrinks_and_stays_inside_thin_walls() -> None:
    box = trimesh.creation.box([10, 20, 30])
    part = prepare_part(box, 1.0, np.random.default_rng(0))
    points = part.eroded_points(1.0)
    np.testing.assert_allclose(points.min(axis=0), [-4, -9, -14], atol=1e-3)
    np.testing.assert_allclose(points.max(axis=0), [4, 9, 14], atol=1e-3)
    plate = trimesh.creation.box([20, 20, 1])
    thin = prepare_part(plate, 1.0, np.random.default_rng(0)).eroded_points(2.0)
    assert np.abs(thin[:, 2]).max() < 0.5


def test_erosion_of_a_triangle_soup_shrinks_from_every_face() -> None:
    box = trimesh.creation.box([10, 20, 30])
    soup = trimesh.Trimesh(box.triangles.reshape(-1, 3), np.arange(36).reshape(-1, 3),
                           process=False)  # fmt: skip
    points = prepare_part(soup, 1.0, np.random.default_rng(0)).eroded_points(1.0)
    np.testing.assert_allclose(points.min(axis=0), [-4, -9, -14], atol=1e-3)
    np.testing.assert_allclose(points.max(axis=0), [4, 9, 14], atol=1e-3)


def test_up_axis() -> None:
    assert find_up_axis([trimesh.creation.box([100, 10, 50])]) == "+y"
    assert find_up_axis([trimesh.creation.box([10, 10, 10])]) == "+z"
    # An L: the long leg (80 x 40) is the widest stable face; the post's side (40 x 20) and
    # the hull's slanted face (76.5 x 40 when the post is 15 tall) are smaller.
    leg = trimesh.creation.box([80, 40, 5])
    post = trimesh.creation.box([5, 40, 15])
    post.apply_translation([37.5, 0, 10])
    assert find_up_axis([leg, post]) == "+z"
    # A taller post makes the slanted hull face (80.8 x 40) the widest stable face, and it
    # snaps to -z; but in the -z frame the table is horizontal, and the L would rest on the
    # post's end and tip over: it stands on its leg, +z.
    tall = trimesh.creation.box([5, 40, 30])
    tall.apply_translation([37.5, 0, 17.5])
    assert find_up_axis([leg, tall]) == "+z"


def test_non_watertight_part_is_warned_once() -> None:
    bottom, top = (p.mesh for p in stacked_boxes().parts)
    opened = top.copy()
    opened.update_faces(np.arange(len(opened.faces)) != 0)
    assert not opened.is_watertight
    rel = compute_relations(Assembly((Part("bottom", bottom), Part("top", opened))))
    assert sum("'top' is not watertight" in w for w in rel.warnings) == 1
    assert rel.contact[0, 1] and rel.C[0, 1] == 5
