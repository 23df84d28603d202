"""Threaded fasteners and the joints they make, with hand-derivable relations.

A screw is drawn as CAD tools draw it: a head and a shank whose thread is either modelled (a
helical V profile between the minor and the major radius, as vendor models are) or drawn as a
plain cylinder at the major radius. Either way the shank overlaps the tapped hole or the nut,
which are drawn at the minor (tap drill) radius: a ``thread overlap`` of ``major - hole``
radially, 0.2 mm for the defaults. ``closed=False`` leaves the tip open, as some exports do
(a non-watertight part).

Conventions: millimetres, the screw axis along +z, its head on top; every joint has the plate
(or block) under the head in ``z <= 0`` and the screw's shank in ``z < 0``.

Examples
--------
>>> screw = threaded_screw(thread=True)
>>> screw.is_watertight, bool(screw.volume > 0)
(True, True)
>>> joint = screw_in_tapped_block()
>>> joint.names
('block', 'screw')
"""

from __future__ import annotations

from typing import cast

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.errors import ModelError
from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.shapes import box
from asgen.synth.sweeps import cut


def threaded_screw(
    major: float = 1.5,
    minor: float = 1.2,
    pitch: float = 0.5,
    length: float = 10.0,
    head_radius: float = 2.75,
    head_height: float = 3.0,
    thread: bool = False,
    closed: bool = True,
    sections: int = 48,
) -> trimesh.Trimesh:
    """Make a screw along +z: shank from ``z = -length`` to 0, head from 0 to ``head_height``.

    Parameters
    ----------
    major, minor : float
        Thread radii: crest and root. A plain shank (``thread=False``) has radius ``major``.
    pitch : float
        Thread pitch (one turn of the helix advances this far along the axis).
    length : float
        Shank length.
    head_radius, head_height : float
        The cylindrical head.
    thread : bool
        Model the thread as a helical V profile (the radius goes from ``minor`` at the root
        to ``major`` at the crest and back within one pitch); else a plain cylinder.
    closed : bool
        False leaves the tip face out: an open (non-watertight) mesh.
    sections : int
        Vertices per turn.

    Returns
    -------
    trimesh.Trimesh
        Outward-wound; closed when ``closed``.
    """
    if not 0 < minor < major < head_radius or pitch <= 0 or length <= 0 or head_height <= 0:
        raise ModelError(
            "synthetic screw: need 0 < minor < major < head_radius and positive pitch, "
            f"length and head_height; got minor={minor}, major={major}, "
            f"head_radius={head_radius}, pitch={pitch}, length={length}"
        )
    theta = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    rows = max(2, int(np.ceil(length / pitch * 8)) + 1) if thread else 2
    z_shank = np.linspace(-length, 0.0, rows)
    if thread:
        phase = (z_shank[:, None] - pitch * theta[None, :] / (2 * np.pi)) / pitch
        tooth = 1.0 - np.abs(2.0 * (phase - np.floor(phase)) - 1.0)  # 0 at the root, 1 at the crest
        radius = minor + (major - minor) * tooth
    else:
        radius = np.full((rows, sections), major)
    radius = np.vstack([radius, np.full((2, sections), head_radius)])
    z = np.concatenate([z_shank, [0.0, head_height]])
    ring = np.stack(
        [
            radius * np.cos(theta)[None, :],
            radius * np.sin(theta)[None, :],
            np.broadcast_to(z[:, None], radius.shape),
        ],
        axis=2,
    ).reshape(-1, 3)
    tip, top = len(ring), len(ring) + 1
    vertices = np.vstack([ring, [[0.0, 0.0, -length], [0.0, 0.0, head_height]]])
    r, s = np.meshgrid(np.arange(len(z) - 1), np.arange(sections), indexing="ij")
    a = r * sections + s
    b = r * sections + (s + 1) % sections
    quads = np.stack([a, b, b + sections, a + sections], axis=-1).reshape(-1, 4)
    faces = [quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]
    s1 = np.arange(sections)
    last = (len(z) - 1) * sections
    faces.append(np.column_stack([np.full(sections, top), last + s1, last + (s1 + 1) % sections]))
    if closed:
        faces.append(np.column_stack([np.full(sections, tip), (s1 + 1) % sections, s1]))
    mesh = trimesh.Trimesh(vertices, np.vstack(faces), process=False)
    if not closed:
        mesh.remove_unreferenced_vertices()
    return mesh


