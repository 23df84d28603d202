"""Parts that interpenetrate in the assembled pose: the overlap given to either part.

A model in which a part passes through solid material of another (a pin through a plate
drawn without its hole, a bearing's spigot in a panel hole drawn too small) can only be read
one way or the other: one of the two is missing the room the other occupies, and the file
does not say which. asgen cuts the overlap out of each part in turn (manifold3d booleans) and
tests the pair's motions against the cut part, so that a part may move back into the room it
already occupies but not into new material. A motion, a translation to infinity or one of the
twelve infinitesimal ones, is free when it is free in either reading: the overlap given to the
plate (it gets a hole), or to the pin. A reading in which the cut part falls apart (a pin cut
by the plate it passes through leaves two loose ends) is not a way the product can be built,
and is not used; when both parts fall apart, the part that loses the smaller share of its
volume is cut. ``free[d, i, j] == free[opposite(d), j, i]`` still holds: both directions of a
sweep come from the same reading.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.directions import DIRECTIONS
from asgen.errors import RelationsError
from asgen.model.welding import WELD_FRACTION, degenerate_faces, weld_vertices
from asgen.relations.contact import ContactPatch, find_contact_prepared
from asgen.relations.free import translation_free_prepared
from asgen.relations.geometry import PartGeometry, prepare_part
from asgen.relations.motions import constraint_free
from asgen.relations.options import Tolerances
from asgen.relations.winding import orient_faces

if TYPE_CHECKING:
    import manifold3d


@dataclass(frozen=True, slots=True, eq=False)
class Carving:
    """Two interpenetrating parts, with their overlap cut out of either.

    Parameters
    ----------
    meshes : tuple of (trimesh.Trimesh or None)
        ``a minus b`` and ``b minus a``, closed and wound outward; None where the cut part
        falls into more pieces than it had (that reading is not used).
    readings : tuple of int
        The parts to cut, in order of preference (0 for a, 1 for b): those that stay whole,
        the one that loses the smaller share of its volume first; when both fall apart, that
        one alone.
    volume : float
        Volume of the overlap ``a ∩ b`` in the assembled pose.
    pieces : tuple of int
        Connected pieces of ``a minus b`` and of ``b minus a``.
    """

    meshes: tuple[trimesh.Trimesh | None, trimesh.Trimesh | None]
    readings: tuple[int, ...]
    volume: float
    pieces: tuple[int, int]

    @property
    def carved(self) -> int:
        """The preferred part to cut (0 for a, 1 for b)."""
        return self.readings[0]

    @property
    def mesh(self) -> trimesh.Trimesh:
        """The preferred cut part."""
        mesh = self.meshes[self.carved]
        if mesh is None:  # never: a preferred reading always has its mesh
            raise RelationsError("no cut mesh for the preferred reading")
        return mesh


def carve_overlap(
    mesh_a: trimesh.Trimesh, mesh_b: trimesh.Trimesh, names: tuple[str, str] = ("a", "b")
) -> Carving:
    """Cut the overlap of two interpenetrating parts out of each of them.

    Parameters
    ----------
    mesh_a, mesh_b : trimesh.Trimesh
        The two parts in their assembled pose (any winding: each shell is wound outward
        first, ``winding.orient_faces``).
    names : tuple of str
        The parts' names, for the error message.

    Returns
    -------
    Carving

    Raises
    ------
    RelationsError
        When manifold3d refuses a mesh (open, or not a 2-manifold), when the two do not
        overlap by any volume, or when one lies wholly inside the other (it is caged: the
        interpenetration rightly blocks it). A part of several shells is cut as their union.

    Examples
    --------
    >>> import trimesh
    >>> plate = trimesh.creation.box([40, 40, 4])
    >>> pin = trimesh.creation.cylinder(radius=3, height=20, sections=32)
    >>> cut = carve_overlap(pin, plate, ("pin", "plate"))
    >>> cut.readings, cut.pieces, round(cut.volume, 1)  # the pin cut falls into two ends
    ((1,), (2, 1), 112.4)
    """
    import manifold3d

    a = _manifold(mesh_a, names[0])
    b = _manifold(mesh_b, names[1])
    volume = float((a ^ b).volume())
    if not volume > 0:
        raise RelationsError(
            f"parts {names[0]!r} and {names[1]!r}: manifold3d finds no overlap volume between them"
        )
    cuts = (a - b, b - a)
    for k, rest in enumerate(cuts):
        if rest.is_empty() or not rest.volume() > 0:
            raise RelationsError(
                f"part {names[k]!r} lies wholly inside {names[1 - k]!r}, so no motion can "
                "take it out without new penetration"
            )
    pieces = (_pieces(cuts[0]), _pieces(cuts[1]))
    whole = (pieces[0] <= _pieces(a), pieces[1] <= _pieces(b))
    smaller = 0 if volume / a.volume() < volume / b.volume() else 1
    order = (smaller, 1 - smaller)
    readings = tuple(k for k in order if whole[k]) or (smaller,)
    meshes: list[trimesh.Trimesh | None] = [None, None]
    for k in readings:
        solid = cuts[k]
        if solid.status() != manifold3d.Error.NoError:
            raise RelationsError(
                f"part {names[k]!r}: manifold3d could not cut the overlap with "
                f"{names[1 - k]!r} out of it ({solid.status().name})"
            )
        out = solid.to_mesh64()
        meshes[k] = trimesh.Trimesh(
            np.asarray(out.vert_properties, np.float64)[:, :3],
            np.asarray(out.tri_verts, np.int64),
            process=False,
        )
    return Carving(meshes=(meshes[0], meshes[1]), readings=readings, volume=volume, pieces=pieces)


def _manifold(mesh: trimesh.Trimesh, name: str) -> manifold3d.Manifold:
    """``mesh`` as a manifold3d solid: vertices welded, every shell wound outward."""
    import manifold3d

    vertices = np.asarray(mesh.vertices, np.float64)
    size = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 1.0
    tolerance = WELD_FRACTION * size if size > 0 else 1.0
    vertices, faces = weld_vertices(vertices, np.asarray(mesh.faces, np.int64), tolerance)
    faces = faces[~degenerate_faces(vertices, faces, tolerance)[0]]
    wound = orient_faces(vertices, faces)
    mesh64 = manifold3d.Mesh64(
        vert_properties=np.ascontiguousarray(vertices),
        tri_verts=np.ascontiguousarray(wound.faces, np.uint64),
    )
    # manifold3d before 4 returns a status, from 4 on it raises ManifoldError
    refused: type[Exception] | tuple[()] = getattr(manifold3d, "ManifoldError", ())
    try:
        solid = manifold3d.Manifold(mesh64)
        status = solid.status().name if solid.status() != manifold3d.Error.NoError else None
    except refused as error:
        status = str(error) or type(error).__name__
    if status is not None:
        closed = "closed" if wound.closed.all() else "open (not watertight)"
        raise RelationsError(
            f"part {name!r}: manifold3d refuses its mesh ({status}; the mesh is "
            f"{closed}), so its overlap cannot be carved out"
        )
    shells = solid.decompose()
    if len(shells) > 1 and all(shell.volume() > 0 for shell in shells):
        # Overlapping shells (a bearing's rings and balls): one solid, their union.
        solid = manifold3d.Manifold.batch_boolean(shells, manifold3d.OpType.Add)
    return solid


def _pieces(solid: manifold3d.Manifold) -> int:
    """Count the connected pieces of material (inner voids, of negative volume, do not)."""
    return sum(1 for piece in solid.decompose() if piece.volume() > 0)


@dataclass(frozen=True, slots=True, eq=False)
class Reading:
    """One reading of an interpenetrating pair ``i < j``: the overlap cut out of one part.

    Parameters
    ----------
    side : int
        The part cut: 0 for i, 1 for j.
    geometry : PartGeometry
        The cut part, prepared.
    patch : ContactPatch
        The contact of i with j, one of them cut (``buried`` and ``buried_depth`` of the
        assembled pose kept).
    """

    side: int
    geometry: PartGeometry
    patch: ContactPatch


@dataclass(frozen=True, slots=True, eq=False)
class Overlap:
    """An interpenetrating pair and the readings it is tested in.

    Parameters
    ----------
    pair : tuple of int
        ``(i, j)``, ``i < j``.
    readings : tuple of Reading
        In order of preference (``Carving.readings``).
    volume : float
        Volume of the overlap.
    apart : tuple of bool
        Whether cutting i (cutting j) makes it fall apart (that reading is not used).
    """

    pair: tuple[int, int]
    readings: tuple[Reading, ...]
    volume: float
    apart: tuple[bool, bool]


def read_overlaps(
    parts: list[PartGeometry],
    patches: dict[tuple[int, int], ContactPatch],
    tol: Tolerances,
    names: tuple[str, ...],
    units: str,
    seed: int = 0,
) -> tuple[dict[tuple[int, int], Overlap], list[str]]:
    """Cut the overlap out of each part of each pair that interpenetrates.

    Only pairs with buried samples (``ContactPatch.buried``) are cut, so models without
    interpenetration pay nothing. The contact of each reading is found again between the
    uncut part and the cut one: the faces the cut leaves are exactly where the two parts
    press on each other, and they decide its motions (``cfree``), its centroid and the
    insertion. A pair manifold3d cannot cut (an open or non-manifold mesh) is left out, and
    its sweeps count the interpenetration as blocking, with a warning saying so.

    Parameters
    ----------
    parts : list of PartGeometry
        The prepared parts.
    patches : dict
        ``{(i, j): ContactPatch}`` of the assembled pose (``find_contacts``).
    tol : Tolerances
        Contact tolerance, overlap limit, sample spacing, angle tolerance.
    names : tuple of str
        Part names, for the warnings.
    units : str
        Model units, for the warnings.
    seed : int
        Seed of the cut parts' surface samples (one stream per pair and side).

    Returns
    -------
    overlaps : dict
        ``{(i, j): Overlap}`` for the pairs that could be cut.
    warnings : list of str
        One per pair that could not be cut.
    """
    overlaps: dict[tuple[int, int], Overlap] = {}
    warnings: list[str] = []
    angle = float(np.degrees(np.arcsin(tol.sin_angle)))
    for (i, j), patch in sorted(patches.items()):
        if not patch.buried:
            continue
        try:
            cut = carve_overlap(parts[i].mesh, parts[j].mesh, (names[i], names[j]))
        except RelationsError as error:
            warnings.append(
                f"{_interpenetrate(names, i, j, patch, tol, units)}, at {patch.buried} sample "
                f"points: the model looks broken there; they are read as in contact, but "
                f"{error}; the sweeps count that interpenetration as blocking"
            )
            continue
        readings = []
        for side in cut.readings:
            mesh = cut.meshes[side]
            if mesh is None:
                continue
            rng = np.random.default_rng([seed, i, j, side])
            geometry = prepare_part(mesh, tol.spacing, rng, tol.penetration + tol.overlap_limit)
            a, b = (geometry, parts[j]) if side == 0 else (parts[i], geometry)
            found = find_contact_prepared(a, b, tol.contact, tol.overlap_limit, angle)
            seen = patch if found is None else found
            readings.append(
                Reading(
                    side,
                    geometry,
                    dataclasses.replace(seen, buried=patch.buried, buried_depth=patch.buried_depth),
                )
            )
        apart = (cut.meshes[0] is None, cut.meshes[1] is None)
        overlaps[(i, j)] = Overlap((i, j), tuple(readings), cut.volume, apart)
    return overlaps, warnings


@dataclass(frozen=True, slots=True)
class OverlapMotions:
    """The motions of an interpenetrating pair, free in either reading.

    Parameters
    ----------
    free : (6,) bool
        ``free[:, i, j]``: free in some reading.
    cfree : (12,) bool
        ``cfree[:, i, j]``: free in some reading.
    patch : ContactPatch
        The patch of the reading that frees the most motions (the preferred one on a
        tie): its centroid is the pair's, and it decides the insertion.
    by_reading : (r, 6) bool
        ``free[:, i, j]`` of each reading.
    """

    free: npt.NDArray[np.bool_]
    cfree: npt.NDArray[np.bool_]
    patch: ContactPatch
    by_reading: npt.NDArray[np.bool_]


def overlap_motions(
    parts: list[PartGeometry],
    overlap: Overlap,
    axes: npt.NDArray[np.float64],
    tol: Tolerances,
) -> OverlapMotions:
    """Sweep and move the pair in each reading; a motion is free when one reading frees it.

    Each reading is swept with the penetration tolerance plus its own contact's overlap
    (the cut faces touch the other part line to line), along the six directions.
    """
    i, j = overlap.pair
    vectors = np.repeat(axes, 2, axis=0) * np.tile([1.0, -1.0], 3)[:, None]
    free = np.zeros((len(overlap.readings), 6), bool)
    cfree = np.zeros((len(overlap.readings), 12), bool)
    for r, reading in enumerate(overlap.readings):
        a, b = (reading.geometry, parts[j]) if reading.side == 0 else (parts[i], reading.geometry)
        erosion = tol.penetration + reading.patch.depth
        points_a, points_b = a.eroded_points(erosion), b.eroded_points(erosion)
        for d in range(6):
            free[r, d] = translation_free_prepared(a, b, vectors[d], erosion, points_a, points_b)
        cfree[r] = constraint_free(reading.patch, axes, tol.sin_angle)
    best = int(np.argmax(free.sum(axis=1) + cfree.sum(axis=1)))
    return OverlapMotions(
        free=np.asarray(free.any(axis=0), dtype=bool),
        cfree=np.asarray(cfree.any(axis=0), dtype=bool),
        patch=overlap.readings[best].patch,
        by_reading=free,
    )


def overlap_warning(
    overlap: Overlap,
    motions: OverlapMotions,
    original: ContactPatch,
    names: tuple[str, ...],
    tol: Tolerances,
    units: str,
) -> str:
    """One line on an interpenetrating pair: depth, volume, and what each reading frees."""
    i, j = overlap.pair
    readings = []
    for reading, free in zip(overlap.readings, motions.by_reading, strict=True):
        holder = names[overlap.pair[reading.side]]
        where = " ".join(DIRECTIONS[d] for d in np.flatnonzero(free)) or "no direction"
        readings.append(f"cut out of {holder!r}, {names[i]!r} leaves {names[j]!r} along {where}")
    used = {reading.side for reading in overlap.readings}
    for side, apart in enumerate(overlap.apart):
        if apart and side not in used:
            readings.append(f"cut out of {names[overlap.pair[side]]!r} it would fall apart")
    return (
        f"{_interpenetrate(names, i, j, original, tol, units)}, {overlap.volume:.3g} {units}^3 "
        "in all: the model looks broken there (one part is drawn without the room the other "
        "occupies). They are read as in contact, with the overlap given to either part: a "
        "motion is free when it is free in either reading, and blocked only where it pushes "
        f"into new material ({'; '.join(readings)})"
    )


def _interpenetrate(
    names: tuple[str, ...], i: int, j: int, patch: ContactPatch, tol: Tolerances, units: str
) -> str:
    depth = max(patch.depth, patch.buried_depth)
    return (
        f"parts {names[i]!r} and {names[j]!r} interpenetrate deeper than the overlap limit "
        f"({tol.overlap_limit:.3g} {units}): {depth:.3g} {units} deep"
    )
