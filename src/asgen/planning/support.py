"""Support under gravity: whether a placed part stays where it is, and the whole stands.

Gravity is -z of the assembly frame; the product stands on a table (``SupportGeometry``).

Support of a step
    Part k is placed while the parts placed before it, and the table, stay fixed. It is
    *supported* when the contacts with them can balance its weight (``asgen.planning.
    balance``): frictionless by default, with Coulomb friction ``friction`` if given; and
    with its centre of mass moved by ``margin`` times its size along +-x and +-y, so that a
    part balanced on a point or an edge (a pin on its tip) is not supported. This is the
    first-order test of Mattikalli, Baraff and Khosla (no twist the contacts allow lowers
    the centre of mass) made robust. A part touching nothing fixed, or whose contacts cannot
    push up, is decided without solving anything. Deformable parts (rings, strings) count
    as supported once placed, when they touch a placed rigid part or the table (they are
    held by what they wrap), and support nothing.

Contact normals
    Each contact point has two measured normals: that of its own facet and that of the
    facet it faces on the other body (``ContactSummary``); on faceted curved surfaces they
    differ by up to the angle tolerance. The test uses, for the part being supported, the
    one whose reaction pushes it up less. Otherwise the tilt of a pin's facets against the
    vertical walls of a slot would wedge the pin up, like friction of ``tan(tilt)``.

Which bodies support it
    The bodies whose contacts carry load in the balances of least total contact force
    (``least_force_balance``; solved only when asked, by ``SupportChecker.step``): a part
    resting on a plate that also touches a wall names the plate only.

Stability of the whole
    After each step the placed parts together must not tip over on the table: their common
    centre of mass, moved by ``margin`` times the size of the placed parts along +-x and
    +-y, lies in the convex hull of their table contact points. A sub-assembly that does not
    reach the table has no such hull: it does not stand, so every step at which the parts
    placed so far hang in the air needs a hold (the issue's rule: the product is built on
    the table, the base first; building it in the air takes a fixture at every step).

Holds
    A step needs a hold when its part is not supported or the whole is not stable after it.

Support of k depends only on which of the parts touching k are placed, and stability of the
whole only on the placed set, so ``SupportChecker`` memoises the balances by ``(k, placed
neighbours of k)`` and the table polygons by the placed table parts.

References
----------
R. Mattikalli, D. Baraff, P. Khosla, B. Repetto, "Gravitational stability of frictionless
assemblies", IEEE Transactions on Robotics and Automation 11(3), 1995; R. Mattikalli,
D. Baraff, P. Khosla, "Finding all stable orientations of assemblies with friction", IEEE
Transactions on Robotics and Automation 12(2), 1996. Kiyokawa et al. (the paper asgen
implements) name the centre of gravity and jigs as open problems in their discussion.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from asgen.arrays import readonly
from asgen.errors import PlanError
from asgen.planning.balance import balance, least_force_balance
from asgen.planning.neighbour_table import MASK_BITS, NeighbourTable
from asgen.planning.part_balance import PartBalance, PartContacts
from asgen.planning.stability import TableStability
from asgen.planning.support_values import Holds, StepSupport, SupportOptions
from asgen.relations.support import ContactSummary, SupportGeometry

__all__ = ["Holds", "StepSupport", "SupportChecker", "SupportOptions", "count_holds"]

#: A contact carries load when its force exceeds this share of the total.
_LOAD_SHARE = 1e-6


@dataclass(frozen=True, slots=True)
class _Body:
    """The contact of part k with one fixed body: points and normals from k into it."""

    body: int  # part index, or -1 for the table
    points: npt.NDArray[np.float64]
    normals: npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, eq=False)
class SupportChecker:
    """Support of steps and stability of sub-assemblies of one model, memoised.

    Build it with ``SupportChecker.of``. The memo tables hold results of pure functions of
    the (immutable) geometry and options, so they never need invalidating; one checker
    serves every run of the GA and the exact front of a model.

    Parameters
    ----------
    geometry : SupportGeometry
        Masses, table and contacts.
    deformable : (n,) bool
        Parts that are supported once placed and support nothing.
    options : SupportOptions
        Friction, margin.

    Examples
    --------
    A unit cube on the table (part 0) and another on top of it (part 1):

    >>> import numpy as np
    >>> from asgen.relations.support import ContactSummary
    >>> square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    >>> up = np.tile([0.0, 0, 1], (4, 1))
    >>> geometry = SupportGeometry(
    ...     mass=[1.0, 1.0], centre=[[0.5, 0.5, 0.5], [0.5, 0.5, 1.5]],
    ...     bounds=[[[0, 0, 0], [1, 1, 1]], [[0, 0, 1], [1, 1, 2]]], mass_source=("solid",) * 2,
    ...     table_height=0.0, table_parts=[0],
    ...     table_contacts=(ContactSummary(square, -up, -up),),
    ...     pairs=[[0, 1]], contacts=(ContactSummary(square + [0, 0, 1], up, up),))
    >>> checker = SupportChecker.of(geometry)
    >>> checker.step(1, [0]), checker.step(1, []).supported
    (StepSupport(supported=True, parts=(0,), table=False), False)
    >>> checker.holds([[0, 1], [1, 0]]).holds.tolist()
    [0, 1]
    >>> checker.holds_after([0b00, 0b01]).tolist()  # placing 0 or 1 onto {} and onto {0}
    [[False, True], [False, False]]
    """

    geometry: SupportGeometry
    deformable: npt.NDArray[np.bool_]
    options: SupportOptions
    _bodies: tuple[tuple[_Body, ...], ...] = field(repr=False)
    _table: tuple[_Body | None, ...] = field(repr=False)
    _neighbours: tuple[npt.NDArray[np.int64], ...] = field(repr=False)
    _flat: NeighbourTable = field(repr=False)
    _stability: TableStability = field(repr=False)
    _parts: dict[int, PartBalance] = field(default_factory=dict, repr=False)
    _carriers: dict[tuple[int, int], StepSupport] = field(default_factory=dict, repr=False)
    infer: bool = field(default=True, repr=False)

    @classmethod
    def of(
        cls,
        geometry: SupportGeometry,
        kinds: Iterable[str] | None = None,
        options: SupportOptions | None = None,
        infer: bool = True,
    ) -> SupportChecker:
        """Prepare the contacts of each part with the bodies that may support it.

        Parameters
        ----------
        geometry : SupportGeometry
            The model's support geometry.
        kinds : iterable of str or None
            Part kinds (``Relations.kinds``); parts not ``"rigid"`` are deformable.
            None: all rigid.
        options : SupportOptions or None
            None for the defaults.
        infer : bool
            Decide a part's support from its earlier balances where they prove it
            (``asgen.planning.part_balance``); False solves every balance (a reference).
        """
        n = geometry.n
        kinds = tuple(kinds) if kinds is not None else ("rigid",) * n
        if len(kinds) != n:
            raise PlanError(f"{len(kinds)} part kinds for {n} parts of the support geometry")
        deformable = np.array([kind != "rigid" for kind in kinds], bool)
        bodies: list[list[_Body]] = [[] for _ in range(n)]
        for (i, j), summary in zip(geometry.pairs.tolist(), geometry.contacts, strict=True):
            if len(summary.points) == 0:
                continue
            if not deformable[j]:
                bodies[i].append(_Body(j, summary.points, _weaker(summary, 1.0)))
            if not deformable[i]:
                bodies[j].append(_Body(i, summary.points, _weaker(summary, -1.0)))
        table: list[_Body | None] = [None] * n
        for k, summary in zip(geometry.table_parts.tolist(), geometry.table_contacts, strict=True):
            table[k] = _Body(-1, summary.points, _weaker(summary, 1.0))
        ordered = tuple(tuple(sorted(b, key=lambda body: body.body)) for b in bodies)
        neighbours = tuple(np.array([b.body for b in row], np.int64) for row in ordered)
        options = options if options is not None else SupportOptions()
        return cls(
            geometry,
            readonly(deformable, bool),
            options,
            ordered,
            tuple(table),
            neighbours,
            NeighbourTable.of(neighbours),
            TableStability(geometry, options.margin),
            infer=infer,
        )

    @property
    def n(self) -> int:
        """Number of parts."""
        return self.geometry.n

    @property
    def table(self) -> NeighbourTable:
        """The neighbour lists side by side, and the support flags found so far."""
        return self._flat

    @property
    def stability(self) -> TableStability:
        """Whether sets of placed parts stand on the table."""
        return self._stability

    def neighbours(self, k: int) -> npt.NDArray[np.int64]:
        """Return the rigid parts whose contact may support part k, ascending."""
        return self._neighbours[k]

    def step(self, k: int, placed: Iterable[int]) -> StepSupport:
        """Support of part ``k`` placed onto the parts ``placed``, with what carries it.

        The table is always there. Naming the carriers solves a linear programme per
        ``(k, placed neighbours)`` (memoised); ``supported`` gives the flag alone.
        """
        local = self._local(k, placed)
        key = (k, local)
        found = self._carriers.get(key)
        if found is None:
            found = self._carriers[key] = self._carried(k, local)
        return found

    def supported(self, k: int, placed: Iterable[int]) -> bool:
        """Whether part ``k`` placed onto the parts ``placed`` is supported (memoised)."""
        return self._supported(k, self._local(k, placed))

    def _local(self, k: int, placed: Iterable[int]) -> int:
        """Bit mask over ``neighbours(k)`` of those in ``placed``."""
        if not 0 <= k < self.n:
            raise PlanError(f"part index {k} is out of range for {self.n} parts")
        fixed = set(int(j) for j in placed)
        return sum(1 << b for b, j in enumerate(self._neighbours[k].tolist()) if j in fixed)

    def _supported(self, k: int, local: int) -> bool:
        """Whether k is supported by the neighbours in bit mask ``local`` (memoised).

        A deformable part is once it touches something fixed; a rigid part by its balance,
        decided from earlier balances where they prove it (``PartBalance``).
        """
        if self.deformable[k] and self.options.deformable_supported:
            return local != 0 or self._table[k] is not None
        return self._part(k).supported(local)

    def _part(self, k: int) -> PartBalance:
        """Return the balance of rigid part k over its neighbour masks, built on first use."""
        found = self._parts.get(k)
        if found is None:
            every = (1 << len(self._bodies[k])) - 1
            points, normals, owner = self._contacts(k, every)
            bit = np.searchsorted(self._neighbours[k], owner)
            contacts = PartContacts(
                points,
                normals,
                np.where(owner < 0, -1, bit),
                self.geometry.centre[k],
                self._size(k),
            )
            o = self.options
            found = PartBalance(contacts, o.friction, o.margin, o.cone_edges, self.infer)
            self._parts[k] = found
        return found

    @property
    def solves(self) -> int:
        """Balances solved so far (the rest were decided from them, or memoised)."""
        return sum(part.solves for part in self._parts.values())

    def _contacts(
        self, k: int, local: int
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.int64]]:
        """Points, normals and owners (-1: the table) of k's contacts with fixed bodies."""
        bodies = [b for bit, b in enumerate(self._bodies[k]) if (local >> bit) & 1]
        table = self._table[k]
        if table is not None:
            bodies.append(table)
        if not bodies:
            empty = np.zeros((0, 3))
            return empty, empty, np.zeros(0, np.int64)
        points = np.concatenate([b.points for b in bodies])
        normals = np.concatenate([b.normals for b in bodies])
        owner = np.concatenate([np.full(len(b.points), b.body, np.int64) for b in bodies])
        return points, normals, owner

    def _balance(self, k: int, local: int) -> npt.NDArray[np.float64] | None:
        """Find a balance of k (``balance``); an empty array for a held deformable part."""
        points, normals, owner = self._contacts(k, local)
        if self.deformable[k] and self.options.deformable_supported:
            return np.zeros(0) if len(owner) else None
        if len(owner) == 0:
            return None
        o = self.options
        size = self._size(k)
        centre = self.geometry.centre[k]
        return balance(points, normals, centre, size, o.friction, o.margin, o.cone_edges)

    def _size(self, k: int) -> float:
        bounds = self.geometry.bounds[k]
        return float(np.linalg.norm(bounds[1] - bounds[0])) or 1.0

    def _carried(self, k: int, local: int) -> StepSupport:
        """``StepSupport`` of k: the flag of ``_supported``, the carriers of least force."""
        if not self._supported(k, local):
            return StepSupport(False)
        points, normals, owner = self._contacts(k, local)
        if self.deformable[k] and self.options.deformable_supported:
            parts = tuple(int(j) for j in np.unique(owner) if j >= 0)
            return StepSupport(True, parts, bool((owner < 0).any()))
        o = self.options
        size, centre = self._size(k), self.geometry.centre[k]
        load = least_force_balance(
            points, normals, centre, size, o.friction, o.margin, o.cone_edges
        )
        if load is None:  # at the tolerance's edge: HiGHS disagrees; take the first balance
            load = self._balance(k, local)
        if load is None:  # pragma: no cover - _supported found a balance
            return StepSupport(True)
        carrying = np.unique(owner[load > _LOAD_SHARE * max(float(load.sum()), 1e-300)])
        parts = tuple(int(j) for j in carrying if j >= 0)
        return StepSupport(True, parts, bool((carrying < 0).any()))

    def supported_after(self, masks: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(L, n) bool``: part k is supported when placed onto placed set ``masks[l]``.

        ``masks`` are ``(L,) int64`` bit masks of placed parts (bit j: part j; at most 62
        parts), as the exact front's dynamic programme keeps them. Entries where k is in
        the mask are computed as if it were not.
        """
        m = np.asarray(masks, np.int64).reshape(-1)
        flat = self._flat
        return self._supported_rows((m[:, None] >> flat.neighbour[None, :]) & 1 == 1)

    def _table_flags(self, index: npt.NDArray[np.int64]) -> npt.NDArray[np.int8]:
        """Return the flags at ``index`` of the neighbour table, solving the unknown ones."""
        flat = self._flat
        found = flat.flags[index]
        if (found < 0).any():
            small = np.flatnonzero(flat.small)
            for at in np.unique(index[found < 0]).tolist():
                k = int(small[np.searchsorted(flat.offset[small], at, side="right") - 1])
                flat.flags[at] = self._supported(k, at - int(flat.offset[k]))
            found = flat.flags[index]
        return found

    def supported_masks(self, parts: npt.ArrayLike, masks: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(m,) bool``: part ``parts[l]`` supported with its neighbours in ``masks[l]`` placed.

        ``masks`` are bit masks over each part's ``neighbours`` (at most ``MASK_BITS`` of them).
        """
        k = np.asarray(parts, np.int64).reshape(-1)
        local = np.asarray(masks, np.int64).reshape(-1)
        flat = self._flat
        out = np.zeros(len(k), bool)
        small = flat.small[k]
        if small.any():
            out[small] = self._table_flags(flat.offset[k[small]] + local[small]) == 1
        for part in np.unique(k[~small]).tolist():  # the few parts with many neighbours
            rows = np.flatnonzero(k == part)
            masks_of, inverse = np.unique(local[rows], return_inverse=True)
            flags = np.array([self._supported(part, m) for m in masks_of.tolist()], bool)
            out[rows] = flags[inverse.reshape(-1)]
        return out

    def _supported_rows(self, bits: npt.NDArray[np.bool_]) -> npt.NDArray[np.bool_]:
        """``(r, n)`` supported flags from placed flags ``(r, D)`` of the flat neighbour list."""
        flat = self._flat
        out = np.zeros((len(bits), self.n), bool)
        keys = flat.keys(bits)
        keyed = np.flatnonzero(flat.degree <= MASK_BITS)
        if len(keyed):
            parts = np.broadcast_to(keyed, (len(bits), len(keyed)))
            flags = self.supported_masks(parts.reshape(-1), keys[:, keyed].reshape(-1))
            out[:, keyed] = flags.reshape(len(bits), len(keyed))
        for k in np.flatnonzero(flat.degree > MASK_BITS).tolist():  # masks past int64
            rows, inverse = np.unique(bits[:, flat.part == k], axis=0, return_inverse=True)
            locals_ = [sum(1 << b for b, on in enumerate(row) if on) for row in rows.tolist()]
            flags = np.array([self._supported(k, local) for local in locals_], bool)
            out[:, k] = flags[inverse.reshape(-1)]
        return out

    def stable_after(self, masks: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(L, n) bool``: the placed set ``masks[l]`` plus part k stands on the table."""
        return self._stability.after(masks)

    def holds_after(self, masks: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """``(L, n) bool``: placing part k onto placed set ``masks[l]`` needs a hold.

        The transition cost of the exact front's dynamic programme: ``~supported_after |
        ~stable_after``. Placing the first part onto the empty set (mask 0) needs a hold
        unless it stands on the table (see the class example).
        """
        return ~self.supported_after(masks) | ~self.stable_after(masks)

    def holds(self, orders: npt.ArrayLike) -> Holds:
        """Count the holds of a population of orders ``(p, n)``; see ``count_holds``."""
        o = np.atleast_2d(np.asarray(orders, np.int64))
        n = o.shape[1]
        if n != self.n or not np.array_equal(
            np.sort(o, axis=1), np.broadcast_to(np.arange(n), o.shape)
        ):
            raise PlanError(f"orders must be (p, {self.n}) permutations, got shape {o.shape}")
        position = np.empty_like(o)
        np.put_along_axis(position, o, np.arange(n)[None, :], axis=1)
        flat = self._flat
        before = position[:, flat.neighbour] < position[:, flat.part]
        supported = np.take_along_axis(self._supported_rows(before), o, axis=1)
        stable = self._stability.of_orders(o)
        holds = (~supported | ~stable).sum(axis=1)
        return Holds(holds, supported, stable)

    def would_support(self, k: int, placed: Iterable[int]) -> tuple[int, ...]:
        """Parts that, placed before k as well, would make it supported.

        The unplaced rigid neighbours of k each of which alone makes it supported; if there
        is none, all of them when together they do; else ``()``: nothing it touches
        supports it (it needs a fixture, or friction).
        """
        fixed = set(int(j) for j in placed)
        missing = [int(j) for j in self._neighbours[k] if int(j) not in fixed]
        single = tuple(j for j in missing if self.supported(k, fixed | {j}))
        if single:
            return single
        if missing and self.supported(k, fixed | set(missing)):
            return tuple(missing)
        return ()


def _weaker(summary: ContactSummary, sense: float) -> npt.NDArray[np.float64]:
    """Pick per point the normal whose reaction pushes the part up less (larger z).

    The two normals are taken ``sense`` times, oriented from the part into the body.
    """
    own, other = sense * summary.normals, sense * summary.other_normals
    return np.where((own[:, 2] >= other[:, 2])[:, None], own, other) + 0.0


def count_holds(orders: npt.ArrayLike, checker: SupportChecker) -> Holds:
    """Count the steps that need a hold in each of a population of orders.

    Parameters
    ----------
    orders : (p, n) int
        Permutations of the parts (a single ``(n,)`` order is a population of one).
    checker : SupportChecker
        The model's support checker (memoised across calls).

    Returns
    -------
    Holds
        ``holds (p,)``, and per step ``supported`` and ``stable``.
    """
    return checker.holds(orders)
