"""The contacts of whole populations of orders from sparse lists: cost that follows the contacts.

A part touches a handful of others, and ``C`` is zero where parts do not touch. ``Contacts``
keeps, for every part, the list of the parts it touches with their ``C``; ``contact_terms``
then computes whether each step of an order touches a part placed before it and its CSTD
(``sum_{j<k} C[order[j], order[k]]``) with one gather of the positions of each listed pair
and two reductions per part: about ``p * (n + e)`` operations for ``e`` contact pairs (the
bit planes of ``C`` this replaces cost ``p * n * 5 * ceil(n / 64)`` word operations). Integer
sums, so the values are those of the dense definition exactly (the tests compare them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.relations.values import Relations

IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True, slots=True)
class Contacts:
    """The contact pairs, listed part by part.

    Entry ``e`` is the pair (``part[e]``, ``other[e]``); the entries of part ``i`` are
    ``starts[i]:starts[i + 1]``. The first of them is ``(i, i)`` with cost 0, which never
    counts (a part is not placed before itself), so no part's list is empty.

    Parameters
    ----------
    part, other : (e,) int32
        The listed pairs, sorted by ``part``: each part itself, then the parts it touches.
    cost : (e,) int32
        ``C[part, other]``.
    starts : (n,) int64
        Where each part's entries begin.
    """

    part: npt.NDArray[np.int32]
    other: npt.NDArray[np.int32]
    cost: npt.NDArray[np.int32]
    starts: IntArray

    @classmethod
    def of(cls, relations: Relations) -> Contacts:
        """List the contact pairs of ``relations``.

        Examples
        --------
        >>> import numpy as np
        >>> rel = Relations.from_matrices(["a", "b", "c"], np.ones((6, 3, 3), bool),
        ...                               C=[[0, 4, 0], [4, 0, 0], [0, 0, 0]])
        >>> lists = Contacts.of(rel)
        >>> lists.part.tolist(), lists.other.tolist(), lists.cost.tolist()
        ([0, 0, 1, 1, 2], [0, 1, 1, 0, 2], [0, 4, 0, 4, 0])
        """
        n = relations.n
        listed = relations.contact.copy()
        listed[np.arange(n), np.arange(n)] = True
        part, other = np.nonzero(listed)  # sorted by part
        own = np.lexsort((part != other, part))  # each part's own entry first
        part, other = part[own], other[own]
        return cls(
            part=readonly(part, np.int32),
            other=readonly(other, np.int32),
            cost=readonly(relations.C[part, other], np.int32),
            starts=readonly(np.searchsorted(part, np.arange(n)), np.int64),
        )

    @property
    def entries(self) -> int:
        """Listed pairs (each part's own entry included)."""
        return len(self.part)


def contact_terms(contacts: Contacts, orders: IntArray) -> tuple[npt.NDArray[np.bool_], IntArray]:
    """``touch, cstd (p, n)`` of ``orders (p, n)`` (``fitness.OrderTerms``), from the lists.

    Per row: the position of every part; an entry counts when its ``other`` is placed
    before its ``part``; per part, whether one counting entry exists and the sum of their
    costs; then from parts to steps. ``touch`` is true at step 0.

    Examples
    --------
    >>> import numpy as np
    >>> rel = Relations.from_matrices(["a", "b", "c"], np.ones((6, 3, 3), bool),
    ...                               C=[[0, 4, 0], [4, 0, 0], [0, 0, 0]])
    >>> touch, cstd = contact_terms(Contacts.of(rel), np.array([[2, 0, 1]]))
    >>> touch.tolist(), cstd.tolist()
    ([[True, False, True]], [[0, 0, 4]])
    """
    p, n = orders.shape
    touch = np.empty((p, n), bool)
    cstd = np.empty((p, n), np.int64)
    steps = np.arange(n, dtype=np.int32)
    rows = max(1, _CHUNK // max(contacts.entries, 1))  # bound the (rows, e) temporaries
    for at in range(0, p, rows):
        o = orders[at : at + rows]
        position = np.empty(o.shape, np.int32)
        np.put_along_axis(position, o, steps[None, :], axis=1)
        earlier = position[:, contacts.other] < position[:, contacts.part]  # (rows, e)
        touching = np.logical_or.reduceat(earlier, contacts.starts, axis=1)
        cost = np.add.reduceat(np.where(earlier, contacts.cost, 0), contacts.starts, axis=1)
        touch[at : at + rows] = np.take_along_axis(touching, o, axis=1)
        cstd[at : at + rows] = np.take_along_axis(cost, o, axis=1)
    touch[:, :1] = True
    return touch, cstd


_CHUNK = 1 << 18  # listed pairs evaluated at once (1 MB per temporary)
