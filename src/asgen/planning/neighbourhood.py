"""The neighbourhood check of a plan (the paper's Case Study 2): every single-part move.

A move takes the part at position ``i`` out of the sequence and puts it back so that it ends
at position ``j != i``, keeping its direction. Moving ``i`` to ``i + 1`` and ``i + 1`` to
``i`` give the same sequence (a swap of neighbours), so the distinct moves are the pairs with
``j != i - 1``: ``(n - 1)**2`` of them (1024 for the paper's 33 parts). The check counts the
feasible ones and lists those that dominate the plan (at least as good in both fitness values,
better in one): none means the plan is locally Pareto-optimal.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.errors import PlanError
from asgen.planning.fitness import evaluate
from asgen.relations.values import Relations

_CELLS = 4_000_000


@dataclass(frozen=True, slots=True)
class Neighbourhood:
    """Every single-part move of a plan, evaluated.

    Parameters
    ----------
    orders : (m, n) int
        The moved sequences, ``m = (n - 1)**2``.
    dirs : (m, n) int
        Their directions (each part keeps its own).
    moves : (m, 2) int
        (from position, to position) of the moved part, 0-based.
    points : (m, 2) float
        (Fitness 1, Fitness 2) of each moved sequence.
    feasible : (m,) bool
        Whether each moved sequence is feasible.
    best : (2,) float
        The checked plan's own (Fitness 1, Fitness 2).
    dominating : (j,) int
        Indices of the moves that dominate the plan.
    """

    orders: npt.NDArray[np.int64]
    dirs: npt.NDArray[np.int64]
    moves: npt.NDArray[np.int64]
    points: npt.NDArray[np.float64]
    feasible: npt.NDArray[np.bool_]
    best: npt.NDArray[np.float64]
    dominating: npt.NDArray[np.int64]

    def __post_init__(self) -> None:
        setter = object.__setattr__
        for name, dtype in (
            ("orders", np.int64),
            ("dirs", np.int64),
            ("moves", np.int64),
            ("points", float),
            ("feasible", bool),
            ("best", float),
            ("dominating", np.int64),
        ):
            setter(self, name, readonly(getattr(self, name), dtype))

    @property
    def n_moves(self) -> int:
        """Number of distinct single-part moves, ``(n - 1)**2``."""
        return len(self.moves)

    @property
    def n_feasible(self) -> int:
        """Number of feasible moved sequences."""
        return int(self.feasible.sum())

    @property
    def dominated(self) -> bool:
        """Whether some move dominates the plan."""
        return len(self.dominating) > 0

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-safe summary: counts, the plan's point and the dominating moves."""
        return {
            "moves": self.n_moves,
            "feasible": self.n_feasible,
            "feasible_share": self.n_feasible / self.n_moves if self.n_moves else 0.0,
            "best": {"insertion": float(self.best[0]), "constraint": float(self.best[1])},
            "dominated": self.dominated,
            "dominating": [
                {
                    "from": int(self.moves[i, 0]),
                    "to": int(self.moves[i, 1]),
                    "insertion": float(self.points[i, 0]),
                    "constraint": float(self.points[i, 1]),
                }
                for i in self.dominating
            ],
        }


def single_part_moves(n: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Return the distinct moves ``(m, 2) int`` and their gathers ``(m, n) int``.

    Row ``r`` of the gathers lists, for each new position, the old position it takes its
    part from: ``new_order = order[gather[r]]``.

    Examples
    --------
    >>> moves, gather = single_part_moves(3)
    >>> moves.tolist()
    [[0, 1], [0, 2], [1, 2], [2, 0]]
    >>> gather.tolist()
    [[1, 0, 2], [1, 2, 0], [0, 2, 1], [2, 0, 1]]
    """
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    keep = j != i - 1
    i, j = i[keep], j[keep]
    t = np.arange(n)[None, :]
    i_, j_ = i[:, None], j[:, None]
    later = np.where((t >= i_) & (t < j_), t + 1, t)  # j > i: the parts between shift left
    earlier = np.where((t > j_) & (t <= i_), t - 1, t)  # j < i: they shift right
    gather = np.where(t == j_, i_, np.where(j_ > i_, later, earlier))
    return np.stack([i, j], axis=1).astype(np.int64), gather.astype(np.int64)


def check_neighbourhood(
    relations: Relations,
    order: npt.ArrayLike,
    dirs: npt.ArrayLike,
    connected: bool = True,
) -> Neighbourhood:
    """Evaluate every single-part move of a plan and find those that dominate it.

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

    Returns
    -------
    Neighbourhood
        All ``(n - 1)**2`` moves, evaluated in one call of ``fitness.evaluate``.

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
    moves, gather = single_part_moves(n)
    orders, moved_dirs = o[gather], d[gather]
    # evaluate gathers (p, n, n) arrays: batch the moves to keep that near 32 MB of int64
    batch = max(1, _CELLS // max(1, n * n))
    points, feasible = np.zeros((0, 2)), np.zeros(0, bool)
    for start in range(0, len(moves), batch):
        ev = evaluate(
            relations,
            orders[start : start + batch],
            moved_dirs[start : start + batch],
            connected=connected,
        )
        points = np.concatenate([points, ev.points])
        feasible = np.concatenate([feasible, ev.feasible])
    best = own.points[0]
    dominating = np.flatnonzero((points >= best).all(axis=1) & (points > best).any(axis=1))
    return Neighbourhood(
        orders.reshape(-1, n), moved_dirs.reshape(-1, n), moves, points, feasible, best, dominating
    )
