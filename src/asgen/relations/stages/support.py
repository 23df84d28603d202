"""The ``support`` stage: what support under gravity needs, as relations.json keeps it.

Each part's mass and centre of mass from its whole mesh (densities and masses from
``asgen.toml``), the table under the product, and a summary of the contact patches the
motions were read from (after carving, threads and clearance fits):
``support.support_geometry``, rounded as relations.json writes it (``support_io.as_written``)
so that a plan from the model and one from its relations.json agree.
"""

from __future__ import annotations

from collections.abc import Callable

from asgen.errors import ModelError, quoted
from asgen.model.assembly import Assembly
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.stages.motions import Motions
from asgen.relations.support import (
    DEFAULT_FRICTION,
    DEFAULT_MARGIN,
    SupportGeometry,
    support_geometry,
)
from asgen.relations.support_io import as_written
from asgen.relations.values import Frame


def support_stage(
    prepared: PreparedAssembly,
    frame: Frame,
    motions: Motions,
    progress: Callable[[int, int], None],
) -> tuple[SupportGeometry, tuple[str, ...]]:
    """Return the support geometry of the assembly and the warnings it gave (module docstring).

    Parameters
    ----------
    prepared : PreparedAssembly
        The parts, their gravity settings and the contact tolerance.
    frame : Frame
        The assembly frame (which way is down).
    motions : Motions
        The patches the motions were read from.
    progress : callable (done, total)
        Told when the stage starts and ends.
    """
    progress(0, 1)
    assembly = prepared.assembly
    names = assembly.names
    densities, masses, mass_warnings = _mass_settings(assembly)
    gravity = assembly.gravity
    support, support_warnings = support_geometry(
        [p.mesh for p in assembly.parts],
        frame,
        names,
        motions.motion_patches,
        prepared.tol.contact,
        density=1.0 if gravity.density is None else gravity.density,
        densities=densities,
        masses=masses,
        friction=DEFAULT_FRICTION if gravity.friction is None else gravity.friction,
        margin=DEFAULT_MARGIN if gravity.margin is None else gravity.margin,
    )
    support = as_written(support, names)  # as relations.json keeps it: plans from either agree
    progress(1, 1)
    return support, (*mass_warnings, *support_warnings)


def _mass_settings(
    assembly: Assembly,
) -> tuple[dict[str, float], dict[str, float], list[str]]:
    """Return the per-part densities and masses of ``asgen.toml`` for the parts planned.

    Settings of parts left out (``exclude``) are dropped. A part read as part of another
    (a bought-in component merged into one part) cannot have its own mass: an error naming
    the part it is in.
    """
    names = set(assembly.names)
    merged_into = {member: p.name for p in assembly.parts for member in p.members}
    out: list[dict[str, float]] = []
    for key, given in (("density", assembly.gravity.densities), ("mass", assembly.gravity.masses)):
        kept: dict[str, float] = {}
        for name, value in given:
            if name in names:
                kept[name] = value
            elif name in merged_into:
                whole = merged_into[name]
                raise ModelError(
                    f"asgen.toml: parts.{quoted(name)}.{key}: the part is read as part of "
                    f"{quoted(whole)} (parts that cannot be taken apart, merged into one); "
                    f"give the {key} of {quoted(whole)} instead"
                )
        out.append(kept)
    densities, masses = out
    warnings = []
    rest = len(names) - len(names & (set(masses) | set(densities)))
    if masses and rest and assembly.gravity.density is None:
        warnings.append(
            f"asgen.toml gives the mass of {len(masses)} part{'s' if len(masses) != 1 else ''} "
            f"but no density: the other {rest} weigh their volume in {assembly.units}^3 "
            "(density 1); set density (mass per cubic model unit, in the masses' unit)"
        )
    return densities, masses, warnings
