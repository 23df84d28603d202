"""Threaded fasteners: recognised by name, shape and thread; read as inserted along their axis."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from asgen.directions import DIRECTIONS, MOTIONS
from asgen.model import Assembly, Part
from asgen.relations import RelationOptions, compute_relations
from asgen.relations.fasteners import role_from_name, screw_shape
from asgen.relations.free import translation_free
from asgen.synth.fasteners import (
    bolted_joint,
    hex_nut,
    plate_with_hole,
    screw_in_tapped_block,
    tapped_block,
    threaded_screw,
)
from helpers import check_identities


def labels(flags: np.ndarray, names: tuple[str, ...] = DIRECTIONS) -> list[str]:
    return [names[k] for k in np.flatnonzero(flags)]


@pytest.mark.parametrize(
    ("name", "role"),
    [
        ("M3x20:1", "screw"),
        ("M2.5 x 8", "screw"),
        ("bolt_m6", "screw"),
        ("Zylinderschraube ISO 4762 M4x12", "screw"),
        ("vis CHC M5", "screw"),
        ("tornillo", "screw"),
        ("DIN 912 M3", "screw"),
        ("BS EN ISO 7045 - M2 x 4 - Z - 4S:1", "screw"),
        ("M3 Locknut:4", "nut"),
        ("Sechskantmutter M3", "nut"),
        ("écrou M4", "nut"),
        ("tuerca", "nut"),
        ("ISO 4032 M6", "nut"),
        ("M3 Washer:12", "washer"),
        ("Unterlegscheibe", "washer"),
        ("rondelle", "washer"),
        ("DIN 125 A 3.2", "washer"),
        ("washer for screw", "screw"),  # the last role word decides
    ],
)
def test_fastener_names_in_several_languages(name: str, role: str) -> None:
    assert role_from_name(name) == role


@pytest.mark.parametrize(
    "name",
    ["08_shaft", "lead_screw", "ball screw", "Laserteil 3:1", "M3", "14_idler_pin", "ISO 9001"],
)
def test_names_that_are_not_fasteners(name: str) -> None:
    assert role_from_name(name) is None


@pytest.mark.parametrize("thread", [False, True])
@pytest.mark.parametrize("angle", [0.0, 35.0, 90.0])
def test_screw_shape_in_any_orientation(thread: bool, angle: float) -> None:
    screw = threaded_screw(thread=thread)
    turn = trimesh.transformations.rotation_matrix(np.radians(angle), [1.0, 0.5, 0.0])
    screw.apply_transform(turn)
    shape = screw_shape(screw)
    assert shape is not None
    head = turn[:3, :3] @ [0.0, 0.0, 1.0]  # the head is on +z before the turn
    assert shape.axis @ head == pytest.approx(1.0, abs=1e-3)
    assert shape.head_radius == pytest.approx(2.75, rel=0.02)


def test_pins_nuts_plates_and_bent_wires_are_not_screw_shaped() -> None:
    pin = trimesh.creation.cylinder(radius=1.5, height=12, sections=32)
    bent = trimesh.boolean.union(
        [trimesh.creation.box([20, 2, 2]), trimesh.creation.box([2, 2, 12])], engine="manifold"
    )
    for mesh in (pin, hex_nut(), plate_with_hole(), trimesh.creation.icosphere(), bent):
        assert screw_shape(mesh) is None


@pytest.mark.parametrize("thread", [False, True], ids=["plain", "thread"])
@pytest.mark.parametrize("closed", [True, False], ids=["closed", "open"])
def test_screw_with_drawn_thread_in_tapped_hole(thread: bool, closed: bool) -> None:
    """0.2 mm thread overlap, modelled helix or plain cylinder, watertight or not."""
    model = screw_in_tapped_block(overlap=0.2, thread=thread, closed=closed)
    assert model.parts[1].mesh.is_watertight == closed
    rel = compute_relations(model)
    check_identities(rel)
    block, screw = rel.index("block"), rel.index("screw")
    # Free along its axis in the sense it comes out, blocked across and into the block.
    assert labels(rel.free[:, screw, block]) == ["+z"]
    assert rel.insertion[screw, block] and rel.insertion_axis[screw, block] == 2
    assert not rel.insertion[block, screw]
    # Locally: out along the axis and the turns about it are free, nothing else.
    assert labels(rel.cfree[:, screw, block], MOTIONS) == ["+z", "+rz", "-rz"]
    (fastener,) = rel.fasteners
    assert (fastener.part, fastener.role, fastener.axis) == ("screw", "screw", "z")
    assert fastener.why == ("name", "shape", "thread") and fastener.threads == ("block",)
    assert not any("overlap by" in w for w in rel.warnings)  # read as a thread, not an overlap


def test_a_modelled_thread_cannot_shrink_out_of_its_hole() -> None:
    """Why the shank is reduced: shrinking the screw by the overlap leaves its crests stuck."""
    model = screw_in_tapped_block(overlap=0.2, thread=True)
    block, screw = (p.mesh for p in model.parts)
    assert not translation_free(screw, block, [0, 0, 1], 0.2 + 0.01, spacing=0.07)
    plain = screw_in_tapped_block(overlap=0.2, thread=False).parts[1].mesh
    assert translation_free(plain, block, [0, 0, 1], 0.2 + 0.01, spacing=0.07)


def test_thread_alone_makes_a_fastener() -> None:
    """No telling name: the shape and the thread say screw."""
    rel = compute_relations(screw_in_tapped_block(thread=True, name="part_7"))
    (fastener,) = rel.fasteners
    assert fastener.part == "part_7" and fastener.why == ("shape", "thread")
    assert labels(rel.free[:, 1, 0]) == ["+z"] and rel.insertion[1, 0]


@pytest.mark.parametrize("thread", [False, True], ids=["plain", "thread"])
def test_nut_on_bolt_with_thread_overlap(thread: bool) -> None:
    rel = compute_relations(bolted_joint(thread=thread))
    check_identities(rel)
    lower, upper, bolt, washer, nut = (rel.index(n) for n in rel.names)
    # The bolt leaves the plates along +z only; it is inserted into both.
    for plate in (lower, upper):
        assert labels(rel.free[:, bolt, plate]) == ["+z"]
        assert rel.insertion[bolt, plate] and rel.insertion_axis[bolt, plate] == 2
    # The nut (0.2 mm into the thread) and the washer come off the bolt's tip only, and are
    # put onto the bolt: the nut is the peg.
    for onto in (nut, washer):
        assert labels(rel.free[:, onto, bolt]) == ["-z"]
        assert rel.insertion[onto, bolt] and not rel.insertion[bolt, onto]
        assert rel.insertion_axis[onto, bolt] == 2
    roles = {f.part: (f.role, f.why, f.threads) for f in rel.fasteners}
    assert roles == {
        "bolt": ("screw", ("name", "shape", "thread"), ("nut",)),
        "washer": ("washer", ("name",), ()),
        "nut": ("nut", ("name", "thread"), ("bolt",)),
    }
    assert rel.overlap[bolt, nut] > 0.15  # the overlap is still reported as drawn


def test_roles_come_from_shape_and_thread_without_names() -> None:
    """Neutral names: the bolt is a screw by shape and thread, the nut small beside it on the
    thread; the washer, which nothing says is a fastener, keeps the geometric reading."""
    names = ("p1", "p2", "p3", "p4", "p5")
    rel = compute_relations(bolted_joint(thread=True, names=names))
    roles = {f.part: (f.role, f.why) for f in rel.fasteners}
    assert roles == {"p3": ("screw", ("shape", "thread")), "p5": ("nut", ("thread",))}
    assert rel.insertion[4, 2] and rel.insertion[2, 3]  # nut onto bolt; bolt into the washer


def test_oblique_screw_is_read_but_not_taken_for_a_rotation() -> None:
    """Along no assembly axis, the sweeps (axis directions only) cannot free the screw."""
    turn = trimesh.transformations.rotation_matrix(np.radians(30), [1.0, 0.0, 0.0])
    parts = []
    for part in screw_in_tapped_block(thread=True).parts:
        mesh = part.mesh.copy()
        mesh.apply_transform(turn)
        parts.append(Part(part.name, mesh))
    rel = compute_relations(Assembly(tuple(parts)), RelationOptions(up="+z"))
    (fastener,) = rel.fasteners
    assert fastener.axis is None and fastener.threads == ("block",)
    assert rel.manual == () and rel.kinds == ("rigid", "rigid")


def test_fasteners_come_after_the_parts_they_join() -> None:
    """Alpha asks for it: a bolt after its plates, its washer and nut after the bolt."""
    from asgen.planning import PlanOptions, plan
    from asgen.planning.fastening import fasteners_last

    options = PlanOptions(runs=2, generations=20)
    rel = compute_relations(bolted_joint(thread=True, bolts=3))
    front = plan(rel, options)
    assert front.exact is not None  # the front is the exact one (11 parts)
    best = fasteners_last(rel, front.best_plan.order)
    assert best.fasteners == 9 and best.late == ()
    # One bolt: the plan best in the insertion objective puts all three last; the best plan
    # overall puts the lower plate onto the bolt, which lowers H (an objective says so).
    rel = compute_relations(bolted_joint(thread=True))
    front = plan(rel, options)
    top = max(front.plans, key=lambda p: (p.insertion, p.constraint))
    assert fasteners_last(rel, top.order).late == ()
    assert fasteners_last(rel, front.best_plan.order).late == ("bolt",)
    assert front.best_plan.constraint > top.constraint


def test_a_tube_pressed_into_a_bore_is_no_screw() -> None:
    """A spacer drawn 0.2 mm into its bore is a thin shell round an axis as a thread is, but
    its axis runs through its bore, not through material: no thread reading, no fastener.
    Its overlap is shrunk away as any pair's: it slides out of the through hole both ways."""
    block = Part("block", tapped_block(hole_radius=1.3))
    outer = trimesh.creation.cylinder(radius=1.5, height=12.0, sections=48)
    bore = trimesh.creation.cylinder(radius=0.8, height=14.0, sections=48)
    tube = trimesh.boolean.difference([outer, bore], engine="manifold")
    tube.apply_translation([0.0, 0.0, -4.0])
    rel = compute_relations(Assembly((block, Part("spacer", tube))), RelationOptions(up="+z"))
    check_identities(rel)
    assert rel.fasteners == ()
    assert labels(rel.free[:, 1, 0]) == ["+z", "-z"]
    assert rel.insertion[1, 0] and rel.insertion_axis[1, 0] == 2
