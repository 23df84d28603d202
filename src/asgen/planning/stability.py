"""Stability of a sub-assembly standing on the table: it must not tip over.

The placed parts, taken as one rigid body, rest on the table through the table contact
points of those of them that reach it (``SupportGeometry.table_contacts``). They stand when
their common centre of mass, moved by ``margin`` times the size of the placed parts (the
diagonal of their bounds) along +x, -x, +y and -y, lies in the convex hull of those points
seen from above: the frictionless balance of ``asgen.planning.balance`` on a plane, where
the set of centres that balance is exactly that hull. A hull with no area (one point, or
points on a line) holds nothing up, and a sub-assembly that does not reach the table has
no polygon at all: it does not stand (something holds it in the air at that step).

The hull depends only on which table parts are placed, so it is memoised by that subset.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from asgen.errors import PlanError
from asgen.relations.support import SupportGeometry


@dataclass(frozen=True, slots=True, eq=False)
class TableStability:
    """Whether sets of placed parts stand on the table (module docstring).

    Parameters
    ----------
    geometry : SupportGeometry
        Masses, centres, bounds and table contacts.
    margin : float
        Share of the placed parts' size by which the centre may move (``SupportOptions``).

    Examples
    --------
    Two unit cubes side by side, only the first on the table (say the second is glued to
    it): alone, the first stands; with the second its centre is over the first's edge; the
    second alone hangs in the air.

    >>> import numpy as np
    >>> from asgen.relations.support import ContactSummary
    >>> square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    >>> down = np.tile([0.0, 0, -1], (4, 1))
    >>> geometry = SupportGeometry(
    ...     mass=[1.0, 1.0], centre=[[0.5, 0.5, 0.5], [1.5, 0.5, 0.6]],
    ...     bounds=[[[0, 0, 0], [1, 1, 1]], [[1, 0, 0.1], [2, 1, 1.1]]],
    ...     mass_source=("solid",) * 2, table_height=0.0, table_parts=[0],
    ...     table_contacts=(ContactSummary(square, down, down),),
    ...     pairs=np.zeros((0, 2), int), contacts=())
    >>> TableStability(geometry, 0.01).of_orders([[0, 1], [1, 0]]).tolist()
    [[True, False], [False, False]]
    """

    geometry: SupportGeometry
    margin: float
    _hulls: dict[int, npt.NDArray[np.float64] | None] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        if len(self.geometry.table_parts) > 62:
            raise PlanError("more than 62 parts rest on the table; stability keys overflow")

    def _weights(self) -> npt.NDArray[np.float64]:
        """Masses, a part that weighs nothing counting a billionth of the heaviest.

        So a set of weightless parts (flat sheets without a given mass) has its centre at
        the mean of theirs, and they hardly move the centre of any other set.
        """
        mass = self.geometry.mass
        return np.maximum(mass, 1e-9 * max(float(mass.max(initial=0.0)), 1e-300))

    def _bits(self) -> npt.NDArray[np.int64]:
        """``(n,)``: each table part's bit in a table-subset key, 0 for the others."""
        g = self.geometry
        bit = np.zeros(g.n, np.int64)
        t = len(g.table_parts)
        bit[g.table_parts] = np.left_shift(np.int64(1), np.arange(t, dtype=np.int64))
        return bit

    def of_orders(self, orders: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(p, n) bool``: the parts placed up to step s of each order stand.

        ``orders`` are permutations ``(p, n)`` (not checked).
        """
        o = np.atleast_2d(np.asarray(orders, np.int64))
        p, n = o.shape
        g = self.geometry
        w = self._weights()
        mass = np.cumsum(w[o], axis=1)
        moment = np.cumsum((w[:, None] * g.centre[:, :2])[o], axis=1)
        com = moment / mass[:, :, None]
        span = np.maximum.accumulate(g.bounds[:, 1][o], axis=1)
        span -= np.minimum.accumulate(g.bounds[:, 0][o], axis=1)
        size = np.sqrt(np.einsum("psx,psx->ps", span, span))
        key = np.bitwise_or.accumulate(self._bits()[o], axis=1)
        return self.stands(com.reshape(-1, 2), size.reshape(-1), key.reshape(-1)).reshape(p, n)

    def after(self, masks: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(L, n) bool``: placed set ``masks[l]`` (bit j: part j) with part k added stands.

        Entries where k is in the mask are the set itself.
        """
        m = np.asarray(masks, np.int64).reshape(-1)
        g = self.geometry
        n = g.n
        members = ((m[:, None] >> np.arange(n, dtype=np.int64)[None, :]) & 1).astype(bool)
        share = np.where(members, 1.0, 0.0)
        w = self._weights()
        weighted = w[:, None] * g.centre[:, :2]
        added = np.where(members, 0.0, 1.0)  # a part already placed is not added twice
        mass = (share @ w)[:, None] + added * w[None, :]  # (L, n)
        moment = (share @ weighted)[:, None, :] + added[:, :, None] * weighted[None]
        com = moment / mass[:, :, None]
        lo = np.full((len(m), 3), np.inf)
        hi = np.full((len(m), 3), -np.inf)
        for j in range(n):  # bounds of each placed set, part by part
            np.minimum(lo, np.where(members[:, j, None], g.bounds[j, 0], np.inf), out=lo)
            np.maximum(hi, np.where(members[:, j, None], g.bounds[j, 1], -np.inf), out=hi)
        square = np.zeros((len(m), n))
        for x in range(3):  # diagonal of the bounds of each set with each part added
            span = np.maximum(hi[:, x, None], g.bounds[None, :, 1, x]) - np.minimum(
                lo[:, x, None], g.bounds[None, :, 0, x]
            )
            square += span * span
        bit = self._bits()
        base = np.zeros(len(m), np.int64)
        for t, part in enumerate(g.table_parts.tolist()):
            base |= ((m >> part) & 1) << t
        key = base[:, None] | bit[None, :]
        stands = self.stands(com.reshape(-1, 2), np.sqrt(square).reshape(-1), key.reshape(-1))
        return stands.reshape(len(m), n)

    def stands(
        self,
        com: npt.NDArray[np.float64],
        size: npt.NDArray[np.float64],
        key: npt.NDArray[np.int64],
    ) -> npt.NDArray[np.bool_]:
        """``(r,) bool``: centres ``com (r, 2)`` of sets of size ``size`` on table subsets ``key``.

        Bit t of ``key``: table part ``table_parts[t]`` is placed; 0: not on the table (does
        not stand).
        """
        out = np.zeros(len(com), bool)  # subset 0: nothing placed reaches the table
        rows = np.flatnonzero(key != 0)
        if len(rows) == 0:
            return out
        rows = rows[np.argsort(key[rows], kind="stable")]
        ordered = key[rows]
        cuts = np.flatnonzero(ordered[1:] != ordered[:-1]) + 1
        for group in np.split(rows, cuts):
            planes = self._hull(int(key[group[0]]))
            if planes is None:
                continue  # no area to stand on
            reach = np.abs(planes[:, :2]).max(axis=1)  # support function of the diamond
            slack = com[group] @ planes[:, :2].T + planes[:, 2]
            slack += (self.margin * size[group])[:, None] * reach[None, :]
            out[group] = (slack <= (1e-9 * size[group])[:, None]).all(axis=1)
        return out

    def _hull(self, subset: int) -> npt.NDArray[np.float64] | None:
        """Edges ``(e, 3)`` (a_x, a_y, b: inside where a.x + b <= 0) of a table polygon."""
        if subset in self._hulls:
            return self._hulls[subset]
        from scipy.spatial import ConvexHull, QhullError

        g = self.geometry
        chosen = [c for t, c in enumerate(g.table_contacts) if (subset >> t) & 1]
        points = np.concatenate([c.points[:, :2] for c in chosen])
        planes: npt.NDArray[np.float64] | None
        try:
            planes = np.asarray(ConvexHull(points).equations, np.float64)
        except (QhullError, ValueError):
            planes = None  # fewer than three points or all on a line: no area to stand on
        self._hulls[subset] = planes
        return planes
