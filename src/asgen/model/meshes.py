"""Reading triangle meshes: one part per file, or several named parts from one file.

Single-part files (a folder with one mesh per part): STL, OBJ, PLY, OFF, GLB/glTF. Every shell
and object in such a file belongs to the one part, in the file's own coordinates (glTF node
transforms applied).

Multi-part files: a GLB/glTF scene (one part per named node that carries a mesh, with the
node's world transform; the primitives of one node stay one part, and unnamed mesh nodes join
their nearest named ancestor, as the bodies of a CAD part do), an OBJ with several
objects (``o NAME``) or, failing that, groups (``g NAME``), and a 3MF (one part per build item,
named by its object, with the item and component transforms and the declared unit; see
``threemf``).

Every reader keeps within ``LoadLimits`` (``[limits]`` in ``asgen.toml``): the triangles a file
declares or expands to (a binary STL's header count, a glTF mesh reused by many nodes, 3MF
components) are counted before the meshes are built, so a small hostile file fails in seconds
with one line naming the file and the limit. Textures and materials are not read.

All readers check the raw numbers before any processing: NaN or infinite coordinates and
out-of-range indices are errors, not silently dropped, and so are coordinates too coarse (too far
from the origin for their float32) to resolve a part. Then vertices closer than a share of the
part's size are welded and collapsed triangles removed; parts are never split or merged.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.errors import ModelError, quoted
from asgen.model.settings import LoadLimits
from asgen.model.welding import Named, make_mesh

PART_SUFFIXES: tuple[str, ...] = (".stl", ".obj", ".ply", ".off", ".glb", ".gltf")
"""File suffixes read as one part each in a folder."""

SCENE_SUFFIXES: tuple[str, ...] = (".glb", ".gltf", ".obj", ".3mf")
"""File suffixes read as several named parts when given as the model itself."""


def place(
    vertices: npt.ArrayLike, faces: npt.ArrayLike, matrix: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Apply a placement to a raw mesh, keeping triangles wound outward.

    Parameters
    ----------
    vertices : (v, 3) float
        Vertex coordinates.
    faces : (f, 3) int
        Triangles.
    matrix : (4, 4) float
        Placement acting on column vectors; a mirror (negative determinant) reverses the
        winding so that normals still point outward.

    Returns
    -------
    vertices : (v, 3) float
    faces : (f, 3) int
    """
    m = np.asarray(matrix, dtype=np.float64)
    with np.errstate(over="ignore", invalid="ignore"):  # make_mesh reports what overflows
        v = np.asarray(vertices, dtype=np.float64).reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
    f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    if np.linalg.det(m[:3, :3]) < 0:
        f = f[:, ::-1]
    return v, f


def concatenate(named: list[Named], where: str) -> trimesh.Trimesh:
    """Join several meshes into one part mesh (shells kept as they are)."""
    if not named:
        raise ModelError(f"{where}: empty mesh (no triangles)")
    if len(named) == 1:
        return named[0][1]
    offsets = np.cumsum([0] + [len(m.vertices) for _, m in named[:-1]])
    vertices = np.concatenate([m.vertices for _, m in named])
    faces = np.concatenate([m.faces + o for (_, m), o in zip(named, offsets, strict=True)])
    return make_mesh(vertices, faces, where)


def read_part_file(path: Path, limits: LoadLimits | None = None) -> trimesh.Trimesh:
    """Read one mesh file as one part (all its shells, objects and nodes together).

    Parameters
    ----------
    path : Path
        An STL, OBJ, PLY, OFF, GLB or glTF file.
    limits : LoadLimits or None
        Budgets (the triangles of the file); None for the defaults.

    Returns
    -------
    trimesh.Trimesh
        The part mesh in the file's coordinates.

    Raises
    ------
    ModelError
        The file cannot be read, its mesh is empty or has bad numbers, or it has more
        triangles than ``limits.triangles``.
    """
    limits = limits or LoadLimits()
    suffix = path.suffix.lower()
    if suffix in (".glb", ".gltf"):
        named, _ = _read_gltf(path, limits)
        return concatenate(named, str(path))
    if suffix == ".stl":
        _check_stl(path, limits)
    loaded = _trimesh_load(path, force="mesh", **_NO_MATERIALS.get(suffix, {}))
    mesh = _checked(loaded, str(path))
    check_triangles(len(mesh.faces), limits, str(path))
    return mesh


