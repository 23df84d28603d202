"""The ``deformations`` stage: rings scaled until they can leave the parts they wrap.

String-like parts were cut down to their rigid end pieces when the assembly was prepared
(``strings.prepare_strings``); here ring-shaped parts are scaled in their plane
(``rings.deform_rings``), and both kinds' ``Deformation`` entries are merged in part order.
The scaled rings' pair relations replace the assembled shape's in the ``motions`` stage
(``rings.apply_ring_overrides``), and a ring goes on after the parts that cage it
(``ring_precedence``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.relations.deformable import merge_deformations
from asgen.relations.prepared import PreparedAssembly
from asgen.relations.rings import RingResult, apply_ring_overrides, deform_rings
from asgen.relations.stages.contacts import Contacts
from asgen.relations.values import Deformation


@dataclass(frozen=True, slots=True, eq=False)
class Deformed:
    """What the ``deformations`` stage decided (empty without deformable parts).

    Parameters
    ----------
    rings : RingResult or None
        The ring search's pair relations and precedence; None without deformable parts.
    deformations : tuple of Deformation
        One per deformable part, in part order.
    warnings : tuple of str
        The strings' warnings, then the rings'.
    """

    rings: RingResult | None = None
    deformations: tuple[Deformation, ...] = ()
    warnings: tuple[str, ...] = ()

    def applied(
        self, free: npt.NDArray[np.bool_], cfree: npt.NDArray[np.bool_]
    ) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
        """``free`` and ``cfree`` with the scaled rings' pair relations written in."""
        if self.rings is None:
            return free, cfree
        return apply_ring_overrides(self.rings, free, cfree)

    def precedence(
        self, names: tuple[str, ...]
    ) -> tuple[npt.NDArray[np.bool_], tuple[tuple[str, str, str], ...]]:
        """``precedence[before, after]`` of the rings and why, by part names."""
        n = len(names)
        precedence = np.zeros((n, n), bool)
        reasons: list[tuple[str, str, str]] = []
        for before, after, why in self.rings.precedence if self.rings is not None else ():
            precedence[before, after] = True
            reasons.append((names[before], names[after], why))
        return precedence, tuple(reasons)


def deformation_stage(
    prepared: PreparedAssembly,
    contacts: Contacts,
    axes: npt.NDArray[np.float64],
    progress: Callable[[int, int], None],
) -> Deformed:
    """Scale the rings and gather the deformations (module docstring).

    Parameters
    ----------
    prepared : PreparedAssembly
        The prepared assembly with its string pieces (``prepared.strings``; None: no
        deformable part, nothing to do).
    contacts : Contacts
        The contact patches of the assembled pose and the parts with their reach.
    axes : (3, 3) float
        Rows: the assembly x, y, z axes in model coordinates.
    progress : callable (done, total)
        Told when the stage starts and ends.
    """
    assembly, strings = prepared.assembly, prepared.strings
    if strings is None:  # no deformable part
        return Deformed()
    progress(0, 1)
    rings = deform_rings(
        assembly,
        contacts.parts,
        contacts.patches,
        prepared.tol,
        axes,
        prepared.options.ring_search,
    )
    deformed = Deformed(
        rings=rings,
        deformations=merge_deformations(assembly, strings.deformations, rings.deformations),
        warnings=(*strings.warnings, *rings.warnings),
    )
    progress(1, 1)
    return deformed
