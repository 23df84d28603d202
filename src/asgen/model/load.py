"""``load_assembly``: from a path (folder or file) to an ``Assembly``.

What a path may be:

- a folder with one mesh per part (``.stl .obj .ply .off .glb .gltf``): part name = file stem;
  other files (``asgen.toml``, licences, ...) and sub-folders are ignored; two files with the
  same stem (``gear.stl`` and ``gear.obj``) are an error;
- one multi-part file: GLB/glTF scene, OBJ with objects or groups, 3MF (see ``meshes``);
- a STEP or IGES assembly through OCP (see ``step``), in mm;
- a single STL/PLY/OFF file: an assembly of one part (with a warning).

Parts are in natural name order (``part_2`` before ``part_10``) for every format, so the load
order, and with it every matrix index, does not depend on the file system or the exporter.
Within one multi-part file, instances with the same name are renamed ``name_2``, ``name_3``, ...
(with a warning); across files of a folder a repeated name is an error.

Kinds: ``asgen.toml`` ``[parts.NAME] kind`` wins (``kind_source = "file"``), else the name is
classified by ``classify_kind`` (``"name"``), else the part is rigid (``"default"``).
Units are not converted: the meshes stay in model units, reported in ``Assembly.units``:
``asgen.toml`` ``units`` for meshes (default mm), the declared unit of a 3MF, mm for STEP/IGES.
glTF is metres by its specification, but CAD exporters write what they like, so its numbers are
taken as mm unless ``asgen.toml`` says otherwise; any model under 1 unit across with no
``units`` set gets a warning suggesting ``units = "m"``.
"""

from __future__ import annotations

import dataclasses
import difflib
import fnmatch
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import cast

import numpy as np
import trimesh

from asgen.errors import ModelError, quoted
from asgen.model.assembly import Assembly, GravitySettings, KindSource, Part, PartKind
from asgen.model.config import MAX_TOLERANCE_FRACTION, ModelConfig, read_config
from asgen.model.groups import MakePart, apply_config, merge_parts
from asgen.model.kinds import classify_kind
from asgen.model.meshes import (
    PART_SUFFIXES,
    SCENE_SUFFIXES,
    check_triangles,
    read_part_file,
    read_scene_file,
)
from asgen.model.names import natural_key, rename_warning, unique_names
from asgen.model.shells import parse_end_piece, shell_labels
from asgen.model.step import CAD_SUFFIXES, read_cad

SINGLE_SUFFIXES: tuple[str, ...] = (".stl", ".ply", ".off")
"""Files that hold exactly one part when given as the model."""

TINY_MODEL = 1.0
"""An assembly whose diagonal is below this many model units, units unset, gets a warning."""


def load_assembly(path: str | Path, config: ModelConfig | None = None) -> Assembly:
    """Load an assembled product from a folder of part meshes or one multi-part file.

    Parameters
    ----------
    path : str or Path
        A folder with one mesh per part, or a GLB/glTF, OBJ, 3MF, STEP/IGES, STL, PLY or OFF
        file (module docstring).
    config : ModelConfig or None
        Settings to use; None reads the ``asgen.toml`` beside the model if there is one.

    Returns
    -------
    Assembly
        Parts in natural name order, in the assembled pose and in model units, with kinds,
        the user's units/up/tolerances, and the warnings of loading (non-watertight parts,
        renamed instances, exclude patterns that match nothing, ...).

    Raises
    ------
    ModelError
        The path is missing or of an unknown format, a file cannot be read, a mesh is empty or
        has NaN coordinates, two parts share a name, ``asgen.toml`` is malformed or names a
        part that does not exist, or nothing is left. The message names the file or part.

    Examples
    --------
    >>> from importlib.resources import files
    >>> assembly = load_assembly(files("asgen") / "data" / "wrs2020_belt_drive")
    >>> assembly.n, assembly.parts[5].name, assembly.parts[5].kind, assembly.units
    (16, '06_belt', 'ring', 'mm')
    """
    path = Path(path)
    if not path.exists():
        raise ModelError(f"{path}: no such file or folder")
    if config is None:
        config = read_config(path)
    warnings: list[str] = []
    if path.is_dir():
        named, units = _load_folder(path, config, warnings)
    else:
        named, units = _load_file(path, config, warnings)

    read = [_make_part(name, mesh, source, config, tree) for name, mesh, source, tree in named]
    merged, split = apply_config(read, config, _merger(config), warnings)
    result = tuple(merged)
    for part in read:
        if not part.mesh.is_watertight:
            open_edges = _open_edges(part.mesh)
            detail = f"{open_edges} open edges" if open_edges else "non-manifold edges"
            warnings.append(
                f"{part.source}: part {part.name!r} is not watertight ({detail}); loaded as is"
            )
    assembly = Assembly(
        parts=result,
        units=units,
        source=str(path),
        warnings=tuple(warnings),
        split=split,
        native_up=native_up(path),
        gravity=GravitySettings(
            density=config.density,
            densities=tuple((p.name, p.density) for p in config.parts if p.density is not None),
            masses=tuple((p.name, p.mass) for p in config.parts if p.mass is not None),
            friction=config.friction,
            margin=config.margin,
        ),
        config=config,
    )
    size = assembly.scale()
    _check_tolerances(config, size, units)
    if config.units is None and units == "mm" and size < TINY_MODEL:
        warning = (
            f"{path}: the model is only {size:.3g} mm across; if it is in metres, "
            'set units = "m" in asgen.toml'
        )
        assembly = dataclasses.replace(assembly, warnings=(*assembly.warnings, warning))
    return assembly


