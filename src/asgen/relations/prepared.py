"""The ``prepare`` stage: every part welded, wound outward and sampled, once per model.

``prepare_assembly`` resolves the tolerances, cuts string-like parts down to their rigid end
pieces, and prepares each part (``geometry.prepare_part``) with its own random stream, seeded
by the relation seed and the part's name: a part's points depend on its own mesh only, so a
prepared model can give its unchanged parts to a variant of itself (``reuse``) and the
variant's relations are what preparing it afresh would give.
"""

from __future__ import annotations

import time
import zlib
from dataclasses import dataclass

import numpy as np

from asgen.errors import ModelError
from asgen.model.assembly import Assembly
from asgen.relations.deformable import StringPieces, prepare_strings
from asgen.relations.geometry import PartGeometry, prepare_part
from asgen.relations.options import (
    RelationOptions,
    Tolerances,
    assembly_tolerances,
    options_of,
)
from asgen.vocabulary import Progress


@dataclass(frozen=True, slots=True, eq=False)
class PreparedAssembly:
    """An assembly with every part prepared for the relation tests.

    Parameters
    ----------
    assembly : Assembly
        The assembly.
    options : RelationOptions
        The options it was prepared with, the model's ``asgen.toml`` filled in.
    tol : Tolerances
        The resolved tolerances.
    parts : tuple of PartGeometry
        One per part, in part order (string-like parts: their rigid end pieces).
    strings : StringPieces or None
        The string-like parts' end pieces, when any part is deformable.
    warnings : tuple of str
        The assembly's warnings, non-watertight parts, faces turned round.
    seconds : float
        Time spent preparing.
    """

    assembly: Assembly
    options: RelationOptions
    tol: Tolerances
    parts: tuple[PartGeometry, ...]
    strings: StringPieces | None
    warnings: tuple[str, ...]
    seconds: float


def prepare_assembly(
    assembly: Assembly,
    options: RelationOptions | None = None,
    progress: Progress | None = None,
    reuse: PreparedAssembly | None = None,
    reach: float | None = None,
) -> PreparedAssembly:
    """Prepare every part of ``assembly`` for the relation tests.

    Parameters
    ----------
    assembly : Assembly
        Parts in their assembled pose.
    options : RelationOptions or None
        Tolerances and sampling; what they leave None, the model's ``asgen.toml`` may set
        (``options.options_of``).
    progress : callable (stage, done, total) or None
        Told about the ``prepare`` stage.
    reuse : PreparedAssembly or None
        A model prepared before with the same options and tolerances: its parts that are
        the very same ``Part`` values here (same name, mesh object, kind) are taken as
        they are. A part of another mesh, a different tolerance or a deformable model
        prepares everything anew.
    reach : float or None
        Check every part's points against erosions up to this now (``geometry.with_reach``;
        at most ``tol.penetration + tol.overlap_limit`` is ever asked, ``inf`` is any), so
        that models reusing these parts need not check them again. None leaves it to the relations,
        which check each part against the deepest erosion its own pairs ask for (cheaper
        for one model). Either way the relations are the same.

    Returns
    -------
    PreparedAssembly

    Raises
    ------
    ModelError
        When two parts have the same surface (a part exported twice).
    """
    clock = time.perf_counter()
    options = options_of(assembly, options)
    names = assembly.names
    meshes = [p.mesh for p in assembly.parts]
    warnings = list(assembly.warnings)
    for part in assembly.parts:
        if not part.mesh.is_watertight and not any(
            f"part {part.name!r} is not watertight" in w for w in warnings
        ):
            warnings.append(
                f"part {part.name!r} is not watertight; its contacts and sweeps "
                "are computed from its faces as they are"
            )
    tol = assembly_tolerances(assembly, options)
    strings = None
    if any(kind in ("ring", "string") for kind in assembly.kinds):
        # String parts act through their rigid end pieces only (relations/deformable.py).
        strings = prepare_strings(assembly, tol)
        meshes = list(strings.meshes)
    usable = (
        reuse is not None
        and strings is None
        and reuse.strings is None
        and reuse.options == options
        and reuse.tol == tol
    )
    before = list(zip(reuse.assembly.parts, reuse.parts, strict=True)) if usable and reuse else []
    parts: list[PartGeometry] = []
    for k, mesh in enumerate(meshes):
        old = next((g for p, g in before if p is assembly.parts[k]), None)
        if old is None:
            # One random stream per part, so that re-meshing one part moves no other's samples.
            rng = np.random.default_rng([options.seed, zlib.crc32(names[k].encode())])
            old = prepare_part(mesh, tol.spacing, rng, reach=0.0 if reach is None else reach)
        parts.append(old)
        if progress is not None:
            progress("prepare", k + 1, assembly.n)
    warnings += winding_warnings(parts, names)
    duplicate = find_duplicates(parts, tol)
    if duplicate is not None:
        i, j = duplicate
        raise ModelError(
            f"parts {names[i]!r} and {names[j]!r} occupy the same space: the model has a "
            "part twice? Leave one of them out"
        )
    return PreparedAssembly(
        assembly=assembly,
        options=options,
        tol=tol,
        parts=tuple(parts),
        strings=strings,
        warnings=tuple(warnings),
        seconds=time.perf_counter() - clock,
    )


