"""The assembly frame: which model axis points up, among the product's stable resting poses."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.errors import ModelError
from asgen.relations.reading import UpChoice

_LABELS = ("+x", "-x", "+y", "-y", "+z", "-z")


#: Parts whose bounding-box diagonal is below this share of the product's are left out of the
#: up axis choice (screws, nuts and washers standing out of the outline must not tip it).
SMALL_PART = 0.15
#: The file's own up axis is kept when its stable face is at least this share of the widest.
NATIVE_MARGIN = 1 / 3
#: Vertices this close (share of the diagonal) to the lowest plane touch the table, by default.
FOOTPRINT_TOLERANCE = 5e-4
#: Order among poses with equally wide faces (a cube rests with +z up).
_PREFERENCE = ("+z", "+y", "+x", "-x", "-y", "-z")


def find_up_axis(meshes: Sequence[trimesh.Trimesh]) -> str:
    """Return the model axis that points up when the product rests on its widest stable face.

    ``choose_up(meshes).up``: the file has no up axis of its own.

    Examples
    --------
    >>> import trimesh
    >>> find_up_axis([trimesh.creation.box([100, 10, 50])])  # lies flat on a 100 x 50 face
    '+y'
    """
    return choose_up(meshes).up


def choose_up(
    meshes: Sequence[trimesh.Trimesh],
    native: str | None = None,
    small_part: float = SMALL_PART,
    tolerance: float | None = None,
) -> UpChoice:
    """Choose the up axis among the product's stable resting poses.

    The candidate resting faces are the facets of the convex hull of the parts (coplanar
    hull triangles grouped); a face is stable when the product's centre of mass (its parts'
    volumes, watertight parts only; the hull's centroid when none is) projects into it. Each
    stable face snaps to the model axis nearest its inward normal, and each axis keeps its
    widest face: those are the poses. The widest pose wins (the paper's rule), unless the
    file has an up axis of its own (``native``: +z for STEP, IGES and 3MF, +y for glTF; none
    for STL, OBJ, PLY, OFF) whose pose is at least ``NATIVE_MARGIN`` of the widest: then the
    file's axis is kept, since the designer drew the product standing that way (an arm on
    its base plate has wider side faces than its base). Parts smaller than ``SMALL_PART``
    of the product's diagonal are left out of the hull and the centre of mass, so adding
    or removing a screw does not turn the product over (unless every part is that small).

    A hull face snaps to an axis up to 45 degrees away, but the assembly frame is that
    axis and the table the horizontal plane through the product's lowest point
    (``asgen.relations.mass.find_table``): a face tilted in that frame is not what the
    product stands on. So the poses kept are those that *stand in their frame*: the
    vertices (small parts left out, as the table leaves them out) within ``tolerance`` of
    the lowest plane along the axis span a polygon that the centre of mass projects into.
    Where no widest face stands, the axes whose footprint stands are the poses (with the
    footprint's area); where none stands at all, the poses are the widest faces as above.

    Parameters
    ----------
    meshes : sequence of trimesh.Trimesh
        The parts in their assembled pose.
    native : str or None
        The up axis the file's format implies, if any.
    small_part : float
        Share of the product's diagonal below which a part is left out (0: none is).
    tolerance : float or None
        Vertices this close above the lowest plane touch the table (the contact
        tolerance); None: ``FOOTPRINT_TOLERANCE`` of the diagonal.

    Returns
    -------
    UpChoice
        The chosen axis, the rule that chose it and every pose, widest first.

    References
    ----------
    Kiyokawa et al., section "Extraction of Part Relationships between Rigid Parts": "the
    Z-axial positive direction ... is vertically upward in a stable pose of the product
    with the widest bottom surface to place on a plane". The file's own axis and the small
    parts are asgen's additions.

    Examples
    --------
    >>> import trimesh
    >>> tall = trimesh.creation.box([40, 40, 100])  # stands on a 40 x 40 base
    >>> choose_up([tall]).up, choose_up([tall], native="+z").up
    ('+y', '+z')
    """
    sizes = np.array([float(np.linalg.norm(np.ptp(m.vertices, axis=0))) for m in meshes])
    everything = np.vstack([np.asarray(m.vertices, dtype=float) for m in meshes])
    diagonal = float(np.linalg.norm(np.ptp(everything, axis=0)))
    keep = sizes >= small_part * diagonal
    if not keep.any():
        keep[:] = True
    kept = [m for m, k in zip(meshes, keep, strict=True) if k]
    vertices = np.vstack([np.asarray(m.vertices, dtype=float) for m in kept])
    try:
        hull = trimesh.convex.convex_hull(vertices)
    except Exception as error:  # qhull raises its own error types for flat inputs
        raise ModelError(
            f"cannot find the up axis: the parts are flat or degenerate ({error})"
        ) from None
    centre = _centre_of_mass(kept, hull)
    groups = [np.asarray(f, dtype=np.int64) for f in hull.facets]
    grouped = np.zeros(len(hull.faces), bool)
    for g in groups:
        grouped[g] = True
    groups += [np.array([f]) for f in np.flatnonzero(~grouped)]
    area = np.array([hull.area_faces[g].sum() for g in groups])
    normal = np.array([_unit(hull.face_normals[g].T @ hull.area_faces[g]) for g in groups])
    stable = np.array(
        [_projects_inside(centre, hull.triangles[g], normal[k]) for k, g in enumerate(groups)]
    )
    if not stable.any():
        stable[:] = True
    widest: dict[str, float] = {}
    for k in np.flatnonzero(stable):
        label = _snap(-normal[k])
        widest[label] = max(widest.get(label, 0.0), float(area[k]))
    # The frame is axis-aligned and the table horizontal in it (asgen.relations.mass): a
    # pose counts where the product (small parts left out) stands on that table.
    gap = FOOTPRINT_TOLERANCE * diagonal if tolerance is None else tolerance
    footprints = {label: _footprint(vertices, centre, label, gap) for label in _LABELS}
    standing = {label: a for label, a in widest.items() if footprints[label][1]}
    if not standing:  # no widest face is flat in its axis frame: the flat footprints
        standing = {label: a for label, (a, stands) in footprints.items() if stands}
    if standing:
        widest = standing
    top = max(widest.values())
    poses = tuple(
        sorted(
            widest.items(), key=lambda pose: (-round(pose[1] / top, 6), _PREFERENCE.index(pose[0]))
        )
    )
    up, rule = poses[0][0], "widest"
    if native is not None and native != up and widest.get(native, 0.0) >= NATIVE_MARGIN * top:
        up, rule = native, "native"
    return UpChoice(up=up, rule=rule, poses=poses, native=native, ignored=int((~keep).sum()))


def _footprint(
    vertices: npt.NDArray[np.float64],
    com: npt.NDArray[np.float64],
    label: str,
    gap: float,
) -> tuple[float, bool]:
    """Area of the footprint with ``label`` up, and whether the product stands on it.

    The footprint is the convex hull, across the axis, of the ``vertices`` within ``gap`` of
    the lowest plane along the axis; the product stands when its centre
    of mass ``com`` projects into it by more than ``gap``.
    """
    from scipy.spatial import ConvexHull, QhullError

    axis = _LABELS.index(label) // 2
    sign = 1.0 if label[0] == "+" else -1.0
    height = sign * vertices[:, axis]
    low = vertices[height <= height.min() + gap]
    across = [a for a in range(3) if a != axis]
    try:
        hull = ConvexHull(low[:, across])
    except (QhullError, ValueError):  # fewer than three points, or all on a line
        return 0.0, False
    inside = bool((hull.equations[:, :2] @ com[across] + hull.equations[:, 2] <= -gap).all())
    return float(hull.volume), inside


def _unit(v: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    length = float(np.linalg.norm(v))
    return v / length if length > 0 else v


def _centre_of_mass(
    meshes: Sequence[trimesh.Trimesh], hull: trimesh.Trimesh
) -> npt.NDArray[np.float64]:
    """Volume-weighted centre of the closed meshes; else the hull's."""
    weights, centres = [], []
    for mesh in meshes:
        volume, centre = _solid(mesh)
        if volume > 0:
            weights.append(volume)
            centres.append(centre)
    if not weights:
        return np.asarray(hull.center_mass, dtype=float)
    return np.average(np.array(centres), axis=0, weights=np.array(weights))


def _solid(mesh: trimesh.Trimesh) -> tuple[float, npt.NDArray[np.float64]]:
    """Volume and centroid of a closed mesh (every edge used twice), else ``(0, nan)``.

    The signed tetrahedra from the mesh's own mean vertex, so far from the origin loses
    nothing; the same values as trimesh's mass properties at a fraction of their cost.
    """
    faces = np.asarray(mesh.faces, dtype=np.int64)
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    key = np.sort(edges[:, 0] * np.int64(max(len(mesh.vertices), 1)) + edges[:, 1])
    boundary = np.flatnonzero(np.concatenate([[True], key[1:] != key[:-1], [True]]))
    if len(faces) == 0 or (np.diff(boundary) != 2).any():
        return 0.0, np.full(3, np.nan)
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    origin = vertices.mean(axis=0)
    a, b, c = (vertices[faces[:, k]] - origin for k in range(3))
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    volume = float(det.sum()) / 6
    if volume == 0:
        return 0.0, np.full(3, np.nan)
    centre = origin + (det[:, None] * (a + b + c)).sum(axis=0) / (4 * 6 * volume)
    return abs(volume), centre


def _projects_inside(
    point: npt.NDArray[np.float64],
    triangles: npt.NDArray[np.float64],
    normal: npt.NDArray[np.float64],
) -> bool:
    """Whether ``point`` projected along ``normal`` falls into one of ``triangles``."""
    p = point - np.outer((point - triangles[:, 0]) @ normal, normal)
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    v0, v1, v2 = b - a, c - a, p - a
    d00 = np.einsum("ij,ij->i", v0, v0)
    d01 = np.einsum("ij,ij->i", v0, v1)
    d11 = np.einsum("ij,ij->i", v1, v1)
    d20 = np.einsum("ij,ij->i", v2, v0)
    d21 = np.einsum("ij,ij->i", v2, v1)
    denom = d00 * d11 - d01 * d01
    ok = denom > 0
    v = np.divide(d11 * d20 - d01 * d21, denom, out=np.full_like(denom, -1.0), where=ok)
    w = np.divide(d00 * d21 - d01 * d20, denom, out=np.full_like(denom, -1.0), where=ok)
    eps = -1e-9
    return bool(((v >= eps) & (w >= eps) & (v + w <= 1 - eps)).any())


def _snap(up: npt.NDArray[np.float64]) -> str:
    axis = int(np.argmax(np.abs(up)))
    return _LABELS[2 * axis + (0 if up[axis] >= 0 else 1)]