Loaded = list[tuple[str, trimesh.Trimesh, str, tuple[str, ...]]]

NATIVE_UP: dict[str, str] = {
    **dict.fromkeys(CAD_SUFFIXES, "+z"),
    ".3mf": "+z",
    ".glb": "+y",
    ".gltf": "+y",
}
"""The up axis a file format implies: CAD tools draw z up and 3MF says so; glTF is y up."""


def native_up(path: Path) -> str | None:
    """Return the up axis the format of ``path`` implies (``NATIVE_UP``), or None.

    STL, OBJ, PLY and OFF have no convention (the WRS meshes are y up, 3D-printing meshes z
    up), nor has a folder of meshes.

    Examples
    --------
    >>> native_up(Path("gripper.step")), native_up(Path("parts"))
    ('+z', None)
    """
    return None if path.is_dir() else NATIVE_UP.get(path.suffix.lower())


def _check_tolerances(config: ModelConfig, size: float, units: str) -> None:
    """Refuse a tolerance of asgen.toml above ``MAX_TOLERANCE_FRACTION`` of the diagonal."""
    if not (math.isfinite(size) and size > 0):
        return  # a degenerate model: the relations stage says so
    settings = (
        ("tolerances.contact", config.contact_tolerance),
        ("tolerances.penetration", config.penetration_tolerance),
        ("tolerances.clearance", config.clearance_limit),
    )
    for key, value in settings:
        if value is not None and value > MAX_TOLERANCE_FRACTION * size:
            raise ModelError(
                f"{config.source}: {key} = {value:g} is more than "
                f"{MAX_TOLERANCE_FRACTION:.0%} of the model's diagonal ({size:.4g} {units}): a "
                "tolerance that large makes every part touch every other; give a smaller one"
            )


def _load_folder(folder: Path, config: ModelConfig, warnings: list[str]) -> tuple[Loaded, str]:
    """Read one part per mesh file; excluded files are not read at all."""
    files = _folder_files(folder)
    names = list(files)
    _check_configured(config, names, {}, str(folder))
    kept = _apply_exclude(config, names, warnings)
    named: Loaded = []
    triangles = 0
    for name in kept:
        mesh = read_part_file(files[name], config.limits)
        triangles += len(mesh.faces)
        check_triangles(triangles, config.limits, f"{folder} (the parts read so far)")
        named.append((name, mesh, str(files[name]), ()))
    return named, config.units or "mm"


def _load_file(path: Path, config: ModelConfig, warnings: list[str]) -> tuple[Loaded, str]:
    """Read the parts of one file, by format; return them in natural name order."""
    suffix = path.suffix.lower()
    units = config.units or "mm"
    paths: dict[str, tuple[str, ...]] = {}
    if suffix in CAD_SUFFIXES:
        cad, cad_warnings = read_cad(path, config.linear_deflection, config.angular_deflection)
        parts = [(name, mesh) for name, mesh, _ in cad]
        paths = {name: tree for name, _, tree in cad}
        check_triangles(sum(len(mesh.faces) for _, mesh in parts), config.limits, str(path))
        warnings += cad_warnings
        if config.units not in (None, "mm"):
            warnings.append(
                f"{config.source}: units = {config.units!r} ignored: "
                f"{suffix.lstrip('.').upper()} files carry their own unit and are read in mm"
            )
        units = "mm"
    elif suffix in SCENE_SUFFIXES:
        parts, declared = read_scene_file(path, config.limits)
        new = unique_names([name for name, _ in parts])
        renamed = [(a, b) for (a, _), b in zip(parts, new, strict=True) if a != b]
        if renamed:
            warnings.append(rename_warning(str(path), "parts", renamed))
        parts = [(b, mesh) for (_, mesh), b in zip(parts, new, strict=True)]
        if declared is not None:
            if config.units not in (None, declared):
                warnings.append(
                    f"{config.source}: units = {config.units!r} ignored: "
                    f"the 3MF file declares {declared!r}"
                )
            units = declared
    elif suffix in SINGLE_SUFFIXES:
        parts = [(path.stem, read_part_file(path, config.limits))]
        warnings.append(
            f"{path}: one mesh file is one part; for an assembly give a folder "
            "with one mesh per part, or a multi-part file"
        )
    else:
        known = sorted(set(PART_SUFFIXES + SCENE_SUFFIXES + CAD_SUFFIXES))
        raise ModelError(
            f"{path}: unknown model format {path.suffix or '(no suffix)'!r}; "
            f"expected a folder or one of {' '.join(known)}"
        )
    names = [name for name, _ in parts]
    _check_configured(config, names, paths, str(path))
    kept = set(_apply_exclude(config, names, warnings, paths))
    by_name = dict(parts)
    return [
        (name, by_name[name], str(path), paths.get(name, ())) for name in _natural_sorted(kept)
    ], units


