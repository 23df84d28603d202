"""The ``frame`` stage: the up axis given, or the one the product's stable poses choose."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
import trimesh

from asgen.relations.frame import choose_up
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.reading import UpChoice
from asgen.relations.values import Frame


def frame_stage(
    prepared: PreparedAssembly, progress: Callable[[int, int], None]
) -> tuple[Frame, UpChoice | None]:
    """Return the assembly frame, and how its up axis was chosen (None: it was given).

    ``RelationOptions.up`` when given; else ``frame.choose_up`` on the parts wound outward
    (strings whole), preferring the file's own up axis (``Assembly.native_up``).
    """
    progress(0, 1)
    options, assembly = prepared.options, prepared.assembly
    up_choice = None
    if options.up is None:
        low, high = assembly.bounds()
        centre, size = (low + high) / 2, float(np.linalg.norm(high - low))
        meshes = []
        for part, geometry in zip(assembly.parts, prepared.parts, strict=True):
            # Centred and scaled to unit size: the up axis does not change under either, and
            # the stable-pose search then never meets numbers far from one (its convex hull
            # merges vertices by an absolute tolerance).
            mesh = part.mesh if part.kind == "string" else geometry.mesh
            vertices = (np.asarray(mesh.vertices, dtype=np.float64) - centre) / size
            meshes.append(trimesh.Trimesh(vertices, np.asarray(mesh.faces), process=False))
        chosen = choose_up(meshes, assembly.native_up, tolerance=prepared.tol.contact / size)
        # the poses' face areas back in model units
        poses = tuple((up, area * size**2) for up, area in chosen.poses)
        up_choice = dataclasses.replace(chosen, poses=poses)
    frame = Frame(up_choice.up if up_choice is not None else str(options.up))
    progress(1, 1)
    return frame, up_choice
