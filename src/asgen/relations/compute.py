"""From an ``Assembly`` to its ``Relations``: a pipeline of stages, each run once, in order.

``prepare`` (``prepared.prepare_assembly``)
    Per part: vertices welded, every shell wound outward (``winding``), a ray scene,
    points spread by area and crease length with their inward moves (``sampling``,
    ``geometry.prepare_part``), each with its own random stream; string-like parts cut down
    to their rigid end pieces. The options are resolved into lengths here, once
    (``options.assembly_tolerances``); every later stage reads them from the prepared
    assembly. Two parts with the same surface (a part exported twice) are refused.
``frame`` (``stages.frame``)
    The up axis: ``RelationOptions.up``, else the stable poses of the parts wound outward.
``contact`` (``stages.contacts``)
    Contact patches, threads read at their core radius, overlaps cut out of broken models.
``deform`` (``stages.deformations``, only with ring-shaped or string-like parts)
    Rings scaled in their plane until they can leave each part that cages them.
``free`` (``stages.free``)
    Translations to infinity, swept along the three axes.
``cfree`` (``stages.motions``)
    Clearance fits, the 12 infinitesimal motions of each pair, the rings' relations, ``C``.
``insertion`` (``stages.insertion``)
    Peg-in-hole pairs and their axes, fasteners, parts that need a rotation.
``support`` (``stages.support``)
    Masses, centres of mass, the table and the contact patches, for support under gravity.

The names are those of ``Relations.timings`` and of the progress callback. The ``deform``
stage runs before ``free`` because its ring search sweeps the parts with the reach the
contacts gave them, and its relations replace the assembled shape's before ``C``, the
insertions and the manual parts are read.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TypeVar

from asgen.model.assembly import Assembly
from asgen.relations.options import RelationOptions
from asgen.relations.prepared import PreparedAssembly, prepare_assembly
from asgen.relations.stages.contacts import contact_stage
from asgen.relations.stages.deformations import Deformed, deformation_stage
from asgen.relations.stages.frame import frame_stage
from asgen.relations.stages.free import free_stage
from asgen.relations.stages.insertion import insertion_stage
from asgen.relations.stages.motions import motion_stage
from asgen.relations.stages.support import support_stage
from asgen.relations.values import Relations
from asgen.vocabulary import Progress

_T = TypeVar("_T")


def compute_relations(
    assembly: Assembly,
    options: RelationOptions | None = None,
    progress: Progress | None = None,
) -> Relations:
    """Compute the part-pair relations of an assembly, its deformable parts included.

    Rigid parts as they are; ring-shaped parts (kind ``ring``) with the radial scale that
    frees them and string-like parts (kind ``string``) through their rigid end pieces
    (``asgen.relations.rings``, ``asgen.relations.strings``); parts of kind ``manual`` as
    rigid parts, marked for the planner.

    Parameters
    ----------
    assembly : Assembly
        Parts in their assembled pose.
    options : RelationOptions or None
        Tolerances, up axis, sampling. What they leave None (all of it for None), the
        model's ``asgen.toml`` may set (``Assembly.config``, ``options.options_of``).
    progress : callable (stage, done, total) or None
        Told how far each stage is; the stages are listed in the module docstring.

    Returns
    -------
    Relations
        Matrices in the assembly frame, with the tolerances used, the warnings (overlaps in
        the assembled pose with their depth, non-watertight parts) and the seconds per stage.

    References
    ----------
    Kiyokawa et al., sections "Extraction of Part Relationships between Rigid Parts" and
    "Extraction of Part Relationships for Deformable Parts".

    Examples
    --------
    >>> import trimesh
    >>> from asgen.model import Assembly, Part
    >>> bottom = trimesh.creation.box([40, 40, 10])
    >>> top = trimesh.creation.box([20, 20, 10])
    >>> _ = top.apply_translation([0, 0, 10])
    >>> rel = compute_relations(Assembly((Part("bottom", bottom), Part("top", top))))
    >>> rel.frame.up, int(rel.C[0, 1]), rel.free[:, 1, 0].astype(int).tolist()
    ('+z', 5, [1, 1, 1, 1, 1, 0])
    """
    return relations_from(prepare_assembly(assembly, options, progress), progress)


def relations_from(prepared: PreparedAssembly, progress: Progress | None = None) -> Relations:
    """Compute the relations of a prepared assembly (every stage after ``prepare``).

    ``compute_relations(assembly, options)`` is
    ``relations_from(prepare_assembly(assembly, options))``; preparing once and reusing
    the unchanged parts of a prepared model (``prepare_assembly(..., reuse=...)``) saves
    preparing them again when only some parts change.
    """
    run = _Stages(progress, prepared.seconds)
    frame, up_choice = run("frame", frame_stage, prepared)
    axes = frame.vectors_in_model()[::2].copy()
    contacts = run("contact", contact_stage, prepared, axes)
    deformed = Deformed()
    if prepared.strings is not None:
        deformed = run("deform", deformation_stage, prepared, contacts, axes)
    swept = run("free", free_stage, prepared, contacts, axes)
    motions = run("cfree", motion_stage, prepared, contacts, swept, deformed, axes)
    inserted = run("insertion", insertion_stage, prepared, contacts, motions, axes)
    support, support_warnings = run("support", support_stage, prepared, frame, motions)

    assembly, tol = prepared.assembly, prepared.tol
    precedence, reasons = deformed.precedence(assembly.names)
    warnings = (
        *prepared.warnings,
        *contacts.warnings,
        *deformed.warnings,
        *swept.warnings,
        *support_warnings,
    )
    return Relations(
        names=assembly.names,
        kinds=inserted.kinds,
        frame=frame,
        free=motions.free,
        contact=motions.contact,
        cfree=motions.cfree,
        C=motions.C,
        insertion=inserted.insertion,
        insertion_axis=inserted.axis,
        contact_centroid=motions.centroid,
        overlap=contacts.overlap,
        contact_tolerance=tol.contact,
        penetration_tolerance=tol.penetration,
        clearance_limit=tol.clearance,
        units=assembly.units,
        deformations=deformed.deformations,
        warnings=warnings,
        timings=run.timings(),
        precedence=precedence,
        precedence_why=reasons,
        fasteners=inserted.fasteners,
        manual=inserted.manual,
        up_choice=up_choice,
        support=support,
    )


class _Stages:
    """Runs each stage once, telling ``progress`` under its name and timing it."""

    def __init__(self, progress: Progress | None, prepare_seconds: float) -> None:
        self._progress = progress
        self._laps: list[tuple[str, float]] = [("prepare", prepare_seconds)]

    def __call__(self, name: str, stage: Callable[..., _T], *records: object) -> _T:
        """Return ``stage(*records, tell)``, ``tell(done, total)`` reporting as ``name``."""
        report = self._progress

        def tell(done: int, total: int) -> None:
            if report is not None:
                report(name, done, total)

        start = time.perf_counter()
        result = stage(*records, tell)
        self._laps.append((name, time.perf_counter() - start))
        return result

    def timings(self) -> tuple[tuple[str, float], ...]:
        """Return the seconds of every stage run, in order, ``prepare`` first."""
        return tuple(self._laps)