def _folder_files(folder: Path) -> dict[str, Path]:
    files: dict[str, Path] = {}
    others = []
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith(".") or not entry.is_file():
            continue
        if entry.suffix.lower() not in PART_SUFFIXES:
            others.append(entry)
            continue
        if entry.stem in files:
            raise ModelError(
                f"{folder}: two parts are named {quoted(entry.stem)} "
                f"({files[entry.stem].name} and {entry.name})"
            )
        files[entry.stem] = entry
    if not files:
        cad = [p.name for p in others if p.suffix.lower() in (*CAD_SUFFIXES, ".3mf")]
        hint = f"; to load {cad[0]}, give the file itself" if cad else ""
        raise ModelError(f"{folder}: folder has no mesh files ({' '.join(PART_SUFFIXES)}){hint}")
    return {name: files[name] for name in _natural_sorted(files)}


def _natural_sorted(names: Iterable[str]) -> list[str]:
    return sorted(names, key=natural_key)


def _check_configured(
    config: ModelConfig, names: list[str], paths: dict[str, tuple[str, ...]], where: str
) -> None:
    """Every ``[parts.NAME]`` names a part, a sub-assembly or a ``merge`` group."""
    known = {*names, *(group for tree in paths.values() for group in tree)}
    known.update(name for name, _ in config.merge_groups)
    for part in config.parts:
        if part.name not in known:
            close = difflib.get_close_matches(part.name, sorted(known), n=1)
            hint = f"; did you mean {quoted(close[0])}?" if close else ""
            raise ModelError(
                f"{config.source or where}: [parts.{part.name}] names no part of {where}{hint}"
            )


def _apply_exclude(
    config: ModelConfig,
    names: list[str],
    warnings: list[str],
    paths: dict[str, tuple[str, ...]] | None = None,
) -> list[str]:
    """Leave out the parts an exclude pattern matches, by name or by a sub-assembly they are in."""
    excluded: set[str] = set()
    trees = paths or {}
    for pattern in config.exclude:
        hits = [
            name
            for name in names
            if any(fnmatch.fnmatchcase(text, pattern) for text in (name, *trees.get(name, ())))
        ]
        if not hits:
            warnings.append(
                f"{config.source or 'config'}: exclude pattern {quoted(pattern)} matches no part"
            )
        excluded.update(hits)
    kept = [name for name in names if name not in excluded]
    if not kept:
        raise ModelError(f"{config.source or 'config'}: exclude leaves out every part")
    return kept


def _make_part(
    name: str,
    mesh: trimesh.Trimesh,
    source: str,
    config: ModelConfig,
    path: tuple[str, ...] = (),
) -> Part:
    settings = config.part(name)
    if settings is not None and settings.kind is not None:
        kind, kind_source = settings.kind, "file"
    else:
        guessed = classify_kind(name)
        kind, kind_source = (guessed, "name") if guessed else ("rigid", "default")
    end_pieces = _end_pieces(config, name, kind, mesh, source)
    return Part(
        name=name,
        mesh=mesh,
        kind=cast(PartKind, kind),  # validated by ModelConfig and Part
        kind_source=cast(KindSource, kind_source),
        source=source,
        end_pieces=end_pieces,
        path=path,
    )


def _merger(config: ModelConfig) -> MakePart:
    """Build a part read as one from several: rigid unless ``[parts.GROUP]`` says otherwise."""

    def make(members: Sequence[Part], name: str, path: tuple[str, ...], group: str) -> Part:
        settings = config.part(group)
        kind, source = ("rigid", "default")
        if settings is not None and settings.kind is not None:
            kind, source = settings.kind, "file"
        merged = merge_parts(members, name, path, kind, source)
        pieces = _end_pieces(config, group, kind, merged.mesh, merged.source)
        return dataclasses.replace(merged, end_pieces=pieces) if pieces else merged

    return make


def _end_pieces(
    config: ModelConfig, name: str, kind: str, mesh: trimesh.Trimesh, source: str
) -> tuple[str, ...]:
    """Return the part's ``end_pieces`` from ``asgen.toml``, checked against kind and shells."""
    settings = config.part(name)
    end_pieces = settings.end_pieces if settings is not None else ()
    where = f"{config.source or source}: part {quoted(name)}"
    if end_pieces:
        if kind != "string":
            raise ModelError(
                f"{where}: end_pieces are only for string-like parts, and this part is "
                f"{quoted(kind)}"
            )
        _, count = shell_labels(mesh)
        for piece in end_pieces:
            parse_end_piece(piece, count, where)
    return end_pieces


def _open_edges(mesh: trimesh.Trimesh) -> int:
    """Count edges used by one triangle only (0 for a watertight mesh)."""
    edges = np.sort(mesh.edges, axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return int((counts == 1).sum())
