"""Small products whose support under gravity a person can derive by hand.

Every builder returns an ``Assembly`` in millimetres with +z up (its ``config.up`` set), whose
parts are closed meshes; the docstrings say which steps are supported and why, for the
tests of ``asgen.planning.support`` and for examples. The table is the plane through the
product's lowest point.

Examples
--------
>>> cover_on_spacers().names
('base', 'spacer_a', 'spacer_b', 'cover')
>>> all(p.mesh.is_watertight for p in l_stand().parts)
True
"""

from __future__ import annotations

import numpy as np
import trimesh

from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.shapes import box


def _assembly(parts: dict[str, trimesh.Trimesh]) -> Assembly:
    return Assembly(
        tuple(Part(name, mesh, source=f"<{name}>") for name, mesh in parts.items()),
        config=ModelConfig(up="+z"),
    )


def block_stack() -> Assembly:
    """Build a 20 mm cube ``top`` on a 40 x 40 x 10 ``bottom`` standing on the table.

    By hand: ``bottom`` rests on the table with its centre over its middle (supported);
    ``top`` rests on ``bottom``'s top face with its centre over the middle of the contact
    (supported). Placed first, ``top`` touches nothing fixed: it floats in mid-air, 10 mm
    above the table (a hold).
    """
    return _assembly(
        {"bottom": box((0, 0, 0), (40, 40, 10)), "top": box((10, 10, 10), (30, 30, 30))}
    )


def shaft_in_bore(sections: int = 32, bore_sections: int = 40) -> Assembly:
    """Build a shaft in a horizontal bore of an upright ``plate``, overhanging on one side.

    ``plate``: 40 (x) by 10 (y) by 50 (z), standing on the table, with a bore of radius 5
    along y at x = 20, z = 35. ``shaft``: radius 5, from y = -5 to 35, so 25 mm overhang
    beyond the plate and its centre of mass (y = 15) lies outside the bore. By hand: the
    plate stands (supported); the shaft, placed after it, cannot move down or turn down:
    the bore holds it at both its faces (a lever), so it is supported, by the plate. The
    shaft may slide along its axis or turn about it, which do not lower its centre.
    Placed first, the shaft floats (a hold).
    """
    plate = box((0, 0, 0), (40, 10, 50))
    bore = trimesh.creation.cylinder(radius=5.0, height=12.0, sections=bore_sections)
    bore.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    bore.apply_translation((20, 5, 35))
    plate = trimesh.boolean.difference([plate, bore], engine="manifold")
    shaft = trimesh.creation.cylinder(radius=5.0, height=40.0, sections=sections)
    shaft.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (1, 0, 0)))
    shaft.apply_translation((20, 15, 35))
    return _assembly({"plate": plate, "shaft": shaft})


def pin_on_tip(
    radius: float = 3.0, height: float = 20.0, tip: float = 0.1, sections: int = 32
) -> Assembly:
    """Build a pin standing on its tip on a 40 x 40 x 5 ``plate``.

    The pin tapers from a radius of ``radius`` at its top to a flat tip of radius ``tip``
    (0.1 mm) at the centre of the plate's top face (z = 5), ``height`` tall, its centre of
    mass straight above the tip. By hand: it rests on a disc 0.2 mm across, so the weight
    is balanced, but a shift of the centre by a hundredth of the pin's size (0.2 mm) takes
    it outside: it tips over, not supported (a hold).
    """
    plate = box((-20, -20, 0), (20, 20, 5))
    angle = 2 * np.pi * np.arange(sections) / sections
    ring = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    rims = [
        np.column_stack([r * ring, np.full(sections, z)])
        for r, z in ((tip, 5.0), (radius, 5.0 + height))
    ]
    pin = trimesh.convex.convex_hull(np.concatenate(rims))
    return _assembly({"plate": plate, "pin": pin})


