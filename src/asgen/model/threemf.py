"""Reading 3MF: one part per build item, with its object's components, in the declared unit.

3MF is a zip archive whose model member is XML. It is read with the standard library (trimesh's
reader needs lxml), streamed, and within ``LoadLimits``:

- the model member's declared unpacked size is checked before anything is unpacked (a zip's
  declared size is all ``zipfile`` ever gives: a member that unpacks to more fails its check);
- the XML is streamed through the parser in chunks with no element tree: each object's
  vertices and triangles go straight into arrays, text between tags is dropped, and parsing
  stops as soon as the file holds more triangles than the budget;
- components are expanded by reference: each object is read once, the triangles an object
  expands to are counted through its components before anything is placed (so components
  nested 30 deep with two children each, 2^30 triangles, fail at once), and then each object's
  vertices are placed by the stacked transforms of all its instances.

A component cycle, a component or item naming a missing object, bad numbers and bad transforms
are errors naming the file and the object.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO
from xml.etree import ElementTree

import numpy as np
import numpy.typing as npt

from asgen.errors import ModelError, quoted
from asgen.model.settings import LoadLimits
from asgen.model.welding import Named, make_mesh

UNITS = {
    "micron": "um",
    "millimeter": "mm",
    "centimeter": "cm",
    "inch": "inch",
    "foot": "ft",
    "meter": "m",
}
"""3MF unit names and the unit asgen reports for them."""

_RELS_BYTES = 1 << 20  # the package relationships member is a few hundred bytes
_CHUNK = 3 << 16  # attribute strings converted to numbers at a time
_READ_BYTES = 1 << 20  # unpacked bytes parsed at a time
_NO_VERTICES = np.zeros((0, 3))
_NO_FACES = np.zeros((0, 3), np.int64)


@dataclass(slots=True)
class _Object:
    """One ``<object>`` as read: its own mesh and its components (object id, 4x4 transform)."""

    name: str
    vertices: npt.NDArray[np.float64]
    faces: npt.NDArray[np.int64]
    components: list[tuple[str, npt.NDArray[np.float64]]] = field(default_factory=list)


def read_3mf(path: Path, limits: LoadLimits) -> tuple[list[Named], str]:
    """Read a 3MF file into named part meshes in the assembled pose.

    Parameters
    ----------
    path : Path
        The ``.3mf`` file.
    limits : LoadLimits
        Budgets: unpacked bytes of the model member, triangles after expansion.

    Returns
    -------
    parts : list of (str, trimesh.Trimesh)
        One per build item, named by its object (``object_ID`` when unnamed).
    units : str
        The declared unit (``"mm"`` when none is declared).

    Raises
    ------
    ModelError
        Naming the file: not a 3MF archive, over a budget (naming the limit and how to raise
        it), malformed XML or numbers, a missing object or a component cycle.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            names = {n.lower(): n for n in archive.namelist()}
            info = archive.getinfo(names[_model_member(archive, names, path)])
            if info.file_size > limits.unpacked_bytes:
                raise ModelError(
                    f"{path}: the 3MF model {info.filename} unpacks to {info.file_size:,} bytes, "
                    f"more than the limit of {limits.unpacked_bytes:,} "
                    "([limits] unpacked_megabytes in asgen.toml)"
                )
            with archive.open(info) as stream:
                unit, objects, items = _parse(stream, path, limits)
    except (OSError, zipfile.BadZipFile, KeyError, EOFError) as exc:
        raise ModelError(f"{path}: cannot read 3MF file ({exc})") from None
    except ElementTree.ParseError as exc:
        raise ModelError(f"{path}: cannot read 3MF file (bad XML: {exc})") from None
    if unit not in UNITS:
        raise ModelError(f"{path}: unknown 3MF unit {quoted(unit)}")
    if not items:
        raise ModelError(f"{path}: empty mesh (3MF build has no items)")
    counts = _triangle_counts(objects, path)
    for k, (object_id, _) in enumerate(items):
        if object_id not in objects:
            raise ModelError(f"{path}: build item {k} names missing object {quoted(object_id)}")
    total = sum(counts[object_id] for object_id, _ in items)
    if total > limits.triangles:
        raise ModelError(
            f"{path}: the 3MF build expands to {total:,} triangles (components counted once per "
            f"instance), more than the limit of {limits.triangles:,} "
            "([limits] triangles in asgen.toml)"
        )
    named: list[Named] = []
    for object_id, matrix in items:
        obj = objects[object_id]
        where = f"{path}: object {quoted(obj.name)}"
        vertices, faces = _expand(object_id, matrix, objects, counts)
        named.append((obj.name, make_mesh(vertices, faces, where)))
    return named, UNITS[unit]


