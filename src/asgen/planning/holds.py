"""Holds as the planner's third objective, and the support of each step of a finished plan.

``holds`` of a sequence is the number of its steps that need a hold or a fixture: the part
placed is not supported by the parts placed before it and the table, or the parts placed so
far do not stand on the table: they tip over, or nothing of them reaches it
(``asgen.planning.support``). It depends on the order alone, not
on the directions. With support data in the relations (``Relations.support``) and
``PlanOptions.holds`` on (asgen's default), it is a third objective, minimised; an
infeasible sequence counts ``n`` holds, as it scores ``n/2`` and 0 in the other two.
``points`` arrays keep every objective maximised, so their third column is ``-holds``.

Manual steps (``asgen.planning.manual``) do not enter holds, as they do not enter the other
objectives: a manual part is held by the parts it hooks into, placed before it, and its
weight is left out of the stability of the parts placed so far. So a manual step needs a hold
only when none of its hooks is placed before it (``PlanSupport.held``), never because the
parts placed before it do not stand: that hold is counted at their own steps. The planner's
objective, plan.json's ``holds`` and ``asgen check`` all count holds by ``PlanSupport.held``.

Examples
--------
>>> import numpy as np
>>> from asgen.relations.support import ContactSummary, SupportGeometry
>>> square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
>>> up = np.tile([0.0, 0, 1], (4, 1))
>>> geometry = SupportGeometry(
...     mass=[1.0, 1.0], centre=[[0.5, 0.5, 0.5], [0.5, 0.5, 1.5]],
...     bounds=[[[0, 0, 0], [1, 1, 1]], [[0, 0, 1], [1, 1, 2]]], mass_source=("solid",) * 2,
...     table_height=0.0, table_parts=[0],
...     table_contacts=(ContactSummary(square, -up, -up),),
...     pairs=[[0, 1]], contacts=(ContactSummary(square + [0, 0, 1], up, up),))
>>> checker = SupportChecker.of(geometry)
>>> with_holds(np.array([[4.0, 10], [1, 0]]), [[0, 1], [1, 0]], [True, False], checker)
array([[ 4., 10.,  0.],
       [ 1.,  0., -2.]])
>>> support = plan_support(checker, [1, 0])
>>> support.holds, support.steps[0].supported, support.would[0]
(1, False, (0,))
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.errors import PlanError
from asgen.planning.support import StepSupport, SupportChecker, SupportOptions
from asgen.relations.values import Relations


@dataclass(frozen=True, slots=True)
class PlanSupport:
    """Support under gravity of every step of one plan.

    Parameters
    ----------
    steps : tuple of StepSupport
        Per step: whether its part is supported, and by which placed parts and the table.
        A manual step is supported by the parts it hooks into.
    stable : (n,) bool
        The parts placed up to each step stand on the table without tipping over (false
        while none of them reaches the table: they hang in the air).
    would : tuple of tuple of int
        Per step whose part is not supported: the parts that would support it, had they
        been placed before it (``SupportChecker.would_support``); ``()`` where it is
        supported, or where nothing it touches can (it needs a fixture, or friction).
    manual : (n,) bool
        Manual steps (``asgen.planning.manual``): held by their hooks, their weight left out
        of ``stable``; empty (the default): no step is manual.
    """

    steps: tuple[StepSupport, ...]
    stable: npt.NDArray[np.bool_]
    would: tuple[tuple[int, ...], ...]
    manual: npt.NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, bool))

    def __post_init__(self) -> None:
        object.__setattr__(self, "stable", readonly(self.stable, bool))
        n = len(self.steps)
        manual = np.asarray(self.manual, bool)
        object.__setattr__(self, "manual", readonly(manual if len(manual) else np.zeros(n), bool))
        if self.stable.shape != (n,) or len(self.would) != n or self.manual.shape != (n,):
            raise PlanError(
                f"plan support: {n} steps, {self.stable.shape} stable flags, "
                f"{self.manual.shape} manual flags"
            )

    @property
    def supported(self) -> npt.NDArray[np.bool_]:
        """``(n,) bool``: each step's part is supported."""
        return np.array([s.supported for s in self.steps], bool)

    @property
    def held(self) -> npt.NDArray[np.bool_]:
        """``(n,) bool``: the step needs a hold (its part floats, or the whole tips).

        A manual step needs one only when its part floats (none of its hooks is placed).
        """
        return ~self.supported | (~self.stable & ~self.manual)

    @property
    def holds(self) -> int:
        """Steps that need a hold."""
        return int(self.held.sum())


