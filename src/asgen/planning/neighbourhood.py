"""The neighbourhood check of a plan: every single-part move, its objectives, the dominating ones.

The check of the paper's Case Study 2 (``check_neighbourhood``) counts the feasible moves of
a plan (``moves.single_part_moves``: ``(n - 1)**2`` of them, 1024 for the paper's 33 parts)
and lists those that dominate it. A feasible plan's moves are scored from its own terms by
``moves.score_moves`` (``O(n**2)``); an infeasible plan's are evaluated one by one, in
batches. The moved sequences are not kept (``(n - 1)**2 * n`` genes, 8 GB at 1,000 parts):
``Neighbourhood.orders`` builds them when asked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.errors import PlanError
from asgen.planning.fitness import evaluate
from asgen.planning.holds import with_holds
from asgen.planning.moves import (
    MoveScores,
    distinct_moves,
    move_gathers,
    score_moves,
    single_part_moves,
)
from asgen.planning.support import SupportChecker
from asgen.relations.values import Relations

__all__ = [
    "MoveScores",
    "Neighbourhood",
    "check_neighbourhood",
    "dominates",
    "move_gathers",
    "score_moves",
    "single_part_moves",
]


@dataclass(frozen=True, slots=True)
class Neighbourhood:
    """Every single-part move of a plan, evaluated.

    Parameters
    ----------
    order, plan_dirs : (n,) int
        The checked plan.
    moves : (m, 2) int
        (from position, to position) of the moved part, 0-based.
    points : (m, k) float
        (Fitness 1, Fitness 2) of each moved sequence, and ``-holds`` where holds are an
        objective.
    feasible : (m,) bool
        Whether each moved sequence is feasible.
    best : (k,) float
        The checked plan's own objectives.
    dominating : (j,) int
        Indices of the feasible moves that dominate the plan.
    """

    order: npt.NDArray[np.int64]
    plan_dirs: npt.NDArray[np.int64]
    moves: npt.NDArray[np.int64]
    points: npt.NDArray[np.float64]
    feasible: npt.NDArray[np.bool_]
    best: npt.NDArray[np.float64]
    dominating: npt.NDArray[np.int64]

    def __post_init__(self) -> None:
        setter = object.__setattr__
        for name, dtype in (
            ("order", np.int64),
            ("plan_dirs", np.int64),
            ("moves", np.int64),
            ("points", float),
            ("feasible", bool),
            ("best", float),
            ("dominating", np.int64),
        ):
            setter(self, name, readonly(getattr(self, name), dtype))

    @property
    def orders(self) -> npt.NDArray[np.int64]:
        """``(m, n) int``: the moved sequences, ``m = (n - 1)**2``, built on each call."""
        return self.order[self.gathers()]

    @property
    def dirs(self) -> npt.NDArray[np.int64]:
        """``(m, n) int``: their directions (each part keeps its own), built on each call."""
        return self.plan_dirs[self.gathers()]

    def gathers(self, rows: npt.ArrayLike | None = None) -> npt.NDArray[np.int64]:
        """``(r, n) int``: the old position of each new one, for ``moves[rows]`` (all: None)."""
        moves = self.moves if rows is None else self.moves[np.asarray(rows, np.int64)]
        return move_gathers(moves[:, 0], moves[:, 1], len(self.order))

    @property
    def n_moves(self) -> int:
        """Number of distinct single-part moves, ``(n - 1)**2``."""
        return len(self.moves)

    @property
    def n_feasible(self) -> int:
        """Number of feasible moved sequences."""
        return int(self.feasible.sum())

    @property
    def n_dominating(self) -> int:
        """Number of feasible moves that dominate the plan."""
        return len(self.dominating)

    @property
    def dominated(self) -> bool:
        """Whether some move dominates the plan."""
        return len(self.dominating) > 0

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe summary: counts, the plan's point and the dominating moves."""

        def named(point: npt.NDArray[np.float64]) -> dict[str, float]:
            out = {"insertion": float(point[0]), "constraint": float(point[1])}
            if len(point) > 2:
                out["holds"] = abs(float(point[2]))
            return out

        return {
            "moves": self.n_moves,
            "feasible": self.n_feasible,
            "feasible_share": self.n_feasible / self.n_moves if self.n_moves else 0.0,
            "best": named(self.best),
            "dominated": self.dominated,
            "dominating_moves": self.n_dominating,
            "dominating": [
                {
                    "from": int(self.moves[i, 0]),
                    "to": int(self.moves[i, 1]),
                    **named(self.points[i]),
                }
                for i in self.dominating
            ],
        }


