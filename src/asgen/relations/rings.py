"""Ring-shaped parts (rubber bands, belts, chains, O-rings): the scale that frees them.

Each ring is scaled radially in its own best-fit plane about its centre
(``asgen.relations.ring_shape``), so it widens or narrows and keeps its thickness along the
normal.

The search tries ``s = 1 + delta`` and ``s = 1 - delta`` for ``delta = step, 2 step, ...``
up to ``max_strain`` (expansion first at equal ``delta``), then bisects between the last
failing and the first passing ``delta`` on that side down to ``resolution``, and adopts
the smallest change that passes. The trial sweeps use the penetration tolerance alone
(not the pair's overlap in the assembled pose, which would let the belt pass rims it
still overlaps); an overlap that is left at a scale
blocks, which can only make the factor larger. A side is abandoned as soon as a coarse
factor that passes makes the ring cut deeper into a part it touches than it does in the
assembled pose (by more than the penetration tolerance): a ring that is inside material
would otherwise look free to slide along inside it. Trials reuse the unscaled ring's ray
scene through the inverse map (``scaled_geometry``).

How "at least one of the 12 constraint-free flags becomes free" is read. (1) *Per
touching part*: a factor passes when, against **every** part that cages the ring -- it
touches the ring in the assembled pose and blocks it in all six directions -- at least
one flag is free. (Parts the ring touches but can already leave, such as a support its
lower run rests on, keep the relations of the assembled shape and do not limit the
scaling, which would otherwise push the ring into them.) Read overall (one flag against
any one part), the rule adopts the first factor that frees the ring from its easiest
pulley while the others still cage it, so no sequence could place it (docs/design.md,
"Deformable parts", has the measured case).
(2) *The translations to infinity* (``free``): infinitesimal flags (``cfree``) cannot
decide, because scaling by any ``s != 1`` lifts the ring off its groove and every
infinitesimal motion into the gap is then "free" -- while the ring still cannot be taken
off. A ring round two pulleys is even free at ``s = 1`` to move infinitesimally away from
one pulley. What the paper's figure shows -- the band stretched until it passes over the
flange -- is a translation that can be continued to infinity. So the search asks, per
caging part, whether one of the six ``free`` flags holds with the scaled shape.
``Deformation.freed`` lists the translations that are free at the adopted factor against
some caging part (all six were blocked at ``s = 1``).

Relations of the adopted shape: for each part j that cages the ring, ``free[:, ring, j]``
and ``cfree[:, ring, j]`` come from the scaled ring (cfree from its contact with j, all
free where the scaled ring no longer touches j: a slack ring adds no constraint, so its C
there is 0); pairs with other parts keep the assembled shape, since the scaled ring may
pass through them;
``contact`` stays that of the assembled pose; insertion rows and columns are zero. A ring
no factor frees keeps its assembled shape, with a warning and ``factor=None``.

References
----------
Kiyokawa, Takamatsu, Ogasawara, "Assembly Sequences Based on Multiple Criteria Against
Products with Deformable Parts", section "Extraction of Part Relationships for Deformable
Parts" (string-like parts by their rigid tips; ring-shaped parts scaled radially until one
of the 12 constraint-free flags becomes 1; insertion entries of rings set to zero).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.directions import DIRECTIONS
from asgen.errors import quoted
from asgen.model.assembly import Assembly
from asgen.relations.contact import ContactPatch, find_contact_prepared
from asgen.relations.free import translation_free_prepared
from asgen.relations.geometry import PartGeometry
from asgen.relations.motions import constraint_free
from asgen.relations.options import RingSearchOptions, Tolerances
from asgen.relations.ring_shape import ring_plane, scaled_geometry
from asgen.relations.values import Deformation


@dataclass(frozen=True, slots=True)
class RingOverride:
    """Relations of a scaled ring with one part it touches.

    Parameters
    ----------
    ring, other : int
        Part indices.
    free : (6,) bool
        ``free[:, ring, other]`` with the scaled ring.
    cfree : (12,) bool
        ``cfree[:, ring, other]`` with the scaled ring (all True where it no longer touches).
    """

    ring: int
    other: int
    free: npt.NDArray[np.bool_]
    cfree: npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class RingResult:
    """What the ring search decided for every ring-shaped part.

    Parameters
    ----------
    overrides : tuple of RingOverride
        The pair relations to use instead of the assembled shape's.
    deformations : tuple of Deformation
        One per ring part, in part order.
    warnings : tuple of str
        Rings no factor frees, rings that are not flat.
    seconds : float
        Time spent.
    precedence : tuple of (int, int, str)
        ``(caging part, ring, why)``: the caging part must be assembled before the ring.
        Against it the stretched ring is free, and by the identity of ``free`` the part could
        then come in through the stretched ring; a robot cannot hold a ring stretched in the
        air while a part is pushed through it, so the ring goes on after the parts it wraps.
    """

    overrides: tuple[RingOverride, ...] = ()
    deformations: tuple[Deformation, ...] = ()
    warnings: tuple[str, ...] = ()
    seconds: float = 0.0
    precedence: tuple[tuple[int, int, str], ...] = ()


@dataclass(frozen=True, slots=True)
class _Trial:
    factor: float
    passed: bool
    cut: bool  # the scaled ring cuts deeper into a part it touches: stop on this side
    geometry: PartGeometry


def deform_rings(
    assembly: Assembly,
    parts: Sequence[PartGeometry],
    patches: Mapping[tuple[int, int], ContactPatch],
    tol: Tolerances,
    axes: npt.ArrayLike,
    options: RingSearchOptions | None = None,
) -> RingResult:
    """Scale every ring-shaped part until it can leave each part it touches.

    Parameters
    ----------
    assembly : Assembly
        The parts, with their kinds.
    parts : sequence of PartGeometry
        The prepared parts, in part order (``geometry.prepare_part``).
    patches : mapping (i, j) -> ContactPatch
        Contact patches of the assembled pose, ``i < j``.
    tol : Tolerances
        Contact and penetration tolerances.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    options : RingSearchOptions or None
        The searched range and resolution (default ``RingSearchOptions()``).

    Returns
    -------
    RingResult
        Pair relations for ``apply_ring_overrides`` and a ``Deformation`` per ring.

    References
    ----------
    Kiyokawa et al., section "Extraction of Part Relationships for Deformable Parts",
    "Ring-shaped parts"; the reading of the rule is in the module docstring.
    """
    clock = time.perf_counter()
    options = options or RingSearchOptions()
    axes = np.asarray(axes, dtype=float)
    vectors = np.repeat(axes, 2, axis=0) * np.tile([1.0, -1.0], 3)[:, None]
    overrides: list[RingOverride] = []
    deformations: list[Deformation] = []
    warnings: list[str] = []
    precedence: list[tuple[int, int, str]] = []
    for r, part in enumerate(assembly.parts):
        if part.kind != "ring":
            continue
        found = _deform_ring(assembly, r, parts, patches, tol, axes, vectors, options)
        overrides.extend(found[0])
        precedence.extend(
            (
                o.other,
                r,
                f"{assembly.names[o.other]} cages the ring {part.name} in its assembled shape "
                "and lets it pass only deformed: a ring goes on after the parts it wraps",
            )
            for o in found[0]
        )
        deformations.append(found[1])
        warnings.extend(found[2])
    return RingResult(
        overrides=tuple(overrides),
        deformations=tuple(deformations),
        warnings=tuple(warnings),
        seconds=time.perf_counter() - clock,
        precedence=tuple(precedence),
    )


def _deform_ring(
    assembly: Assembly,
    r: int,
    parts: Sequence[PartGeometry],
    patches: Mapping[tuple[int, int], ContactPatch],
    tol: Tolerances,
    axes: npt.NDArray[np.float64],
    vectors: npt.NDArray[np.float64],
    options: RingSearchOptions,
) -> tuple[list[RingOverride], Deformation, list[str]]:
    part = assembly.parts[r]
    names = assembly.names
    warnings: list[str] = []
    plane = ring_plane(part.mesh)
    if plane.flatness > 0.25:
        warnings.append(
            f"ring part {quoted(part.name)} is not flat (flatness {plane.flatness:.2f}); it is "
            "scaled in its best-fit plane"
        )
    touching = sorted({j if i == r else i for (i, j) in patches if r in (i, j)})
    depth = {j: patches[(min(r, j), max(r, j))].depth for j in touching}
    base = parts[r]
    if not touching:
        note = "touches no part; left as it is"
        return [], Deformation(part.name, "ring", part.kind_source, 1.0, (), (), note), warnings
    # Directions along the ring's normal first: they are the ones scaling frees.
    order = sorted(range(6), key=lambda d: (-round(float(abs(vectors[d] @ plane.normal)), 9), d))
    eroded: dict[tuple[int, float], npt.NDArray[np.float64]] = {}

    def flags(
        geometry: PartGeometry, j: int, overlap: float, stop_at_free: bool
    ) -> npt.NDArray[np.bool_]:
        # Only penetration added by the motion counts: the pair's own overlap at this scale.
        erosion = tol.penetration + overlap
        own = geometry.eroded_points(erosion)
        if (j, erosion) not in eroded:
            eroded[(j, erosion)] = parts[j].eroded_points(erosion)
        other = eroded[(j, erosion)]
        out = np.zeros(6, bool)
        for d in order:
            out[d] = translation_free_prepared(geometry, parts[j], vectors[d], erosion, own, other)
            if out[d] and stop_at_free:
                break
        return out

    angle = float(np.degrees(np.arcsin(tol.sin_angle)))

    def contact(geometry: PartGeometry, j: int) -> ContactPatch | None:
        return find_contact_prepared(geometry, parts[j], tol.contact, tol.overlap_limit, angle)

    # The parts that cage the ring: touching and blocking it in all six directions. Parts it
    # can already leave (a support its lower run rests on) keep the assembled relations and
    # do not limit the scaling.
    before = {j: flags(base, j, depth[j], stop_at_free=False) for j in touching}
    caging = [j for j in touching if not before[j].any()]
    blocking_first = list(caging)

    def trial(factor: float, check_cut: bool) -> _Trial:
        # Swept with the penetration tolerance alone: an overlap left at this scale blocks,
        # which can only make the adopted factor larger, never free a ring that is not.
        geometry = scaled_geometry(base, plane, factor)
        for j in list(blocking_first):
            if not flags(geometry, j, 0.0, stop_at_free=True).any():
                blocking_first.remove(j)
                blocking_first.insert(0, j)
                return _Trial(factor, False, False, geometry)
        for j in caging if check_cut else ():
            patch = contact(geometry, j)
            if patch is not None and patch.depth > depth[j] + tol.penetration:
                return _Trial(factor, False, True, geometry)
        return _Trial(factor, True, False, geometry)

    if not caging:
        note = "can leave every part it touches as it is; left as it is"
        return [], Deformation(part.name, "ring", part.kind_source, 1.0, (), (), note), warnings
    adopted = _search(trial, options)
    if adopted is None:
        stuck = ", ".join(repr(names[j]) for j in caging)
        note = (
            f"no radial scale factor in [{1 - options.max_strain:g}, {1 + options.max_strain:g}] "
            f"frees it from every part it touches (blocked in all six directions by {stuck} "
            "in the assembled pose); its relations are those of its assembled shape"
        )
        warnings.append(f"ring part {quoted(part.name)}: {note}")
        return [], Deformation(part.name, "ring", part.kind_source, None, (), (), note), warnings

    overrides: list[RingOverride] = []
    freed = np.zeros(6, bool)
    details = []
    for j in caging:
        patch = contact(adopted.geometry, j)
        after = flags(adopted.geometry, j, 0.0 if patch is None else patch.depth, False)
        motions = (
            np.ones(12, bool) if patch is None else constraint_free(patch, axes, tol.sin_angle)
        )
        overrides.append(RingOverride(r, j, after, np.asarray(motions, bool)))
        freed |= after & ~before[j]
        labels = " ".join(DIRECTIONS[d] for d in range(6) if after[d]) or "nothing"
        details.append(f"{names[j]}: {labels}" + ("" if patch is not None else " (slack)"))
    factor = round(adopted.factor, 6)
    kept = [names[j] for j in touching if j not in caging]
    note = (
        f"scaled by {factor:g} in its plane (normal {np.round(plane.normal, 3).tolist()}, "
        f"centre {np.round(plane.centre, 3).tolist()}); free to infinity against "
        + "; ".join(details)
        + (f"; as assembled against {', '.join(kept)} (it can leave them unscaled)" if kept else "")
        + f"; assembled after {', '.join(names[j] for j in caging)} (they cage it in its "
        "assembled shape: a ring goes on after the parts it wraps)"
    )
    freed_labels = tuple(DIRECTIONS[d] for d in range(6) if freed[d])
    deformation = Deformation(part.name, "ring", part.kind_source, factor, freed_labels, (), note)
    return overrides, deformation, warnings


def _search(trial: Callable[[float, bool], _Trial], options: RingSearchOptions) -> _Trial | None:
    """Coarse steps both ways, then bisection on the first side that passes.

    Only the coarse trials check for cutting into a touching part: between a factor that
    fails and one that passes without cutting, a smaller change cuts no deeper.
    """
    count = math.ceil(options.max_strain / options.step - 1e-9)
    deltas = [min(options.step * k, options.max_strain) for k in range(1, count + 1)]
    open_side = {1: True, -1: True}
    last_fail = {1: 0.0, -1: 0.0}
    hit: tuple[int, float, _Trial] | None = None
    for delta in deltas:
        for side in (1, -1):
            if not open_side[side]:
                continue
            result = trial(1.0 + side * delta, True)
            if result.passed:
                hit = (side, delta, result)
                break
            if result.cut:
                open_side[side] = False
            else:
                last_fail[side] = delta
        if hit is not None:
            break
    if hit is None:
        return None
    side, high, best = hit
    low = last_fail[side]
    while high - low > options.resolution:
        middle = (low + high) / 2.0
        result = trial(1.0 + side * middle, False)
        if result.passed:
            high, best = middle, result
        else:
            low = middle
    return best


def apply_ring_overrides(
    result: RingResult, free: npt.ArrayLike, cfree: npt.ArrayLike
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Write the scaled rings' pair relations into ``free`` and ``cfree``.

    Parameters
    ----------
    result : RingResult
        From ``deform_rings``.
    free : (6, n, n) bool
        Interference-free matrix of the assembled shapes.
    cfree : (12, n, n) bool
        Constraint-free flags of the assembled shapes.

    Returns
    -------
    free : (6, n, n) bool
    cfree : (12, n, n) bool
        New arrays, with ``free[d, i, j] == free[d ^ 1, j, i]`` and the same for ``cfree``.
    """
    free_out = np.array(free, dtype=bool, copy=True)
    cfree_out = np.array(cfree, dtype=bool, copy=True)
    flip6, flip12 = np.arange(6) ^ 1, np.arange(12) ^ 1
    for o in result.overrides:
        free_out[:, o.ring, o.other] = o.free
        free_out[flip6, o.other, o.ring] = o.free
        cfree_out[:, o.ring, o.other] = o.cfree
        cfree_out[flip12, o.other, o.ring] = o.cfree
    return free_out, cfree_out
