"""Prepared part geometry: a ray scene, surface samples and inward offsets of one mesh.

Every relation test in asgen is a batch of rays cast from the samples of one part against the
mesh of another (embreex, about 10 M rays/s here), so a part is prepared once and reused by
every pair it belongs to.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

_FAR = np.float32(1e30)


class RayScene:
    """Ray casting against one mesh (embreex), in float64 coordinates.

    Parameters
    ----------
    vertices : (v, 3) float
        Mesh vertices.
    faces : (f, 3) int
        Triangles.
    """

    __slots__ = ("_origin", "_scene")

    def __init__(self, vertices: npt.NDArray[np.float64], faces: npt.NDArray[np.int64]) -> None:
        # Shift to a local origin so that float32 keeps ~1e-5 of the model's size.
        self._origin = vertices.min(axis=0) if len(vertices) else np.zeros(3)
        self._scene = rtcore_scene.EmbreeScene()
        TriangleMesh(
            scene=self._scene,
            vertices=np.ascontiguousarray(vertices - self._origin, dtype=np.float32),
            indices=np.ascontiguousarray(faces, dtype=np.int32),
        )

    def first_hit(
        self,
        origins: npt.NDArray[np.float64],
        directions: npt.NDArray[np.float64],
        max_distance: npt.NDArray[np.float64] | float | None = None,
    ) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.float64]]:
        """Return the first triangle each ray hits and the distance to it.

        Parameters
        ----------
        origins, directions : (r, 3) float
            Ray starts and unit directions.
        max_distance : (r,) float or float or None
            Ignore hits farther than this.

        Returns
        -------
        triangle : (r,) int
            Hit triangle, -1 for a miss.
        distance : (r,) float
            Distance to the hit, ``inf`` for a miss.
        """
        r = len(origins)
        if r == 0:
            return np.zeros(0, np.int64), np.zeros(0)
        o = np.ascontiguousarray(origins - self._origin, dtype=np.float32)
        d = np.ascontiguousarray(directions, dtype=np.float32)
        if max_distance is None:
            dists = np.full(r, _FAR, np.float32)
        else:
            dists = np.ascontiguousarray(np.broadcast_to(max_distance, (r,)), dtype=np.float32)
        out = self._scene.run(o, d, dists=dists, output=1)
        triangle = np.asarray(out["primID"], np.int64)
        distance = np.where(triangle >= 0, np.asarray(out["tfar"], np.float64), np.inf)
        return triangle, distance


@dataclass(frozen=True, slots=True, eq=False)
class PartGeometry:
    """One mesh prepared for relation tests.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The part's mesh (all shells), unchanged.
    scene : RayScene
        Ray casting against ``mesh``.
    face_normals : (f, 3) float
        Outward unit normals (flipped for a closed mesh of negative volume).
    bounds : (2, 3) float
        Axis-aligned bounds.
    sample_faces : (k,) int
        Face of each surface sample (every face centre, plus more on large faces).
    sample_bary : (k, 3) float
        Barycentric coordinates of each sample in its face.
    offset_dirs : (v, 3) float
        Per vertex, the inward move that shifts every incident face plane by one unit.
    offset_limit : (v,) float
        Largest erosion (in units of the offset) that keeps a vertex inside its shell.
    watertight : bool
        Whether the mesh is closed.

    Notes
    -----
    Sample positions are derived from the vertices on each call, so a copy with moved
    vertices (``dataclasses.replace``, as the ring search does) stays consistent.
    """

    mesh: trimesh.Trimesh
    scene: RayScene
    face_normals: npt.NDArray[np.float64]
    bounds: npt.NDArray[np.float64]
    sample_faces: npt.NDArray[np.int64]
    sample_bary: npt.NDArray[np.float64]
    offset_dirs: npt.NDArray[np.float64]
    offset_limit: npt.NDArray[np.float64]
    watertight: bool

    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """Mesh vertices, ``(v, 3) float``."""
        return np.asarray(self.mesh.vertices, dtype=np.float64)

    @property
    def faces(self) -> npt.NDArray[np.int64]:
        """Mesh triangles, ``(f, 3) int``."""
        return np.asarray(self.mesh.faces, dtype=np.int64)

    def surface_samples(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Return the surface samples and their own facet normals, ``(k, 3)`` each."""
        return self.samples_near(None, 0.0)

    def samples_near(
        self, box: npt.NDArray[np.float64] | None, margin: float
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Return the surface samples on faces that come within ``margin`` of ``box``.

        Parameters
        ----------
        box : (2, 3) float or None
            Axis-aligned box; None for every sample.
        margin : float
            How far outside the box a face may lie.

        Returns
        -------
        points, normals : (k, 3) float
            Samples and their own facet normals.
        """
        vertices, faces = self.vertices, self.faces
        sample_faces, bary = self.sample_faces, self.sample_bary
        if box is not None:
            triangles = vertices[faces]
            near = (triangles.min(axis=1) <= box[1] + margin).all(axis=1) & (
                triangles.max(axis=1) >= box[0] - margin
            ).all(axis=1)
            keep = near[sample_faces]
            sample_faces, bary = sample_faces[keep], bary[keep]
        points = np.einsum("kc,kcx->kx", bary, vertices[faces[sample_faces]])
        return points, self.face_normals[sample_faces]

    def eroded_points(self, erosion: float) -> npt.NDArray[np.float64]:
        """Return vertices and surface samples of the part shrunk inward by ``erosion``.

        Each vertex moves so that its incident face planes move by ``erosion`` (less where
        the shell is thinner than about twice that); samples follow their face's corners.

        Returns
        -------
        (v + k, 3) float
        """
        shift = np.minimum(erosion, self.offset_limit)[:, None] * self.offset_dirs
        moved = self.vertices - shift
        corners = moved[self.faces[self.sample_faces]]
        samples = np.einsum("kc,kcx->kx", self.sample_bary, corners)
        return np.concatenate([moved, samples])


def prepare_part(mesh: trimesh.Trimesh, spacing: float, rng: np.random.Generator) -> PartGeometry:
    """Prepare ``mesh`` for relation tests.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The part in its assembled pose.
    spacing : float
        Mean distance between surface samples; a face gets ``area / spacing**2`` random
        samples on top of its centre.
    rng : numpy.random.Generator
        Source of the random sample positions.

    Returns
    -------
    PartGeometry
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    triangles = vertices[faces]
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    doubled = np.linalg.norm(cross, axis=1)
    normals = np.divide(
        cross, doubled[:, None], out=np.zeros_like(cross), where=doubled[:, None] > 0
    )
    watertight = bool(mesh.is_watertight)
    if watertight and _signed_volume(triangles) < 0:
        normals = -normals
    area = doubled / 2
    extra = np.floor(area / spacing**2 + rng.random(len(faces))).astype(np.int64)
    sample_faces = np.concatenate([np.arange(len(faces)), np.repeat(np.arange(len(faces)), extra)])
    centre = np.full((len(faces), 3), 1 / 3)
    uv = rng.random((int(extra.sum()), 2))
    flip = uv.sum(axis=1) > 1
    uv[flip] = 1 - uv[flip]
    random_bary = np.column_stack([1 - uv.sum(axis=1), uv])
    sample_bary = np.concatenate([centre, random_bary])
    scene = RayScene(vertices, faces)
    offset_dirs = _offset_directions(vertices, faces, normals, mesh)
    offset_limit = _offset_limits(scene, vertices, offset_dirs, float(mesh.scale))
    return PartGeometry(
        mesh=mesh,
        scene=scene,
        face_normals=normals,
        bounds=np.array([vertices.min(axis=0), vertices.max(axis=0)]),
        sample_faces=sample_faces,
        sample_bary=sample_bary,
        offset_dirs=offset_dirs,
        offset_limit=offset_limit,
        watertight=watertight,
    )


def _signed_volume(triangles: npt.NDArray[np.float64]) -> float:
    return float(
        np.einsum("ij,ij->i", triangles[:, 0], np.cross(triangles[:, 1], triangles[:, 2])).sum() / 6
    )


def _offset_directions(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.int64],
    normals: npt.NDArray[np.float64],
    mesh: trimesh.Trimesh,
) -> npt.NDArray[np.float64]:
    """Per vertex ``m`` with ``n_k . m = 1`` for its incident face normals (least squares).

    Vertices at the same place count as one (a mesh whose faces do not share vertices, as
    some CAD tessellations write, still erodes at its edges from both faces).
    """
    angles = np.nan_to_num(np.asarray(mesh.face_angles, dtype=np.float64))
    weight = angles.reshape(-1)
    corner_normals = np.repeat(normals, 3, axis=0)
    size = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 1.0
    keys = np.round(vertices / (1e-7 * max(size, 1e-12))).astype(np.int64)
    _, place = np.unique(keys, axis=0, return_inverse=True)
    place = place.reshape(-1)
    index = place[faces.reshape(-1)]
    count = int(place.max()) + 1 if len(place) else 0
    outer = np.empty((count, 3, 3))
    rhs = np.empty((count, 3))
    for r in range(3):
        rhs[:, r] = np.bincount(index, weight * corner_normals[:, r], minlength=count)
        for c in range(3):
            outer[:, r, c] = np.bincount(
                index, weight * corner_normals[:, r] * corner_normals[:, c], minlength=count
            )
    total = np.trace(outer, axis1=1, axis2=2)
    ridge = 1e-4 * np.maximum(total, 1e-12)[:, None, None] * np.eye(3)
    m = np.linalg.solve(outer + ridge, rhs[:, :, None])[:, :, 0]
    length = np.linalg.norm(m, axis=1)
    too_long = length > 3.0
    m[too_long] *= (3.0 / length[too_long])[:, None]
    return m[place]