def dominates(points: npt.ArrayLike, point: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """Return ``(...) bool``: which rows of ``points (..., k)`` dominate ``point``.

    A row dominates when it is at least as good in every objective and better in one (all
    objectives maximised).
    """
    pts = np.asarray(points, dtype=float)
    ref = np.asarray(point, dtype=float)
    return np.asarray((pts >= ref).all(axis=-1) & (pts > ref).any(axis=-1), dtype=bool)


def check_neighbourhood(
    relations: Relations,
    order: npt.ArrayLike,
    dirs: npt.ArrayLike,
    connected: bool = True,
    checker: SupportChecker | None = None,
) -> Neighbourhood:
    """Evaluate every single-part move of a plan and find the feasible ones that dominate it.

    Parameters
    ----------
    relations : Relations
        The model.
    order : (n,) int
        The plan's permutation of the parts.
    dirs : (n,) int
        Its directions.
    connected : bool
        The feasibility rule (as for the plan).
    checker : SupportChecker or None
        With it, holds are the third objective (``asgen.planning.holds``).

    Returns
    -------
    Neighbourhood
        All ``(n - 1)**2`` moves; scored by ``score_moves`` for a feasible plan, by
        ``fitness.evaluate`` (in batches) for an infeasible one.

    Raises
    ------
    PlanError
        If ``order``/``dirs`` are not one sequence of the model's parts.

    Examples
    --------
    A lid coming down (-z) onto a base: the only move (a swap) puts the lid first, and the
    base, still moving -z, would then have to pass through it:

    >>> import numpy as np
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[5, 1, 0] = free[4, 0, 1] = False
    >>> rel = Relations.from_matrices(["base", "lid"], free, C=[[0, 5], [5, 0]])
    >>> hood = check_neighbourhood(rel, [0, 1], [5, 5])
    >>> hood.orders.tolist(), hood.points.tolist(), hood.n_feasible, hood.dominated
    ([[1, 0]], [[1.0, 0.0]], 0, False)

    References
    ----------
    Kiyokawa et al., Case Study 2 (reordering one part: (eta - 1)**2 sequences).
    """
    n = relations.n
    o = np.asarray(order, dtype=np.int64)
    d = np.asarray(dirs, dtype=np.int64)
    if o.shape != (n,) or d.shape != (n,):
        raise PlanError(f"order and dirs must both have shape ({n},), got {o.shape} and {d.shape}")
    own = evaluate(relations, o, d, connected=connected)
    moves = distinct_moves(n)
    if own.feasible[0]:
        scores = score_moves(relations, o, d, connected, checker)
        points = scores.points[moves[:, 0], moves[:, 1]]
        feasible = scores.feasible[moves[:, 0], moves[:, 1]]
    else:
        points, feasible = _evaluate_in_batches(relations, o, d, moves, connected, checker)
    best = with_holds(own.points, o[None], own.feasible, checker)[0]
    dominating = np.flatnonzero(feasible & dominates(points, best))
    return Neighbourhood(o, d, moves, points, feasible, best, dominating)


_CELLS = 4_000_000


def _evaluate_in_batches(
    relations: Relations,
    order: npt.NDArray[np.int64],
    dirs: npt.NDArray[np.int64],
    moves: npt.NDArray[np.int64],
    connected: bool,
    checker: SupportChecker | None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
    """``fitness.evaluate`` (and holds) of the moved sequences, built batch by batch."""
    n = relations.n
    batch = max(1, _CELLS // max(1, n * n))
    points, feasible = [np.zeros((0, 2 + (checker is not None)))], [np.zeros(0, bool)]
    for start in range(0, len(moves), batch):
        part = moves[start : start + batch]
        gather = move_gathers(part[:, 0], part[:, 1], n)
        ev = evaluate(relations, order[gather], dirs[gather], connected)
        points.append(with_holds(ev.points, order[gather], ev.feasible, checker))
        feasible.append(ev.feasible)
    return np.concatenate(points), np.concatenate(feasible)
