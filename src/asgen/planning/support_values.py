"""The values of support under gravity: its options, one step's support, a population's holds.

``asgen.planning.support`` decides them (and re-exports these names).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.errors import PlanError


@dataclass(frozen=True, slots=True)
class SupportOptions:
    """How support under gravity is decided (module docstring).

    Parameters
    ----------
    friction : float
        Coulomb friction coefficient at every contact; 0 (default) ignores friction, the
        conservative choice.
    margin : float
        Share of the part's (or the placed parts') size by which the centre of mass may
        move and still be balanced; 0 gives the plain first-order test, in which a part
        balanced on a point counts as supported.
    cone_edges : int
        Edges of the pyramid that replaces each friction cone (at least 3).
    deformable_supported : bool
        Deformable parts count as supported once placed onto a rigid part they touch (or
        onto the table); False decides them by the balance as rigid parts.

    Examples
    --------
    >>> SupportOptions(friction=0.5).friction
    0.5
    """

    friction: float = 0.0
    margin: float = 0.01
    cone_edges: int = 8
    deformable_supported: bool = True

    def __post_init__(self) -> None:
        for name in ("friction", "margin"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise PlanError(f"support option {name} must be a number, got {value!r}")
            if not np.isfinite(value) or value < 0:
                raise PlanError(f"support option {name} must be finite and >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.margin >= 0.5:
            raise PlanError(f"support option margin must be below 0.5, got {self.margin!r}")
        edges = self.cone_edges
        if isinstance(edges, bool) or not isinstance(edges, int) or edges < 3:
            raise PlanError(f"support option cone_edges must be an integer >= 3, got {edges!r}")


@dataclass(frozen=True, slots=True)
class StepSupport:
    """Whether a placed part is supported, and by what.

    Parameters
    ----------
    supported : bool
        Contact forces from the fixed bodies can balance its weight (module docstring).
    parts : tuple of int
        The placed parts that carry it, ascending (for a deformable part: the placed parts
        it touches). Empty when it is not supported.
    table : bool
        The table carries it.
    """

    supported: bool
    parts: tuple[int, ...] = ()
    table: bool = False


@dataclass(frozen=True, slots=True)
class Holds:
    """Holds of ``p`` sequences of ``n`` steps.

    Parameters
    ----------
    holds : (p,) int
        Steps that need a hold: ``(~supported | ~stable).sum(axis=1)``.
    supported : (p, n) bool
        Step k's part is supported by the parts placed before it and the table.
    stable : (p, n) bool
        The parts placed up to step k do not tip over on the table.
    """

    holds: npt.NDArray[np.int64]
    supported: npt.NDArray[np.bool_]
    stable: npt.NDArray[np.bool_]

    def __post_init__(self) -> None:
        object.__setattr__(self, "holds", readonly(self.holds, np.int64))
        object.__setattr__(self, "supported", readonly(self.supported, bool))
        object.__setattr__(self, "stable", readonly(self.stable, bool))
