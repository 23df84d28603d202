"""Feasibility and the two fitness values of whole populations of sequences, as array gathers.

A population is ``orders (p, n)`` (each row a permutation of the parts) and ``dirs (p, n)``
(the direction index each step's part moves in). Every quantity of docs/design.md
("Feasibility", "The objectives") is computed for all ``p`` rows at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.directions import DOWN
from asgen.errors import PlanError
from asgen.planning.sparse import Contacts, contact_terms
from asgen.relations.values import Relations


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The evaluation of ``p`` sequences of ``n`` parts.

    Parameters
    ----------
    feasible : (p,) bool
        Every step is free and ordered (and, under the connected rule, touches an earlier
        part).
    step_free : (p, n) bool
        Step k passes Smith's test: ``free[opposite(dirs[k]), order[k], order[j]]`` for
        every ``j < k``.
    step_connected : (p, n) bool
        Step k touches a part placed before it (true at k = 0).
    step_ordered : (p, n) bool
        Every part that must come before step k's part (``precedence[a, order[k]]``) is
        placed at an earlier step.
    alpha : (p,) int
        Insertion pairs (i into j) with j placed before i.
    beta : (p,) int
        Insertion pairs with i placed before j.
    direction_changes : (p,) int
        ``r``: steps k >= 1 (0-based) with ``dirs[k] != dirs[k - 1]``.
    cstd : (p, n) int
        ``sum_{j<k} C[order[j], order[k]]`` per step.
    max_cstd : (p,) int
        ``H``: the maximum CSTD (0 when n = 1).
    insertion : (p,) float
        Fitness 1: ``2n + alpha - beta - r`` if feasible else ``n/2``.
    constraint : (p,) float
        Fitness 2: ``12(n - 1) - H`` if feasible else 0.
    """

    feasible: npt.NDArray[np.bool_]
    step_free: npt.NDArray[np.bool_]
    step_connected: npt.NDArray[np.bool_]
    step_ordered: npt.NDArray[np.bool_]
    alpha: npt.NDArray[np.int64]
    beta: npt.NDArray[np.int64]
    direction_changes: npt.NDArray[np.int64]
    cstd: npt.NDArray[np.int64]
    max_cstd: npt.NDArray[np.int64]
    insertion: npt.NDArray[np.float64]
    constraint: npt.NDArray[np.float64]

    @property
    def points(self) -> npt.NDArray[np.float64]:
        """``(p, 2) float``: (Fitness 1, Fitness 2) per row, both maximised."""
        return np.stack([self.insertion, self.constraint], axis=1)


