"""A rigid assembly of any number of parts, for benchmarks: a grid of pegged blocks."""

from __future__ import annotations

import math

import numpy as np
import trimesh

from asgen.errors import ModelError
from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.shapes import box
from asgen.synth.sweeps import closed_solid, cut, rod_z


def build_peg_grid(n: int, spacing: float = 30.0, sections: int = 32) -> Assembly:
    """Build a rigid assembly of exactly ``n`` parts for benchmarks: a grid of pegged blocks.

    Part 0 is a base plate; then cell after cell adds ``block_k`` (a box standing on the base,
    with a blind hole from the top), ``peg_k`` (a pin in the hole, on its bottom, sticking out)
    and ``collar_k`` (an annulus round the peg, resting on the block), until ``n`` parts exist.
    Every part touches; pegs are inserted along z into blocks and collars.

    Parameters
    ----------
    n : int
        Number of parts, at least 1.
    spacing : float
        Distance between cell centres (mm).
    sections : int
        Polygon resolution of pegs and holes.

    Returns
    -------
    Assembly
        Units mm, up ``+z``.

    Examples
    --------
    >>> grid = build_peg_grid(25)
    >>> grid.n, grid.names[:4]
    (25, ('base', 'block_1', 'peg_1', 'collar_1'))
    """
    if n < 1:
        raise ModelError(f"peg grid: need at least 1 part, got {n}")
    source = "asgen.synth.peg_grid"
    cells = math.ceil((n - 1) / 3)
    cols = max(1, math.ceil(math.sqrt(cells)))
    rows = max(1, math.ceil(cells / cols))
    base_t, block, block_h, peg_r, depth, out, collar_r, collar_h = (
        5.0,
        20.0,
        10.0,
        4.0,
        8.0,
        7.0,
        7.0,
        3.0,
    )
    z_top = base_t + block_h
    peg = rod_z(peg_r, 0.0, 0.0, z_top - depth, z_top + out, sections)
    hole = rod_z(peg_r, 0.0, 0.0, z_top - depth, z_top + 1.0, sections)
    block_mesh = cut(
        box([-block / 2, -block / 2, base_t], [block / 2, block / 2, z_top]), [hole], "block"
    )
    collar_prof = np.array(
        [
            [peg_r, z_top],
            [collar_r, z_top],
            [collar_r, z_top + collar_h],
            [peg_r, z_top + collar_h],
            [peg_r, z_top],
        ]
    )
    collar = closed_solid(trimesh.creation.revolve(collar_prof, sections=sections), "collar")
    parts = [
        Part(
            "base",
            box(
                [-spacing / 2, -spacing / 2, 0.0],
                [cols * spacing - spacing / 2, rows * spacing - spacing / 2, base_t],
            ),
            source=source,
        )
    ]
    templates = (("block", block_mesh), ("peg", peg), ("collar", collar))
    for index in range(n - 1):
        cell, member = divmod(index, 3)
        row, col = divmod(cell, cols)
        name, template = templates[member]
        mesh = template.copy()
        mesh.apply_translation([col * spacing, row * spacing, 0.0])
        parts.append(Part(f"{name}_{cell + 1}", mesh, source=source))
    return Assembly(tuple(parts), units="mm", config=ModelConfig(up="+z"), source=source)
