"""From an ``Assembly`` to its ``Relations``: frame, contacts, free, cfree and C, insertions.

Stages (their seconds go to ``Relations.timings``):

``prepare``
    Per part: vertices welded, every shell wound outward (``winding``), a ray scene,
    points spread by area and crease length with their inward moves (``sampling``,
    ``geometry.prepare_part``), each with its own random stream. Two parts with the same
    surface (a part exported twice) are refused (``prepared.find_duplicates``).
``frame``
    The up axis (``RelationOptions.up``, else the stable poses of the parts wound outward:
    ``frame.choose_up``).
``contact``
    Pairs whose boxes come within the contact tolerance: contact points with their own
    facet normals, the centroid, the overlap depth (``contact.find_contact_prepared``).
    Pairs that interpenetrate (a broken model) get the overlap cut out of either part
    (``overlap.read_overlaps``). Each part's points are then checked against the deepest
    erosion its pairs will ask for (``geometry.with_reach``).
``deform``
    Only when a part is ring-shaped or string-like: rings scaled in their plane until they
    can leave each part they touch, strings cut down to their rigid end pieces before
    ``prepare`` (``deformable``).
``free``
    The three positive directions swept, pairs pruned by swept boxes, the negative directions
    by transpose (``free.free_matrix``); interpenetrating pairs swept in each reading, a
    direction free when either reading frees it (``overlap.overlap_motions``).
``cfree``
    First the clearance fits (``find_clearance_fits``): pairs blocked across an axis by the
    sweeps and free along it, whose contact found with the clearance limit as the
    tolerance makes them an insertion, join the contacts with that patch. Then the 12
    motions from the contact normals, upper triangle, ``C = 12 - sum cfree``.
``insertion``
    Peg-in-hole pairs and their axes (``motions.insertion_axis``); the fasteners
    (``fasteners.find_fasteners``: a nut or washer is put onto its screw) and the parts that
    need a rotation (``rotation.find_manual_parts``, kind ``manual``).
``support``
    What support under gravity needs (``support.support_geometry``): each part's mass and
    centre of mass from its whole mesh (densities and masses from ``asgen.toml``), the table
    under the product, and a summary of the contact patches the motions were read from
    (after carving, threads and clearance fits).

Threads drawn into their mates are read between ``contact`` and ``free``
(``threads.read_threads``): the screw's shank is reduced to its core radius for that pair's
sweeps and motions, as one reading of the pair in place of carving.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.errors import ModelError, quoted
from asgen.model.assembly import Assembly
from asgen.relations.contact import ContactPatch, find_contact_prepared
from asgen.relations.deformable import (
    apply_ring_overrides,
    deform_rings,
    merge_deformations,
)
from asgen.relations.fasteners import find_fasteners, orient_insertions
from asgen.relations.frame import choose_up
from asgen.relations.free import free_matrix
from asgen.relations.geometry import PartGeometry, with_reach
from asgen.relations.motions import constraint_free, insertion_axis
from asgen.relations.options import RelationOptions, Tolerances
from asgen.relations.overlap import (
    Overlap,
    Reading,
    overlap_motions,
    overlap_warning,
    read_overlaps,
)
from asgen.relations.prepared import PreparedAssembly, prepare_assembly
from asgen.relations.rotation import read_manual_parts
from asgen.relations.support import DEFAULT_FRICTION, DEFAULT_MARGIN, support_geometry
from asgen.relations.support_io import as_written
from asgen.relations.threads import read_threads
from asgen.relations.values import Frame, Relations
from asgen.vocabulary import Progress


def compute_relations(
    assembly: Assembly,
    options: RelationOptions | None = None,
    progress: Progress | None = None,
) -> Relations:
    """Compute the part-pair relations of an assembly, its deformable parts included.

    Rigid parts as they are; ring-shaped parts (kind ``ring``) with the radial scale that
    frees them and string-like parts (kind ``string``) through their rigid end pieces
    (``asgen.relations.rings``, ``asgen.relations.strings``); parts of kind ``manual`` as
    rigid parts, marked for the planner.

    Parameters
    ----------
    assembly : Assembly
        Parts in their assembled pose.
    options : RelationOptions or None
        Tolerances, up axis, sampling. What they leave None (all of it for None), the
        model's ``asgen.toml`` may set (``Assembly.config``, ``options.options_of``).
    progress : callable (stage, done, total) or None
        Told how far each stage is; the stages are listed in the module docstring.

    Returns
    -------
    Relations
        Matrices in the assembly frame, with the tolerances used, the warnings (overlaps in
        the assembled pose with their depth, non-watertight parts) and the seconds per stage.

    References
    ----------
    Kiyokawa et al., sections "Extraction of Part Relationships between Rigid Parts" and
    "Extraction of Part Relationships for Deformable Parts".

    Examples
    --------
    >>> import trimesh
    >>> from asgen.model import Assembly, Part
    >>> bottom = trimesh.creation.box([40, 40, 10])
    >>> top = trimesh.creation.box([20, 20, 10])
    >>> _ = top.apply_translation([0, 0, 10])
    >>> rel = compute_relations(Assembly((Part("bottom", bottom), Part("top", top))))
    >>> rel.frame.up, int(rel.C[0, 1]), rel.free[:, 1, 0].astype(int).tolist()
    ('+z', 5, [1, 1, 1, 1, 1, 0])
    """
    return relations_from(prepare_assembly(assembly, options, progress), progress)


def relations_from(prepared: PreparedAssembly, progress: Progress | None = None) -> Relations:
    """Compute the relations of a prepared assembly (every stage after ``prepare``).

    ``compute_relations(assembly, options)`` is
    ``relations_from(prepare_assembly(assembly, options))``; preparing once and reusing
    the unchanged parts of a prepared model (``prepare_assembly(..., reuse=...)``) saves
    preparing them again when only some parts change.
    """
    report = progress if progress is not None else _silent
    timings: list[tuple[str, float]] = [("prepare", prepared.seconds)]
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        timings.append((stage, now - clock))
        clock = now

    assembly, options, tol = prepared.assembly, prepared.options, prepared.tol
    n = assembly.n
    names = assembly.names
    parts = list(prepared.parts)
    warnings = list(prepared.warnings)
    strings = prepared.strings
    deformable = strings is not None

    report("frame", 0, 1)
    up_choice = None
    if options.up is None:
        unit_meshes, size = _frame_meshes(assembly, parts)
        chosen = choose_up(unit_meshes, assembly.native_up)
        # the poses' face areas back in model units
        poses = tuple((up, area * size**2) for up, area in chosen.poses)
        up_choice = dataclasses.replace(chosen, poses=poses)
    frame = Frame(up_choice.up if up_choice is not None else str(options.up))
    axes = frame.vectors_in_model()[::2].copy()
    report("frame", 1, 1)
    lap("frame")

    patches = find_contacts(parts, tol, lambda done, total: report("contact", done, total))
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
    parts = [with_reach(part, float(need[k])) for k, part in enumerate(parts)]
    lap("contact")

    if strings is not None:
        report("deform", 0, 1)
        rings = deform_rings(assembly, parts, patches, tol, axes, options.ring_search)
        warnings += list(strings.warnings) + list(rings.warnings)
        deformations = merge_deformations(assembly, strings.deformations, rings.deformations)
        report("deform", 1, 1)
        lap("deform")
    else:
        deformations = ()

    erosion = tol.penetration + absorbed
    free = free_matrix(
        parts,
        axes,
        erosion,
        lambda done, total: report("free", done, total),
        {*overlaps, *threaded},
    )
    # Interpenetrating pairs: a motion is free when it is free in either reading; thread
    # pairs in their one reading.
    overlap_flags: dict[tuple[int, int], npt.NDArray[np.bool_]] = {}
    for (i, j), interpenetrating in sorted({**overlaps, **threaded}.items()):
        moves = overlap_motions(parts, interpenetrating, axes, tol)
        free[:, i, j] = moves.free
        free[np.arange(6) ^ 1, j, i] = moves.free
        motion_patches[(i, j)] = moves.patch
        overlap_flags[(i, j)] = moves.cfree
        if (i, j) in overlaps:
            carve_warnings.append(
                overlap_warning(
                    interpenetrating, moves, patches[(i, j)], names, tol, assembly.units
                )
            )
    warnings += carve_warnings
    lap("free")

    ring = np.array([kind == "ring" for kind in assembly.kinds])
    fits = find_clearance_fits(parts, motion_patches, free, tol, axes, ring)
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
        flags = overlap_flags.get((i, j))
        if flags is None:
            flags = constraint_free(patch, axes, tol.sin_angle)
        if patch.buried and (i, j) not in overlap_flags and not patch.facing.any():
            flags[:] = False  # interpenetrating, not carved, no face contact to read: stuck
        cfree[:, i, j] = flags
        cfree[flip, j, i] = flags
        report("cfree", k + 1, len(patches))
    if deformable:
        free, cfree = apply_ring_overrides(rings, free, cfree)
    C = np.where(contact, 12 - cfree.sum(axis=0), 0).astype(np.int64)
    lap("cfree")

    insertion = np.zeros((n, n), bool)
    axis = np.full((n, n), -1, np.int64)
    for k, ((i, j), patch) in enumerate(sorted(motion_patches.items())):
        found, sense = insertion_axis(patch, cfree[:, i, j], free[:, i, j], axes, tol.sin_angle)
        if sense > 0:
            insertion[i, j], axis[i, j] = True, found
        elif sense < 0:
            insertion[j, i], axis[j, i] = True, found
        report("insertion", k + 1, len(patches))
    insertion[ring, :] = insertion[:, ring] = False
    axis[~insertion] = -1
    # Fasteners (name, shape, thread): a nut or washer is put onto its screw. Then the parts
    # no translation frees from the parts they hook into become manual steps.
    fasteners = find_fasteners(
        names, [p.mesh for p in assembly.parts], threads, axes, tol.sin_angle
    )
    insertion, axis = orient_insertions(insertion, axis, cfree, fasteners, names)
    manual, kinds = read_manual_parts(
        assembly, free, contact, patches, motion_patches, set(threads.fits), axes, tol.sin_angle
    )
    lap("insertion")

    report("support", 0, 1)
    densities, masses, mass_warnings = _mass_settings(assembly)
    gravity = assembly.gravity
    support, support_warnings = support_geometry(
        [p.mesh for p in assembly.parts],
        frame,
        names,
        motion_patches,
        tol.contact,
        density=1.0 if gravity.density is None else gravity.density,
        densities=densities,
        masses=masses,
        friction=DEFAULT_FRICTION if gravity.friction is None else gravity.friction,
        margin=DEFAULT_MARGIN if gravity.margin is None else gravity.margin,
    )
    support = as_written(support, names)  # as relations.json keeps it: plans from either agree
    warnings += [*mass_warnings, *support_warnings]
    report("support", 1, 1)
    lap("support")

    precedence = np.zeros((n, n), bool)
    reasons: list[tuple[str, str, str]] = []
    for before, after, why in rings.precedence if deformable else ():
        precedence[before, after] = True
        reasons.append((names[before], names[after], why))

    return Relations(
        names=names,
        kinds=kinds,
        frame=frame,
        free=free,
        contact=contact,
        cfree=cfree,
        C=C,
        insertion=insertion,
        insertion_axis=axis,
        contact_centroid=centroid,
        overlap=overlap,
        contact_tolerance=tol.contact,
        penetration_tolerance=tol.penetration,
        clearance_limit=tol.clearance,
        units=assembly.units,
        deformations=deformations,
        warnings=tuple(warnings),
        timings=tuple(timings),
        precedence=precedence,
        precedence_why=tuple(reasons),
        fasteners=fasteners,
        manual=manual,
        up_choice=up_choice,
        support=support,
    )


def _mass_settings(
    assembly: Assembly,
) -> tuple[dict[str, float], dict[str, float], list[str]]:
    """Return the per-part densities and masses of ``asgen.toml`` for the parts planned.

    Settings of parts left out (``exclude``) are dropped. A part read as part of another
    (a bought-in component merged into one part) cannot have its own mass: an error naming
    the part it is in.
    """
    names = set(assembly.names)
    merged_into = {member: p.name for p in assembly.parts for member in p.members}
    out: list[dict[str, float]] = []
    for key, given in (("density", assembly.gravity.densities), ("mass", assembly.gravity.masses)):
        kept: dict[str, float] = {}
        for name, value in given:
            if name in names:
                kept[name] = value
            elif name in merged_into:
                whole = merged_into[name]
                raise ModelError(
                    f"asgen.toml: parts.{quoted(name)}.{key}: the part is read as part of "
                    f"{quoted(whole)} (parts that cannot be taken apart, merged into one); "
                    f"give the {key} of {quoted(whole)} instead"
                )
        out.append(kept)
    densities, masses = out
    warnings = []
    rest = len(names) - len(names & (set(masses) | set(densities)))
    if masses and rest and assembly.gravity.density is None:
        warnings.append(
            f"asgen.toml gives the mass of {len(masses)} part{'s' if len(masses) != 1 else ''} "
            f"but no density: the other {rest} weigh their volume in {assembly.units}^3 "
            "(density 1); set density (mass per cubic model unit, in the masses' unit)"
        )
    return densities, masses, warnings


def find_contacts(
    parts: list[PartGeometry],
    tol: Tolerances,
    progress: Callable[[int, int], None] | None = None,
) -> dict[tuple[int, int], ContactPatch]:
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
    near = _boxes_near(bounds, tol.contact)
    angle = float(np.degrees(np.arcsin(tol.sin_angle)))
    candidates = np.argwhere(np.triu(near, 1))
    patches: dict[tuple[int, int], ContactPatch] = {}
    for k, (i, j) in enumerate(candidates):
        patch = find_contact_prepared(parts[i], parts[j], tol.contact, tol.overlap_limit, angle)
        if patch is not None:
            patches[(int(i), int(j))] = patch
        if progress is not None:
            progress(k + 1, len(candidates))
    return patches


def find_clearance_fits(
    parts: list[PartGeometry],
    patches: dict[tuple[int, int], ContactPatch],
    free: npt.NDArray[np.bool_],
    tol: Tolerances,
    axes: npt.NDArray[np.float64],
    excluded: npt.NDArray[np.bool_] | None = None,
) -> dict[tuple[int, int], ContactPatch]:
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
    near = np.triu(_boxes_near(bounds, tol.clearance), 1)
    if excluded is not None:
        near[excluded, :] = near[:, excluded] = False
    angle = float(np.degrees(np.arcsin(tol.sin_angle)))
    fits: dict[tuple[int, int], ContactPatch] = {}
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


def _frame_meshes(
    assembly: Assembly, parts: list[PartGeometry]
) -> tuple[list[trimesh.Trimesh], float]:
    """Return the parts wound outward (strings whole), centred and scaled to unit size.

    Also returns the size (the assembly's diagonal) they were divided by.

    The up axis does not change under either, and the stable-pose search then never meets
    numbers far from one (its convex hull merges vertices by an absolute tolerance).
    """
    low, high = assembly.bounds()
    centre, size = (low + high) / 2, float(np.linalg.norm(high - low))
    out = []
    for part, geometry in zip(assembly.parts, parts, strict=True):
        mesh = part.mesh if part.kind == "string" else geometry.mesh
        vertices = (np.asarray(mesh.vertices, dtype=np.float64) - centre) / size
        out.append(trimesh.Trimesh(vertices, np.asarray(mesh.faces), process=False))
    return out, size


def _boxes_near(bounds: npt.NDArray[np.float64], margin: float) -> npt.NDArray[np.bool_]:
    lo, hi = bounds[:, 0], bounds[:, 1]
    near = (lo[:, None] <= hi[None] + margin) & (lo[None] <= hi[:, None] + margin)
    return np.asarray(near.all(axis=2), dtype=bool)


def _silent(stage: str, done: int, total: int) -> None:
    """Progress sink that does nothing."""
