"""The local search after the GA: no neighbour of a front plan would join the front.

A Pareto local search. Every plan on the front is scored against its whole neighbourhood
(``moves.score_moves``): every single-part move with each part keeping its direction
(the moves of the paper's Case Study 2), every single-part move with the moved part taking
its best free direction at its new place, and every change of one step's direction. The
neighbours that no front plan weakly dominates (in particular every neighbour that dominates
the plan) join the pool, and the front is taken again; this repeats until every plan on the
front has been scored. A neighbour turned away once stays dominated (the front only gets
better), and each neighbour taken enlarges the dominated area, whose fitness values are
integers within bounds, so it ends; afterwards no neighbour of a front plan dominates it (the
neighbourhood check of the paper finds no dominating move: a guarantee rather than an
observation), nor would any join the front.

References
----------
Kiyokawa et al., Case Study 2 (the neighbourhood of the best plan: reordering one part).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.errors import PlanError
from asgen.planning.fitness import evaluate, fewest_changes
from asgen.planning.holds import with_holds
from asgen.planning.moves import MoveScores, move_gathers, score_moves
from asgen.planning.neighbourhood import dominates
from asgen.planning.nsga import nondominated
from asgen.planning.support import SupportChecker
from asgen.relations.values import Relations

IntArray = npt.NDArray[np.int64]

COMPOUND_MOVES = 64
"""Most moves made one after another by ``_compound``: its batch of evaluations then costs
about as much as one pass over the ``(n, n, 6)`` arrays of ``score_moves``."""

MAX_ROUNDS = 100_000
"""A bound the search never reaches in practice (each round enlarges the dominated area)."""


@dataclass(frozen=True, slots=True)
class Improved:
    """The result of ``improve``.

    Parameters
    ----------
    orders, dirs : (k, n) int
        The front after the search: distinct, feasible, non-dominated chromosomes, none
        with a neighbour that would join the front.
    points : (k, m) float
        Their objectives (with ``-holds`` as a third column when holds are counted).
    found : (k,) bool
        True for the chromosomes the search found (not among the ones it was given).
    rounds : int
        Rounds of scoring.
    scored : int
        Plans whose neighbourhoods were scored.
    """

    orders: IntArray
    dirs: IntArray
    points: npt.NDArray[np.float64]
    found: npt.NDArray[np.bool_]
    rounds: int
    scored: int


def _key(order: IntArray, dirs: IntArray) -> bytes:
    return np.concatenate([order, dirs]).astype(np.int16).tobytes()


def improve(
    relations: Relations,
    orders: npt.ArrayLike,
    dirs: npt.ArrayLike,
    connected: bool = True,
    best_directions: bool = False,
    checker: SupportChecker | None = None,
) -> Improved:
    """Improve feasible chromosomes until no neighbour of one on their front would join it.

    Parameters
    ----------
    relations : Relations
        The model.
    orders, dirs : (k, n) int
        Feasible chromosomes (the GA's front); infeasible rows are ignored.
    connected : bool
        The connected rule.
    best_directions : bool
        Give every chromosome the search finds the fewest-change directions of its order
        (``fitness.fewest_changes``), as the GA does with this option.
    checker : SupportChecker or None
        With it, holds are the third objective (``asgen.planning.holds``).

    Returns
    -------
    Improved

    Raises
    ------
    PlanError
        If no row is feasible.

    Examples
    --------
    Base 0 with lid 1 slid in along -x and lid 2 from above, (4, 18): moving lid 1 to the
    end with its best direction, from above, gives one run of -z, (6, 18):

    >>> import numpy as np
    >>> free = np.ones((6, 3, 3), bool)
    >>> for lid in (1, 2):
    ...     free[5, lid, 0] = free[4, 0, lid] = False
    >>> rel = Relations.from_matrices(["base", "lid1", "lid2"], free,
    ...                               C=[[0, 5, 6], [5, 0, 0], [6, 0, 0]])
    >>> out = improve(rel, [[0, 1, 2]], [[5, 1, 5]])
    >>> out.points.tolist(), out.dirs.tolist(), out.found.tolist()
    ([[6.0, 18.0]], [[5, 5, 5]], [True])
    """
    o = np.array(orders, dtype=np.int64, ndmin=2)
    d = np.array(dirs, dtype=np.int64, ndmin=2)
    ev = evaluate(relations, o, d, connected)
    if not ev.feasible.any():
        raise PlanError("the local search needs at least one feasible chromosome")
    pool_orders = [row for row in o[ev.feasible]]
    pool_dirs = [row for row in d[ev.feasible]]
    pool_points = [row for row in with_holds(ev.points, o, ev.feasible, checker)[ev.feasible]]
    given = len(pool_orders)
    seen = {_key(a, b): k for k, (a, b) in enumerate(zip(pool_orders, pool_dirs, strict=True))}
    checked: set[int] = set()
    rounds = 0
    while True:
        front = [int(k) for k in np.flatnonzero(_front_mask(np.array(pool_points)))]
        todo = [k for k in front if k not in checked]
        if not todo:
            break
        rounds += 1
        if rounds > MAX_ROUNDS:  # pragma: no cover - see MAX_ROUNDS
            raise PlanError(f"the local search did not settle within {MAX_ROUNDS} rounds")
        for k in todo:
            checked.add(k)
            front_points = np.array([pool_points[f] for f in front])
            for order, direction in _joining_neighbours(
                relations,
                pool_orders[k],
                pool_dirs[k],
                front_points,
                connected,
                checker,
                pool_points[k],
            ):
                if best_directions:
                    direction = fewest_changes(relations, order[None], direction[None])[0]
                key = _key(order, direction)
                if key in seen:
                    continue
                seen[key] = len(pool_orders)
                pool_orders.append(order)
                pool_dirs.append(direction)
                own = evaluate(relations, order, direction, connected)
                point = with_holds(own.points, order[None], own.feasible, checker)[0]
                pool_points.append(point)
                front.append(len(pool_points) - 1)
    points = np.array(pool_points)
    keep = np.flatnonzero(_front_mask(points))
    return Improved(
        orders=np.array(pool_orders)[keep],
        dirs=np.array(pool_dirs)[keep],
        points=points[keep],
        found=keep >= given,
        rounds=rounds,
        scored=len(checked),
    )


def _front_mask(points: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
    """``(k,) bool``: rows no other row dominates."""
    mask = np.zeros(len(points), bool)
    mask[nondominated(points)] = True
    return mask


def _joining_neighbours(
    relations: Relations,
    order: IntArray,
    dirs: IntArray,
    front: npt.NDArray[np.float64],
    connected: bool,
    checker: SupportChecker | None,
    own: npt.NDArray[np.float64],
) -> list[tuple[IntArray, IntArray]]:
    """Return the neighbours of a feasible plan that would join the front, one per point.

    A neighbour joins when no point of ``front (f, k)`` is at least as good in every
    objective (so every neighbour that dominates the plan joins). Kinds: 0 a move keeping
    directions, 1 a move with the moved part's best direction, 2 a direction change
    (``a`` the step, ``b`` the direction). The moves that dominate the plan's own point
    ``own`` are also tried together (``_compound``); a combination that dominates the plan
    comes last.
    """
    scores = score_moves(relations, order, dirs, connected, checker)
    sources = (
        (scores.feasible, scores.points),
        (scores.redirected_feasible, scores.redirected),
        (scores.turn_feasible, scores.turn_points),
    )
    kinds, firsts, seconds, points = [], [], [], []
    for kind, (feasible, pts) in enumerate(sources):
        rows, cols = np.nonzero(feasible)
        candidate = pts[rows, cols]
        covered = np.any(np.all(front[None, :, :] >= candidate[:, None, :], axis=2), axis=1)
        rows, cols = rows[~covered], cols[~covered]
        kinds.append(np.full(len(rows), kind))
        firsts.append(rows)
        seconds.append(cols)
        points.append(pts[rows, cols])
    kind_of = np.concatenate(kinds)
    if not len(kind_of):
        return []
    first, second = np.concatenate(firsts), np.concatenate(seconds)
    pts = np.concatenate(points)
    best = nondominated(pts)  # the non-dominated among them
    _, unique = np.unique(pts[best], axis=0, return_index=True)  # one neighbour per point
    chosen = best[np.sort(unique)]
    out = [
        _apply(order, dirs, (int(kind_of[c]), int(first[c]), int(second[c])), scores)
        for c in chosen.tolist()
    ]
    better = dominates(pts, own)
    moves = np.stack([kind_of, first, second], axis=1)[better]
    combined = _compound(
        relations, order, dirs, scores, moves, pts[better], own, connected, checker
    )
    if combined is not None:
        out.append(combined)
    return out


def _apply(
    order: IntArray, dirs: IntArray, move: tuple[int, int, int], scores: MoveScores
) -> tuple[IntArray, IntArray]:
    """Return the plan with one scored move (kind, a, b) applied."""
    kind, a, b = move
    if kind == 2:
        turned = dirs.copy()
        turned[a] = b
        return order.copy(), turned
    gather = move_gathers([a], [b], len(order))[0]
    moved = dirs[gather].copy()
    if kind == 1:
        moved[b] = scores.best_direction[a, b]
    return order[gather], moved


def _compound(
    relations: Relations,
    order: IntArray,
    dirs: IntArray,
    scores: MoveScores,
    moves: IntArray,
    points: npt.NDArray[np.float64],
    own: npt.NDArray[np.float64],
    connected: bool,
    checker: SupportChecker | None,
) -> tuple[IntArray, IntArray] | None:
    """Return the plan with several of its dominating moves made one after another, or None.

    ``moves (m, 3)`` (kind, a, b), each dominating the plan, with their ``points``: the best
    move of each part (Fitness 1, then 2, then holds, then the shortest span; ties in move
    order), the best ``COMPOUND_MOVES`` parts first, are made in turn, each on the plan the
    previous ones left: the part goes just after (moving later) or before (earlier) the part
    it was scored against, with the direction it was scored with, and a direction change
    turns the same part. Every prefix of two or more moves is evaluated exactly (one batch);
    the best that dominates the plan (lexicographically, then the most moves) is returned.
    Far from a local optimum, a large plan has many improving moves of different parts; the
    search would otherwise score the whole neighbourhood again after each one.
    """
    span = np.where(moves[:, 0] == 2, 0, np.abs(moves[:, 1] - moves[:, 2]))
    ranked = moves[np.lexsort((moves[:, 2], moves[:, 1], moves[:, 0], span, *(-points.T[::-1])))]
    _, first = np.unique(order[ranked[:, 1]], return_index=True)  # the part's best move
    ranked = ranked[np.sort(first)][:COMPOUND_MOVES]
    if len(ranked) < 2:
        return None
    o, d = order.copy(), dirs.copy()
    made_o, made_d = [], []
    for kind, a, b in ranked.tolist():
        part = order[a]
        at = int(np.flatnonzero(o == part)[0])
        if kind == 2:
            d[at] = b
        else:
            direction = scores.best_direction[a, b] if kind == 1 else d[at]
            o, d = np.delete(o, at), np.delete(d, at)
            to = int(np.flatnonzero(o == order[b])[0]) + (1 if b > a else 0)
            o, d = np.insert(o, to, part), np.insert(d, to, direction)
        made_o.append(o)
        made_d.append(d)
    orders, directions = np.array(made_o[1:]), np.array(made_d[1:])
    ev = evaluate(relations, orders, directions, connected)
    got = with_holds(ev.points, orders, ev.feasible, checker)
    good = np.flatnonzero(ev.feasible & dominates(got, own))
    if not len(good):
        return None
    best = good[np.lexsort((good, *got[good].T[::-1]))[-1]]
    return orders[best], directions[best]