def support_checker(relations: Relations) -> SupportChecker | None:
    """Return the support checker of a model, or None when its relations have no support data.

    Friction and margin are the model's (``SupportGeometry.friction``, ``.margin``); parts
    that are not rigid (rings, strings, manual parts) count as supported once placed onto a
    rigid part they touch, and support nothing.
    """
    geometry = relations.support
    if geometry is None:
        return None
    options = SupportOptions(friction=geometry.friction, margin=geometry.margin)
    return SupportChecker.of(geometry, relations.kinds, options)


def with_holds(
    points: npt.NDArray[np.float64],
    orders: npt.ArrayLike,
    feasible: npt.ArrayLike,
    checker: SupportChecker | None,
) -> npt.NDArray[np.float64]:
    """Return ``points (p, 2)`` with the column ``-holds`` added (unchanged without a checker).

    An infeasible row counts ``n`` holds.
    """
    if checker is None:
        return points
    o = np.atleast_2d(np.asarray(orders, np.int64))
    ok = np.broadcast_to(np.asarray(feasible, bool), o.shape[:1])
    holds = np.full(len(o), o.shape[1], np.int64)  # counted for the feasible rows only
    if ok.any():
        holds[ok] = checker.holds(o[ok]).holds
    return np.column_stack([points, 0.0 - holds])


def plan_support(checker: SupportChecker, order: Sequence[int] | npt.ArrayLike) -> PlanSupport:
    """Return the support of every step of ``order`` (carriers by a linear programme each)."""
    o = np.asarray(order, np.int64)
    flags = checker.holds(o[None])
    steps = []
    would: list[tuple[int, ...]] = []
    for s, k in enumerate(o.tolist()):
        step = checker.step(k, o[:s].tolist())
        steps.append(step)
        would.append(() if step.supported else checker.would_support(k, o[:s].tolist()))
    return PlanSupport(tuple(steps), flags.stable[0], tuple(would))


@dataclass(frozen=True, slots=True)
class HoldReason:
    """Why one step of a plan needs a hold.

    Parameters
    ----------
    step : int
        The step (0-based).
    part : int
        The part placed at it.
    why : {"floats", "tips", "air"}
        ``floats``: the part is not supported (whatever the whole does); ``tips``: it is, but
        the parts placed so far tip over on the table; ``air``: it is, but none of the parts
        placed so far reaches the table.
    would : tuple of int
        For a part that floats: the parts that would support it, had they been placed
        before it; ``()`` when nothing it touches can (it needs a fixture, or friction).
    """

    step: int
    part: int
    why: str
    would: tuple[int, ...] = ()


def hold_reasons(
    support: PlanSupport, order: npt.ArrayLike, table_parts: npt.ArrayLike
) -> tuple[HoldReason, ...]:
    """Return why each step of a plan that needs a hold does (``PlanSupport.held``).

    ``table_parts`` are the parts that rest on the table (``SupportGeometry.table_parts``).
    """
    o = np.asarray(order, np.int64).tolist()
    on_table = set(np.asarray(table_parts, np.int64).tolist())
    out = []
    for s in np.flatnonzero(support.held).tolist():
        if not support.steps[s].supported:
            out.append(HoldReason(s, o[s], "floats", support.would[s]))
        elif on_table & set(o[: s + 1]):
            out.append(HoldReason(s, o[s], "tips"))
        else:
            out.append(HoldReason(s, o[s], "air"))
    return tuple(out)
