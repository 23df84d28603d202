"""Swept solids for the synthetic products: sections revolved about an axis or swept along a path.

Solids of revolution and cylinders along +y (``revolve_y``, ``rod_y``) and along +z
(``rod_z``), a convex section swept along a plane path (``sweep_section``) round the tangent
hull of circles (``hull_centreline``) or round one circle (``torus_ring``), polylines with
rounded corners to sweep along (``fillet``), and holes cut with such solids (``cut``). Every
solid returned is checked closed and turned outward (``closed_solid``); one that is not is a
``ModelError``. Boxes and plain prisms are in ``asgen.synth.shapes``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import trimesh
from scipy.spatial import ConvexHull

from asgen.errors import ModelError

_Z_TO_Y = np.array(
    [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
)  # rotation about x by -90 degrees: maps +z to +y


def closed_solid(mesh: trimesh.Trimesh, what: str) -> trimesh.Trimesh:
    """Orient a mesh outward and check it is closed."""
    if mesh.volume < 0:
        mesh.invert()
    if not mesh.is_watertight or mesh.volume <= 0:
        raise ModelError(f"synthetic {what}: mesh is not a closed solid")
    return mesh


def revolve_y(
    profile: npt.ArrayLike, x: float, y0: float, z: float, sections: int
) -> trimesh.Trimesh:
    """Revolve a closed ``(radius, axial)`` profile about the line ``(x, ., z)`` along +y."""
    prof = np.asarray(profile, dtype=float)
    if not np.allclose(prof[0], prof[-1]):
        prof = np.vstack([prof, prof[:1]])
    transform = _Z_TO_Y.copy()
    transform[:3, 3] = (x, y0, z)
    mesh = trimesh.creation.revolve(prof, sections=sections, transform=transform)
    return closed_solid(mesh, "solid of revolution")


def rod_y(
    radius: float, x: float, y0: float, y1: float, z: float, sections: int
) -> trimesh.Trimesh:
    """Make a cylinder along +y from ``y0`` to ``y1`` (revolved: holes cut with it coincide)."""
    return revolve_y(
        [[0.0, 0.0], [radius, 0.0], [radius, y1 - y0], [0.0, y1 - y0]], x, y0, z, sections
    )


def cut(solid: trimesh.Trimesh, tools: list[trimesh.Trimesh], what: str) -> trimesh.Trimesh:
    """Cut ``tools`` out of ``solid`` (manifold); ``what`` names the result in an error."""
    if not tools:
        return solid
    out = trimesh.boolean.difference([solid, *tools], engine="manifold")
    return closed_solid(out, what)


def hull_centreline(
    centres: npt.ArrayLike, radii: npt.ArrayLike, arc_samples: int = 256
) -> npt.NDArray[np.float64]:
    """Centreline of a ring round circles: the boundary of the convex hull of the circles.

    Each circle is sampled as the regular polygon that circumscribes it, so the returned
    closed polyline never comes closer than ``radii[i]`` to ``centres[i]``.

    Parameters
    ----------
    centres : (k, 2) float
        Circle centres in the ring's plane.
    radii : (k,) float
        Circle radii.
    arc_samples : int
        Polygon vertices per full circle.

    Returns
    -------
    (m, 2) float
        The hull's vertices, counter-clockwise, not repeating the first.

    Examples
    --------
    >>> line = hull_centreline([[0.0, 0.0], [10.0, 0.0]], [1.0, 1.0], arc_samples=64)
    >>> bool(np.all(np.hypot(line[:, 0] - np.clip(line[:, 0], 0, 10), line[:, 1]) >= 1.0))
    True
    """
    centres = np.atleast_2d(np.asarray(centres, dtype=float))
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(centres),))
    angles = 2.0 * np.pi * np.arange(arc_samples) / arc_samples
    unit = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    scale = radii / math.cos(math.pi / arc_samples)
    points = (centres[:, None, :] + scale[:, None, None] * unit[None]).reshape(-1, 2)
    if len(centres) == 1:
        return points
    hull = ConvexHull(points)
    return points[hull.vertices]  # counter-clockwise for 2-D input


def sweep_section(
    centreline: npt.ArrayLike, section: npt.ArrayLike, normal: npt.ArrayLike, closed: bool = True
) -> trimesh.Trimesh:
    """Sweep a convex planar section along a polyline lying in a plane.

    Parameters
    ----------
    centreline : (m, 3) float
        The path, in a plane with normal ``normal``; a closed path is counter-clockwise seen
        from ``normal``.
    section : (k, 2) float
        Convex section polygon as offsets ``(outward, along normal)`` from the path, in order
        round the polygon.
    normal : (3,) float
        Normal of the path's plane.
    closed : bool
        Closed ring (True) or an open tube with flat caps at both ends.

    Returns
    -------
    trimesh.Trimesh
        A closed, outward-oriented mesh with ``m * k`` vertices.
    """
    path = np.asarray(centreline, dtype=float)
    sec = np.asarray(section, dtype=float)
    axis = np.asarray(normal, dtype=float)
    axis = axis / np.linalg.norm(axis)
    m, k = len(path), len(sec)
    if closed:
        tangent = np.roll(path, -1, axis=0) - np.roll(path, 1, axis=0)
    else:
        tangent = np.gradient(path, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    outward = np.cross(tangent, axis)
    outward /= np.linalg.norm(outward, axis=1, keepdims=True)
    vertices = (
        path[:, None, :]
        + sec[None, :, 0, None] * outward[:, None, :]
        + sec[None, :, 1, None] * axis[None, None, :]
    ).reshape(-1, 3)
    i = np.arange(m if closed else m - 1)[:, None]
    j = np.arange(k)[None, :]
    a = i * k + j
    b = ((i + 1) % m) * k + j
    c = ((i + 1) % m) * k + (j + 1) % k
    d = i * k + (j + 1) % k
    faces = np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
    )
    if not closed:
        fan = np.stack([np.zeros(k - 2, int), np.arange(1, k - 1), np.arange(2, k)], axis=1)
        faces = np.concatenate([faces, fan, fan[:, ::-1] + (m - 1) * k])
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return closed_solid(mesh, "swept section")


def round_section(radius: float, samples: int) -> npt.NDArray[np.float64]:
    """Regular polygon section of a round ring, ``(samples, 2)``, vertices on the circle."""
    angles = 2.0 * np.pi * np.arange(samples) / samples
    return radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)


def torus_ring(
    centre: npt.ArrayLike,
    normal: npt.ArrayLike,
    radius: float,
    tube_radius: float,
    arc_samples: int = 128,
    section_samples: int = 16,
) -> trimesh.Trimesh:
    """Make a round ring (O-ring) of centreline radius ``radius`` round ``centre``.

    The ring lies in the plane through ``centre`` perpendicular to ``normal``.

    The centreline polygon circumscribes the circle of ``radius``; the section polygon has its
    vertices on the circle of ``tube_radius``.
    """
    axis = np.asarray(normal, float) / np.linalg.norm(normal)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    line2 = hull_centreline([[0.0, 0.0]], [radius], arc_samples)
    line3 = np.asarray(centre, float) + line2[:, :1] * u + line2[:, 1:] * v
    return sweep_section(line3, round_section(tube_radius, section_samples), axis)


def rod_z(
    radius: float, x: float, y: float, z0: float, z1: float, sections: int
) -> trimesh.Trimesh:
    """Make a vertical cylinder from ``z0`` to ``z1`` (revolved: holes cut with it coincide)."""
    prof = np.array([[0.0, z0], [radius, z0], [radius, z1], [0.0, z1], [0.0, z0]])
    mesh = trimesh.creation.revolve(prof, sections=sections)
    mesh.apply_translation([x, y, 0.0])
    return closed_solid(mesh, "pin")


def fillet(points: npt.ArrayLike, radius: float, samples: int) -> npt.NDArray[np.float64]:
    """Round the inner corners of a 2-D polyline with circular arcs of ``radius``."""
    pts = np.asarray(points, dtype=float)
    out = [pts[0]]
    for a, b, c in zip(pts[:-2], pts[1:-1], pts[2:], strict=True):
        u = (a - b) / np.linalg.norm(a - b)
        w = (c - b) / np.linalg.norm(c - b)
        half = math.acos(float(np.clip(u @ w, -1.0, 1.0))) / 2.0
        back = radius / math.tan(half)
        p0, p1 = b + u * back, b + w * back
        bis = (u + w) / np.linalg.norm(u + w)
        centre = b + bis * radius / math.sin(half)
        a0 = math.atan2(*(p0 - centre)[::-1])
        a1 = math.atan2(*(p1 - centre)[::-1])
        sweep = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi
        t = a0 + sweep * np.linspace(0.0, 1.0, samples)
        out.extend(centre + radius * np.stack([np.cos(t), np.sin(t)], axis=1))
    out.append(pts[-1])
    return np.array(out)