_NO_MATERIALS = {".obj": {"skip_materials": True}}


def check_triangles(count: int, limits: LoadLimits, where: str) -> None:
    """Refuse ``count`` triangles when they are more than the budget.

    Raises
    ------
    ModelError
        Naming ``where``, the count and the limit (``[limits] triangles`` in ``asgen.toml``).
    """
    if count > limits.triangles:
        raise ModelError(
            f"{where}: {count:,} triangles, more than the limit of {limits.triangles:,} "
            "([limits] triangles in asgen.toml)"
        )


def _check_stl(path: Path, limits: LoadLimits) -> None:
    """Refuse an STL that is neither a whole binary STL nor ASCII text."""
    try:
        with path.open("rb") as handle:
            head = handle.read(1024)
        size = path.stat().st_size
    except OSError as exc:
        raise ModelError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if size >= 84:
        count = int(np.frombuffer(head[80:84], dtype="<u4")[0])
        if size == 84 + 50 * count:
            check_triangles(count, limits, str(path))
            return  # a complete binary STL
    text = head.lstrip()
    if text[:5].lower() == b"solid" and _is_text(head):
        return  # ASCII STL: trimesh parses it, an empty result is caught later
    if size < 84:
        raise ModelError(
            f"{path}: corrupt STL file ({size} bytes: too short for a binary STL and not ASCII STL)"
        )
    raise ModelError(
        f"{path}: corrupt STL file (binary header says {count} triangles = "
        f"{84 + 50 * count} bytes, the file has {size}: truncated or not an STL)"
    )


def _is_text(data: bytes) -> bool:
    try:
        data.decode("ascii")
    except UnicodeDecodeError:
        return False
    return True


def read_scene_file(path: Path, limits: LoadLimits | None = None) -> tuple[list[Named], str | None]:
    """Read a multi-part file into named part meshes in the assembled pose.

    Parameters
    ----------
    path : Path
        A GLB/glTF, OBJ or 3MF file.
    limits : LoadLimits or None
        Budgets (triangles after expansion, unpacked bytes of a 3MF); None for the defaults.

    Returns
    -------
    parts : list of (str, trimesh.Trimesh)
        Part name and mesh, in no particular order (the caller sorts by name).
    units : str or None
        The unit the file declares (3MF), or None.

    Raises
    ------
    ModelError
        The file cannot be read, a part mesh is empty or has bad numbers, or the file is over
        a budget.
    """
    limits = limits or LoadLimits()
    suffix = path.suffix.lower()
    if suffix in (".glb", ".gltf"):
        return _read_gltf(path, limits)
    if suffix == ".3mf":
        from asgen.model.threemf import read_3mf

        return read_3mf(path, limits)
    if suffix == ".obj":
        return _read_obj(path, limits), None
    raise ModelError(f"{path}: not a multi-part mesh format ({', '.join(SCENE_SUFFIXES)})")


def _trimesh_load(path: Path, **kwargs: Any) -> Any:
    try:
        # bad numbers are reported by make_mesh; trimesh's own arithmetic on them stays quiet
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            return trimesh.load(str(path), process=False, **kwargs)
    except ModelError:
        raise
    except Exception as exc:  # trimesh raises anything from struct.error to KeyError
        raise ModelError(
            f"{path}: cannot read {path.suffix.lstrip('.').upper()} file ({_reason(exc)})"
        ) from None


def _reason(exc: Exception) -> str:
    """One line saying why a reader failed (not which optional module it missed)."""
    text = str(exc).strip()
    if isinstance(exc, ImportError) or not text:
        return "unreadable or corrupt data"
    return text.splitlines()[0]


