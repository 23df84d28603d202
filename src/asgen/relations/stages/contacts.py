"""The ``contacts`` stage: the pairs that touch, with their patches, threads and overlaps.

Pairs whose boxes come within the contact tolerance get their contact points with their own
facet normals, the centroid and the overlap depth (``contact.find_contact_prepared``).
Threads drawn into their mates are read with the screw's shank at its core radius
(``threads.read_threads``); pairs that interpenetrate (a broken model) get the overlap cut
out of either part (``overlap.read_overlaps``). Each part's points are then checked against
the deepest erosion its pairs will ask for (``geometry.with_reach``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.relations.contact import ContactPatch, find_contact_prepared
from asgen.relations.geometry import PartGeometry, with_reach
from asgen.relations.options import Tolerances
from asgen.relations.overlap import Overlap, Reading, read_overlaps
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.threads import ThreadReading, read_threads

Pair = tuple[int, int]


@dataclass(frozen=True, slots=True, eq=False)
class Contacts:
    """What the ``contacts`` stage found.

    Parameters
    ----------
    parts : tuple of PartGeometry
        The prepared parts, checked against the erosions their pairs ask for.
    patches : dict
        ``{(i, j): ContactPatch}`` of the assembled pose, ``i < j``.
    threads : ThreadReading
        The thread fits and their readings.
    overlaps : dict
        ``{(i, j): Overlap}``: interpenetrating pairs with the overlap cut out.
    threaded : dict
        ``{(i, j): Overlap}``: thread pairs, in their one reading.
    motion_patches : dict
        ``{(i, j): ContactPatch}``: the patch each pair's motions are read from.
    contact : (n, n) bool
        Pairs in contact.
    overlap : (n, n) float
        The deepest overlap of each pair in the assembled pose (reported).
    absorbed : (n, n) float
        The overlap the sweeps erode away.
    warnings : tuple of str
        Pairs overlapping in the assembled pose, read as touching.
    carve_warnings : tuple of str
        What cutting out the overlaps noticed.
    """

    parts: tuple[PartGeometry, ...]
    patches: dict[Pair, ContactPatch]
    threads: ThreadReading
    overlaps: dict[Pair, Overlap]
    threaded: dict[Pair, Overlap]
    motion_patches: dict[Pair, ContactPatch]
    contact: npt.NDArray[np.bool_]
    overlap: npt.NDArray[np.float64]
    absorbed: npt.NDArray[np.float64]
    warnings: tuple[str, ...]
    carve_warnings: tuple[str, ...]


def contact_stage(
    prepared: PreparedAssembly, axes: npt.NDArray[np.float64], progress: Callable[[int, int], None]
) -> Contacts:
    """Find the contacts of every pair, read threads and cut out overlaps (module docstring).

    Parameters
    ----------
    prepared : PreparedAssembly
        The prepared parts, options and tolerances.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    progress : callable (done, total)
        Called after each candidate pair.
    """
    assembly, options, tol = prepared.assembly, prepared.options, prepared.tol
    n, names = assembly.n, assembly.names
    parts = list(prepared.parts)
    patches = find_contacts(parts, tol, progress)
    # Threads drawn into their mates are read with the screw's shank at its core radius:
    # one reading of the pair, swept and moved as the readings of a carved overlap are.
    threads = read_threads(parts, patches, tol, axes, options.seed)
    overlaps, carve_warnings = read_overlaps(
        parts,
        {pair: patch for pair, patch in patches.items() if pair not in threads.fits},
        tol,
        names,
        assembly.units,
        options.seed,
    )
    threaded = {
        pair: Overlap(pair, (Reading(side, geometry, threads.patches[pair]),), 0.0, (False, False))
        for pair, (side, geometry) in threads.reduced.items()
    }
    motion_patches = dict(patches)
    motion_patches.update(threads.patches)
    for pair, interpenetrating in overlaps.items():
        motion_patches[pair] = interpenetrating.readings[0].patch
    contact = np.zeros((n, n), bool)
    overlap = np.zeros((n, n))  # the real deepest overlap, reported
    absorbed = np.zeros((n, n))  # the overlap the sweeps erode away
    warnings = []
    for (i, j), patch in patches.items():
        contact[i, j] = contact[j, i] = True
        overlap[i, j] = overlap[j, i] = max(patch.depth, patch.buried_depth)
        absorbed[i, j] = absorbed[j, i] = motion_patches[(i, j)].depth
        if not patch.buried and patch.depth > tol.penetration and (i, j) not in threads.fits:
            warnings.append(
                f"parts {names[i]!r} and {names[j]!r} overlap by "
                f"{patch.depth:.3g} {assembly.units} in the assembled pose; read as "
                "touching, only penetration added by a motion counts"
            )
    # Each part's points are checked against the deepest erosion its pairs will ask for.
    need = np.full(n, tol.penetration)
    deepest = [(pair, patch.depth) for pair, patch in patches.items()]
    deepest += [
        (o.pair, r.patch.depth)
        for o in (*overlaps.values(), *threaded.values())
        for r in o.readings
    ]
    for (i, j), depth in deepest:
        need[[i, j]] = np.maximum(need[[i, j]], tol.penetration + depth)
    return Contacts(
        parts=tuple(with_reach(part, float(need[k])) for k, part in enumerate(parts)),
        patches=patches,
        threads=threads,
        overlaps=overlaps,
        threaded=threaded,
        motion_patches=motion_patches,
        contact=contact,
        overlap=overlap,
        absorbed=absorbed,
        warnings=tuple(warnings),
        carve_warnings=tuple(carve_warnings),
    )


def find_contacts(
    parts: list[PartGeometry],
    tol: Tolerances,
    progress: Callable[[int, int], None] | None = None,
) -> dict[Pair, ContactPatch]:
    """Contact patches of every pair ``i < j`` that touches or overlaps.

    Parameters
    ----------
    parts : list of PartGeometry
        The prepared parts.
    tol : Tolerances
        Contact tolerance and overlap limit.
    progress : callable (done, total) or None
        Called after each candidate pair.

    Returns
    -------
    dict
        ``{(i, j): ContactPatch}`` with the patch of i against j (normals from i into j).
    """
    n = len(parts)
    if n < 2:
        return {}
    bounds = np.array([p.bounds for p in parts])
    near = boxes_near(bounds, tol.contact)
    angle = float(np.degrees(np.arcsin(tol.sin_angle)))
    candidates = np.argwhere(np.triu(near, 1))
    patches: dict[Pair, ContactPatch] = {}
    for k, (i, j) in enumerate(candidates):
        patch = find_contact_prepared(parts[i], parts[j], tol.contact, tol.overlap_limit, angle)
        if patch is not None:
            patches[(int(i), int(j))] = patch
        if progress is not None:
            progress(k + 1, len(candidates))
    return patches


def boxes_near(bounds: npt.NDArray[np.float64], margin: float) -> npt.NDArray[np.bool_]:
    """``[i, j]``: the boxes ``bounds[i]`` and ``bounds[j]`` come within ``margin``."""
    lo, hi = bounds[:, 0], bounds[:, 1]
    near = (lo[:, None] <= hi[None] + margin) & (lo[None] <= hi[:, None] + margin)
    return np.asarray(near.all(axis=2), dtype=bool)
