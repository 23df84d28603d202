"""Mass properties of the parts and the table the product stands on, in the assembly frame.

Gravity acts along -z of the assembly frame (z up, ``Frame``). Each part gets a centre of
mass and a mass from its mesh, uniform density unless densities or masses are given; the
product stands on a table, the horizontal plane through its lowest point, and the parts
that reach down to that plane rest on it.

Centre of mass of a part, first rule that applies (``MassProperties.source``):

``"solid"``
    The mesh is closed (watertight) and encloses a positive volume: the divergence theorem
    over all its triangles (trimesh's mass properties). Inner voids wound inward subtract;
    shells that overlap (a bearing's balls in its rings) are counted once each, so their
    common volume counts twice (a few per cent of a bearing, its centre unchanged).
``"shells"``
    Otherwise, shell by shell: a closed shell counts as solid whatever its winding (its
    volume taken positive), an open shell (holes in the mesh) by its convex hull. A part
    whose mesh is open is warned about: its volume and centre are those of a hull.
``"surface"``
    Nothing encloses a volume (flat sheets): the area-weighted centre of the surface, with
    volume 0, so the part weighs nothing unless it is given a mass (warned about).
``"given"``
    The mass was given; the centre is found by the rules above.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.arrays import readonly
from asgen.errors import ModelError
from asgen.model.shells import shell_labels
from asgen.relations.values import Frame

#: Relative volume below which a closed mesh counts as enclosing nothing.
_FLAT = 1e-9


@dataclass(frozen=True, slots=True)
class MassProperties:
    """Mass and centre of mass of each part, in the assembly frame.

    Parameters
    ----------
    mass : (n,) float
        Mass of each part: ``density * volume`` (density 1 unless given, so the unit is
        the model's length unit cubed), or the mass given for the part.
    centre : (n, 3) float
        Centre of mass in assembly coordinates (z up).
    volume : (n,) float
        Volume found from the mesh (see ``source``).
    bounds : (n, 2, 3) float
        Axis-aligned bounds of each part in assembly coordinates.
    source : tuple of str
        How each part's centre and volume were found: ``"solid"``, ``"shells"``,
        ``"surface"``, and ``"given"`` when its mass was given (module docstring).
    """

    mass: npt.NDArray[np.float64]
    centre: npt.NDArray[np.float64]
    volume: npt.NDArray[np.float64]
    bounds: npt.NDArray[np.float64]
    source: tuple[str, ...]

    def __post_init__(self) -> None:
        for name in ("mass", "centre", "volume", "bounds"):
            object.__setattr__(self, name, readonly(getattr(self, name), float))


def mass_properties(
    meshes: Sequence[trimesh.Trimesh],
    frame: Frame,
    names: Sequence[str],
    density: float = 1.0,
    densities: Mapping[str, float] | None = None,
    masses: Mapping[str, float] | None = None,
) -> tuple[MassProperties, tuple[str, ...]]:
    """Return the mass properties of parts in their assembled pose, and warnings.

    Parameters
    ----------
    meshes : sequence of trimesh.Trimesh
        The parts in model coordinates, in load order.
    frame : Frame
        The assembly frame (z up).
    names : sequence of str
        Part names, for the settings and the messages.
    density : float
        Density of the parts not named in ``densities`` (mass per model unit cubed).
    densities : mapping of str to float or None
        Density per part name.
    masses : mapping of str to float or None
        Mass per part name; overrides the density of that part.

    Returns
    -------
    MassProperties
    warnings : tuple of str
        One per part whose centre comes from a hull or its surface.

    Raises
    ------
    ModelError
        When a density or mass is not a finite positive number, or names no part.

    Examples
    --------
    >>> import trimesh
    >>> block = trimesh.creation.box([10, 20, 30])
    >>> _ = block.apply_translation([0, 0, 15])
    >>> props, _ = mass_properties([block], Frame("+y"), ["block"], masses={"block": 2.0})
    >>> (props.centre[0] + 0.0).round(6).tolist(), props.mass.tolist(), props.source
    ([0.0, -15.0, 0.0], [2.0], ('given',))
    """
    names = tuple(names)
    if len(names) != len(meshes):
        raise ModelError(f"{len(names)} part names for {len(meshes)} meshes")
    _check_value("density", "all parts", density)
    per_part = _per_part(names, densities, "density")
    given = _per_part(names, masses, "mass")
    n = len(meshes)
    volume = np.zeros(n)
    centre = np.zeros((n, 3))
    bounds = np.zeros((n, 2, 3))
    sources: list[str] = []
    warnings: list[str] = []
    for k, mesh in enumerate(meshes):
        volume[k], model_centre, source = _part_centre(mesh)
        centre[k] = frame.to_assembly(model_centre)
        vertices = frame.to_assembly(np.asarray(mesh.vertices, np.float64))
        bounds[k] = (vertices.min(axis=0), vertices.max(axis=0))
        if source == "shells" and not mesh.is_watertight:
            warnings.append(
                f"part {names[k]!r}: its mesh is open, so its volume and centre of mass "
                "are taken from the convex hull of each open shell"
            )
        elif source == "surface" and names[k] not in given:
            warnings.append(
                f"part {names[k]!r} encloses no volume: its centre of mass is the centre of "
                "its surface and it weighs nothing unless asgen.toml gives it a mass"
            )
        sources.append("given" if names[k] in given else source)
    mass = np.array(
        [
            given.get(name, per_part.get(name, density) * v)
            for name, v in zip(names, volume, strict=True)
        ]
    )
    props = MassProperties(mass, centre, volume, bounds, tuple(sources))
    return props, tuple(warnings)


def _check_value(what: str, part: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ModelError(f"{what} of {part} must be a number, got {value!r}")
    if not np.isfinite(value) or value <= 0:
        raise ModelError(f"{what} of {part} must be a finite positive number, got {value!r}")
    return float(value)


def _per_part(
    names: tuple[str, ...], values: Mapping[str, float] | None, what: str
) -> dict[str, float]:
    out: dict[str, float] = {}
    for name, value in (values or {}).items():
        if name not in names:
            raise ModelError(f"{what} given for {name!r}, which is not a part of the model")
        out[name] = _check_value(what, f"part {name!r}", value)
    return out


def _part_centre(mesh: trimesh.Trimesh) -> tuple[float, npt.NDArray[np.float64], str]:
    """Volume, centre of mass (model coordinates) and how they were found (module docstring)."""
    vertices = np.asarray(mesh.vertices, np.float64)
    faces = np.asarray(mesh.faces, np.int64)
    triangles = vertices[faces]
    size = float(np.ptp(vertices, axis=0).prod()) if len(vertices) else 0.0
    if mesh.is_watertight:
        volume, centre = _signed_moments(triangles)
        if volume > _FLAT * max(size, 1e-300):
            return volume, centre, "solid"
    labels, count = shell_labels(mesh)
    origin = triangles.reshape(-1, 3).mean(axis=0)
    local = triangles - origin
    six = np.einsum("ij,ij->i", local[:, 0], np.cross(local[:, 1], local[:, 2]))
    signed = np.bincount(labels, six, minlength=count) / 6
    moment = (
        np.stack(
            [np.bincount(labels, six * local.sum(axis=1)[:, c], minlength=count) for c in range(3)],
            axis=1,
        )
        / 24
    )
    centres = origin + np.divide(
        moment, signed[:, None], out=np.zeros_like(moment), where=signed[:, None] != 0
    )
    volumes = np.abs(signed)
    # A shell is closed when each of its edges joins exactly two of its triangles.
    edge_shell = np.repeat(labels, 3)
    edges = np.asarray(mesh.edges_sorted, np.int64)
    v = max(len(vertices), 1)
    if count * v * v < 2**62:  # one integer per (shell, edge): a flat unique, not by rows
        key = (edge_shell * v + edges[:, 0]) * v + edges[:, 1]
        _, inverse, counts = np.unique(key, return_inverse=True, return_counts=True)
    else:
        key = np.column_stack([edge_shell, edges])
        _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    open_shells = np.unique(edge_shell[counts[inverse.reshape(-1)] != 2])
    if len(open_shells):
        by_shell = np.argsort(labels, kind="stable")
        starts = np.searchsorted(labels[by_shell], np.arange(count + 1))
        for s in open_shells.tolist():
            shell_faces = faces[by_shell[starts[s] : starts[s + 1]]]
            volumes[s], centres[s] = _hull_moments(vertices[np.unique(shell_faces)])
    total = float(volumes.sum())
    if total > _FLAT * max(size, 1e-300):
        return total, (volumes @ centres) / total, "shells"
    area = np.linalg.norm(
        np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0]), axis=1
    )
    if area.sum() > 0:
        return 0.0, (area @ triangles.mean(axis=1)) / area.sum(), "surface"
    return 0.0, vertices.mean(axis=0) if len(vertices) else np.zeros(3), "surface"


def _signed_moments(triangles: npt.NDArray[np.float64]) -> tuple[float, npt.NDArray[np.float64]]:
    """Signed volume and centroid of the solid a closed triangle set bounds (origin tetrahedra)."""
    origin = triangles.reshape(-1, 3).mean(axis=0)  # near the solid: less cancellation
    local = triangles - origin
    six = np.einsum("ij,ij->i", local[:, 0], np.cross(local[:, 1], local[:, 2]))
    volume = float(six.sum() / 6)
    if volume == 0:
        return 0.0, origin
    centre = origin + (six @ local.sum(axis=1)) / (4 * six.sum())
    return volume, centre


def _hull_moments(points: npt.NDArray[np.float64]) -> tuple[float, npt.NDArray[np.float64]]:
    """Volume and centroid of the convex hull of ``points`` (0 and their mean when flat)."""
    mean = points.mean(axis=0) if len(points) else np.zeros(3)
    if len(points) < 4:
        return 0.0, mean
    spread = np.linalg.svd(points - mean, compute_uv=False)
    if spread[-1] <= 1e-9 * spread[0]:
        return 0.0, mean  # flat or a line: no hull volume
    try:
        hull = trimesh.convex.convex_hull(points)
    except Exception:  # qhull raises its own error types for flat inputs
        return 0.0, mean
    volume, centre = _signed_moments(np.asarray(hull.triangles, np.float64))
    return (abs(volume), centre) if volume != 0 else (0.0, mean)


@dataclass(frozen=True, slots=True)
class Table:
    """The table under the product: the horizontal plane through its lowest point.

    Parameters
    ----------
    height : float
        z of the plane in assembly coordinates.
    parts : (t,) int
        The parts that reach down to the plane (within the contact tolerance), ascending.
    points : tuple of (k, 3) float arrays
        For each of ``parts``, its contact points with the table: the corners of the convex
        hull (in the plane) of its vertices within the tolerance of it, at most
        ``max_points`` of them, in assembly coordinates.
    """

    height: float
    parts: npt.NDArray[np.int64]
    points: tuple[npt.NDArray[np.float64], ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "parts", readonly(self.parts, np.int64))
        object.__setattr__(self, "points", tuple(readonly(p, float) for p in self.points))


def find_table(
    meshes: Sequence[trimesh.Trimesh], frame: Frame, tolerance: float, max_points: int = 16
) -> Table:
    """Return the table under the product and the parts resting on it.

    Parameters
    ----------
    meshes : sequence of trimesh.Trimesh
        The parts in model coordinates, in load order.
    frame : Frame
        The assembly frame (z up).
    tolerance : float
        Vertices this close above the lowest point touch the table (the contact tolerance).
    max_points : int
        At most this many contact points per part (corners of the hull of its touching
        vertices, picked as the farthest along evenly spaced directions in the plane).

    Returns
    -------
    Table

    Examples
    --------
    >>> import trimesh
    >>> base = trimesh.creation.box([40, 40, 10])
    >>> top = trimesh.creation.box([10, 10, 10])
    >>> _ = top.apply_translation([0, 0, 10])
    >>> table = find_table([base, top], Frame("+z"), 0.01)
    >>> table.height, table.parts.tolist(), len(table.points[0])
    (-5.0, [0], 4)
    """
    lowest = [frame.to_assembly(np.asarray(m.vertices, np.float64)) for m in meshes]
    height = float(min(v[:, 2].min() for v in lowest if len(v)))
    parts: list[int] = []
    points: list[npt.NDArray[np.float64]] = []
    for k, vertices in enumerate(lowest):
        near = vertices[vertices[:, 2] <= height + tolerance]
        if len(near):
            parts.append(k)
            points.append(near[extreme_points(near[:, :2], max_points)])
    return Table(height, np.array(parts, np.int64), tuple(points))


def extreme_points(points: npt.NDArray[np.float64], count: int) -> npt.NDArray[np.int64]:
    """Return the points farthest along ``count`` evenly spaced directions, ascending.

    For 2D ``points``: corners of their convex hull, at most ``count`` of them, whose hull
    lies inside theirs (an inscribed polygon). Ties go to the lowest index.

    Examples
    --------
    >>> import numpy as np
    >>> square = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    >>> extreme_points(square, 8).tolist()
    [0, 1, 2, 3]
    """
    angles = 2 * np.pi * (np.arange(count) + 0.5) / count
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    centred = points - points.mean(axis=0)
    return np.unique(np.argmax(centred @ directions.T, axis=0)).astype(np.int64)
