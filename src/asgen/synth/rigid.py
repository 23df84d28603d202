"""Small rigid products whose relations a person derives by hand: fits, slots, cages.

Every builder returns an ``Assembly`` in millimetres with +z up; its docstring gives the
relations a person derives by hand, and asgen's tests assert exactly those (free directions,
contacts, the degree of constraint C, insertions). They are as useful to check a change of
tolerances or a new kernel as to learn what the matrices mean:

- ``stacked_boxes``: a cube resting on a plate (a face contact, C = 5), optionally sunk in;
- ``pin_in_plate``: a pin in a through or blind hole, line-to-line or with clearance (an
  insertion along z, C = 8 or 9);
- ``pin_in_slot``: a round pin between two flat walls (line contacts, C = 4);
- ``shaft_through_bearings``: a shaft through two multi-shell bearings and a spacer;
- ``caged_block``: a block locked in a closed cage (free nowhere, C = 12);
- ``rotated``: any of them turned about an axis (the matrices permute with the directions);
- ``block_grid``: ``n`` drilled blocks and pins on a base plate, for timing (no hand answer).

Examples
--------
>>> from asgen.relations import compute_relations
>>> rel = compute_relations(stacked_boxes())
>>> top, bottom = rel.index("top"), rel.index("bottom")
>>> int(rel.C[top, bottom]), bool(rel.free[4, top, bottom]), bool(rel.free[5, top, bottom])
(5, True, False)
"""

from __future__ import annotations

from typing import cast

import numpy as np
import trimesh

from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.shapes import annulus, assembly_of, box, cylinder, difference


def stacked_boxes(overlap: float = 0.0) -> Assembly:
    """Build a 20 mm cube ``top`` resting on a 40 x 40 x 10 ``bottom``, sunk by ``overlap``.

    By hand (indices: bottom 0, top 1): top is free along +x -x +y -y +z and blocked along
    -z; C = 5 (free: the four slides, lifting off, turning about z either way).
    """
    bottom = box((0, 0, 0), (40, 40, 10))
    top = box((10, 10, 10 - overlap), (30, 30, 30 - overlap))
    return assembly_of({"bottom": bottom, "top": top})


def pin_in_plate(
    blind: bool = False, clearance: float = 0.0, pin_sections: int = 32, hole_sections: int = 40
) -> Assembly:
    """Build a 10 mm pin in a hole of a 60 x 60 x 10 plate (z from 0 to 10).

    Through hole: the pin runs from z = -10 to 20 and is free along +z and -z only; C = 8
    (free: +z -z +rz -rz). Blind hole (6 mm deep from the top): the pin runs from z = 4 to
    20 and is free along +z only; C = 9 (free: +z +rz -rz). The pin (index 1) is inserted
    into the plate (index 0) along z. The hole is meshed with more sections than the pin,
    so a line-to-line fit (``clearance=0``) overlaps by up to 0.015 mm, as real CAD does.
    """
    r = 5.0
    plate = box((-30, -30, 0), (30, 30, 10))
    z0 = 4.0 if blind else -1.0
    plate = difference(plate, cylinder(r + clearance, z0, 11.0, hole_sections))
    pin = cylinder(r, 4.0 if blind else -10.0, 20.0, pin_sections)
    return assembly_of({"plate": plate, "pin": pin})


def pin_in_slot(sections: int = 24) -> Assembly:
    """Build a 10 mm pin standing in a 10 mm wide slot of a 60 x 60 x 10 plate, open to +y.

    The slot runs from y = -20 to the plate's edge; the pin (z from -10 to 20) touches its
    two flat walls along lines. By hand: the pin is free along +z, -z and +y (out of the
    open end; -y hits the slot's end); locally it slides along y and z, turns about its own
    axis and tilts about x (along the slot), but cannot move across or tilt about y:
    cfree = +y -y +z -z +rx -rx +rz -rz, C = 4. Not an insertion (blocked across x only).
    With 24 facets and a 0.2 mm contact tolerance, wall points up to 1.3 mm beside the line
    of contact face the pin's nearest facet, where the pin's turn about its axis moves them
    15 degrees into the wall's own normal: only the pin's normal there shows it is free.
    """
    plate = box((-30, -30, 0), (30, 30, 10))
    plate = difference(plate, box((-5, -20, -1), (5, 30, 11)))
    return assembly_of({"plate": plate, "pin": cylinder(5.0, -10.0, 20.0, sections)})


