"""Prepared part geometry: a ray scene, surface points and how they move inward, per mesh.

Every relation test in asgen is a batch of rays cast from the points of one part against the
mesh of another (embreex, about 10 M rays/s here), so a part is prepared once and reused by
every pair it belongs to. Preparing makes the result a property of the part's shape, not of
its file: vertices closer than a share of the part's size are welded, every shell is wound
consistently and outward (``winding``), and the points are spread by area and crease length
(``sampling``), so a part re-meshed finer or coarser, wound the other way, scaled or moved
gives the same points up to their random placement.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh
from embreex import rtcore_scene
from embreex.mesh_construction import TriangleMesh

from asgen.model.welding import (
    WELD_FRACTION,
    coordinate_resolution,
    degenerate_faces,
    weld_vertices,
)
from asgen.relations.sampling import (
    Creases,
    corner_points,
    crease_samples,
    erosion_reach,
    find_creases,
    surface_samples,
)
from asgen.relations.winding import edge_pairs, orient_faces

_FAR = np.float32(1e30)
#: Share of the wall behind a point that it may move into when the part is eroded.
WALL_SHARE = 0.4


class RayScene:
    """Ray casting against one mesh (embreex), in float64 coordinates.

    Parameters
    ----------
    vertices : (v, 3) float
        Mesh vertices.
    faces : (f, 3) int
        Triangles.

    A scene can also stand for an affine image ``c + A (x - c)`` of its mesh without being
    built again (``mapped``): a ray ``o + t d`` meets the image where
    ``c + A^-1 (o - c) + t A^-1 d`` meets the mesh, at the same ``t``.
    """

    __slots__ = ("_maps", "_origin", "_scene")

    def __init__(self, vertices: npt.NDArray[np.float64], faces: npt.NDArray[np.int64]) -> None:
        # Shift to a local origin so that float32 keeps ~1e-5 of the model's size.
        self._origin = vertices.min(axis=0) if len(vertices) else np.zeros(3)
        self._scene = rtcore_scene.EmbreeScene()
        TriangleMesh(
            scene=self._scene,
            vertices=np.ascontiguousarray(vertices - self._origin, dtype=np.float32),
            indices=np.ascontiguousarray(faces, dtype=np.int32),
        )
        # (c, A^-1) of each map applied to the mesh, the last applied first
        self._maps: tuple[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]], ...] = ()

    def mapped(self, centre: npt.NDArray[np.float64], inverse: npt.NDArray[np.float64]) -> RayScene:
        """Return this scene as the image ``c + A (x - c)`` of its mesh, sharing its rays.

        Parameters
        ----------
        centre : (3,) float
            The fixed point ``c`` of the map.
        inverse : (3, 3) float
            ``A^-1``, symmetric (a scaling along and across a plane's normal).
        """
        image = copy.copy(self)
        image._maps = ((centre, inverse), *self._maps)
        return image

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
        for centre, inverse in self._maps:
            origins = (np.asarray(origins, dtype=float) - centre) @ inverse + centre
            directions = np.asarray(directions, float) @ inverse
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
        The part's mesh (all shells), vertices welded and every shell wound outward.
    scene : RayScene
        Ray casting against ``mesh``.
    spacing : float
        The spacing of the samples.
    reach : float
        The largest erosion ``sample_reach`` and ``feature_reach`` were computed for.
    flat : float
        How far off a plane a point may lie and still be on it: a few steps of the
        coordinates' resolution (``model.welding.coordinate_resolution``), at least 1e-7 of
        the part's size.
    creases : Creases
        The sharp convex edges (``sampling.find_creases``).
    face_normals : (f, 3) float
        Outward unit normals.
    bounds : (2, 3) float
        Axis-aligned bounds.
    contact_points : (k + e, 3) float
        The contact samples: first the surface samples (spread by area,
        ``sampling.surface_samples``), then samples along the sharp edges, once on each of
        the edge's two faces (a contact patch that ends at an edge keeps its rim).
    contact_faces : (k + e,) int
        The face each contact sample lies on (its normal is that face's).
    sample_limit : (k,) float
        How far each surface sample may move inward: ``WALL_SHARE`` of the wall behind it.
    sample_reach : (k,) float
        The erosion beyond which a surface sample falls outside the eroded part (near a
        sharp convex edge; ``sampling.erosion_reach``), inf elsewhere.
    feature_points : (c, 3) float
        The crease samples on convex edges and the corner points (``sampling``): with the
        surface samples, the points of the sweeps.
    feature_dirs : (c, 3) float
        Their inward move per unit of erosion (every incident face plane moves by one).
    feature_limit : (c,) float
        Largest erosion that keeps each of them inside its shell (``WALL_SHARE`` of the wall).
    feature_reach : (c,) float
        The erosion beyond which each of them falls outside the eroded part (a crease
        sample near a corner), inf elsewhere.
    watertight : bool
        Whether every edge is shared by exactly two triangles.
    turned : int
        Triangles the file wound against the rest of their shell, or inward, turned round.
    unresolved : int
        Triangles in shells that cannot be wound consistently (used as the file winds them).

    Notes
    -----
    Points are stored in model coordinates: a copy with moved vertices must move them with
    the mesh (the ring search's ``deformable.scaled_geometry`` maps them by its linear map).
    """

    mesh: trimesh.Trimesh
    scene: RayScene
    spacing: float
    reach: float
    flat: float
    creases: Creases
    face_normals: npt.NDArray[np.float64]
    bounds: npt.NDArray[np.float64]
    contact_points: npt.NDArray[np.float64]
    contact_faces: npt.NDArray[np.int64]
    sample_limit: npt.NDArray[np.float64]
    sample_reach: npt.NDArray[np.float64]
    feature_points: npt.NDArray[np.float64]
    feature_dirs: npt.NDArray[np.float64]
    feature_limit: npt.NDArray[np.float64]
    feature_reach: npt.NDArray[np.float64]
    watertight: bool
    turned: int = 0
    unresolved: int = 0

    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """Mesh vertices, ``(v, 3) float``."""
        return np.asarray(self.mesh.vertices, dtype=np.float64)

    @property
    def faces(self) -> npt.NDArray[np.int64]:
        """Mesh triangles, ``(f, 3) int``."""
        return np.asarray(self.mesh.faces, dtype=np.int64)

    def surface_samples(self) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Return the contact samples and their own facet normals, ``(k, 3)`` each."""
        return self.samples_near(None, 0.0)

    def samples_near(
        self, box: npt.NDArray[np.float64] | None, margin: float
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Return the contact samples (surface and edge samples) within ``margin`` of ``box``.

        Parameters
        ----------
        box : (2, 3) float or None
            Axis-aligned box; None for every sample.
        margin : float
            How far outside the box a sample may lie.

        Returns
        -------
        points, normals : (k, 3) float
            Samples and their own facet normals.
        """
        points, normals = self.contact_points, self.face_normals[self.contact_faces]
        if box is None:
            return points, normals
        near = ((points >= box[0] - margin) & (points <= box[1] + margin)).all(axis=1)
        return points[near], normals[near]

    def eroded_points(self, erosion: float) -> npt.NDArray[np.float64]:
        """Return points of the part shrunk inward by ``erosion``.

        Crease samples and corner points move along their ``feature_dirs``, surface samples
        along their facet's normal, each at most as far as its limit (a wall thinner than
        about twice the erosion is not eroded through). Points that would land outside the
        eroded part (near a sharp convex edge, or a corner) are left out, for erosions up
        to ``reach``.

        Returns
        -------
        (c' + k', 3) float
        """
        shift = np.minimum(erosion, self.feature_limit)
        near = shift <= self.feature_reach
        features = self.feature_points[near] - shift[near][:, None] * self.feature_dirs[near]
        move = np.minimum(erosion, self.sample_limit)
        keep = np.flatnonzero(move <= self.sample_reach)
        normals = self.face_normals[self.contact_faces[keep]]
        samples = self.contact_points[keep] - move[keep][:, None] * normals
        return np.concatenate([features, samples])


def _at(
    vertices: npt.NDArray[np.float64],
    faces: npt.NDArray[np.int64],
    which: npt.NDArray[np.int64],
    bary: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    return np.asarray(np.einsum("kc,kcx->kx", bary, vertices[faces[which]]), dtype=np.float64)


def prepare_part(
    mesh: trimesh.Trimesh,
    spacing: float,
    rng: np.random.Generator,
    reach: float | None = None,
) -> PartGeometry:
    """Prepare ``mesh`` for relation tests.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        The part in its assembled pose (any winding, welded or not).
    spacing : float
        Mean distance between surface samples (about ``area / spacing**2`` of them) and
        between crease samples along the sharp edges.
    rng : numpy.random.Generator
        Source of the random sample positions.
    reach : float or None
        The largest erosion the part will be asked for (``eroded_points``); default three
        spacings. Points near sharp edges are checked against erosions up to it (more:
        ``with_reach``).

    Returns
    -------
    PartGeometry
    """
    raw = np.asarray(mesh.vertices, dtype=np.float64)
    size = float(np.ptp(raw, axis=0).max()) if len(raw) else 0.0
    tolerance = WELD_FRACTION * size if size > 0 else 1.0
    vertices, faces = weld_vertices(raw, np.asarray(mesh.faces, dtype=np.int64), tolerance)
    collapsed, sliver = degenerate_faces(vertices, faces, tolerance)
    faces = faces[~collapsed]  # flat slivers stay: they keep a closed part closed
    triangles = vertices[faces]
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    doubled = np.where(sliver[~collapsed], 0.0, np.linalg.norm(cross, axis=1))
    edges = edge_pairs(faces, len(vertices))
    winding = orient_faces(vertices, faces, edges, doubled / 2)
    turned = winding.faces[:, 0] != faces[:, 0]
    faces = winding.faces
    triangles = np.where(turned[:, None, None], triangles[:, ::-1], triangles)
    cross = np.where(turned[:, None], -cross, cross)
    # A sliver's normal is noise: it gets none, never a sample, never a crease.
    normals = np.divide(
        cross, doubled[:, None], out=np.zeros_like(cross), where=doubled[:, None] > 0
    )
    creases = find_creases(vertices, edges, normals)
    convex = creases.select(creases.convex)
    sample_faces, sample_bary = surface_samples(triangles, spacing, rng, doubled / 2)
    edge_faces, edge_bary, crease = crease_samples(vertices, faces, creases, spacing, rng)
    on_convex = creases.convex[crease]
    edge_faces, edge_bary = edge_faces.reshape(-1), edge_bary.reshape(-1, 3)
    corner_faces, corner_bary, corner_dirs = corner_points(
        vertices, faces, normals, convex, winding.shells
    )
    feature_faces = np.concatenate([edge_faces[::2][on_convex], corner_faces])
    feature_bary = np.concatenate([edge_bary[::2][on_convex], corner_bary])
    feature_dirs = np.concatenate([creases.bisector[crease[on_convex]], corner_dirs])
    scene = RayScene(vertices, faces)
    points = _at(vertices, faces, sample_faces, sample_bary)
    sample_normals = normals[sample_faces]
    features = _at(vertices, faces, feature_faces, feature_bary)
    step = 1e-6 * max(size, 1e-300)
    sample_limit = _wall_limits(scene, points, sample_normals, step)
    feature_limit = _wall_limits(scene, features, feature_dirs, step)
    reach = 3 * spacing if reach is None else reach
    flat = max(1e-7 * size, 4 * coordinate_resolution(vertices)[1])
    sample_reach = erosion_reach(
        points, sample_normals, vertices, normals, convex, reach, spacing, flat
    )
    feature_reach = erosion_reach(
        features, feature_dirs, vertices, normals, convex, reach, spacing, flat
    )
    return PartGeometry(
        spacing=spacing,
        reach=reach,
        flat=flat,
        creases=convex,
        mesh=trimesh.Trimesh(vertices, faces, process=False),
        scene=scene,
        face_normals=normals,
        bounds=np.array([vertices.min(axis=0), vertices.max(axis=0)]),
        contact_points=np.concatenate([points, _at(vertices, faces, edge_faces, edge_bary)]),
        contact_faces=np.concatenate([sample_faces, edge_faces]),
        sample_limit=sample_limit,
        sample_reach=sample_reach,
        feature_points=features,
        feature_dirs=feature_dirs,
        feature_limit=feature_limit,
        feature_reach=feature_reach,
        watertight=not bool(edges.open_faces.any()),
        turned=winding.turned,
        unresolved=winding.unresolved,
    )


def with_reach(part: PartGeometry, reach: float) -> PartGeometry:
    """Return ``part`` with its points checked against erosions up to ``reach`` (at least)."""
    if reach <= part.reach:
        return part
    k = len(part.sample_limit)
    samples, faces = part.contact_points[:k], part.contact_faces[:k]
    vertices, normals = part.vertices, part.face_normals
    return dataclasses.replace(
        part,
        reach=reach,
        sample_reach=erosion_reach(
            samples, normals[faces], vertices, normals, part.creases, reach, part.spacing, part.flat
        ),
        feature_reach=erosion_reach(
            part.feature_points,
            part.feature_dirs,
            vertices,
            normals,
            part.creases,
            reach,
            part.spacing,
            part.flat,
        ),
    )


def _wall_limits(
    scene: RayScene,
    points: npt.NDArray[np.float64],
    dirs: npt.NDArray[np.float64],
    step: float,
) -> npt.NDArray[np.float64]:
    """How far each point may move along ``dirs`` (in units of ``dirs``): a share of the wall.

    A ray from just inside the point, against ``dirs``' sense reversed (into the part),
    measures the wall behind it; a miss (an open mesh) puts no limit.
    """
    length = np.linalg.norm(dirs, axis=1)
    unit = np.divide(dirs, length[:, None], out=np.zeros_like(dirs), where=length[:, None] > 0)
    _, thickness = scene.first_hit(points - unit * step, -unit)
    return np.divide(WALL_SHARE * thickness, length, out=np.zeros_like(length), where=length > 0)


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
