"""The ``free`` stage: which translations to infinity each pair allows (``free[d, i, j]``).

The three positive directions are swept, pairs pruned by swept boxes, the negative
directions by transpose (``free.free_matrix``); interpenetrating pairs are swept in each
reading of their cut overlap and thread pairs in their one reading, a direction free when
either reading frees it (``overlap.overlap_motions``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.relations.contact import ContactPatch
from asgen.relations.free import free_matrix
from asgen.relations.overlap import overlap_motions, overlap_warning
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.stages.contacts import Contacts, Pair


@dataclass(frozen=True, slots=True, eq=False)
class Swept:
    """What the ``free`` stage found.

    Parameters
    ----------
    free : (6, n, n) bool
        The interference-free matrix of the assembled shapes.
    motion_patches : dict
        ``{(i, j): ContactPatch}``: the patch each pair's motions are read from (an
        interpenetrating pair's from the reading that frees it).
    overlap_flags : dict
        ``{(i, j): (12,) bool}``: the constraint-free flags of interpenetrating and thread
        pairs, from their readings.
    warnings : tuple of str
        What cutting out the overlaps noticed, and how each overlap was read.
    """

    free: npt.NDArray[np.bool_]
    motion_patches: dict[Pair, ContactPatch]
    overlap_flags: dict[Pair, npt.NDArray[np.bool_]]
    warnings: tuple[str, ...]


def free_stage(
    prepared: PreparedAssembly,
    contacts: Contacts,
    axes: npt.NDArray[np.float64],
    progress: Callable[[int, int], None],
) -> Swept:
    """Sweep every pair along the six directions (module docstring).

    Parameters
    ----------
    prepared : PreparedAssembly
        The tolerances and part names.
    contacts : Contacts
        The parts, their patches and overlaps.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    progress : callable (done, total)
        Called after each swept pair.
    """
    tol, assembly = prepared.tol, prepared.assembly
    parts = list(contacts.parts)
    readings = {**contacts.overlaps, **contacts.threaded}
    free = free_matrix(parts, axes, tol.penetration + contacts.absorbed, progress, {*readings})
    motion_patches = dict(contacts.motion_patches)
    warnings = list(contacts.carve_warnings)
    # Interpenetrating pairs: a motion is free when it is free in either reading; thread
    # pairs in their one reading.
    overlap_flags: dict[Pair, npt.NDArray[np.bool_]] = {}
    for (i, j), interpenetrating in sorted(readings.items()):
        moves = overlap_motions(parts, interpenetrating, axes, tol)
        free[:, i, j] = moves.free
        free[np.arange(6) ^ 1, j, i] = moves.free
        motion_patches[(i, j)] = moves.patch
        overlap_flags[(i, j)] = moves.cfree
        if (i, j) in contacts.overlaps:
            warnings.append(
                overlap_warning(
                    interpenetrating,
                    moves,
                    contacts.patches[(i, j)],
                    assembly.names,
                    tol,
                    assembly.units,
                )
            )
    return Swept(free, motion_patches, overlap_flags, tuple(warnings))
