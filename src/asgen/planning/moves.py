"""Every single-part move and direction change of a feasible plan, scored from the plan's terms.

A move takes the part at position ``i`` out of the sequence and puts it back so that it ends
at position ``j != i``, keeping its direction. Moving ``i`` to ``i + 1`` and ``i + 1`` to
``i`` give the same sequence (a swap of neighbours), so the distinct moves are the pairs with
``j != i - 1``: ``(n - 1)**2`` of them (``single_part_moves``).

``score_moves`` scores all ``n**2`` moves of a feasible plan without building them: moving
one part changes the placed set of the parts it passes by one part, so every quantity of the
evaluation (blocking, contact, precedence, alpha - beta, direction changes, CSTD and its
maximum) follows from the plan's own terms by running sums and maxima along the rows of
``(n, n)`` matrices in position space: ``O(n**2)`` for all moves (a few dozen passes over
``(n, n)`` and ``(n, n, 6)`` arrays) instead of ``O(n**4)`` for evaluating them one by one
(the tests check it against ``fitness.evaluate``). Holds (with a support checker) are
counted for the moves that can be feasible from the plan's own prefix sets
(``asgen.planning.move_holds``), also in ``O(n**2)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from asgen.directions import DOWN
from asgen.errors import PlanError
from asgen.planning.fitness import evaluate
from asgen.planning.move_holds import move_holds
from asgen.planning.support import SupportChecker
from asgen.relations.values import Relations


@dataclass(frozen=True, slots=True)
class MoveScores:
    """Every single-part move of a feasible plan, scored; and every direction change.

    Entry ``[i, j]`` is the move of the part at position ``i`` to position ``j`` (the
    diagonal is the plan itself, marked infeasible).

    Parameters
    ----------
    feasible : (n, n) bool
        The moved sequence, each part keeping its direction, is feasible.
    points : (n, n, m) float
        Its (Fitness 1, Fitness 2), and ``-holds`` with a support checker;
        ``(n/2, 0, -n)`` where infeasible, as ``evaluate`` scores.
    best_direction : (n, n) int
        The direction the moved part takes in the redirected move: free at its new step,
        with the fewest direction changes against its new neighbours (its own direction,
        then -z, then the lowest index on ties); -1 where none is free.
    redirected : (n, n, m) float
        The objectives of the redirected move (only Fitness 1 can differ: holds depend on
        the order alone); the penalty where it is infeasible.
    redirected_feasible : (n, n) bool
        The redirected move is feasible.
    turn_feasible : (n, 6) bool
        Changing step k's direction to d keeps the plan feasible (false for its own d).
    turn_points : (n, 6, m) float
        The objectives of each direction change.
    """

    feasible: npt.NDArray[np.bool_]
    points: npt.NDArray[np.float64]
    best_direction: npt.NDArray[np.int64]
    redirected: npt.NDArray[np.float64]
    redirected_feasible: npt.NDArray[np.bool_]
    turn_feasible: npt.NDArray[np.bool_]
    turn_points: npt.NDArray[np.float64]


def _running(values: npt.NDArray[Any], ufunc: np.ufunc, upper: bool) -> npt.NDArray[Any]:
    """Accumulate ``values[i, t]`` along t away from the diagonal.

    ``upper``: result ``[i, j]`` for ``j > i`` accumulates ``t`` in ``(i, j]``; else, for
    ``j < i``, ``t`` in ``[j, i)`` (accumulated from ``i - 1`` down). Entries on the other
    side of the diagonal are unspecified.
    """
    n = len(values)
    if upper:
        tri = np.triu(np.ones((n, n), bool), 1)
        identity = ufunc.identity if ufunc.identity is not None else 0
        masked = np.where(tri, values, identity)
        return ufunc.accumulate(masked, axis=1)
    tri = np.tril(np.ones((n, n), bool), -1)
    identity = ufunc.identity if ufunc.identity is not None else 0
    masked = np.where(tri, values, identity)[:, ::-1]
    return ufunc.accumulate(masked, axis=1)[:, ::-1]


def score_moves(
    relations: Relations,
    order: npt.ArrayLike,
    dirs: npt.ArrayLike,
    connected: bool = True,
    checker: SupportChecker | None = None,
) -> MoveScores:
    """Score every single-part move and direction change of a feasible plan.

    Parameters
    ----------
    relations : Relations
        The model.
    order, dirs : (n,) int
        A feasible plan (a infeasible one raises: its neighbours would not be scored
        correctly).
    connected : bool
        The connected rule.
    checker : SupportChecker or None
        With it, holds are the third objective (``asgen.planning.holds``).

    Returns
    -------
    MoveScores

    Raises
    ------
    PlanError
        If the plan is not one feasible sequence of the model's parts.

    Examples
    --------
    Base 0 with lid 1 slid in along -x and lid 2 from above: moving lid 1 to the end turns
    two direction changes into one, (4, 18) to (5, 18):

    >>> import numpy as np
    >>> free = np.ones((6, 3, 3), bool)
    >>> for lid in (1, 2):
    ...     free[5, lid, 0] = free[4, 0, lid] = False
    >>> rel = Relations.from_matrices(["base", "lid1", "lid2"], free,
    ...                               C=[[0, 5, 6], [5, 0, 0], [6, 0, 0]])
    >>> scores = score_moves(rel, [0, 1, 2], [5, 1, 5])
    >>> scores.points[1, 2].tolist(), bool(scores.feasible[1, 0])
    ([5.0, 18.0], False)
    >>> scores.redirected[1, 2].tolist(), int(scores.best_direction[1, 2])  # lid 1 from above
    ([6.0, 18.0], 5)
    """
    n = relations.n
    o = np.asarray(order, dtype=np.int64)
    d = np.asarray(dirs, dtype=np.int64)
    if o.shape != (n,) or d.shape != (n,):
        raise PlanError(f"order and dirs must both have shape ({n},), got {o.shape} and {d.shape}")
    own = evaluate(relations, o, d, connected=connected)
    if not own.feasible[0]:
        raise PlanError("score_moves needs a feasible plan")
    base_f1 = float(own.insertion[0])
    r = int(own.direction_changes[0])
    # position-space matrices: [a, b] relates the parts at positions a and b
    blocked = ~relations.free[np.arange(6) ^ 1][:, o[:, None], o[None, :]]  # (6, a, b)
    own_dir = blocked[d, np.arange(n)]  # (a, b): part a, along its own direction, hits b
    contact = relations.contact[np.ix_(o, o)]
    cost = relations.C[np.ix_(o, o)].astype(np.int64)
    ins = relations.insertion[np.ix_(o, o)].astype(np.int64)
    swing = 2 * (ins - ins.T)  # alpha - beta change when b moves from after a to before it
    must = relations.precedence[np.ix_(o, o)]  # a must come before b
    cstd = own.cstd[0]
    earlier = np.tri(n, n, -1, dtype=bool)
    touches = (contact & earlier).sum(axis=1)  # earlier parts each step touches
    i_idx = np.arange(n)[:, None]
    j_idx = np.arange(n)[None, :]
    up = j_idx > i_idx
    # --- feasibility, each part keeping its direction
    # j > i: the moved part passes every part up to j; the parts passed lose it (monotone)
    hits_up = np.cumsum(own_dir, axis=1) > 0  # [i, j]: part i hits one at positions <= j
    late_must = _running(must, np.logical_or, upper=True)  # i must precede a part it passes
    alone = (touches[None, :] - contact.T) == 0  # [i, t]: t's only earlier contact is i
    alone[0, 1] = False  # moving the first part: the second becomes first, exempt
    loses_touch = _running(alone, np.logical_or, upper=True)
    reaches = np.cumsum(contact, axis=1) > 0  # [i, j]: i touches a part at positions <= j
    ok_up = ~hits_up & ~late_must
    if connected:
        ok_up &= reaches & ~loses_touch
    # j < i: the parts passed get the moved part before them
    hit_by = _running(own_dir.T, np.logical_or, upper=False)  # [i, j]: i blocks a t in [j, i)
    early_must = _running(must.T, np.logical_or, upper=False)  # a t in [j, i) must precede i
    ok_down = ~hit_by & ~early_must
    if connected:
        before = np.zeros((n, n), bool)  # [i, j]: i touches a part at positions < j
        before[:, 1:] = reaches[:, :-1]
        # to the front: the moved part is exempt, the old first part must then touch it
        ok_down &= np.where(j_idx == 0, contact[:, :1], before)
    feasible = np.where(up, ok_up, ok_down) & (i_idx != j_idx)
    # --- Fitness 1: alpha - beta and r
    swing_up = _running(swing, np.add, upper=True)
    swing_down = -_running(swing, np.add, upper=False)
    delta_ab = np.where(up, swing_up, swing_down)
    r_taken = _removal_changes(d, r)  # (n,): r once part i is taken out
    left, right = _new_neighbours(d)  # (n, n): directions around position j after the move
    pair = np.stack([left, right])
    own_turns = _insertion_changes(d[:, None], pair)
    f1 = 2 * n + (base_f1 - 2 * n + r) + delta_ab - (r_taken[:, None] + own_turns)
    # --- Fitness 2: the largest CSTD after the move
    prefix_max = np.maximum.accumulate(cstd)
    suffix_max = np.maximum.accumulate(cstd[::-1])[::-1]
    shifted_up = _running(cstd[None, :] - cost.T, np.maximum, upper=True)
    shifted_down = _running(cstd[None, :] + cost.T, np.maximum, upper=False)
    moved_up = np.cumsum(cost, axis=1)  # the moved part's CSTD at j > i
    moved_down = np.zeros((n, n), np.int64)
    moved_down[:, 1:] = np.cumsum(cost, axis=1)[:, :-1]
    outside_lo = np.where(i_idx > 0, prefix_max[np.maximum(i_idx - 1, 0)], 0)
    outside_hi = np.where(j_idx < n - 1, suffix_max[np.minimum(j_idx + 1, n - 1)], 0)
    h_up = np.max(np.broadcast_arrays(outside_lo, outside_hi, shifted_up, moved_up), axis=0)
    lo_down = np.where(j_idx > 0, prefix_max[np.maximum(j_idx - 1, 0)], 0)
    hi_down = np.where(i_idx < n - 1, suffix_max[np.minimum(i_idx + 1, n - 1)], 0)
    h_down = np.max(np.broadcast_arrays(lo_down, hi_down, shifted_down, moved_down), axis=0)
    f2 = 12 * (n - 1) - np.where(up, h_up, h_down)
    penalty = np.array([n / 2, 0.0])
    points = np.where(feasible[:, :, None], np.stack([f1, f2], axis=2).astype(float), penalty)
    # --- the moved part with its best free direction at its new place
    hits_dir_up = np.cumsum(blocked.transpose(1, 2, 0), axis=1) > 0  # [i, j, e]
    hits_dir_down = np.zeros((n, n, 6), bool)
    hits_dir_down[:, 1:] = hits_dir_up[:, :-1]
    free_at = ~np.where(up[:, :, None], hits_dir_up, hits_dir_down)  # [i, j, e]
    turns = _insertion_changes(np.arange(6)[None, None, :], pair[..., None])  # [i, j, e]
    preference = turns * 4 + (np.arange(6) != d[:, None, None]) * 2 + (np.arange(6) != DOWN)
    preference = np.where(free_at, preference, 1 << 20)
    best_dir = preference.argmin(axis=2)
    any_free = free_at.any(axis=2)
    others_ok = np.where(up, ~late_must, ~hit_by & ~early_must)
    if connected:
        others_ok &= np.where(up, reaches & ~loses_touch, ok_down)
    re_feasible = any_free & others_ok & (i_idx != j_idx)
    re_turns = np.take_along_axis(turns, best_dir[:, :, None], axis=2)[:, :, 0]
    re_f1 = 2 * n + (base_f1 - 2 * n + r) + delta_ab - (r_taken[:, None] + re_turns)
    redirected = np.where(
        re_feasible[:, :, None], np.stack([re_f1, f2], axis=2).astype(float), penalty
    )
    # --- direction changes of one step
    step_mask = _step_masks(blocked)  # (n, 6): free directions of each step
    prev_d = np.concatenate([[-1], d[:-1]])
    next_d = np.concatenate([d[1:], [-1]])
    e = np.arange(6)[None, :]
    turn_r = (
        r
        - ((prev_d >= 0) & (prev_d != d)).astype(int)[:, None]
        - ((next_d >= 0) & (next_d != d)).astype(int)[:, None]
        + ((prev_d[:, None] >= 0) & (prev_d[:, None] != e))
        + ((next_d[:, None] >= 0) & (next_d[:, None] != e))
    )
    turn_feasible = step_mask & (e != d[:, None])
    turn_f1 = base_f1 + r - turn_r
    turn_points = np.where(
        turn_feasible[:, :, None],
        np.stack([turn_f1, np.full((n, 6), float(own.constraint[0]))], axis=2),
        penalty,
    )
    turn_points = turn_points.astype(float)
    if checker is not None:  # holds follow the order: a move's, for both of its kinds
        # only the moves that can be feasible are counted (the rest score n holds below)
        wanted = np.flatnonzero((feasible | re_feasible).reshape(-1))
        counted = np.full(n * n, n, np.int64)
        if len(wanted):  # from the plan's own prefix sets, n**2 work (move_holds)
            i_all, j_all = np.divmod(wanted, n)
            counted[wanted] = move_holds(checker, o, i_all, j_all)
        moved = counted.reshape(n, n)
        own_holds = float(checker.holds(o[None]).holds[0])  # the plan itself
        points = np.concatenate([points, -np.where(feasible, moved, n)[..., None]], axis=2)
        redirected = np.concatenate(
            [redirected, -np.where(re_feasible, moved, n)[..., None]], axis=2
        )
        turn_points = np.concatenate(
            [turn_points, -np.where(turn_feasible, own_holds, n)[..., None]], axis=2
        )
    return MoveScores(
        feasible=feasible,
        points=points,
        best_direction=np.where(any_free, best_dir, -1),
        redirected=redirected,
        redirected_feasible=re_feasible,
        turn_feasible=turn_feasible,
        turn_points=turn_points,
    )


def _step_masks(blocked: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
    """``(n, 6) bool``: the directions each step is free in, from ``blocked (6, a, b)``."""
    n = blocked.shape[1]
    earlier = np.tri(n, n, -1, dtype=bool)
    return ~(blocked & earlier[None]).any(axis=2).T


def _removal_changes(d: npt.NDArray[np.int64], r: int) -> npt.NDArray[np.int64]:
    """``(n,)``: direction changes of the plan once the part at position i is taken out."""
    prev_d = np.concatenate([[-1], d[:-1]])
    next_d = np.concatenate([d[1:], [-1]])
    return (
        r
        - ((prev_d >= 0) & (prev_d != d))
        - ((next_d >= 0) & (next_d != d))
        + ((prev_d >= 0) & (next_d >= 0) & (prev_d != next_d))
    ).astype(np.int64)


def _new_neighbours(d: npt.NDArray[np.int64]) -> tuple[npt.NDArray[np.int64], ...]:
    """Directions just before and after position j once the part at i moved there (-1: none).

    Moving later (j > i), the part lands between old positions j and j + 1; moving earlier
    (j < i), between old positions j - 1 and j.
    """
    n = len(d)
    i_idx = np.arange(n)[:, None]
    j_idx = np.arange(n)[None, :]
    padded = np.concatenate([[-1], d, [-1]])  # padded[k + 1] = d[k]
    up = j_idx > i_idx
    left = np.where(up, padded[j_idx + 1], padded[j_idx])
    right = np.where(up, padded[np.minimum(j_idx + 2, n + 1)], padded[j_idx + 1])
    return np.broadcast_to(left, (n, n)), np.broadcast_to(right, (n, n))


def _insertion_changes(
    direction: npt.NDArray[np.int64], pair: npt.NDArray[np.int64]
) -> npt.NDArray[np.int64]:
    """Direction changes added by putting ``direction`` between ``pair[0]`` and ``pair[1]``."""
    left, right = pair[0], pair[1]
    return (
        ((left >= 0) & (left != direction)).astype(np.int64)
        + ((right >= 0) & (direction != right))
        - ((left >= 0) & (right >= 0) & (left != right))
    )


def single_part_moves(n: int) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Return the distinct moves ``(m, 2) int`` and their gathers ``(m, n) int``.

    Row ``r`` of the gathers lists, for each new position, the old position it takes its
    part from: ``new_order = order[gather[r]]`` (``m * n`` genes: for small ``n``; see
    ``distinct_moves``).

    Examples
    --------
    >>> moves, gather = single_part_moves(3)
    >>> moves.tolist()
    [[0, 1], [0, 2], [1, 2], [2, 0]]
    >>> gather.tolist()
    [[1, 0, 2], [1, 2, 0], [0, 2, 1], [2, 0, 1]]
    """
    moves = distinct_moves(n)
    return moves, move_gathers(moves[:, 0], moves[:, 1], n)


def distinct_moves(n: int) -> npt.NDArray[np.int64]:
    """``(m, 2) int``: (from, to) of the ``(n - 1)**2`` distinct single-part moves.

    Examples
    --------
    >>> distinct_moves(3).tolist()
    [[0, 1], [0, 2], [1, 2], [2, 0]]
    """
    i, j = np.nonzero(~np.eye(n, dtype=bool))
    keep = j != i - 1
    return np.stack([i[keep], j[keep]], axis=1).astype(np.int64)


def move_gathers(i: npt.ArrayLike, j: npt.ArrayLike, n: int) -> npt.NDArray[np.int64]:
    """``(m, n) int``: for moves of position ``i`` to ``j``, the old position of each new one."""
    t = np.arange(n)[None, :]
    i_ = np.asarray(i, np.int64)[:, None]
    j_ = np.asarray(j, np.int64)[:, None]
    later = np.where((t >= i_) & (t < j_), t + 1, t)  # j > i: the parts between shift left
    earlier = np.where((t > j_) & (t <= i_), t - 1, t)  # j < i: they shift right
    return np.where(t == j_, i_, np.where(j_ > i_, later, earlier)).astype(np.int64)
