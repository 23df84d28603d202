"""The ``motions`` stage: clearance fits, the 12 infinitesimal motions of each pair, and ``C``.

First the clearance fits (``find_clearance_fits``): pairs blocked across an axis by the
sweeps and free along it, whose contact found with the clearance limit as the tolerance
makes them an insertion, join the contacts with that patch. Then the 12 motions from the
contact normals (``motions.constraint_free``), upper triangle, the scaled rings' relations
written in, and ``C = 12 - sum cfree`` on the pairs in contact.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.relations.contact import ContactPatch, find_contact_prepared
from asgen.relations.geometry import PartGeometry
from asgen.relations.motions import constraint_free, insertion_axis
from asgen.relations.options import Tolerances
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.stages.contacts import Contacts, Pair, boxes_near
from asgen.relations.stages.deformations import Deformed
from asgen.relations.stages.free import Swept


@dataclass(frozen=True, slots=True, eq=False)
class Motions:
    """What the ``motions`` stage found.

    Parameters
    ----------
    free : (6, n, n) bool
        The interference-free matrix, the scaled rings' relations written in.
    cfree : (12, n, n) bool
        The constraint-free flags, likewise.
    C : (n, n) int
        ``12 - sum cfree`` on the pairs in contact, 0 elsewhere.
    contact : (n, n) bool
        Pairs in contact, clearance fits included.
    centroid : (n, n, 3) float
        The centroid of each pair's motion patch (NaN: no contact).
    patches : dict
        ``{(i, j): ContactPatch}`` of the assembled pose, with the clearance fits.
    motion_patches : dict
        ``{(i, j): ContactPatch}``: the patch each pair's motions were read from.
    """

    free: npt.NDArray[np.bool_]
    cfree: npt.NDArray[np.bool_]
    C: npt.NDArray[np.int64]
    contact: npt.NDArray[np.bool_]
    centroid: npt.NDArray[np.float64]
    patches: dict[Pair, ContactPatch]
    motion_patches: dict[Pair, ContactPatch]


def motion_stage(
    prepared: PreparedAssembly,
    contacts: Contacts,
    swept: Swept,
    deformed: Deformed,
    axes: npt.NDArray[np.float64],
    progress: Callable[[int, int], None],
) -> Motions:
    """Read the clearance fits and every pair's 12 motions (module docstring).

    Parameters
    ----------
    prepared : PreparedAssembly
        The tolerances and part kinds.
    contacts, swept, deformed
        The records of the ``contacts``, ``free`` and ``deformations`` stages.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    progress : callable (done, total)
        Called after each pair in contact.
    """
    tol, assembly = prepared.tol, prepared.assembly
    n = assembly.n
    parts = list(contacts.parts)
    contact = contacts.contact.copy()
    patches = dict(contacts.patches)
    motion_patches = dict(swept.motion_patches)
    ring = np.array([kind == "ring" for kind in assembly.kinds])
    fits = find_clearance_fits(parts, motion_patches, swept.free, tol, axes, ring)
    for (i, j), patch in fits.items():
        contact[i, j] = contact[j, i] = True
        motion_patches[(i, j)] = patch
        if (i, j) not in patches:
            patches[(i, j)] = patch
    centroid = np.full((n, n, 3), np.nan)
    for (i, j), patch in motion_patches.items():
        centroid[i, j] = centroid[j, i] = patch.centroid

    cfree = np.ones((12, n, n), bool)
    flip = np.arange(12) ^ 1
    for k, ((i, j), patch) in enumerate(sorted(motion_patches.items())):
        flags = swept.overlap_flags.get((i, j))
        if flags is None:
            flags = constraint_free(patch, axes, tol.sin_angle)
        if patch.buried and (i, j) not in swept.overlap_flags and not patch.facing.any():
            flags[:] = False  # interpenetrating, not carved, no face contact to read: stuck
        cfree[:, i, j] = flags
        cfree[flip, j, i] = flags
        progress(k + 1, len(patches))
    free, cfree = deformed.applied(swept.free, cfree)
    C = np.where(contact, 12 - cfree.sum(axis=0), 0).astype(np.int64)
    return Motions(free, cfree, C, contact, centroid, patches, motion_patches)


def find_clearance_fits(
    parts: list[PartGeometry],
    patches: dict[Pair, ContactPatch],
    free: npt.NDArray[np.bool_],
    tol: Tolerances,
    axes: npt.NDArray[np.float64],
    excluded: npt.NDArray[np.bool_] | None = None,
) -> dict[Pair, ContactPatch]:
    """Pairs that are a clearance fit: an insertion with a real gap (``clearance_limit``).

    A pair ``i < j`` is a candidate when its boxes come within the clearance limit, it is
    not already an insertion on its own contact patch, and for some assembly axis ``k``
    the sweeps block the four translations across ``k`` (``free``) and let one sense along
    ``k`` go. Its contact is found again with the clearance limit as the tolerance, and
    the pair is a clearance fit when ``motions.insertion_axis`` finds an insertion on that
    patch along an axis whose four lateral translations the sweeps block. Pairs merely
    near each other (stacked with a gap, side by side) can slide apart across every axis
    and are never candidates.

    Parameters
    ----------
    parts : list of PartGeometry
        The prepared parts.
    patches : dict
        ``{(i, j): ContactPatch}`` of the pairs in contact (the patches the motions use).
    free : (6, n, n) bool
        The interference-free matrix.
    tol : Tolerances
        The clearance limit (0: no clearance fits), overlap limit, angle tolerance.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    excluded : (n,) bool or None
        Parts that take no part (rings, whose insertions are zero). Pairs that
        interpenetrate (``ContactPatch.buried``) keep their relations too.

    Returns
    -------
    dict
        ``{(i, j): ContactPatch}``: the clearance patch of each fit (normals from i into j).
    """
    n = len(parts)
    if n < 2 or tol.clearance <= 0:
        return {}
    bounds = np.array([p.bounds for p in parts])
    near = np.triu(boxes_near(bounds, tol.clearance), 1)
    if excluded is not None:
        near[excluded, :] = near[:, excluded] = False
    angle = float(np.degrees(np.arcsin(tol.sin_angle)))
    fits: dict[Pair, ContactPatch] = {}
    for i, j in np.argwhere(near):
        pair = (int(i), int(j))
        moves = free[:, i, j]
        candidate = [
            k
            for k in range(3)
            if not moves[[d for d in range(6) if d // 2 != k]].any()
            and moves[[2 * k, 2 * k + 1]].any()
        ]
        if not candidate:
            continue
        if pair in patches:
            patch = patches[pair]
            if patch.buried:
                continue
            flags = constraint_free(patch, axes, tol.sin_angle)
            if insertion_axis(patch, flags, moves, axes, tol.sin_angle)[1] != 0:
                continue
        found = find_contact_prepared(parts[i], parts[j], tol.clearance, tol.overlap_limit, angle)
        if found is None or found.buried:
            continue
        flags = constraint_free(found, axes, tol.sin_angle)
        k, sense = insertion_axis(found, flags, moves, axes, tol.sin_angle)
        if sense != 0 and k in candidate:
            if pair in patches:  # keep the overlap of the assembled pose
                found = dataclasses.replace(found, depth=patches[pair].depth)
            fits[pair] = found
    return fits
