"""The ``Assembly`` value: named parts with their meshes in the assembled pose."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.directions import MODEL_AXES
from asgen.errors import ModelError, quoted
from asgen.model.settings import ModelConfig
from asgen.vocabulary import KINDS

PartKind = Literal["rigid", "ring", "string", "manual"]
KindSource = Literal["default", "name", "file"]


@dataclass(frozen=True, slots=True)
class Part:
    """One part of an assembly, in the assembled pose, in model units.

    Parameters
    ----------
    name : str
        Unique part name (the file stem for a folder of meshes).
    mesh : trimesh.Trimesh
        All shells of the part as one mesh (a bearing with rings and balls is one part).
    kind : {"rigid", "ring", "string", "manual"}
        How the part deforms during assembly; ``manual``: assembled by hand outside the
        translation check, after the parts it hooks into (a part that needs a rotation).
    kind_source : {"default", "name", "file"}
        Where the kind came from: nothing said (rigid), the part name, or ``asgen.toml``.
    source : str
        The file the part was read from, for messages.
    end_pieces : tuple of str
        For string-like parts, how ``asgen.toml`` names the rigid end pieces (may be empty).
    path : tuple of str
        The sub-assemblies of the model's tree (STEP/IGES) the part is in, outermost first;
        each name stands for one sub-assembly instance (names are unique among them). Empty
        for a folder of meshes and the other formats.
    members : tuple of str
        For a part made of several parts read as one (a bought-in component, a group named
        in ``asgen.toml`` ``merge``), the names of those parts; empty otherwise.
    """

    name: str
    mesh: trimesh.Trimesh
    kind: PartKind = "rigid"
    kind_source: KindSource = "default"
    source: str = ""
    end_pieces: tuple[str, ...] = ()
    path: tuple[str, ...] = ()
    members: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ModelError(
                f"{self.source or self.name}: part {quoted(self.name)} has unknown kind "
                f"{quoted(self.kind)}; expected one of {', '.join(KINDS)}"
            )
        # Immutable geometry: the mesh is shared by every stage, none may change it.
        self.mesh.vertices.flags.writeable = False
        self.mesh.faces.flags.writeable = False


@dataclass(frozen=True, slots=True)
class GravitySettings:
    """What ``asgen.toml`` says about masses and support under gravity (all optional).

    Parameters
    ----------
    density : float or None
        Density of every part not given one (mass per model unit cubed); None: 1.
    densities : tuple of (str, float)
        ``[parts.NAME] density``: per part.
    masses : tuple of (str, float)
        ``[parts.NAME] mass``: per part, overriding its density.
    friction : float or None
        ``[support] friction``: the Coulomb coefficient at every contact; None: 0.
    margin : float or None
        ``[support] margin``: the share of a part's size its centre of mass may move and
        still be balanced; None: the default (``asgen.relations.support.DEFAULT_MARGIN``).
    """

    density: float | None = None
    densities: tuple[tuple[str, float], ...] = ()
    masses: tuple[tuple[str, float], ...] = ()
    friction: float | None = None
    margin: float | None = None


@dataclass(frozen=True, slots=True)
class Assembly:
    """An assembled product: parts in load order, units, and the settings it was read with.

    It holds the geometry; the settings that steer the relations (up axis, tolerances) are
    ``config``'s, and reach them only through ``RelationOptions.from_config(config)``
    (``relations.options.options_of``).

    Parameters
    ----------
    parts : tuple of Part
        Parts in load order; indices into every matrix follow this order.
    units : str
        Length unit of the meshes (``"mm"`` unless ``asgen.toml`` says otherwise).
    source : str
        The path the assembly was read from.
    warnings : tuple of str
        What loading noticed and carried on past (non-watertight parts, ...).
    split : tuple of str
        Sub-assemblies (names in ``Part.path``) that ``asgen.toml`` ``split`` keeps as
        separate parts: the relations stage never reads them as one part.
    native_up : str or None
        The up axis the file's format implies (``"+z"`` for STEP, IGES and 3MF, ``"+y"`` for
        glTF), which the up axis choice prefers within a margin; None for formats without
        one (STL, OBJ, PLY, OFF, folders of meshes).
    gravity : GravitySettings
        Densities, masses, friction and margin from ``asgen.toml``, for support under
        gravity.
    config : ModelConfig
        The settings the assembly was loaded with (its ``asgen.toml``; empty when there is
        none). The relations read its up axis and tolerances when given no options.
    """

    parts: tuple[Part, ...]
    units: str = "mm"
    source: str = ""
    warnings: tuple[str, ...] = field(default=())
    split: tuple[str, ...] = ()
    native_up: str | None = None
    gravity: GravitySettings = field(default=GravitySettings())
    config: ModelConfig = field(default=ModelConfig())

    def __post_init__(self) -> None:
        if self.native_up is not None and self.native_up not in MODEL_AXES:
            raise ModelError(f"{self.source or 'assembly'}: native up {self.native_up!r}")
        if not self.parts:
            raise ModelError(f"{self.source or 'assembly'}: no parts")
        seen: dict[str, str] = {}
        for part in self.parts:
            if part.name in seen:
                raise ModelError(
                    f"{self.source or 'assembly'}: two parts are named {quoted(part.name)} "
                    f"({seen[part.name]} and {part.source})"
                )
            seen[part.name] = part.source

    def __repr__(self) -> str:
        counts = {kind: self.kinds.count(kind) for kind in KINDS if kind in self.kinds}
        kinds = ", ".join(f"{count} {kind}" for kind, count in counts.items())
        up = "found from the shape" if self.config.up is None else self.config.up
        name = Path(self.source).name if self.source else ""
        where = f", from {quoted(name)}" if name else ""
        return f"Assembly({self.n} parts ({kinds}), units {self.units}, up {up}{where})"

    @property
    def names(self) -> tuple[str, ...]:
        """Part names in load order."""
        return tuple(p.name for p in self.parts)

    @property
    def kinds(self) -> tuple[str, ...]:
        """Part kinds in load order."""
        return tuple(p.kind for p in self.parts)

    @property
    def n(self) -> int:
        """Number of parts."""
        return len(self.parts)

    def bounds(self) -> npt.NDArray[np.float64]:
        """Axis-aligned bounds of the whole assembly, ``(2, 3) float``."""
        lows = np.array([p.mesh.bounds[0] for p in self.parts])
        highs = np.array([p.mesh.bounds[1] for p in self.parts])
        return np.array([lows.min(axis=0), highs.max(axis=0)])

    def scale(self) -> float:
        """Diagonal of the assembly's bounding box, in model units."""
        low, high = self.bounds()
        return float(np.linalg.norm(high - low))

    def index(self, name: str) -> int:
        """Return the load-order index of the part called ``name``."""
        try:
            return self.names.index(name)
        except ValueError:
            raise ModelError(f"{self.source or 'assembly'}: no part named {quoted(name)}") from None