def tapped_block(
    size: tuple[float, float, float] = (12.0, 12.0, 8.0),
    hole_radius: float = 1.3,
    sections: int = 48,
) -> trimesh.Trimesh:
    """Make a block under ``z = 0`` with a through hole of ``hole_radius`` on the z axis."""
    block = box((-size[0] / 2, -size[1] / 2, -size[2]), (size[0] / 2, size[1] / 2, 0.0))
    hole = trimesh.creation.cylinder(radius=hole_radius, height=3 * size[2], sections=sections)
    hole.apply_translation([0.0, 0.0, -size[2] / 2])
    return cut(block, [hole], "tapped block")


def hex_nut(
    across_flats: float = 5.5,
    thickness: float = 2.4,
    hole_radius: float = 1.3,
    z_top: float = 0.0,
    sections: int = 48,
) -> trimesh.Trimesh:
    """Make a hexagon nut on the z axis between ``z_top - thickness`` and ``z_top``."""
    prism = trimesh.creation.cylinder(
        radius=across_flats / np.sqrt(3.0), height=thickness, sections=6
    )
    prism.apply_translation([0.0, 0.0, z_top - thickness / 2])
    hole = trimesh.creation.cylinder(radius=hole_radius, height=3 * thickness, sections=sections)
    hole.apply_translation([0.0, 0.0, z_top - thickness / 2])
    return cut(prism, [hole], "nut")


def plate_with_hole(
    size: tuple[float, float] = (30.0, 20.0),
    thickness: float = 3.0,
    hole_radius: float = 1.7,
    z_top: float = 0.0,
    sections: int = 48,
) -> trimesh.Trimesh:
    """Make a plate between ``z_top - thickness`` and ``z_top`` with a hole on the z axis."""
    plate = box((-size[0] / 2, -size[1] / 2, z_top - thickness), (size[0] / 2, size[1] / 2, z_top))
    hole = trimesh.creation.cylinder(radius=hole_radius, height=3 * thickness, sections=sections)
    hole.apply_translation([0.0, 0.0, z_top - thickness / 2])
    return cut(plate, [hole], "plate")


def screw_in_tapped_block(
    overlap: float = 0.2, thread: bool = False, closed: bool = True, name: str = "screw"
) -> Assembly:
    """Make a screw whose thread is drawn into a tapped hole: ``block`` and ``screw``.

    The hole has radius 1.3, the screw's major radius is ``1.3 + overlap`` (minor radius 1.1
    for a modelled thread), its head sits on the block's top face and its 10 mm shank lies in
    the 8 mm deep block, the tip 2 mm below it.

    Hand-derived relations (assembly frame = model frame, up +z): the screw leaves along +z
    only; across, the hole wall blocks it; down, its head sits on the block. It is inserted
    into the block along z.
    """
    block = tapped_block(hole_radius=1.3)
    screw = threaded_screw(major=1.3 + overlap, minor=1.1, pitch=0.5, thread=thread, closed=closed)
    return Assembly(
        (Part("block", block), Part(name, screw)),
        units="mm",
        config=ModelConfig(up="+z"),
        source="synthetic",
    )