def find_duplicates(parts: list[PartGeometry], tol: Tolerances) -> tuple[int, int] | None:
    """Return the first pair ``(i, j)`` of parts with the same surface, or None.

    Two parts have the same surface when their boxes agree within the contact tolerance
    and every surface sample of each (face centres and random samples, at most 2000) has
    a facet of the other within the contact tolerance, facing the same way. A part
    exported twice is read as two parts that neither touch nor block each other (their
    faces coincide), so the model is refused instead.
    """
    n = len(parts)
    if n < 2:
        return None
    bounds = np.array([p.bounds for p in parts]).reshape(n, 6)
    same = np.abs(bounds[:, None] - bounds[None]).max(axis=2) <= tol.contact
    for i, j in np.argwhere(np.triu(same, 1)):
        if _on_surface(parts[i], parts[j], tol) and _on_surface(parts[j], parts[i], tol):
            return int(i), int(j)
    return None


def _on_surface(a: PartGeometry, b: PartGeometry, tol: Tolerances) -> bool:
    """Whether (nearly) every sample of a lies on a facet of b facing the same way."""
    points, normals = a.surface_samples()
    if len(points) > 2000:
        pick = np.linspace(0, len(points) - 1, 2000).astype(np.int64)
        points, normals = points[pick], normals[pick]
    live = np.linalg.norm(normals, axis=1) > 0
    points, normals = points[live], normals[live]
    if len(points) == 0:
        return False
    reach = tol.contact if tol.contact > 0 else 1e-6 * float(np.ptp(a.bounds, axis=0).max())
    tri, _ = b.scene.first_hit(points + normals * reach, -normals, 2 * reach)
    hit = tri >= 0
    aligned = np.zeros(len(points), bool)
    aligned[hit] = np.einsum("ij,ij->i", b.face_normals[tri[hit]], normals[hit]) > np.sqrt(
        1 - tol.sin_angle**2
    )
    return bool(aligned.mean() >= 0.99)


def winding_warnings(parts: list[PartGeometry], names: tuple[str, ...]) -> list[str]:
    """One warning per part whose faces were turned round or cannot be wound consistently."""
    out = []
    for part, name in zip(parts, names, strict=True):
        total = len(part.face_normals)
        if part.turned:
            out.append(
                f"part {name!r}: {part.turned} of {total} triangles were wound against their "
                "shell or inward; turned round (relations read every shell wound outward)"
            )
        if part.unresolved:
            out.append(
                f"part {name!r}: {part.unresolved} of {total} triangles lie in shells that "
                "cannot be wound consistently (non-orientable, or edges shared by more than "
                "two triangles); they are used as the file winds them"
            )
    return out
