"""The ``insertion`` stage: peg-in-hole pairs and their axes, fasteners, and manual parts.

Each pair's insertion axis is read from its motion patch and flags
(``motions.insertion_axis``); rings have none. Then the fasteners (``fasteners.find_fasteners``:
a nut or washer is put onto its screw) orient their insertions, and the parts no
translation frees from the parts they hook into become manual steps
(``rotation.read_manual_parts``, kind ``manual``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.relations.fasteners import find_fasteners, orient_insertions
from asgen.relations.motions import insertion_axis
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.reading import Fastener, ManualPart
from asgen.relations.rotation import read_manual_parts
from asgen.relations.stages.contacts import Contacts
from asgen.relations.stages.motions import Motions


@dataclass(frozen=True, slots=True, eq=False)
class Insertions:
    """What the ``insertion`` stage found.

    Parameters
    ----------
    insertion : (n, n) bool
        ``[i, j]``: part i goes into part j.
    axis : (n, n) int
        The direction index of each insertion, -1 elsewhere.
    fasteners : tuple of Fastener
        The nuts and washers put onto their screws.
    manual : tuple of ManualPart
        The parts that need a rotation.
    kinds : tuple of str
        The part kinds, ``manual`` where a part needs one.
    """

    insertion: npt.NDArray[np.bool_]
    axis: npt.NDArray[np.int64]
    fasteners: tuple[Fastener, ...]
    manual: tuple[ManualPart, ...]
    kinds: tuple[str, ...]


def insertion_stage(
    prepared: PreparedAssembly,
    contacts: Contacts,
    motions: Motions,
    axes: npt.NDArray[np.float64],
    progress: Callable[[int, int], None],
) -> Insertions:
    """Find the insertions, fasteners and manual parts (module docstring).

    Parameters
    ----------
    prepared : PreparedAssembly
        The parts and tolerances.
    contacts, motions
        The records of the ``contacts`` and ``motions`` stages.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    progress : callable (done, total)
        Called after each pair in contact.
    """
    assembly, sin_angle = prepared.assembly, prepared.tol.sin_angle
    n, names = assembly.n, assembly.names
    free, cfree = motions.free, motions.cfree
    insertion = np.zeros((n, n), bool)
    axis = np.full((n, n), -1, np.int64)
    for k, ((i, j), patch) in enumerate(sorted(motions.motion_patches.items())):
        found, sense = insertion_axis(patch, cfree[:, i, j], free[:, i, j], axes, sin_angle)
        if sense > 0:
            insertion[i, j], axis[i, j] = True, found
        elif sense < 0:
            insertion[j, i], axis[j, i] = True, found
        progress(k + 1, len(motions.patches))
    ring = np.array([kind == "ring" for kind in assembly.kinds])
    insertion[ring, :] = insertion[:, ring] = False
    axis[~insertion] = -1
    # Fasteners (name, shape, thread): a nut or washer is put onto its screw. Then the parts
    # no translation frees from the parts they hook into become manual steps.
    threads = contacts.threads
    fasteners = find_fasteners(names, [p.mesh for p in assembly.parts], threads, axes, sin_angle)
    insertion, axis = orient_insertions(insertion, axis, cfree, fasteners, names)
    manual, kinds = read_manual_parts(
        assembly,
        free,
        motions.contact,
        motions.patches,
        motions.motion_patches,
        set(threads.fits),
        axes,
        sin_angle,
    )
    return Insertions(insertion, axis, fasteners, manual, kinds)
