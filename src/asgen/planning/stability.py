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

#: Bits of the fixed-point masses and centres (``FixedMass``).
_FIXED_BITS = 24
#: Most parts whose fixed-point moments sum without overflow (2**63 / 2**(2 * 24)).
_MAX_PARTS = 1 << 15


@dataclass(frozen=True, slots=True)
class FixedMass:
    """Masses and moments in fixed point, so that a set's centre does not depend on the order.

    A sum of floats depends on the order of its terms; the stability of a set of parts must
    not (it is a property of the set, and a single-part move is scored from its parent's
    sums: ``asgen.planning.move_holds``). So masses are integers, ``2**24`` for the heaviest
    part and at least 1 for any, and centres integers over ``2**24`` steps of the product's
    extent: sums of them are exact in any order.

    Parameters
    ----------
    mass : (n,) int64
        Fixed-point masses.
    moment : (n, 2) int64
        ``mass`` times the fixed-point x, y of each centre.
    origin : (2,) float
        The model point of fixed-point centre 0.
    step : float
        The model length of one fixed-point step.
    """

    mass: npt.NDArray[np.int64]
    moment: npt.NDArray[np.int64]
    origin: npt.NDArray[np.float64]
    step: float

    @classmethod
    def of(cls, weights: npt.NDArray[np.float64], centres: npt.NDArray[np.float64]) -> FixedMass:
        """Quantise ``weights (n,)`` (positive) and horizontal ``centres (n, 2)``."""
        unit = float(1 << _FIXED_BITS)
        mass = np.maximum(np.rint(weights / weights.max(initial=1e-300) * unit), 1).astype(np.int64)
        origin = centres.min(axis=0) if len(centres) else np.zeros(2)
        extent = float((centres - origin).max(initial=0.0)) if len(centres) else 0.0
        step = (extent or 1.0) / unit
        at = np.rint((centres - origin) / step).astype(np.int64)
        return cls(mass, mass[:, None] * at, origin, step)

    def centre(
        self, mass: npt.NDArray[np.int64], moment: npt.NDArray[np.int64]
    ) -> npt.NDArray[np.float64]:
        """Model x, y of the centres of sets with summed ``mass (...)`` and ``moment (..., 2)``."""
        share = moment / np.maximum(mass, 1)[..., None]
        return self.origin + share * self.step


def diagonal(span: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """Length of bounds' spans ``(..., 3)``, summed in one fixed order whatever the shape."""
    x, y, z = span[..., 0], span[..., 1], span[..., 2]
    return np.sqrt(x * x + y * y + z * z)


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
    _fixed: list[FixedMass] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        if len(self.geometry.table_parts) > 62:
            raise PlanError("more than 62 parts rest on the table; stability keys overflow")
        if self.geometry.n > _MAX_PARTS:
            raise PlanError(f"more than {_MAX_PARTS} parts: the stability sums overflow")

    def masses(self) -> FixedMass:
        """Return the parts' masses and moments in fixed point (``FixedMass``), made once."""
        if not self._fixed:
            self._fixed.append(FixedMass.of(self._weights(), self.geometry.centre[:, :2]))
        return self._fixed[0]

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
        fixed = self.masses()
        com = fixed.centre(np.cumsum(fixed.mass[o], axis=1), np.cumsum(fixed.moment[o], axis=1))
        span = np.maximum.accumulate(g.bounds[:, 1][o], axis=1)
        span -= np.minimum.accumulate(g.bounds[:, 0][o], axis=1)
        key = np.bitwise_or.accumulate(self._bits()[o], axis=1)
        return self.stands(com.reshape(-1, 2), diagonal(span).reshape(-1), key.reshape(-1)).reshape(
            p, n
        )

    def after(self, masks: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(L, n) bool``: placed set ``masks[l]`` (bit j: part j) with part k added stands.

        Entries where k is in the mask are the set itself.
        """
        m = np.asarray(masks, np.int64).reshape(-1)
        g = self.geometry
        n = g.n
        members = ((m[:, None] >> np.arange(n, dtype=np.int64)[None, :]) & 1).astype(bool)
        share = members.astype(np.int64)
        fixed = self.masses()
        added = 1 - share  # a part already placed is not added twice
        mass = (share @ fixed.mass)[:, None] + added * fixed.mass[None, :]  # (L, n)
        moment = (share @ fixed.moment)[:, None, :] + added[:, :, None] * fixed.moment[None]
        com = fixed.centre(mass, moment)
        lo = np.full((len(m), 3), np.inf)
        hi = np.full((len(m), 3), -np.inf)
        for j in range(n):  # bounds of each placed set, part by part
            np.minimum(lo, np.where(members[:, j, None], g.bounds[j, 0], np.inf), out=lo)
            np.maximum(hi, np.where(members[:, j, None], g.bounds[j, 1], -np.inf), out=hi)
        span = np.maximum(hi[:, None, :], g.bounds[None, :, 1]) - np.minimum(
            lo[:, None, :], g.bounds[None, :, 0]
        )  # the bounds of each set with each part added
        bit = self._bits()
        base = np.zeros(len(m), np.int64)
        for t, part in enumerate(g.table_parts.tolist()):
            base |= ((m >> part) & 1) << t
        key = base[:, None] | bit[None, :]
        stands = self.stands(com.reshape(-1, 2), diagonal(span).reshape(-1), key.reshape(-1))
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
            c = com[group]  # elementwise, not a matrix product: the same bits in any grouping
            slack = c[:, :1] * planes[None, :, 0] + c[:, 1:] * planes[None, :, 1] + planes[:, 2]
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