def _offset_limits(
    scene: RayScene,
    vertices: npt.NDArray[np.float64],
    offset_dirs: npt.NDArray[np.float64],
    scale: float,
) -> npt.NDArray[np.float64]:
    """How far each vertex may move inward: 0.4 of the wall thickness behind it."""
    length = np.linalg.norm(offset_dirs, axis=1)
    unit = np.divide(
        offset_dirs, length[:, None], out=np.zeros_like(offset_dirs), where=length[:, None] > 0
    )
    start = vertices - unit * (1e-6 * scale)
    _, thickness = scene.first_hit(start, -unit)
    # A miss (an open mesh) puts no limit: nothing behind the vertex to cross.
    return np.divide(0.4 * thickness, length, out=np.zeros_like(length), where=length > 0)


def pair_size(mesh_a: trimesh.Trimesh, mesh_b: trimesh.Trimesh) -> float:
    """Diagonal of the box around two meshes: the length the pair defaults scale with."""
    return float(np.linalg.norm(np.ptp(np.vstack([mesh_a.bounds, mesh_b.bounds]), axis=0)))


def prepare_pair(
    mesh_a: trimesh.Trimesh,
    mesh_b: trimesh.Trimesh,
    spacing: float | None = None,
    rng: np.random.Generator | None = None,
) -> tuple[PartGeometry, PartGeometry]:
    """Prepare two meshes for a one-off pair test (spacing default: 1/300 of the pair's size)."""
    rng = np.random.default_rng(0) if rng is None else rng
    spacing = pair_size(mesh_a, mesh_b) / 300 if spacing is None else spacing
    return prepare_part(mesh_a, spacing, rng), prepare_part(mesh_b, spacing, rng)