def cylinder_on_rim(radius: float = 5.0, height: float = 20.0, sections: int = 32) -> Assembly:
    """Build a cylinder alone on the table, balanced on one vertex of its rim.

    Tilted about y by ``atan(2 radius / height)`` so that the rim vertex at angle 0 lies
    straight below the centre of mass (and lowest: its neighbours are
    ``radius (1 - cos(2 pi / sections)) sin(tilt)`` higher, 0.043 mm at the defaults).
    By hand: it is balanced on a point, and tips at the least shift: not supported.
    """
    mesh = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    tilt = np.arctan2(2 * radius, height)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(tilt, (0, 1, 0)))
    mesh.apply_translation((0, 0, -mesh.bounds[0, 2]))
    return _assembly({"cylinder": mesh})


def cover_on_spacers() -> Assembly:
    """Build a ``cover`` resting on two spacers on a ``base`` plate.

    ``base``: 80 x 30 x 5 on the table. ``spacer_a`` at x 5..15 and ``spacer_b`` at x
    65..75: 10 x 30 x 10 each, standing on the base. ``cover``: 80 x 30 x 5 on both, centre
    of mass at x = 40. By hand: everything is supported when both spacers are placed before
    the cover (the cover carried by both). With only ``spacer_a`` placed, the cover's centre
    (x = 40) overhangs the contact (x 5..15) by 25 mm: it tips off, a hold.
    """
    return _assembly(
        {
            "base": box((0, 0, 0), (80, 30, 5)),
            "spacer_a": box((5, 0, 5), (15, 30, 15)),
            "spacer_b": box((65, 0, 5), (75, 30, 15)),
            "cover": box((0, 0, 15), (80, 30, 20)),
        }
    )


def l_stand() -> Assembly:
    """Build an L-shaped ``stand`` with an ``arm``, and a ``weight`` on its overhang.

    ``stand``: 40 (x) by 20 by 60, on the table (footprint x 0..40), with a 10 x 10 square
    hole along x at y 5..15, z 45..55. ``arm``: a 10 x 10 bar through the hole, x 0..100
    (60 mm overhang). ``weight``: 20 x 20 x 20 on the arm's end, x 80..100, z 55..75.
    Volumes (density 1): stand 44 000 (centre x 20), arm 10 000 (x 50), weight 8 000
    (x 90). By hand: the stand stands; the arm is held by the hole as a lever
    (supported); stand and arm together have their centre at x = 25.6, over the footprint
    (stable). The weight rests on the arm (supported). With uniform density the whole then
    has its centre at x = 33.9, still over the footprint; a weight five times as dense
    (40 000) moves it to x = 53.0, past the table edge at x = 40: the whole tips, a hold.
    """
    stand = box((0, 0, 0), (40, 20, 60))
    stand = trimesh.boolean.difference([stand, box((-1, 5, 45), (41, 15, 55))], engine="manifold")
    return _assembly(
        {
            "stand": stand,
            "arm": box((0, 5, 45), (100, 15, 55)),
            "weight": box((80, 0, 55), (100, 20, 75)),
        }
    )


def block_on_ramp(slope_deg: float = 30.0, width: float = 60.0, block: float = 10.0) -> Assembly:
    """Build a cube resting face down on a ramp (a wedge) whose slope is ``slope_deg``.

    ``ramp``: the prism over the triangle (0, 0), (width, 0), (0, width tan(slope)) in the
    xz plane, 30 mm deep in y, standing on the table; its slope faces +x and up. ``block``:
    a cube of side ``block`` turned by the slope about y, its bottom face on the slope at
    the slope's middle. By hand: without friction the block slides down (a hold); with
    Coulomb friction ``mu`` it stays when ``mu >= tan(slope)`` (0.577 for 30 degrees).
    """
    slope = np.radians(slope_deg)
    top = width * np.tan(slope)
    corners = np.array(
        [[x, y, z] for y in (0.0, 30.0) for x, z in ((0.0, 0.0), (width, 0.0), (0.0, top))]
    )
    ramp = trimesh.convex.convex_hull(corners)
    cube = trimesh.creation.box(extents=(block, block, block))
    cube.apply_transform(trimesh.transformations.rotation_matrix(slope, (0, 1, 0)))
    normal = np.array([np.sin(slope), 0.0, np.cos(slope)])
    foot = np.array([width / 2, 15.0, top / 2])
    cube.apply_translation(foot + normal * block / 2)
    return _assembly({"ramp": ramp, "block": cube})