def _model_member(archive: zipfile.ZipFile, names: dict[str, str], path: Path) -> str:
    """Return the (lower-case) name of the 3D model member, from the package relationships."""
    rels = names.get("_rels/.rels")
    if rels is not None and archive.getinfo(rels).file_size <= _RELS_BYTES:
        for rel in ElementTree.fromstring(archive.read(rels)).iter():
            if rel.get("Type", "").endswith("/3dmodel") and rel.get("Target"):
                target = rel.get("Target", "").lstrip("/").lower()
                if target in names:
                    return target
    if "3d/3dmodel.model" in names:
        return "3d/3dmodel.model"
    raise ModelError(f"{path}: cannot read 3MF file (no 3D model part in the archive)")


class _Column:
    """Attribute strings of one mesh, converted to an array in chunks as they arrive."""

    __slots__ = ("chunks", "dtype", "path", "pending")

    def __init__(self, dtype: type, path: Path) -> None:
        self.dtype = dtype
        self.path = path
        self.pending: list[str | None] = []
        self.chunks: list[np.ndarray] = []

    def add(self, a: str | None, b: str | None, c: str | None) -> None:
        self.pending += (a, b, c)
        if len(self.pending) >= _CHUNK:
            self.flush()

    def flush(self) -> None:
        if not self.pending:
            return
        try:
            self.chunks.append(np.array(self.pending, dtype=self.dtype))
        except (TypeError, ValueError, OverflowError):
            what = "vertex coordinate" if self.dtype is np.float64 else "triangle index"
            raise ModelError(
                f"{self.path}: bad 3MF number (a {what} is missing or not a number)"
            ) from None
        self.pending = []

    def take(self) -> np.ndarray:
        """Return all values as an ``(r, 3)`` array and start again."""
        self.flush()
        values = np.concatenate(self.chunks) if self.chunks else np.zeros(0, self.dtype)
        self.chunks = []
        return values.reshape(-1, 3)


class _Reader:
    """An ``XMLParser`` target: reads the model as it streams, building no element tree.

    Text between tags is dropped as it comes (a tree builder would keep it, all of it, in
    memory); triangles, and objects, components and items together, are counted against
    ``limits.triangles`` as they arrive.
    """

    def __init__(self, path: Path, limits: LoadLimits) -> None:
        self.path = path
        self.limits = limits
        self.unit = "millimeter"
        self.objects: dict[str, _Object] = {}
        self.items: list[tuple[str, npt.NDArray[np.float64]]] = []
        self.coordinates = _Column(np.float64, path)
        self.corners = _Column(np.int64, path)
        self.components: list[tuple[str, npt.NDArray[np.float64]]] = []
        self.mesh: tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]] | None = None
        self.current: tuple[str, str] | None = None  # id and name of the open <object>
        self.triangles = self.records = 0

    def start(self, tag: str, attrib: dict[str, str]) -> None:
        tag = tag.rpartition("}")[2]
        get = attrib.get
        if tag == "vertex":
            self.coordinates.add(get("x"), get("y"), get("z"))
        elif tag == "triangle":
            self.corners.add(get("v1"), get("v2"), get("v3"))
            self.triangles += 1
            if self.triangles > self.limits.triangles:
                raise ModelError(
                    f"{self.path}: the 3MF model holds more than the limit of "
                    f"{self.limits.triangles:,} triangles ([limits] triangles in asgen.toml)"
                )
        elif tag in ("component", "object", "item"):
            self.records += 1
            if self.records > self.limits.triangles:
                raise ModelError(
                    f"{self.path}: the 3MF model has more than {self.limits.triangles:,} "
                    "objects, components and build items ([limits] triangles in asgen.toml)"
                )
            if tag == "component":
                where = f"{self.path}: component of object {quoted(get('objectid') or '?')}"
                self.components.append((str(get("objectid")), _matrix(get("transform"), where)))
            elif tag == "object":
                object_id = str(get("id"))
                self.current = (object_id, get("name") or f"object_{object_id}")
                self.mesh, self.components = None, []
            else:
                where = f"{self.path}: build item {len(self.items)}"
                self.items.append((str(get("objectid")), _matrix(get("transform"), where)))
        elif tag == "model":
            self.unit = get("unit", "millimeter")

    def end(self, tag: str) -> None:
        tag = tag.rpartition("}")[2]
        if tag == "mesh":
            self.mesh = _arrays(self.coordinates.take(), self.corners.take(), self.path)
        elif tag == "object" and self.current is not None:
            object_id, name = self.current
            vertices, faces = self.mesh if self.mesh is not None else (_NO_VERTICES, _NO_FACES)
            self.objects[object_id] = _Object(name, vertices, faces, self.components)
            self.mesh, self.components, self.current = None, [], None

    def data(self, text: str) -> None:
        """Drop the text between tags (3MF keeps nothing there)."""

    def close(self) -> None:
        """Nothing to finish: the results are the attributes."""