def check_population(
    orders: npt.ArrayLike, dirs: npt.ArrayLike, n: int
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Return ``orders, dirs`` as ``(p, n) int`` arrays, or raise ``PlanError``.

    A single sequence ``(n,)`` becomes a population of one.
    """
    o = np.atleast_2d(np.asarray(orders, dtype=np.int64))
    d = np.atleast_2d(np.asarray(dirs, dtype=np.int64))
    if o.ndim != 2 or o.shape[1] != n:
        raise PlanError(f"orders must have shape (p, {n}), got {o.shape}")
    if d.shape != o.shape:
        raise PlanError(f"dirs must have the shape of orders {o.shape}, got {d.shape}")
    if not np.array_equal(np.sort(o, axis=1), np.broadcast_to(np.arange(n), o.shape)):
        row = int(np.nonzero((np.sort(o, axis=1) != np.arange(n)).any(axis=1))[0][0])
        raise PlanError(f"order {o[row].tolist()} is not a permutation of 0..{n - 1}")
    if d.size and (d.min() < 0 or d.max() > 5):
        raise PlanError(f"direction indices must lie in 0..5, got {d.min()}..{d.max()}")
    return o, d


def evaluate(
    relations: Relations,
    orders: npt.ArrayLike,
    dirs: npt.ArrayLike,
    connected: bool = True,
) -> Evaluation:
    """Evaluate feasibility, alpha, beta, r, CSTD, H and both fitness values of sequences.

    Parameters
    ----------
    relations : Relations
        The part-pair matrices (``free``, ``contact``, ``C``, ``insertion``, ``precedence``).
    orders : (p, n) int
        Each row a permutation of ``0..n-1``: the parts in assembly order. A single
        ``(n,)`` sequence is treated as ``p = 1``.
    dirs : (p, n) int
        Direction index of each step.
    connected : bool
        Also require each part after the first to touch an earlier one.

    Returns
    -------
    Evaluation
        Arrays with a leading population axis ``p``.

    Raises
    ------
    PlanError
        If an order is not a permutation or a direction is outside ``0..5``.

    Examples
    --------
    A lid (part 1) that comes down (-z) onto a base (part 0) it is inserted into:

    >>> import numpy as np
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[5, 1, 0] = free[4, 0, 1] = False
    >>> rel = Relations.from_matrices(["base", "lid"], free, C=[[0, 8], [8, 0]],
    ...                               insertion=[[False, False], [True, False]])
    >>> ev = evaluate(rel, [[0, 1], [1, 0]], [[5, 5], [5, 4]])
    >>> ev.feasible.tolist(), ev.insertion.tolist(), ev.constraint.tolist()
    ([True, True], [5.0, 2.0], [4.0, 4.0])

    References
    ----------
    Kiyokawa et al., equations of Fitness 1 and Fitness 2; Smith et al. (2001) for the
    feasibility test.
    """
    o, d = check_population(orders, dirs, relations.n)
    return evaluate_terms(relations, order_terms(relations, o), o, d, connected)


@dataclass(frozen=True, slots=True)
class OrderTerms:
    """What depends on the order alone (not on the directions), per step.

    Parameters
    ----------
    allowed : (p, n) uint8
        6-bit masks: bit d set when ``free[opposite(d), order[k], order[j]]`` holds for every
        earlier step j (step k could be assembled along d). 63 at k = 0.
    touch : (p, n) bool
        Step k touches a part placed before it (true at k = 0).
    cstd : (p, n) int
        ``sum_{j<k} C[order[j], order[k]]``.
    """

    allowed: npt.NDArray[np.uint8]
    touch: npt.NDArray[np.bool_]
    cstd: npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class PairBits:
    """The part-pair matrices prepared for ``order_terms``: blocking as bitsets, contacts listed.

    ``table[w, i, d]`` holds, in word ``w``, bit ``j % 64`` for every part
    ``j = 64 w + (0..63)`` that blocks part i assembled along direction d
    (``not free[opposite(d), i, j]``). Blocking is not local (a part in line blocks from
    afar: on the generated peg grids 5, 8 and 15 parts per part and direction at 100, 300 and
    1,000 parts), so it stays a bitset; contacts and ``C`` are sparse and are listed
    (``sparse.Contacts``).

    Parameters
    ----------
    table : (words, n, 6) uint64
        The packed blocking rows, one contiguous ``(n, 6)`` block per word.
    contacts : Contacts
        The contact pairs with their ``C``.
    """

    table: npt.NDArray[np.uint64]
    contacts: Contacts

    @classmethod
    def of(cls, relations: Relations) -> PairBits:
        """Pack the blocking of ``relations`` (``free``) and list its contacts (``C``)."""
        planes = ~relations.free[np.arange(6) ^ 1].transpose(1, 0, 2)  # (i, d, j)
        return cls(
            table=readonly(pack_bits(planes).transpose(2, 0, 1), np.uint64),
            contacts=Contacts.of(relations),
        )

    @property
    def words(self) -> int:
        """64-bit words per bitset."""
        return int(self.table.shape[0])


def pack_bits(flags: npt.NDArray[np.bool_]) -> npt.NDArray[np.uint64]:
    """Pack the last axis of ``flags (..., n) bool`` into ``(..., ceil(n / 64)) uint64``.

    Bit ``j % 64`` of word ``j // 64`` is ``flags[..., j]``.

    Examples
    --------
    >>> import numpy as np
    >>> pack_bits(np.array([[True, False, True]])).tolist()
    [[5]]
    """
    n = flags.shape[-1]
    words = max(1, -(-n // 64))
    padded = np.zeros((*flags.shape[:-1], words * 64), bool)
    padded[..., :n] = flags
    packed = np.packbits(padded, axis=-1, bitorder="little")
    return np.ascontiguousarray(packed).view("<u8").astype(np.uint64)


def prefix_bits(orders: npt.NDArray[np.int64], words: int) -> npt.NDArray[np.uint64]:
    """``(p, n, words) uint64``: the set of parts placed before each step, as bitsets."""
    p, n = orders.shape
    one_hot = np.zeros((p, n, words), np.uint64)
    rows = np.arange(p)[:, None]
    one_hot[rows, np.arange(n)[None, :], orders >> 6] = np.left_shift(
        np.uint64(1), (orders & 63).astype(np.uint64)
    )
    before = np.zeros_like(one_hot)
    if n > 1:
        np.bitwise_or.accumulate(one_hot[:, :-1], axis=1, out=before[:, 1:])
    return before


def order_terms(
    relations: Relations, orders: npt.ArrayLike, bits: PairBits | None = None
) -> OrderTerms:
    """Compute the free-direction masks, contacts and CSTD of each step of ``orders``.

    The parts placed before each step form a bitset (a running OR of one-hot words); each
    step's part brings its packed blocking rows (``PairBits``), and one AND per direction
    gives what blocks it: about ``p * n * 6 * ceil(n / 64)`` word operations. Contacts and
    CSTD come from the listed contact pairs (``sparse.contact_terms``): about ``p * (n + e)``
    for ``e`` contact pairs.

    Parameters
    ----------
    relations : Relations
        ``free``, ``contact`` and ``C`` are used.
    orders : (p, n) int
        Permutations (not checked; see ``check_population``).
    bits : PairBits or None
        ``PairBits.of(relations)``, when already made (the GA makes it once per run).

    Examples
    --------
    >>> import numpy as np
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[5, 1, 0] = free[4, 0, 1] = False  # 1 sits on 0: it cannot arrive along +z
    >>> terms = order_terms(Relations.from_matrices(["a", "b"], free, C=[[0, 3], [3, 0]]),
    ...                     [[0, 1]])
    >>> [format(m, "06b") for m in terms.allowed[0]], terms.cstd.tolist()
    (['111111', '101111'], [[0, 3]])
    """
    o = np.atleast_2d(np.asarray(orders, dtype=np.int64))
    prepared = PairBits.of(relations) if bits is None else bits
    table = prepared.table
    p, n = o.shape
    words = table.shape[0]
    allowed = np.empty((p, n), np.uint8)
    rows = max(1, _CHUNK // max(n * 6, 1))  # bound the (rows, n, 6) temporaries
    for at in range(0, p, rows):
        part = o[at : at + rows]
        before = prefix_bits(part, words)
        hits = np.zeros((*part.shape, 6), np.uint64)
        g = np.empty_like(hits)
        for w in range(words):  # a few words: one gather and AND each (np.take: a fast copy)
            np.take(table[w], part, axis=0, out=g)
            g &= before[:, :, w, None]
            hits |= g
        allowed[at : at + rows] = np.packbits(hits == 0, axis=2, bitorder="little")[:, :, 0]
    touch, cstd = contact_terms(prepared.contacts, o)
    return OrderTerms(allowed=allowed, touch=touch, cstd=cstd)


_CHUNK = 1 << 18  # step-direction words gathered at once by order_terms (2 MB per temporary)


def evaluate_terms(
    relations: Relations,
    terms: OrderTerms,
    orders: npt.NDArray[np.int64],
    dirs: npt.NDArray[np.int64],
    connected: bool = True,
) -> Evaluation:
    """Finish the evaluation of ``orders, dirs`` from their ``order_terms``.

    The inner loop of the GA computes the terms once per offspring and reuses them for
    ``fewest_changes``; ``evaluate`` is this after checking its input.
    """
    o, d = orders, dirs
    p, n = o.shape
    step_free = (terms.allowed >> d.astype(np.uint8)) & 1 == 1
    position = np.empty_like(o)
    np.put_along_axis(position, o, np.arange(n)[None, :], axis=1)
    step_ordered = ordered_steps(relations, o, position)
    feasible = step_free.all(axis=1) & step_ordered.all(axis=1)
    if connected:
        feasible &= terms.touch.all(axis=1)
    cstd = terms.cstd
    max_cstd = cstd[:, 1:].max(axis=1) if n > 1 else np.zeros(p, np.int64)

    peg, hole = np.nonzero(relations.insertion)
    alpha = (position[:, hole] < position[:, peg]).sum(axis=1)
    beta = len(peg) - alpha
    r = (d[:, 1:] != d[:, :-1]).sum(axis=1)

    insertion = np.where(feasible, 2 * n + alpha - beta - r, n / 2).astype(float)
    constraint = np.where(feasible, 12 * (n - 1) - max_cstd, 0).astype(float)
    return Evaluation(
        feasible=feasible,
        step_free=step_free,
        step_connected=terms.touch,
        step_ordered=step_ordered,
        alpha=alpha.astype(np.int64),
        beta=np.asarray(beta, np.int64),
        direction_changes=r.astype(np.int64),
        cstd=cstd,
        max_cstd=max_cstd.astype(np.int64),
        insertion=insertion,
        constraint=constraint,
    )


def ordered_steps(
    relations: Relations,
    orders: npt.NDArray[np.int64],
    position: npt.NDArray[np.int64] | None = None,
) -> npt.NDArray[np.bool_]:
    """``(p, n) bool``: every part that must come before step k's part is placed earlier.

    ``position`` (the step of each part, ``(p, n)``) is computed when not given.
    """
    p, n = orders.shape
    ordered = np.ones((p, n), bool)
    first, then = np.nonzero(relations.precedence)
    if len(first):
        if position is None:
            position = np.empty_like(orders)
            np.put_along_axis(position, orders, np.arange(n)[None, :], axis=1)
        rows, pair = np.nonzero(position[:, first] > position[:, then])
        ordered[rows, position[rows, then[pair]]] = False
    return ordered


def reference_point(relations: Relations, holds: bool = False) -> npt.NDArray[np.float64]:
    """Return the hypervolume reference point ``(2,) float`` of a model (``(3,)`` with holds).

    One below the worst feasible value of each objective any sequence can have:
    Fitness 1 ``>= 2n - q - (n - 1)`` (q insertion pairs, all reversed, direction changing at
    every step), Fitness 2 ``>= 12(n - 1) - max_i sum_j C[i, j]`` and, with ``holds``, at
    most ``n`` holds (the column ``-holds``: ``-(n + 1)``). The same point serves the GA front
    and the exact front, so their hypervolumes compare.

    Examples
    --------
    >>> import numpy as np
    >>> rel = Relations.from_matrices(["a", "b"], np.ones((6, 2, 2), bool), C=[[0, 8], [8, 0]])
    >>> reference_point(rel).tolist(), reference_point(rel, holds=True).tolist()
    ([2.0, 3.0], [2.0, 3.0, -3.0])
    """
    n = relations.n
    q = int(relations.insertion.sum())
    worst_h = int(relations.C.sum(axis=1).max(initial=0))
    point = [2 * n - q - (n - 1) - 1, 12 * (n - 1) - worst_h - 1]
    return np.array(point + ([-(n + 1)] if holds else []), dtype=float)


def fewest_changes(
    relations: Relations,
    orders: npt.ArrayLike,
    dirs: npt.ArrayLike,
    allowed: npt.NDArray[np.uint8] | None = None,
) -> npt.NDArray[np.int64]:
    """Return directions that make each order feasible with the fewest direction changes.

    For a fixed order, feasibility of a step depends only on its own direction, and neither
    alpha, beta nor CSTD depend on directions, so the best directions minimise ``r``:
    greedily extend each run of steps while the directions free for all of them (the
    intersection of their masks) stay non-empty; this is optimal. Each run comes down from
    above (-z) when that is free for the whole run (the easiest motion for a robot), else
    takes its first step's current gene when that is free for the whole run, else the lowest
    free index. Steps with no free direction keep their gene (the order is infeasible anyway).

    Parameters
    ----------
    relations : Relations
        ``free`` is used.
    orders : (p, n) int
        Part orders.
    dirs : (p, n) int
        Current direction genes (used to break ties).
    allowed : (p, n) uint8 or None
        ``order_terms(relations, orders).allowed``, when already computed.

    Returns
    -------
    (p, n) int
        The new direction genes.

    Examples
    --------
    >>> import numpy as np
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[5, 1, 0] = free[4, 0, 1] = False
    >>> rel = Relations.from_matrices(["a", "b"], free)
    >>> fewest_changes(rel, [[0, 1]], [[2, 2]]).tolist()  # one run, free from above
    [[5, 5]]
    >>> free[4, 1, 0] = free[5, 0, 1] = False  # now b cannot leave upwards either
    >>> rel = Relations.from_matrices(["a", "b"], free)
    >>> fewest_changes(rel, [[0, 1], [0, 1]], [[2, 0], [4, 0]]).tolist()
    [[2, 2], [0, 0]]

    Without -z (b could not leave along +z), a run keeps its first gene where that is free
    for the whole run (+y), else takes the lowest free index (+x: b cannot arrive along +z).
    """
    o = np.atleast_2d(np.asarray(orders, dtype=np.int64))
    genes = np.atleast_2d(np.asarray(dirs, dtype=np.int64))
    p, n = o.shape
    if n == 0:
        return genes.copy()
    if allowed is None:
        allowed = order_terms(relations, o).allowed
    # forward: the intersection of the masks of the current run, and where runs start
    steps_first = np.ascontiguousarray(allowed.T)  # (n, p): one contiguous row per step
    run_mask = np.empty((n, p), np.uint8)
    starts = np.zeros((n, p), bool)
    starts[0] = True
    cur = run_mask[0] = steps_first[0]
    for k in range(1, n):
        both = cur & steps_first[k]
        starts[k] = both == 0
        cur = run_mask[k] = np.where(starts[k], steps_first[k], both)
    run_mask, starts = run_mask.T, starts.T
    index = np.arange(n)
    start = np.maximum.accumulate(np.where(starts, index, 0), axis=1)  # start of each run
    ends = np.ones((p, n), bool)
    ends[:, :-1] = starts[:, 1:]
    end = np.minimum.accumulate(np.where(ends, index, n)[:, ::-1], axis=1)[:, ::-1]
    final = np.take_along_axis(run_mask, end, axis=1)  # the mask of the whole run
    first_gene = np.take_along_axis(genes, start, axis=1)
    keep = (final >> first_gene.astype(np.uint8)) & 1 == 1
    choice = np.where(keep, first_gene, _LOWEST_BIT[final])
    choice = np.where((final >> DOWN) & 1 == 1, DOWN, choice)  # from above where it can
    return np.where(final == 0, genes, choice)


_LOWEST_BIT = np.array([(m & -m).bit_length() - 1 if m else 0 for m in range(256)], np.int64)
