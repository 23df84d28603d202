"""Bought-in components: sub-assemblies whose parts cannot be taken apart, read as one part.

Vendor models (servos, motors, bearings) arrive as sub-assemblies of the STEP tree whose
pieces (case, cover, gears, horn, screws) overlap or lock each other: as modelled, no
sequence can assemble them, and a robot gets them as one unit anyway. ``merge_components``
reads such a sub-assembly as one rigid part named after it.

A sub-assembly (a name in ``Part.path``) is read as one part when all of these hold:

- it is not the whole model (it leaves some part out) and has at least two parts;
- ``asgen.toml`` does not keep it split (``Assembly.split``);
- its parts lie together: their boxes, grown by the contact tolerance, connect them all (a
  cheap test that skips bags of fasteners spread over the product at once);
- they cannot be taken apart: greedy disassembly by translations of its parts alone gets
  stuck (``separation.stuck_parts``: some of them lock each other), or two of them
  interpenetrate deeper than the overlap limit.

The relations deciding this are those of the sub-assembly's parts alone, computed with the
tolerances of the whole model (pairwise relations do not depend on the other parts, so these
are the whole model's relations restricted to them). Sub-assemblies are tried innermost
first; a merged one is one part of the sub-assembly around it. Each merge leaves a note at the
start of ``Assembly.warnings`` saying what was merged and why.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import numpy.typing as npt
from scipy.sparse.csgraph import connected_components

from asgen.model.assembly import Assembly, Part
from asgen.model.groups import merge_parts, sub_assemblies
from asgen.model.names import natural_key, unique_names
from asgen.relations.compute import compute_relations
from asgen.relations.options import (
    RelationOptions,
    Tolerances,
    assembly_tolerances,
    options_of,
)
from asgen.relations.separation import stuck_parts
from asgen.vocabulary import Progress


def merge_components(
    assembly: Assembly,
    options: RelationOptions | None = None,
    progress: Progress | None = None,
) -> Assembly:
    """Read every sub-assembly whose parts cannot be taken apart as one rigid part.

    Parameters
    ----------
    assembly : Assembly
        Parts with their ``path`` in the model's tree (empty paths: nothing to do).
    options : RelationOptions or None
        The options the whole model's relations will be computed with (what they leave
        None, its ``asgen.toml`` may set: ``options.options_of``).
    progress : callable (stage, done, total) or None
        Told how many sub-assemblies were decided (stage ``"components"``).

    Returns
    -------
    Assembly
        ``assembly`` itself when nothing is merged; else a copy with each merged
        sub-assembly as one part (``Part.members`` lists its parts), in natural name
        order, with a note per merge at the start of ``warnings``.

    Examples
    --------
    A servo sub-assembly whose horn overlaps its case by 2 mm (deeper than the overlap
    limit of this 100 mm model), on a plate that is not part of it:

    >>> import trimesh
    >>> from asgen.model import Assembly, Part
    >>> def box(size, centre):
    ...     return trimesh.creation.box(size, trimesh.transformations.translation_matrix(centre))
    >>> plate = Part("plate", box([100, 60, 5], [0, 0, -2.5]), path=("robot",))
    >>> case = Part("case", box([20, 10, 20], [0, 0, 10]), path=("robot", "servo"))
    >>> horn = Part("horn", box([4, 4, 6], [0, 0, 21]), path=("robot", "servo"))
    >>> merged = merge_components(Assembly((case, horn, plate)))
    >>> merged.names, merged.parts[1].members
    (('plate', 'servo'), ('case', 'horn'))
    """
    report = progress if progress is not None else _silent
    groups = sub_assemblies(assembly.parts)
    if not groups:
        return assembly
    options = options_of(assembly, options)
    tol = assembly_tolerances(assembly, options)
    local = RelationOptions(
        contact_tolerance=tol.contact,
        penetration_tolerance=tol.penetration,
        overlap_limit=tol.overlap_limit,
        clearance_limit=tol.clearance,
        up="+z",  # any frame: its six directions are the model's axes either way
        sample_spacing=tol.spacing,
        angle_tolerance=options.angle_tolerance,
        seed=options.seed,
        ring_search=options.ring_search,
    )
    parts = list(assembly.parts)
    notes: list[str] = []
    for done, (group, _) in enumerate(groups, start=1):
        members = [k for k, p in enumerate(parts) if group in p.path]
        report("components", done, len(groups))
        if group in assembly.split or len(members) < 2 or len(members) == len(parts):
            continue
        if not _boxes_connected(np.array([parts[k].mesh.bounds for k in members]), tol.contact):
            continue
        chosen = [parts[k] for k in members]
        reason = _inseparable(assembly, chosen, local, tol)
        if reason is None:
            continue
        level = chosen[0].path.index(group)
        rest = [p for k, p in enumerate(parts) if k not in members]
        name = unique_names([group], taken=sorted(p.name for p in rest))[0]
        merged = merge_parts(chosen, name, chosen[0].path[:level])
        parts = sorted([*rest, merged], key=lambda p: natural_key(p.name))
        notes.append(
            f"{assembly.source or 'assembly'}: sub-assembly {group!r} is read as one part "
            f"({len(chosen)} parts: {', '.join(p.name for p in chosen)}): {reason}; "
            f"asgen.toml split = [{group!r}] keeps its parts apart"
        )
    if not notes:
        return assembly
    # the notes come first: they change what the parts are, so they are shown first
    return dataclasses.replace(assembly, parts=tuple(parts), warnings=(*notes, *assembly.warnings))


def _inseparable(
    assembly: Assembly, members: list[Part], options: RelationOptions, tol: Tolerances
) -> str | None:
    """Why ``members`` cannot be taken apart from each other, or None if they can."""
    sub = Assembly(tuple(members), units=assembly.units, source=assembly.source)
    rel = compute_relations(sub, options)
    stuck = stuck_parts(np.asarray(~rel.free | rel.precedence[None], dtype=bool))
    if stuck.any():
        names = ", ".join(rel.names[k] for k in np.flatnonzero(stuck))
        return f"{names} cannot be taken apart by any translation"
    upper = np.triu(rel.overlap > tol.overlap_limit, 1)
    if upper.any():
        i, j = np.argwhere(upper)[0]
        return (
            f"{rel.names[i]} and {rel.names[j]} interpenetrate {rel.overlap[i, j]:.3g} "
            f"{assembly.units} deep (the overlap limit is {tol.overlap_limit:.3g})"
        )
    return None


def _boxes_connected(bounds: npt.NDArray[np.float64], margin: float) -> bool:
    """Whether boxes ``(m, 2, 3)`` grown by ``margin`` overlap in one connected chain."""
    lo, hi = bounds[:, 0], bounds[:, 1]
    near = ((lo[:, None] <= hi[None] + margin) & (lo[None] <= hi[:, None] + margin)).all(axis=2)
    count, _ = connected_components(near, directed=False)
    return bool(count == 1)


def _silent(stage: str, done: int, total: int) -> None:
    """Progress sink that does nothing."""
