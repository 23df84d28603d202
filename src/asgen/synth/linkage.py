"""A Z-bend push rod hooked into a lever plate: a part only a rotation assembles.

Parts (mm, z up): ``base`` (60 x 40 x 5, z 0..5), ``lever`` (a plate standing on the base,
x -2..2, y -20..20, z 5..45, with a round hole of radius 1 along x at y 0, z 35) and
``push_rod`` (a wire of radius 1 bent into a Z: its middle run lies in the hole, from x -3 to 3,
and its two legs run along y against the lever's faces, ``+y`` at x 3 and ``-y`` at x -3).

Hand-derived relations: the legs lie on both faces of the lever (blocking ±x) and the hole
holds the middle run (blocking ±y, ±z), so no translation separates rod and lever; turning
about the hole's axis (x through y 0, z 35) moves the legs along the faces: free. The rod needs
a rotation to assemble and hooks into the lever.

Examples
--------
>>> linkage = hooked_rod()
>>> linkage.names, all(p.mesh.is_watertight for p in linkage.parts)
(('base', 'lever', 'push_rod'), True)
"""

from __future__ import annotations

import trimesh

from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.shapes import box


def hooked_rod(name: str = "push_rod", sections: int = 32) -> Assembly:
    """Return the linkage of the module docstring (the rod called ``name``)."""
    base = box((-30, -20, 0), (30, 20, 5))
    lever = box((-2, -20, 5), (2, 20, 45))
    hole = _rod((0, 0, 35), (1, 0, 0), 1.0, 20.0, sections)
    lever = trimesh.boolean.difference([lever, hole], engine="manifold")
    middle = _rod((0, 0, 35), (1, 0, 0), 1.0, 6.0, sections)
    leg_up = _rod((3, 7.5, 35), (0, 1, 0), 1.0, 15.0, sections)
    leg_down = _rod((-3, -7.5, 35), (0, 1, 0), 1.0, 15.0, sections)
    rod = trimesh.boolean.union([middle, leg_up, leg_down], engine="manifold")
    return Assembly(
        (Part("base", base), Part("lever", lever), Part(name, rod)),
        units="mm",
        config=ModelConfig(up="+z"),
        source="synthetic linkage",
    )


def _rod(
    centre: tuple[float, float, float],
    axis: tuple[float, float, float],
    radius: float,
    length: float,
    sections: int,
) -> trimesh.Trimesh:
    """Make a cylinder of ``length`` about ``centre`` along ``axis`` (a unit axis vector)."""
    cylinder = trimesh.creation.cylinder(radius=radius, height=length, sections=sections)
    rotation = trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis)
    cylinder.apply_transform(rotation)
    cylinder.apply_translation(centre)
    return cylinder