def bolted_joint(
    thread: bool = False, names: tuple[str, ...] | None = None, bolts: int = 1
) -> Assembly:
    """Make two plates clamped by bolts, each with a washer and a nut drawn onto its thread.

    Parts (default names, for one bolt): ``lower_plate`` (z -6..-3), ``upper_plate`` (z
    -3..0), ``bolt`` (M3-like: head on the upper plate, shank 12 mm down to z -12, major
    radius 1.5), ``washer`` (z -6.6..-6, under the lower plate, a clearance fit on the bolt),
    ``nut`` (z -9..-6.6, its bore of radius 1.3 drawn into the bolt's thread: 0.2 mm
    overlap). Plate holes are clearance holes of radius 1.7. With ``bolts > 1`` the bolts
    stand 10 mm apart along x and are named ``bolt_1``, ``washer_1``, ``nut_1``, ...

    Hand-derived: a bolt leaves the plates along +z only (its head sits on the upper plate,
    the holes hold it across); its nut and washer leave it along -z only (the bolt holds
    them across, the lower plate is above them). A bolt is inserted into both plates; its
    nut and washer are put onto it.
    """
    if bolts < 1:
        raise ModelError(f"synthetic bolted joint: need at least one bolt, got {bolts}")
    xs = np.asarray((np.arange(bolts) - (bolts - 1) / 2) * 10.0, dtype=np.float64)
    if bolts == 1:
        default: tuple[str, ...] = ("lower_plate", "upper_plate", "bolt", "washer", "nut")
    else:
        default = (
            "lower_plate",
            "upper_plate",
            *(f"{what}_{k + 1}" for k in range(bolts) for what in ("bolt", "washer", "nut")),
        )
    labels = default if names is None else names
    if len(labels) != len(default):
        raise ModelError(f"synthetic bolted joint: need {len(default)} names, got {len(labels)}")
    size = (30.0 + 10.0 * (bolts - 1), 20.0)
    meshes = [
        _plate_with_holes(size, -6.0, -3.0, xs, 1.7),
        _plate_with_holes(size, -3.0, 0.0, xs, 1.7),
    ]
    for x in xs:
        bolt = threaded_screw(
            major=1.5, minor=1.2, pitch=0.5, length=12.0, head_radius=2.75, thread=thread
        )
        washer = _disc_with_hole(3.5, 1.6, -6.6, -6.0)
        nut = hex_nut(thickness=2.4, hole_radius=1.3, z_top=-6.6)
        for mesh in (bolt, washer, nut):
            mesh.apply_translation([x, 0.0, 0.0])
            meshes.append(mesh)
    return Assembly(
        tuple(Part(name, mesh) for name, mesh in zip(labels, meshes, strict=True)),
        units="mm",
        config=ModelConfig(up="+z"),
        source="synthetic",
    )


def _plate_with_holes(
    size: tuple[float, float],
    z0: float,
    z1: float,
    xs: npt.NDArray[np.float64],
    hole_radius: float,
    sections: int = 48,
) -> trimesh.Trimesh:
    plate = box((-size[0] / 2, -size[1] / 2, z0), (size[0] / 2, size[1] / 2, z1))
    holes = []
    for x in xs:
        hole = trimesh.creation.cylinder(
            radius=hole_radius, height=3 * (z1 - z0), sections=sections
        )
        hole.apply_translation([x, 0.0, (z0 + z1) / 2])
        holes.append(hole)
    return cut(plate, [cast(trimesh.Trimesh, trimesh.util.concatenate(holes))], "plate")


def _disc_with_hole(
    radius: float, hole_radius: float, z0: float, z1: float, sections: int = 48
) -> trimesh.Trimesh:
    disc = trimesh.creation.cylinder(radius=radius, height=z1 - z0, sections=sections)
    disc.apply_translation([0.0, 0.0, (z0 + z1) / 2])
    hole = trimesh.creation.cylinder(radius=hole_radius, height=3 * (z1 - z0), sections=sections)
    hole.apply_translation([0.0, 0.0, (z0 + z1) / 2])
    return cut(disc, [hole], "washer")