def _checked(loaded: Any, where: str) -> trimesh.Trimesh:
    if not isinstance(loaded, trimesh.Trimesh):
        raise ModelError(f"{where}: empty mesh (no triangles)")
    return make_mesh(loaded.vertices, loaded.faces, where)


def _read_gltf(path: Path, limits: LoadLimits) -> tuple[list[Named], str | None]:
    try:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            scene = trimesh.load_scene(
                str(path), process=False, merge_primitives=True, skip_materials=True
            )
    except Exception as exc:
        raise ModelError(f"{path}: cannot read glTF file ({_reason(exc)})") from None
    parents = scene.graph.transforms.parents
    base = scene.graph.base_frame
    nodes = []
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry[geometry_name]
        if isinstance(geometry, trimesh.Trimesh) and len(geometry.faces):
            nodes.append((node, transform, geometry_name, geometry))  # lines, points: no parts
    # a mesh reused by many nodes counts once per node, before anything is placed
    check_triangles(sum(len(g.faces) for *_, g in nodes), limits, f"{path} (all nodes)")
    groups: dict[str, list[tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]]] = {}
    for node, transform, geometry_name, geometry in nodes:
        # trimesh names unnamed nodes by their index: such a node belongs to its nearest named
        # ancestor, as the unnamed bodies of a named part do; with none it is a part itself
        owner = str(node)
        while owner.isdigit() and parents.get(owner) not in (None, base):
            owner = str(parents[owner])
        name = owner if not owner.isdigit() else str(geometry_name)
        groups.setdefault(name, []).append(place(geometry.vertices, geometry.faces, transform))
    if not groups:
        raise ModelError(f"{path}: empty mesh (no node carries triangles)")
    named: list[Named] = []
    for name, pieces in groups.items():
        offsets = np.cumsum([0] + [len(v) for v, _ in pieces[:-1]])
        vertices = np.concatenate([v for v, _ in pieces])
        faces = np.concatenate([f + o for (_, f), o in zip(pieces, offsets, strict=True)])
        named.append((name, make_mesh(vertices, faces, f"{path}: node {quoted(name)}")))
    return named, None


_OBJ_NAME = re.compile(rb"^(o|g)[ \t]+(\S.*)$", re.MULTILINE)


def _read_obj(path: Path, limits: LoadLimits) -> list[Named]:
    try:
        head = path.read_bytes()
    except OSError as exc:
        raise ModelError(f"{path}: cannot read ({exc.strerror or exc})") from None
    objects = {m.group(2).strip() for m in _OBJ_NAME.finditer(head) if m.group(1) == b"o"}
    groups = {m.group(2).strip() for m in _OBJ_NAME.finditer(head) if m.group(1) == b"g"}
    split_objects = len(objects) > 1
    split_groups = not split_objects and len(groups) > 1
    try:
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            scene = trimesh.load_scene(
                str(path),
                process=False,
                group_material=False,
                split_objects=split_objects,
                split_groups=split_groups,
                skip_materials=True,
            )
    except Exception as exc:
        raise ModelError(f"{path}: cannot read OBJ file ({_reason(exc)})") from None
    named: list[Named] = []
    check_triangles(
        sum(len(getattr(g, "faces", ())) for g in scene.geometry.values()), limits, str(path)
    )
    for node in scene.graph.nodes_geometry:
        transform, geometry_name = scene.graph[node]
        geometry = scene.geometry[geometry_name]
        if not isinstance(geometry, trimesh.Trimesh) or len(geometry.faces) == 0:
            continue
        name = str(geometry_name) if len(scene.geometry) > 1 else path.stem
        vertices, faces = place(geometry.vertices, geometry.faces, transform)
        named.append((name, make_mesh(vertices, faces, f"{path}: object {quoted(name)}")))
    if not named:
        raise ModelError(f"{path}: empty mesh (no triangles)")
    return named
