"""Deformable parts: rings are scaled in their own plane, strings act through their end pieces.

The two algorithms are ``asgen.relations.rings`` (ring-shaped parts: rubber bands, belts,
chains, O-rings) and ``asgen.relations.strings`` (string-like parts: cables, wires, hoses with
plugs or pins); this module gathers what the relations stage uses of them and merges their
``Deformation`` entries.

References
----------
Kiyokawa, Takamatsu, Ogasawara, "Assembly Sequences Based on Multiple Criteria Against
Products with Deformable Parts", section "Extraction of Part Relationships for Deformable
Parts".
"""

from __future__ import annotations

from collections.abc import Sequence

from asgen.model.assembly import Assembly
from asgen.relations.options import RingSearchOptions
from asgen.relations.ring_shape import RingPlane, ring_plane, scaled_geometry
from asgen.relations.rings import (
    RingOverride,
    RingResult,
    apply_ring_overrides,
    deform_rings,
)
from asgen.relations.strings import (
    LENGTH_SHARE,
    TIP_SHARE,
    StringPieces,
    find_end_pieces,
    prepare_strings,
)
from asgen.relations.values import Deformation

__all__ = [
    "LENGTH_SHARE",
    "TIP_SHARE",
    "RingOverride",
    "RingPlane",
    "RingResult",
    "RingSearchOptions",
    "StringPieces",
    "apply_ring_overrides",
    "deform_rings",
    "find_end_pieces",
    "merge_deformations",
    "prepare_strings",
    "ring_plane",
    "scaled_geometry",
]


def merge_deformations(
    assembly: Assembly, *groups: Sequence[Deformation]
) -> tuple[Deformation, ...]:
    """All deformations of the given groups, in part order (for ``Relations.deformations``)."""
    merged = [d for group in groups for d in group]
    rank = {name: k for k, name in enumerate(assembly.names)}
    return tuple(sorted(merged, key=lambda d: rank.get(d.part, len(rank))))
