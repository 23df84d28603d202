"""A ring's shape: the plane it lies in, and the ring scaled radially in that plane.

The ring's plane is the best fit of its surface (area-weighted principal axes of the
triangle centres; the normal is the axis of least spread) and its centre is the centroid
of its volume, which for a tube of constant section is the centroid of the centreline --
not the centre of the bounding box, which for a belt round pulleys of different sizes is
somewhere else. The ring is scaled radially in that plane about that centre,
``v -> c + P_n (v - c) + s (I - P_n) (v - c)``, so it widens or narrows and keeps its
thickness along the normal. The ring search (``asgen.relations.rings``) tries such scales.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.errors import ModelError
from asgen.relations.geometry import PartGeometry


@dataclass(frozen=True, slots=True)
class RingPlane:
    """The plane a ring lies in, and its centre.

    Parameters
    ----------
    centre : (3,) float
        Centroid of the ring (of its volume when closed), on the plane.
    normal : (3,) float
        Unit normal of the best-fit plane, its largest component positive.
    flatness : float
        RMS distance of the surface from the plane over its RMS distance from the centre
        (about 0 for a flat ring).
    """

    centre: npt.NDArray[np.float64]
    normal: npt.NDArray[np.float64]
    flatness: float


def ring_plane(mesh: trimesh.Trimesh) -> RingPlane:
    """Find a ring's plane and centre from its shape.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The ring in its assembled pose.

    Returns
    -------
    RingPlane

    Examples
    --------
    >>> import trimesh
    >>> ring = trimesh.creation.torus(10.0, 1.0)
    >>> plane = ring_plane(ring)
    >>> (plane.normal.round(6) + 0.0).tolist(), bool(np.allclose(plane.centre, 0.0))  # no -0.0
    ([0.0, 0.0, 1.0], True)
    """
    triangles = np.asarray(mesh.triangles, dtype=float)
    if len(triangles) == 0:
        raise ModelError("ring part has an empty mesh")
    area = np.asarray(mesh.area_faces, dtype=float)
    weight = area / area.sum()
    centres = triangles.mean(axis=1)
    mean = weight @ centres
    spread = centres - mean
    covariance = (spread * weight[:, None]).T @ spread
    values, vectors = np.linalg.eigh(covariance)
    normal = vectors[:, 0]
    normal = normal * np.sign(normal[np.argmax(np.abs(normal))])
    centroid = mean
    if mesh.is_watertight and abs(float(mesh.volume)) > 0:
        centroid = np.asarray(mesh.center_mass, dtype=float)
    centre = centroid - ((centroid - mean) @ normal) * normal
    flatness = math.sqrt(max(values[0], 0.0) / max(values[1] + values[2], 1e-300))
    return RingPlane(centre=centre, normal=normal, flatness=flatness)


def _plane_scaling(normal: npt.NDArray[np.float64], factor: float) -> npt.NDArray[np.float64]:
    """Symmetric 3×3 map scaling by ``factor`` across ``normal`` and by 1 along it."""
    along = np.outer(normal, normal)
    return along + factor * (np.eye(3) - along)


def scaled_geometry(base: PartGeometry, plane: RingPlane, factor: float) -> PartGeometry:
    """Derive the prepared geometry of a ring scaled by ``factor`` from the unscaled one.

    The surface points are mapped with the vertices (so they keep their places on their
    faces), normals transform by the inverse transpose, and the inward offsets are mapped
    with the vertices (so the erosion of faces
    facing across the normal changes by the factor, at most 30 % at the default range).
    Rays are cast against the unscaled mesh's scene through the inverse map. Cheaper than
    ``prepare_part`` by the offset solve, the offset limit rays and the ray scene.
    """
    linear = _plane_scaling(plane.normal, factor)
    inverse = _plane_scaling(plane.normal, 1.0 / factor)
    vertices = (base.vertices - plane.centre) @ linear + plane.centre
    faces = base.faces
    normals = base.face_normals @ inverse
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return dataclasses.replace(
        base,
        mesh=mesh,
        scene=base.scene.mapped(plane.centre, inverse),
        face_normals=normals,
        bounds=np.array([vertices.min(axis=0), vertices.max(axis=0)]),
        contact_points=(base.contact_points - plane.centre) @ linear + plane.centre,
        feature_points=(base.feature_points - plane.centre) @ linear + plane.centre,
        feature_dirs=base.feature_dirs @ linear,
    )
