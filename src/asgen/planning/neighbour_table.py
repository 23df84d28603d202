"""The neighbour lists of every part side by side, with support flags filled on demand.

``asgen.planning.support.SupportChecker`` decides the support of part k from the bit mask of
its placed neighbours; for a population of orders it builds those masks for every part at
once from this table (``keys``), and keeps the flags of the parts with few neighbours in one
flat array indexed by part and mask.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

#: Parts with at most this many neighbours keep their flags in a table of 2**d entries.
TABLE_BITS = 16
#: Masks are int64: exact for parts with at most this many neighbours.
MASK_BITS = 62


@dataclass(frozen=True, slots=True, eq=False)
class NeighbourTable:
    """Support flags of every part over every set of its placed neighbours, filled on demand.

    The neighbour lists of all parts side by side: entry c says that part ``part[c]`` has
    neighbour ``neighbour[c]``, whose placement sets bit ``bit[c]`` of that part's key
    (``keys``). ``flags[offset[k] + key]`` is -1 (not yet known), 0 or 1 for the parts with
    at most ``TABLE_BITS`` neighbours (``small``); the others ask their ``PartBalance``.
    """

    neighbour: npt.NDArray[np.int64]  # (D,)
    part: npt.NDArray[np.int64]  # (D,)
    bit: npt.NDArray[np.int64]  # (D,)
    starts: npt.NDArray[np.int64]  # start in (D,) of each part with neighbours
    degree: npt.NDArray[np.int64]  # (n,)
    small: npt.NDArray[np.bool_]  # (n,)
    offset: npt.NDArray[np.int64]  # (n,)
    flags: npt.NDArray[np.int8]

    @classmethod
    def of(cls, neighbours: tuple[npt.NDArray[np.int64], ...]) -> NeighbourTable:
        """Lay out ``neighbours[k]``, each part's neighbours ascending, with no flag known."""
        n = len(neighbours)
        degree = np.array([len(nb) for nb in neighbours], np.int64)
        small = degree <= TABLE_BITS
        neighbour = np.concatenate([*neighbours, np.zeros(0, np.int64)])
        part = np.repeat(np.arange(n), degree)
        bit = np.concatenate([np.arange(d) for d in degree.tolist()] + [np.zeros(0, np.int64)])
        starts = (np.cumsum(degree) - degree)[degree > 0]
        sizes = np.where(small, 1 << np.minimum(degree, TABLE_BITS), 0)
        offset = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        flags = np.full(int(sizes.sum()), -1, np.int8)
        return cls(neighbour, part, bit, starts, degree, small, offset, flags)

    def keys(self, bits: npt.NDArray[np.bool_]) -> npt.NDArray[np.int64]:
        """``(r, n)``: each part's key from placed flags ``(r, D)``.

        Exact for parts with at most ``MASK_BITS`` neighbours.
        """
        out = np.zeros((len(bits), len(self.degree)), np.int64)
        if len(self.starts) and len(bits):
            values = np.where(bits, np.left_shift(1, np.minimum(self.bit, MASK_BITS)), 0)
            out[:, self.degree > 0] = np.add.reduceat(values, self.starts, axis=1)
        return out
