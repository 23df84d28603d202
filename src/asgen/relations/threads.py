"""Threads drawn into their mates: a screw's shank read at its core radius for that pair.

CAD models draw a screw's thread at its nominal (major) diameter, often as a modelled helix,
and the nut or tapped hole at the tap-drill (minor) diameter, so the two overlap by a thin
shell round the screw's axis (0.2 mm for an M2 in the gripper's SG90 servo shaft). Reading
that overlap as solid blocks the screw: the sweeps shrink a part by the pair's overlap, but a
modelled thread is too thin at its crests to shrink by 0.2 mm (its vertices may move only 0.4
of the wall behind them), and a part that cannot shrink that far stays locked.

**A thread pair** is a pair in contact whose overlap in the assembled pose (deeper than the
penetration tolerance) is a thin shell round an axis: the contact points whose normals are
within 45 degrees of radial (thread flanks lean 30 degrees) lie round the axis in at least
seven of its eight sectors, their radii spread no more than 1.5 times the overlap depth plus
twice the contact tolerance, the overlap is at most half the mean radius, and 90 % of the
normals point the same way radially -- out of the *inner* part (the screw) into the *outer*
one (the nut, the tapped hole) -- and the shell runs along the axis at least twice as far as it
is thick across it (a spacer's rim drawn 1 mm into a panel is a shell across its axis, not
along it). The axis is tried along the three assembly axes, then along
the principal axes of the contact normals; the first candidate that fits is taken.

**Reading a thread pair.** For that pair only, the inner part's threaded shank is reduced to
the outer part's smallest radius there, its *core*: every vertex of the inner part closer to
the axis than the core radius plus twice the overlap is moved radially in to the core radius,
and the head (farther out) stays as it is. This is exact for what the matrices ask: the shank
then fits its hole line to line, so the sweeps find it free along the axis where nothing else
(a head, a blind hole's bottom) stops it and blocked across, and the contact with the reduced
shank gives the motions (``cfree``: the turn about the axis is free) and the insertion. It
costs one vertex move and one ``prepare_part`` per thread pair. The reduced part replaces the
inner one in that pair's sweeps and motions as a carved part does (``contact.carve_overlap``,
which needs watertight meshes and cuts the nut's material instead; reducing needs neither),
and the pair is not carved. A press fit with a shallow interference (a pin drawn larger than
its bore) is the same shell, and is read the same way: inserted along its axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.relations.contact import ContactPatch, find_contact_prepared
from asgen.relations.geometry import PartGeometry, prepare_part
from asgen.relations.options import Tolerances


@dataclass(frozen=True, slots=True)
class ThreadFit:
    """A thread pair's shell (``fit_thread``).

    Parameters
    ----------
    inner : int
        Which part of the pair is inside: 0 for a (the patch's first part), 1 for b.
    axis : (3,) float
        Unit axis of the shell.
    centre : (3,) float
        A point on the axis.
    core : float
        The outer part's smallest radius in the overlap: the inner part is reduced to it.
    crest : float
        The inner part's largest radius in the overlap (of its sampled contact points).
    """

    inner: int
    axis: npt.NDArray[np.float64]
    centre: npt.NDArray[np.float64]
    core: float
    crest: float


#: Share of the thread shell's lateral normals that must point out of the inner part.
SHELL_AGREEMENT = 0.8
#: The shell must hold points in at least this many of the eight sectors round its axis.
SHELL_SECTORS = 7
#: The overlap may be at most this share of the shell's mean radius (a thin shell).
SHELL_THINNESS = 0.5
#: The shell must run along the axis at least this many times its thickness across it.
SHELL_LENGTH = 2.0


def fit_thread(
    patch: ContactPatch,
    candidates: npt.NDArray[np.float64],
    contact_tolerance: float,
    penetration_tolerance: float,
) -> ThreadFit | None:
    """Return the thread shell of a pair's contact patch, or None (module docstring).

    Parameters
    ----------
    patch : ContactPatch
        The pair's contact in the assembled pose (normals from a into b).
    candidates : (k, 3) float
        Axis directions to try (unit vectors); the principal axes of the patch's normals
        are tried after them.
    contact_tolerance, penetration_tolerance : float
        Model lengths: the spread allowed beyond the overlap, and the overlap below which
        there is nothing to read (the sweeps' own shrinking absorbs it).

    Examples
    --------
    >>> from asgen.relations.contact import find_contact
    >>> from asgen.synth.fasteners import tapped_block, threaded_screw
    >>> screw, block = threaded_screw(major=1.5, thread=True), tapped_block(hole_radius=1.3)
    >>> fit = fit_thread(find_contact(screw, block, 0.01, 0.3), np.eye(3), 0.01, 0.01)
    >>> fit.inner, fit.axis.round(3).tolist(), round(fit.core, 2), round(fit.crest, 2)
    (0, [0.0, 0.0, 1.0], 1.3, 1.5)
    """
    if not patch.depth > penetration_tolerance:
        return None
    points, normals = patch.points, patch.normals
    if len(points) < 16:
        return None
    scatter = normals.T @ normals
    _, principal = np.linalg.eigh(scatter)
    tried = np.vstack([np.asarray(candidates, float).reshape(-1, 3), principal.T])
    for u in tried:
        fit = _shell(points, normals, patch.from_a, u / np.linalg.norm(u), patch.depth,
                     contact_tolerance)  # fmt: skip
        if fit is not None:
            return fit
    return None


def _shell(
    points: npt.NDArray[np.float64],
    normals: npt.NDArray[np.float64],
    from_a: npt.NDArray[np.bool_],
    u: npt.NDArray[np.float64],
    depth: float,
    tolerance: float,
) -> ThreadFit | None:
    """Return the shell round axis direction ``u``, or None when the points do not form one."""
    lateral = np.abs(normals @ u) < np.sqrt(0.5)
    if lateral.sum() < 16:
        return None
    p, n, own = points[lateral], normals[lateral], from_a[lateral]
    # Two axes across u, then a circle fit (Kasa) of the points projected on them.
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    q = np.column_stack([p @ e1, p @ e2])
    system = np.column_stack([2 * q, np.ones(len(q))])
    solution, *_ = np.linalg.lstsq(system, (q**2).sum(axis=1), rcond=None)
    middle = solution[:2]
    offset = q - middle
    radius = np.linalg.norm(offset, axis=1)
    mean_radius = float(radius.mean())
    if not mean_radius > 0 or depth > SHELL_THINNESS * mean_radius:
        return None
    if np.ptp(radius) > 1.5 * depth + 2 * tolerance:
        return None
    angle = np.arctan2(offset[:, 1], offset[:, 0])
    sectors = np.unique(((angle + np.pi) / (2 * np.pi) * 8).astype(np.int64) % 8)
    if len(sectors) < SHELL_SECTORS:
        return None
    outward = np.einsum("ij,ij->i", np.column_stack([n @ e1, n @ e2]), offset)
    share = float(np.mean(np.sign(outward)))
    if abs(share) < 2 * SHELL_AGREEMENT - 1:
        return None
    inner = 0 if share > 0 else 1  # normals from a into b point away from the axis: a inside
    inner_points = own if inner == 0 else ~own
    if not inner_points.any() or inner_points.all():
        return None
    core = float(np.quantile(radius[~inner_points], 0.02))
    crest = float(radius[inner_points].max())
    if np.ptp(p @ u) < SHELL_LENGTH * max(crest - core, depth):
        return None  # a rim sunk into a face: an overlap thin along the axis, not across it
    centre = middle[0] * e1 + middle[1] * e2
    return ThreadFit(inner=inner, axis=u, centre=centre, core=core, crest=crest)


def solid_on_axis(part: PartGeometry, fit: ThreadFit) -> bool:
    """Whether the shell's axis runs through material of the inner part (a shank, not a tube).

    A ray along the axis from beyond the part hits a screw's end or head; it passes through
    the bore of a tube (a spacer or bushing pressed into a hole) without touching it. Only
    a shank is read at its core radius: reducing a tube's wall would not free it, and its
    overlap is absorbed by shrinking as any other pair's.
    """
    along = (part.vertices - fit.centre) @ fit.axis
    start = fit.centre + fit.axis * (along.min() - 1.0 - float(np.ptp(along)))
    tri, _ = part.scene.first_hit(start[None], fit.axis[None])
    return bool(tri[0] >= 0)


def reduce_shank(mesh: trimesh.Trimesh, fit: ThreadFit, margin: float) -> trimesh.Trimesh:
    """Return the inner part with its shank reduced to the core radius (``fit.core - margin``).

    Every vertex closer to the axis than the core radius plus twice the overlap
    (``2 (fit.crest - fit.core)``: the sampled crest may miss the thread's outermost vertices)
    moves radially in to at most the reduced radius; the others (the head) stay. The faces are
    the mesh's own.

    Examples
    --------
    >>> from asgen.synth.fasteners import threaded_screw
    >>> screw = threaded_screw(major=1.5, minor=1.2, thread=True)
    >>> fit = ThreadFit(0, np.array([0.0, 0, 1]), np.zeros(3), core=1.3, crest=1.5)
    >>> reduced = reduce_shank(screw, fit, 0.0)
    >>> r = np.linalg.norm(reduced.vertices[:, :2], axis=1)
    >>> round(float(r[reduced.vertices[:, 2] < 0].max()), 6), round(float(r.max()), 2)
    (1.3, 2.75)
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    arm = vertices - fit.centre
    along = arm @ fit.axis
    lateral = arm - np.outer(along, fit.axis)
    radius = np.linalg.norm(lateral, axis=1)
    target = max(fit.core - margin, 0.0)
    move = (radius < fit.core + 2 * (fit.crest - fit.core)) & (radius > target)
    scale = np.ones(len(vertices))
    scale[move] = target / radius[move]
    reduced = fit.centre + np.outer(along, fit.axis) + lateral * scale[:, None]
    return trimesh.Trimesh(reduced, np.asarray(mesh.faces), process=False)


@dataclass(frozen=True, slots=True, eq=False)
class ThreadReading:
    """The thread pairs of an assembly, read with the inner part's shank at its core radius.

    Parameters
    ----------
    fits : dict
        ``{(i, j): ThreadFit}`` for the pairs ``i < j`` that are thread pairs.
    reduced : dict
        ``{(i, j): (side, PartGeometry)}``: which part of the pair is reduced (0 for i, 1 for
        j) and the reduced part prepared, in the form ``free.free_matrix`` takes for carved
        pairs.
    patches : dict
        ``{(i, j): ContactPatch}``: the contact of the reduced part with its mate (normals
        from i into j), for the motions and the insertion.
    """

    fits: dict[tuple[int, int], ThreadFit]
    reduced: dict[tuple[int, int], tuple[int, PartGeometry]]
    patches: dict[tuple[int, int], ContactPatch]


def read_threads(
    parts: list[PartGeometry],
    patches: dict[tuple[int, int], ContactPatch],
    tol: Tolerances,
    axes: npt.NDArray[np.float64],
    seed: int = 0,
) -> ThreadReading:
    """Find the thread pairs among the contacts and prepare their reduced inner parts.

    Parameters
    ----------
    parts : list of PartGeometry
        The prepared parts.
    patches : dict
        ``{(i, j): ContactPatch}`` of the assembled pose (``stages.contacts.find_contacts``).
    tol : Tolerances
        Contact and penetration tolerances, overlap limit, sample spacing, angle tolerance.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates (tried first as thread axes).
    seed : int
        Seed of the reduced parts' surface samples (one stream per pair).

    Returns
    -------
    ThreadReading
    """
    angle = float(np.degrees(np.arcsin(tol.sin_angle)))
    fits: dict[tuple[int, int], ThreadFit] = {}
    reduced: dict[tuple[int, int], tuple[int, PartGeometry]] = {}
    found: dict[tuple[int, int], ContactPatch] = {}
    for (i, j), patch in sorted(patches.items()):
        fit = fit_thread(patch, axes, tol.contact, tol.penetration)
        if fit is None:
            continue
        inner = parts[(i, j)[fit.inner]]
        if not solid_on_axis(inner, fit):
            continue  # a tube pressed into a bore: its overlap is eroded as any other
        mesh = reduce_shank(inner.mesh, fit, 0.0)
        rng = np.random.default_rng([seed, i, j, 1])
        geometry = prepare_part(mesh, tol.spacing, rng, tol.penetration + tol.overlap_limit)
        a, b = (geometry, parts[j]) if fit.inner == 0 else (parts[i], geometry)
        contact = find_contact_prepared(a, b, tol.contact, tol.overlap_limit, angle)
        if contact is None:
            continue
        fits[(i, j)] = fit
        reduced[(i, j)] = (fit.inner, geometry)
        found[(i, j)] = contact
    return ThreadReading(fits=fits, reduced=reduced, patches=found)
