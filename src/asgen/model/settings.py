"""The validated settings of a model: ``ModelConfig``, per part ``PartConfig``, ``LoadLimits``.

What an ``asgen.toml`` says once it is read (``asgen.model.config`` reads it and documents its
schema), or what a caller gives in code. Each value is checked where it is declared, so a
setting made in code is refused as one read from a file would be.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from asgen.directions import DIRECTIONS
from asgen.errors import ModelError, quoted, shortened
from asgen.vocabulary import KINDS

UNITS: dict[str, str] = {
    "mm": "mm",
    "millimeter": "mm",
    "millimetre": "mm",
    "cm": "cm",
    "m": "m",
    "meter": "m",
    "metre": "m",
    "um": "um",
    "micron": "um",
    "inch": "inch",
    "in": "inch",
    "ft": "ft",
    "foot": "ft",
}
"""Accepted spellings of a length unit, mapped to the name asgen reports."""

_END_PIECE = re.compile(r"shell:(-?\d{1,9})\Z")
INT64_LIMIT = 2**63
"""Integers of the settings must be smaller than this in size (they fit in 64 bits)."""

MAX_TOLERANCE_FRACTION = 0.1
"""Largest tolerance (and relations length option), as a fraction of the model's diagonal."""


@dataclass(frozen=True, slots=True)
class LoadLimits:
    """Budgets of the mesh readers, so that a hostile file fails in seconds with one line.

    Parameters
    ----------
    triangles : int
        Most triangles of all parts together, counted before they are built: 3MF components and
        glTF nodes that reuse a mesh count once per instance. Default 10 million (16 times the
        630k-triangle motor of the benchmark); ``[limits] triangles`` in ``asgen.toml``.
    unpacked_bytes : int
        Most bytes a 3MF archive member may unpack to (its declared size is checked before
        anything is unpacked). Default 1 GiB; ``[limits] unpacked_megabytes`` in ``asgen.toml``.

    Examples
    --------
    >>> LoadLimits().triangles
    10000000
    """

    triangles: int = 10_000_000
    unpacked_bytes: int = 1 << 30

    def __post_init__(self) -> None:
        for name in ("triangles", "unpacked_bytes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 0 < value < INT64_LIMIT:
                raise ModelError(f"load limit {name} must be a positive integer, got {value!r}")


@dataclass(frozen=True, slots=True)
class PartConfig:
    """Settings of one part from ``[parts.NAME]``.

    Parameters
    ----------
    name : str
        The exact part name.
    kind : {"rigid", "ring", "string", "manual"} or None
        The kind the file gives, or None if it gives none.
    end_pieces : tuple of str
        End-piece selectors (``"shell:K"``) for a string-like part.
    mass : float or None
        The part's mass (``> 0``), or None to take it from its volume and density.
    density : float or None
        The part's density (``> 0``), or None for the model's.
    """

    name: str
    kind: str | None = None
    end_pieces: tuple[str, ...] = ()
    mass: float | None = None
    density: float | None = None


@dataclass(frozen=True, slots=True)
class ModelConfig:
    """Validated contents of an ``asgen.toml`` (all None / empty when there is none).

    Parameters
    ----------
    units : str or None
        Length unit of the mesh numbers (a value of ``UNITS``), or None (mm).
    up : str or None
        Up axis as a model axis label (``"+y"``), or None to find it.
    contact_tolerance, penetration_tolerance : float or None
        Tolerances in model units, or None for the defaults.
    linear_deflection : float or None
        STEP/IGES chord error in model units, or None for the size-relative default.
    angular_deflection : float or None
        STEP/IGES angular deflection in radians, or None for the default.
    exclude : tuple of str
        Glob patterns of part names to leave out.
    merge : tuple of str
        Glob patterns of sub-assembly names to read as one part each (list form).
    merge_groups : tuple of (str, tuple of str)
        Named groups (table form): the new part's name and the glob patterns of its parts
        (matched against part names and the names of the sub-assemblies they are in).
    split : tuple of str
        Glob patterns of sub-assembly names never read as one part automatically.
    parts : tuple of PartConfig
        Per-part settings, in file order.
    limits : LoadLimits
        Budgets of the mesh readers (``[limits]``).
    density : float or None
        Density of the parts (``density``), or None (1: masses are volumes).
    friction, margin : float or None
        ``[support]`` friction coefficient and centre-of-mass margin, or None (0, 0.01).
    source : str
        The file read, or ``""`` when the settings were made in code.
    """

    units: str | None = None
    up: str | None = None
    contact_tolerance: float | None = None
    penetration_tolerance: float | None = None
    clearance_limit: float | None = None
    linear_deflection: float | None = None
    angular_deflection: float | None = None
    exclude: tuple[str, ...] = ()
    parts: tuple[PartConfig, ...] = field(default=())
    merge: tuple[str, ...] = ()
    merge_groups: tuple[tuple[str, tuple[str, ...]], ...] = ()
    split: tuple[str, ...] = ()
    limits: LoadLimits = field(default=LoadLimits())
    density: float | None = None
    friction: float | None = None
    margin: float | None = None

    source: str = ""

    def __post_init__(self) -> None:
        where = self.source or "config"
        if self.units is not None and self.units not in UNITS.values():
            raise ModelError(
                f"{where}: units {quoted(self.units)} is not one of "
                f"{', '.join(sorted(set(UNITS.values())))}"
            )
        if self.up is not None and self.up not in DIRECTIONS:
            raise ModelError(f"{where}: up {quoted(self.up)} is not one of {', '.join(DIRECTIONS)}")
        names = [p.name for p in self.parts]
        if len(set(names)) != len(names):
            raise ModelError(f"{where}: a part is configured twice")
        for p in self.parts:
            if p.kind is not None and p.kind not in KINDS:
                raise ModelError(
                    f"{where}: parts.{shortened(p.name)}.kind {quoted(p.kind)} is not one of "
                    f"{', '.join(KINDS)}"
                )
            for piece in p.end_pieces:
                if not _END_PIECE.match(piece):
                    raise ModelError(
                        f"{where}: parts.{shortened(p.name)}.end_pieces entry {quoted(piece)} is "
                        "not of the form 'shell:K' (K an integer of at most 9 digits)"
                    )

    def part(self, name: str) -> PartConfig | None:
        """Return the settings of the part called ``name``, or None."""
        for p in self.parts:
            if p.name == name:
                return p
        return None