def bearing(z0: float, sections: int = 32) -> trimesh.Trimesh:
    """Make a ball bearing, one mesh of overlapping closed shells: two rings and 8 balls.

    Bore 10 mm, outside 26 mm, 6 mm wide, from ``z0`` to ``z0 + 6``.
    """
    shells = [annulus(5.0, 8.0, z0, z0 + 6, sections), annulus(10.0, 13.0, z0, z0 + 6, sections)]
    for k in range(8):
        ball = trimesh.creation.icosphere(subdivisions=2, radius=1.6)
        angle = 2 * np.pi * k / 8
        ball.apply_translation([9.0 * np.cos(angle), 9.0 * np.sin(angle), z0 + 3])
        shells.append(ball)
    return cast(trimesh.Trimesh, trimesh.util.concatenate(shells))


def shaft_through_bearings() -> Assembly:
    """Build a 10 mm shaft through two multi-shell bearings with a spacer between them.

    Parts: ``bearing_a`` (z 0..6), ``spacer`` (inner-ring spacer, bore 10, outside 14,
    z 6..10), ``bearing_b`` (z 10..16), ``shaft`` (z -5..21). By hand: the shaft is
    inserted along z into each bearing and the spacer, free along +z and -z against each,
    C = 8; each bearing touches the spacer face to face (C = 5: free across, away, +-rz);
    the bearings do not touch, and bearing_a moving +z is blocked by bearing_b.
    """
    return assembly_of(
        {
            "bearing_a": bearing(0.0),
            "spacer": annulus(5.0, 7.0, 6.0, 10.0, 32),
            "bearing_b": bearing(10.0),
            "shaft": cylinder(5.0, -5.0, 21.0, 32),
        }
    )


def caged_block() -> Assembly:
    """Build a 10 mm cube ``block`` in a closed ``cage`` whose cavity it fills exactly.

    The cage is one part of two shells (outside and cavity). The block is free nowhere
    and every motion is blocked: C = 12. No insertion (no free axis).
    """
    cage = difference(box((-10, -10, -10), (10, 10, 10)), box((-5, -5, -5), (5, 5, 5)))
    return assembly_of({"cage": cage, "block": box((-5, -5, -5), (5, 5, 5))})


def rotated(
    assembly: Assembly, angle_deg: float, axis: tuple[float, float, float], up: str | None = None
) -> Assembly:
    """Return ``assembly`` rotated about ``axis`` through the origin (names, kinds kept)."""
    matrix = trimesh.transformations.rotation_matrix(np.radians(angle_deg), axis)
    parts = []
    for part in assembly.parts:
        mesh = part.mesh.copy()
        mesh.vertices.flags.writeable = True
        mesh.apply_transform(matrix)
        parts.append(Part(part.name, mesh, kind=part.kind, source=part.source))
    return Assembly(tuple(parts), units=assembly.units, config=ModelConfig(up=up))


def block_grid(n: int, size: float = 10.0) -> Assembly:
    """Build ``n`` parts: a base plate and ``n - 1`` blocks with pins, for benchmarks.

    Cells of a square grid on the base, alternately a block with a vertical hole and a
    pin standing in the previous cell's hole, so every part touches another and half the
    pins are inserted.
    """
    if n < 1:
        raise ValueError("n must be at least 1")
    cells = n - 1
    side = max(1, int(np.ceil(np.sqrt(max(cells, 1) / 2))))
    pitch = 2.5 * size
    width = side * pitch
    parts: dict[str, trimesh.Trimesh] = {"base": box((0, 0, -4), (2 * width, width, 0))}
    hole = cylinder(size / 4, 2.0, size + 1, 24)
    k = 0
    for cell in range(2 * side * side):
        if k >= cells:
            break
        cx, cy = (cell % (2 * side)) * pitch + pitch / 2, (cell // (2 * side)) * pitch + pitch / 2
        block = box((cx - size / 2, cy - size / 2, 0), (cx + size / 2, cy + size / 2, size))
        drilled = hole.copy()
        drilled.apply_translation([cx, cy, 0])
        parts[f"block_{k}"] = difference(block, drilled)
        k += 1
        if k < cells:
            parts[f"pin_{k}"] = cylinder(size / 4, 2.0, 2 * size, 24, (cx, cy))
            k += 1
    return assembly_of(parts)
