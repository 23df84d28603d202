"""Relations: the part-pair matrices (free, contact, cfree, C, insertion) of an assembly.

Importing this package is light: geometry libraries load only when relations are computed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from asgen.relations.options import RelationOptions
from asgen.relations.values import Deformation, Frame, Relations

if TYPE_CHECKING:
    from asgen.relations.compute import compute_relations

__all__ = ["Deformation", "Frame", "RelationOptions", "Relations", "compute_relations"]


def __getattr__(name: str) -> Any:
    if name == "compute_relations":
        from asgen.relations.compute import compute_relations

        return compute_relations
    raise AttributeError(f"module 'asgen.relations' has no attribute {name!r}")
