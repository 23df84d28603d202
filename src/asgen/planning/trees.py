"""Spanning trees of the parts still in place, for reverse disassembly under the connected rule.

``disassembly.rebuild`` takes out leaves only, so the parts left stay connected in the
contact graph. A tree is grown in Prim's order (the lowest-key part touching the tree joins,
hung on the part through which it was first reached), for all rows of a population at once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    from asgen.planning.disassembly import Tables

IntArray = npt.NDArray[np.int64]
BoolArray = npt.NDArray[np.bool_]


class Trees:
    """Spanning trees of the parts in place, one per row (mutable, local to one ``rebuild``).

    The fixed prefix is the root (parts in it have no entries); ``parent[r, k]`` is the
    tail part k hangs on (``n``, a sink column, for the prefix or the root), ``children[r,
    k]`` how many tail parts hang on k (column ``n`` counts nothing). A part is a leaf when
    nothing hangs on it. ``active[r]`` is False once a row has left the connected rule
    (then every part counts as a leaf).
    """

    def __init__(
        self, prefix: BoolArray, parent: IntArray, children: IntArray, spans: BoolArray
    ) -> None:
        n = parent.shape[1]
        self.prefix = prefix
        self.parent = np.where(parent < 0, n, parent)
        self.children = np.zeros((len(parent), n + 1), np.int64)
        self.children[:, :n] = children
        self.spans = spans  # (p,) the tree reached every loose part: the parts are connected
        self.active = np.ones(len(parent), bool)

    @classmethod
    def grow(
        cls,
        contact: BoolArray,
        placed: BoolArray,
        loose: BoolArray,
        key: IntArray,
        late: BoolArray | None = None,
        late_root: bool = False,
        order: Tables | None = None,
    ) -> Trees:
        """Grow a tree over the ``loose`` parts of each row from the ``placed`` parts.

        Rows with nothing placed start from their lowest-key loose part (with
        ``late_root``, not a ``late`` one where possible: the root goes out last). Then,
        repeatedly, the lowest-key loose part that touches the tree
        joins it (``late`` parts only when no other can, so they tend to be leaves); each
        part hangs on its neighbour that joined first (the one through which it was first
        reached). With ``order`` (the tables' precedence), a part joins only after the
        loose parts that must come before it, so that it hangs below none of them (unless
        nothing else can join). Loose parts the tree never reaches get a child count that
        keeps them from ever being leaves.
        """
        p, n = loose.shape
        rows = np.arange(p)
        # column n is a sink for the rows that are done
        wide = np.zeros((n + 1, n + 1), bool)
        wide[:n, :n] = contact
        rank = np.where(loose, key, 0).astype(np.int64)
        if late is not None:
            rank = rank + np.where(late, 2 * n + 2, 0)
        priority = np.zeros((p, n + 1), np.int64)  # int64: numpy's fast argmax
        priority[:, :n] = np.where(loose, 4 * n + 4 - rank, 0)  # higher joins first
        outside = np.zeros((p, n + 1), bool)
        outside[:, :n] = loose
        seedless = np.asarray(~placed.any(axis=1) & loose.any(axis=1), dtype=bool)
        seed_rank = rank if late_root else np.where(loose, key, np.iinfo(np.int64).max)
        seed = np.where(seedless, np.where(loose, seed_rank, np.iinfo(np.int64).max).argmin(1), n)
        outside[rows, seed] = False
        joined = np.full((p, n + 1), _NEVER, np.int64)  # the step each part joined at
        joined[:, :n][placed] = -1
        joined[rows, seed] = 0
        opened = np.zeros((p, n + 1), bool)
        if placed.any():  # einsum's own loop: a BLAS call this small costs more to start
            opened[:, :n] = np.einsum("pj,jk->pk", placed.astype(np.float32), contact) > 0
        opened |= wide[seed]
        opened &= outside
        # the part through which each was first reached (n: the prefix, or not yet)
        opener = np.full((p, n + 1), n, np.int64)
        np.copyto(opener, seed[:, None], where=opened & seedless[:, None])
        score = np.empty((p, n + 1), np.int64)
        waiting = None
        if order is not None and order.precedence.any():  # loose predecessors not yet in
            waiting = np.zeros((p, n + 1), np.int64)
            waiting[:, :n] = np.einsum(
                "pa,ak->pk", (loose & ~inside_of(seed, p, n)), order.precedence
            )
            succ = np.zeros((n + 1, n + 1), np.int64)
            succ[:n, :n] = order.precedence
        for step in range(1, int(loose.sum(axis=1).max(initial=0)) + 1):
            np.multiply(opened, priority, out=score)
            if waiting is not None:
                held = score * (waiting <= 0)
                score = np.where(held.any(axis=1, keepdims=True), held, score)
            k = score.argmax(axis=1)
            reach = score[rows, k] > 0
            if not reach.any():
                break
            k = np.where(reach, k, n)
            joined[rows, k] = step
            outside[rows, k] = False
            opened[rows, k] = False
            newly = wide[k] & outside & ~opened
            np.copyto(opener, k[:, None], where=newly)
            opened |= newly
            if waiting is not None:
                waiting -= succ[k]
        at = joined[:, :n]
        hook = opener[:, :n]
        in_tail = loose & (at < _NEVER) & (hook < n)
        parent = np.where(in_tail, hook, -1)
        children = np.bincount((rows[:, None] * n + parent)[in_tail], minlength=p * n).reshape(p, n)
        unreached = loose & (at == _NEVER)
        children[unreached] = _NEVER_LEAF
        return cls(placed, parent, children, np.asarray(~unreached.any(axis=1), dtype=bool))

    def leaves(self, a: int) -> BoolArray:
        """Return ``(a, n) bool`` for the first ``a`` rows: the parts nothing hangs on."""
        return self.children[:a, :-1] <= 0

    def remove(self, rows: IntArray, x: IntArray) -> None:
        """Take leaf ``x[i]`` out of row ``rows[i]``'s tree."""
        self.children[rows, self.parent[rows, x]] -= 1  # the sink column absorbs the roots

    def regrow(
        self,
        tables: Tables,
        loose: BoolArray,
        key: IntArray,
        late: BoolArray,
        idx: IntArray,
    ) -> None:
        """Grow the trees of rows ``idx`` anew over their ``loose`` parts, ``late`` last.

        The parts in place that are not loose (the fixed prefix) stay the root. Rows that
        left the connected rule (``drop``) are not grown.
        """
        idx = idx[self.active[idx]]
        if not len(idx):
            return
        fresh = Trees.grow(
            tables.contact, self.prefix[idx], loose[idx], key[idx], late[idx], True, tables
        )
        self.parent[idx] = fresh.parent
        self.children[idx] = fresh.children
        self.spans[idx] = fresh.spans

    def drop(self, idx: IntArray) -> None:
        """Rows ``idx`` leave the connected rule: every part counts as a leaf from now on."""
        self.active[idx] = False
        self.children[idx] = -_NEVER_LEAF


def inside_of(seed: IntArray, p: int, n: int) -> BoolArray:
    """``(p, n) bool``: the seed part of each row (``n``: none)."""
    out = np.zeros((p, n + 1), bool)
    out[np.arange(p), seed] = True
    return out[:, :n]


_NEVER = 1 << 40  # join step of a part the tree has not reached
_NEVER_LEAF = 1 << 30  # child count of a part the tree cannot reach
