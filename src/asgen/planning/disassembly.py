"""Reverse disassembly: the kernel of the feasible start and of the repair of offspring.

A product is taken apart in reverse: repeatedly take out a part that is free, in some
direction, of every part still in place (and whose later parts, by ``precedence``, are out);
read backwards, the removals are an assembly sequence in which every step is free (Smith et
al. 2001). Taking a part out only frees the others, so under the paper's rule this never
dead-ends where any feasible sequence exists. ``rebuild`` does it for a window of given
sequences: the parts before ``start`` stay in place, those from ``stop`` on are out from the
beginning (they stay where they are), and of the window's parts that can go, the one latest
in the given sequence goes first. From random sequences (window: everything) this is the
interference-guided initial population (``population``); from an infeasible offspring, with
the window from its first to its last infeasible step, it is the repair (``repair``). A
feasible sequence is a fixed point: every step that is feasible where it stands stays there,
and a blocked part is taken out (so assembled) only after the parts blocking it.

Under the connected rule (every part after the first touches an earlier one) the parts still
in place must stay connected in the contact graph. The kernel keeps a spanning tree of them
(Prim's order from the kept prefix, or from the lowest key: the lowest-key part touching the
tree joins, hung on the part through which it was first reached) and takes out leaves only.
When no free part is a leaf, the tree is grown anew with the free parts joining last, so that
they become leaves where the contact graph allows. When even that finds none, the highest-key
free part goes anyway and the row is marked incomplete: it fails the connected rule (the
bounded fallback; the callers retry, and ``locks.find_sequence`` searches exhaustively).

All ``p`` rows are taken apart together, a loop over the steps of the longest window (rows
sorted by window length, so a step touches only the rows still working). The work follows the
contacts: each part keeps, per direction, a count of the parts in place that block it (packed
into bit fields of one or two ``uint64`` words per part, ``_Fields``), and each row the set of
its candidates (free, waiting on no later part, a leaf) by position in the given sequence.
Taking part x out updates only the parts x blocks (``Tables.blocking``), those that must come
before it (``Tables.waiting``) and its parent in the tree, and re-tests only those of them
whose count reached zero; the candidate latest in the sequence is the first set position. A
step so costs what x blocks (84 parts on average on the 1,000-part peg grid), not a test of
every part (``p · n²`` in all, as before; ``tests/helpers.dense_take_apart`` keeps that way
as the reference).

References
----------
Tariki et al. (2020), interference-based chromosome initialisation, as used by Kiyokawa et al.;
Smith et al. (2001) for the feasibility test; the monotonicity of disassembly is the
classical non-directional blocking-graph argument.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.errors import PlanError
from asgen.planning.trees import Trees
from asgen.relations.values import Relations

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class _Fields:
    """Six small counters (one per direction) packed into ``words`` uint64 per part.

    Each counter has ``width`` bits, the top one a guard that stays clear (counts stay
    below ``2 ** (width - 1)``), so a zero counter shows as a borrow into its guard bit
    after subtracting one from every field: ``((v - ones) & guards) != 0``.
    """

    width: int
    words: int
    shift: npt.NDArray[np.uint64]  # (6,) bit offset of each direction in its word
    word: IntArray  # (6,) word of each direction
    ones: npt.NDArray[np.uint64]  # (words,)
    guards: npt.NDArray[np.uint64]  # (words,)

    @classmethod
    def for_parts(cls, n: int) -> _Fields:
        width = max(2, max(n - 1, 1).bit_length() + 1)
        per_word = 64 // width
        words = -(-6 // per_word)
        d = np.arange(6)
        word = d // per_word
        shift = ((d % per_word) * width).astype(np.uint64)
        ones = np.zeros(words, np.uint64)
        for k in range(6):
            ones[word[k]] |= np.uint64(1) << shift[k]
        return cls(width, words, shift, word, ones, ones << np.uint64(width - 1))

    def pack(self, counts: IntArray) -> npt.NDArray[np.uint64]:
        """``(..., 6)`` counts to ``(..., words)`` packed words."""
        out = np.zeros((*counts.shape[:-1], self.words), np.uint64)
        for d in range(6):
            out[..., self.word[d]] += counts[..., d].astype(np.uint64) << self.shift[d]
        return out

    def zero(
        self, packed: npt.NDArray[np.uint64], scratch: npt.NDArray[np.uint64] | None = None
    ) -> BoolArray:
        """``(...)`` bool: some counter of ``(..., words)`` is zero (``scratch``: a buffer)."""
        hit = np.subtract(packed, self.ones, out=scratch)
        hit &= self.guards
        return hit[..., 0] != 0 if self.words == 1 else (hit != 0).any(axis=-1)

    def zero_first(self, packed: npt.NDArray[np.uint64]) -> BoolArray:
        """``(...)`` bool: some counter of ``(words, ...)`` packed words is zero."""
        hit = packed[0] - self.ones[0]
        hit &= self.guards[0]
        for w in range(1, self.words):
            word = packed[w] - self.ones[w]
            word &= self.guards[w]
            hit |= word
        return hit != 0


@dataclass(frozen=True, slots=True)
class Tables:
    """What ``rebuild`` needs of a model, prepared once (the GA makes it once per run).

    Parameters
    ----------
    fields : _Fields
        The packing of the six blocking counts of a part (with room for the offset that
        retires a part).
    blocking : Lists
        Per part x, the parts k it blocks in some direction (``not free[opposite(d), k,
        x]``), each with its packed directions: what taking x out subtracts from k's counts.
    waiting : Lists
        Per part x, the parts k that must come before it (``precedence[k, x]``): taken apart
        in reverse, k waits until x is out.
    retired : (words,) uint64
        Added to a part taken out (or kept in place): it never counts as free again.
    total : (n, 6) int
        Parts blocking each part along each direction.
    blocked : (6, n, n) float32
        ``blocked[d, k, x]``, for the counts left once some parts are out (a product).
    later : (n, n) int
        ``precedence.T`` as integers: ``later[x, k]``, part k must come before part x.
    precedence : (n, n) int
        ``precedence`` as integers (for the trees: a part joins after its predecessors).
    contact : (n, n) bool
        The contact matrix.
    """

    fields: _Fields
    blocking: Lists
    waiting: Lists
    retired: npt.NDArray[np.uint64]
    total: IntArray
    blocked: npt.NDArray[np.float32]
    later: IntArray
    precedence: IntArray
    contact: BoolArray

    @classmethod
    def of(cls, relations: Relations) -> Tables:
        """Prepare the tables of ``relations``."""
        n = relations.n
        fields = _Fields.for_parts(2 * n)
        blocked = ~relations.free[np.arange(6) ^ 1]  # (6, k, x): x blocks k along d
        x, k = np.nonzero(blocked.any(axis=0).T)
        packed = np.ascontiguousarray(fields.pack(blocked[:, k, x].T.astype(np.int64)).T)
        later = relations.precedence.T.astype(np.int64)
        late, early = np.nonzero(later)
        return cls(
            fields=fields,
            blocking=Lists.of(n, x, k, packed),
            waiting=Lists.of(n, late, early),
            retired=fields.pack(np.full(6, n, np.int64)),
            total=blocked.sum(axis=2).T.astype(np.int64),
            blocked=blocked.astype(np.float32),
            later=later,
            precedence=relations.precedence.astype(np.int64),
            contact=relations.contact,
        )


@dataclass(frozen=True, slots=True)
class Lists:
    """Lists of parts per part, flattened (compressed rows), with an optional value each.

    Parameters
    ----------
    start : (n + 1,) int
        Part x's entries are ``start[x] .. start[x + 1] - 1``.
    part : (e,) int
        The listed parts.
    value : (words, e) uint64
        A packed value per entry, word by word (``words`` may be 0).
    """

    start: IntArray
    part: IntArray
    value: npt.NDArray[np.uint64]

    @classmethod
    def of(
        cls, n: int, x: IntArray, k: IntArray, value: npt.NDArray[np.uint64] | None = None
    ) -> Lists:
        """List ``k[e]`` under ``x[e]`` (``x`` sorted), with ``value[:, e]`` (None: none)."""
        start = np.zeros(n + 1, np.int64)
        np.cumsum(np.bincount(x, minlength=n), out=start[1:])
        values = np.zeros((0, len(k)), np.uint64) if value is None else value
        return cls(start, np.asarray(k, np.int64), values)

    def gather(self, rows: IntArray, x: IntArray) -> tuple[IntArray, IntArray]:
        """Entries of parts ``x[i]`` tagged with ``rows[i]``: ``(rows, entry index)``."""
        begin, end = self.start[x], self.start[x + 1]
        size = end - begin
        owner = np.repeat(rows, size)
        entry = np.arange(int(size.sum())) + np.repeat(begin - np.cumsum(size) + size, size)
        return owner, entry


@dataclass(frozen=True, slots=True)
class Rebuilt:
    """Sequences whose tails were rebuilt by reverse disassembly.

    Parameters
    ----------
    orders : (p, n) int
        Part indices in assembly order.
    dirs : (p, n) int
        Each part's given direction, moved with it (``fit_directions`` makes them free).
    complete : (p,) bool
        No fallback was needed: every tail step is free, ordered and (under the connected
        rule) touches an earlier part.
    """

    orders: IntArray
    dirs: IntArray
    complete: BoolArray


def rebuild(
    relations: Relations,
    orders: npt.ArrayLike,
    dirs: npt.ArrayLike,
    start: npt.ArrayLike,
    connected: bool = True,
    stop: npt.ArrayLike | None = None,
    tables: Tables | None = None,
    free_last: bool = False,
    regrows: int | None = None,
) -> Rebuilt:
    """Rebuild positions ``start`` .. ``stop - 1`` of each sequence by reverse disassembly.

    The parts before ``start`` stay in place (they must form a feasible prefix), and so do
    the parts from ``stop`` on (each feasible where it stands, which a reordering of the
    window before it does not change). The window's parts are taken out one by one, with
    the later parts already out: of those free, in some direction, of every part still in
    place (and whose later parts by ``precedence`` are out; under the connected rule, whose
    removal keeps the rest connected), the one latest in the given sequence first. Read
    backwards, the removals fill the window.

    Parameters
    ----------
    relations : Relations
        ``free``, ``contact`` (connected rule) and ``precedence`` are used.
    orders, dirs : (p, n) int
        The given sequences.
    start : (p,) int
        First rebuilt position of each row, ``0 .. n``.
    connected : bool
        Keep the parts in place connected (the connected rule).
    stop : (p,) int or None
        One past the last rebuilt position (``start .. n``); None: ``n``.
    tables : Tables or None
        ``Tables.of(relations)``, when already made.
    free_last : bool
        Under the connected rule, grow the first spanning tree with the parts free from the
        start joining last (fewer regrown trees when the keys are random); False keeps the
        tree in key order, so that a feasible order comes back unchanged.
    regrows : int or None
        Under the connected rule, how many times the trees may be grown anew when no free
        part is a leaf (each time a loop over the steps); after that such rows take the
        fallback. None: no limit.

    Returns
    -------
    Rebuilt

    Examples
    --------
    A peg (2) in a blind hole of a box (0) closed by a lid (1): the peg cannot go in last.
    Taken apart latest first, the peg cannot go while the lid is on, so the lid goes, then
    the peg, then the box:

    >>> import numpy as np
    >>> free = np.ones((6, 3, 3), bool)
    >>> def block(k, d, j):  # part k moved along direction d hits part j
    ...     free[d, k, j] = free[d ^ 1, j, k] = False
    >>> for d in (0, 1, 2, 3, 5):
    ...     block(2, d, 0)
    >>> block(1, 5, 0); block(2, 4, 1)
    >>> C = [[0, 5, 8], [5, 0, 4], [8, 4, 0]]
    >>> rel = Relations.from_matrices(["box", "lid", "peg"], free, C=C)
    >>> out = rebuild(rel, [[0, 1, 2]], [[4, 4, 4]], [0])
    >>> out.orders.tolist(), bool(out.complete[0])
    ([[0, 2, 1]], True)

    With the box and lid kept in place (``start`` 2) the peg cannot go at all:

    >>> bool(rebuild(rel, [[0, 1, 2]], [[4, 4, 4]], [2]).complete[0])
    False
    """
    o = np.array(orders, dtype=np.int64, ndmin=2)
    d = np.array(dirs, dtype=np.int64, ndmin=2)
    n = relations.n
    p = len(o)
    first = np.broadcast_to(np.asarray(start, np.int64), (p,))
    last = np.broadcast_to(np.asarray(n if stop is None else stop, np.int64), (p,))
    if o.shape != (p, n) or d.shape != o.shape:
        raise PlanError(f"orders and dirs must both have shape (p, {n}), got {o.shape}")
    if ((first < 0) | (first > last) | (last > n)).any():
        raise PlanError(f"need 0 <= start <= stop <= {n}")
    prepared = Tables.of(relations) if tables is None else tables
    out, complete = _take_apart(prepared, o, first, last, connected, free_last, regrows)
    gene = np.empty((p, n), np.int64)
    gene[np.arange(p)[:, None], o] = d
    return Rebuilt(orders=out, dirs=np.take_along_axis(gene, out, axis=1), complete=complete)


def _take_apart(
    tables: Tables,
    o: IntArray,
    first: IntArray,
    last: IntArray,
    connected: bool,
    free_last: bool = False,
    regrows: int | None = None,
) -> tuple[IntArray, BoolArray]:
    """Run the kernel of ``rebuild``: the new orders and which rows needed no fallback."""
    n = len(tables.contact)
    p = len(o)
    if p == 0 or n == 0:
        return o.copy(), np.ones(p, bool)
    # rows sorted by window length, longest first: step i works on the first `active[i]` rows
    width = last - first
    sort = np.argsort(-width, kind="stable")
    o, first, last, width = o[sort], first[sort], last[sort], width[sort]
    active = np.searchsorted(-width, -np.arange(int(width.max(initial=0))), side="left").tolist()
    rows = np.arange(p)
    # column n of the per-part arrays is a sink that list entries may name: never a candidate
    key = np.zeros((p, n + 1), np.int64)
    key[rows[:, None], o] = np.arange(1, n + 1)[None, :]
    loose = np.zeros((p, n + 1), bool)
    loose[:, :n] = (key[:, :n] > first[:, None]) & (key[:, :n] <= last[:, None])
    after = key[:, :n] > last[:, None]  # parts kept after the window: out from the start
    fields, retired = tables.fields, tables.retired
    count = np.zeros((p, n + 1, fields.words), np.uint64)
    if after.any():  # (p, n, 6): blockers left once the parts after the window are out
        gone = after.astype(np.float32)
        per_direction = np.stack([gone @ tables.blocked[e].T for e in range(6)], -1)
        count[:, :n] = fields.pack(tables.total[None] - np.rint(per_direction).astype(np.int64))
    else:
        count[:, :n] = fields.pack(tables.total)
    count[~loose] += retired
    waiting = None
    if tables.later.any():
        waiting = np.zeros((p, n + 1), np.int64)
        waiting[:, :n] = (~after).astype(np.int64) @ tables.later
    out = o.copy()
    complete = np.ones(p, bool)
    tree = None
    if connected:
        late = None
        if free_last:  # the parts free from the start join last, so they tend to be leaves
            late = fields.zero(count[:, :n]) & loose[:, :n]
            if waiting is not None:
                late &= waiting[:, :n] == 0
        tree = Trees.grow(
            tables.contact, ~loose[:, :n] & ~after, loose[:, :n], key[:, :n], late, order=tables
        )
    if tree is not None:  # parts the tree cannot reach: the rule fails whatever the order
        complete &= tree.spans
        tree.drop(np.flatnonzero(~tree.spans))
    # place[r, b]: the part of key n - b is a candidate (the latest in the sequence first);
    # the per-part state is read through flat indices r * (n + 1) + k (one-axis gathers),
    # the counts word by word (words, p * (n + 1))
    place = np.zeros((p, n), bool)
    stride = n + 1
    counts = np.ascontiguousarray(count.transpose(2, 0, 1)).reshape(fields.words, p * stride)
    flat_loose, flat_key = loose.reshape(-1), key.reshape(-1)
    flat_waiting = None if waiting is None else waiting.reshape(-1)
    unblock = tables.blocking.value
    words = list(counts)  # one row view per word

    def free_at(at: IntArray) -> BoolArray:
        ok = flat_loose[at] & fields.zero_first(counts[:, at])
        return ok if flat_waiting is None else ok & (flat_waiting[at] == 0)

    def candidates(at: IntArray, counted: bool = False) -> None:
        """Mark the parts at flat indices ``at`` that are candidates (``counted``: free)."""
        ok = flat_loose[at] if counted else free_at(at)
        if counted and flat_waiting is not None:
            ok &= flat_waiting[at] == 0
        if tree is not None:
            ok &= tree.children.reshape(-1)[at] <= 0
        at = at[ok]
        place[at // stride, n - flat_key[at]] = True

    def whole(idx: IntArray) -> IntArray:
        return idx[:, None] * stride + np.arange(n)

    def recount(idx: IntArray) -> None:
        place[idx] = False
        candidates(whole(idx).ravel())

    recount(rows)
    for i, a in enumerate(active):
        r = rows[:a]
        b = place[:a].argmax(axis=1)
        x = o[r, n - 1 - b]
        if not place[r, b].all():
            stuck = ~place[r, b]
            idx = np.flatnonzero(stuck)
            free = np.zeros((a, n), bool)
            free[idx] = free_at(whole(idx))
            grow = regrows is None or regrows > 0
            x, broken = _unstick(tables, tree, loose[:a, :n], key[:a, :n], free, x, stuck, grow)
            complete[:a] &= ~broken
            if tree is not None:
                recount(idx)
                if regrows is not None:
                    regrows -= 1
        out[r, last[:a] - 1 - i] = x
        place[r, n - key[r, x]] = False
        at = r * stride + x
        flat_loose[at] = False
        for w, word in enumerate(words):
            word[at] += retired[w]
        owner, entry = tables.blocking.gather(r, x)
        at = owner * stride + tables.blocking.part[entry]
        left = np.empty((fields.words, len(at)), np.uint64)
        for w, word in enumerate(words):
            np.subtract(word[at], unblock[w][entry], out=left[w])
            word[at] = left[w]
        candidates(at[fields.zero_first(left)], counted=True)  # a count reached zero: free
        if flat_waiting is not None:
            owner, entry = tables.waiting.gather(r, x)
            at = owner * stride + tables.waiting.part[entry]
            flat_waiting[at] -= 1
            candidates(at[flat_waiting[at] == 0])
        if tree is not None:
            parent = tree.parent[r, x]
            tree.remove(r, x)
            candidates(r * stride + parent)
    unsort = np.argsort(sort)
    return out[unsort], complete[unsort]


def _unstick(
    tables: Tables,
    tree: Trees | None,
    loose: BoolArray,
    key: IntArray,
    free: BoolArray,
    x: IntArray,
    stuck: BoolArray,
    grow: bool = True,
) -> tuple[IntArray, BoolArray]:
    """Choose the part to take out of the rows where no free part is a tree leaf.

    The trees of those rows are grown anew with the free parts joining last; rows where
    that still leaves no free leaf take out their highest-key free part (with none free,
    their highest-key part) and are returned as broken (their tree is dropped).
    """
    x = x.copy()
    broken = np.zeros(len(x), bool)
    idx = np.flatnonzero(stuck)
    if tree is not None and grow:
        tree.regrow(tables, loose, key, free, idx)
        broken[idx[~tree.spans[idx]]] = True
        tree.drop(idx[~tree.spans[idx]])
        candidate = free[idx] & tree.leaves(len(x))[idx]
        found = candidate.any(axis=1)
        x[idx[found]] = np.where(candidate[found], key[idx[found]], 0).argmax(axis=1)
        idx = idx[~found]
    if len(idx):
        pool = np.where(free[idx].any(axis=1, keepdims=True), free[idx], loose[idx])
        x[idx] = np.where(pool, key[idx], 0).argmax(axis=1)
        broken[idx] = True
        if tree is not None:
            tree.drop(idx)
    return x, broken