def _parse(
    stream: IO[bytes], path: Path, limits: LoadLimits
) -> tuple[str, dict[str, _Object], list[tuple[str, npt.NDArray[np.float64]]]]:
    """Stream the model XML in chunks: its unit, the objects by id, and the build items."""
    reader = _Reader(path, limits)
    parser = ElementTree.XMLParser(target=reader)
    while chunk := stream.read(_READ_BYTES):
        parser.feed(chunk)
    parser.close()
    return reader.unit, reader.objects, reader.items


def _arrays(
    vertices: npt.NDArray[np.float64], faces: npt.NDArray[np.int64], path: Path
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Check one mesh's triangle indices against its vertices."""
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ModelError(
            f"{path}: triangle indices out of range (0..{len(vertices) - 1}) in a 3MF mesh"
        )
    return vertices, faces


def _triangle_counts(objects: dict[str, _Object], path: Path) -> dict[str, int]:
    """Return the triangles each object expands to, through its components, without expanding.

    Raises
    ------
    ModelError
        A component names a missing object, or components form a cycle.
    """
    counts: dict[str, int] = {}
    for root in objects:
        # depth-first with an explicit stack: (object, children pushed yet)
        stack = [(root, False)]
        open_ids: set[str] = set()
        while stack:
            object_id, expanded = stack.pop()
            if object_id in counts:
                continue
            obj = objects[object_id]
            if expanded:
                open_ids.discard(object_id)
                counts[object_id] = len(obj.faces) + sum(counts[c] for c, _ in obj.components)
                continue
            open_ids.add(object_id)
            stack.append((object_id, True))
            for child, _ in obj.components:
                if child not in objects:
                    raise ModelError(
                        f"{path}: object {quoted(obj.name)}: component names missing object "
                        f"{quoted(child)}"
                    )
                if child in open_ids:
                    raise ModelError(
                        f"{path}: object {quoted(obj.name)}: components form a cycle "
                        f"(object {quoted(objects[child].name)} contains itself)"
                    )
                if child not in counts:
                    stack.append((child, False))
    return counts


def _expand(
    object_id: str,
    matrix: npt.NDArray[np.float64],
    objects: dict[str, _Object],
    counts: dict[str, int],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64]]:
    """Place every mesh an object holds, through its components, by its transforms."""
    placements: dict[str, list[npt.NDArray[np.float64]]] = {}
    stack = [(object_id, matrix)]
    while stack:
        current, placed = stack.pop()
        obj = objects[current]
        if len(obj.faces):
            placements.setdefault(current, []).append(placed)
        with np.errstate(over="ignore", invalid="ignore"):
            stack.extend((c, placed @ m) for c, m in obj.components if counts[c] > 0)
    pieces_v, pieces_f = [], []
    offset = 0
    for current, matrices in placements.items():
        obj = objects[current]
        stacked = np.array(matrices)  # (k, 4, 4), one per instance
        with np.errstate(over="ignore", invalid="ignore"):  # make_mesh reports what overflows
            vertices = np.einsum("kij,vj->kvi", stacked[:, :3, :3], obj.vertices)
            vertices += stacked[:, None, :3, 3]
        mirrored = np.linalg.det(stacked[:, :3, :3]) < 0  # keep those wound outward
        faces = np.where(mirrored[:, None, None], obj.faces[:, ::-1], obj.faces)
        faces = faces + (offset + len(obj.vertices) * np.arange(len(matrices)))[:, None, None]
        offset += len(matrices) * len(obj.vertices)
        pieces_v.append(vertices.reshape(-1, 3))
        pieces_f.append(faces.reshape(-1, 3))
    if not pieces_v:
        return np.zeros((0, 3)), np.zeros((0, 3), np.int64)
    return np.concatenate(pieces_v), np.concatenate(pieces_f)


def _matrix(transform: str | None, where: str) -> npt.NDArray[np.float64]:
    """Return a 3MF ``transform`` (12 numbers for row vectors, ``p' = [p 1] @ M``) as 4x4."""
    matrix = np.eye(4)
    if not transform:
        return matrix
    try:
        m = np.array(transform.split(), dtype=np.float64)
    except ValueError:
        raise ModelError(f"{where}: bad 3MF transform {quoted(transform)}") from None
    if m.shape != (12,) or not np.isfinite(m).all():
        raise ModelError(f"{where}: bad 3MF transform {quoted(transform)}")
    m = m.reshape(4, 3)
    matrix[:3, :3] = m[:3].T
    matrix[:3, 3] = m[3]
    return matrix
