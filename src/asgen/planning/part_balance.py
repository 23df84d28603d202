"""Support of one part over the subsets of its placed neighbours, with as few solves as can be.

Whether part k is supported (``asgen.planning.balance``) depends on which of its neighbours are
placed: a bit mask ``local`` over ``SupportChecker.neighbours(k)``, the table always there.
The GA asks it for thousands of masks per part, and each answer is a non-negative least
squares solve (about a millisecond). Two facts answer most masks without solving:

Monotone
    Placing one more neighbour only adds contact forces, so a part supported by the
    neighbours in ``local`` is supported by every superset of ``local``, and a part not
    supported by them is not supported by any subset. ``PartBalance`` keeps the smallest
    known supporting masks and the largest known failing ones, and decides a mask that
    contains one of the first or lies inside one of the second.

Certificates
    A solve says more than its mask. A balance names the neighbours that carry load: that
    smaller mask supports the part too. A failed balance ends with a residual wrench ``r``
    (the weight the contacts cannot carry) with ``a . r <= 0`` for every contact force ``a``
    of the mask (the optimality conditions of NNLS): a Farkas certificate. Every other
    neighbour whose contact forces all satisfy ``a . r < 0`` cannot help either (adding its
    forces leaves the least-squares optimum where it is), so the mask with all of them
    added fails too.

The columns of the balance matrices are built once per part for all its contacts, in the
order ``balance`` builds them (neighbours ascending, then the table); a mask selects its
columns. So a solved mask gets exactly the numbers ``balance`` would give it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from asgen.planning.balance import balance_blocks, least_force_balance, nnls_balances

#: A neighbour joins a failing mask when its forces have ``a . r`` below ``-_CERTAIN * |a| |r|``:
#: strictly against the residual, so that rounding cannot turn the certificate.
_CERTAIN = 1e-9
#: The upward force below which a contact cannot carry weight (as ``balance``).
_LIFT = 1e-9


@dataclass(frozen=True, slots=True)
class PartContacts:
    """The contacts of one part with the bodies that may support it.

    Parameters
    ----------
    points, normals : (q, 3) float
        Contact points and normals from the part into the bodies; the neighbours' contacts
        first, in neighbour order, then the table's.
    owner : (q,) int
        Per point: the neighbour's bit (0, 1, ...) in a mask, or -1 for the table.
    centre : (3,) float
        The part's centre of mass.
    size : float
        Its length scale (``balance``).
    """

    points: npt.NDArray[np.float64]
    normals: npt.NDArray[np.float64]
    owner: npt.NDArray[np.int64]
    centre: npt.NDArray[np.float64]
    size: float


@dataclass(eq=False, slots=True)
class PartBalance:
    """Whether one rigid part is supported, for masks of its placed neighbours (memoised).

    Parameters
    ----------
    contacts : PartContacts
        The part's contacts with every neighbour and the table.
    friction, margin : float
        As ``SupportOptions``.
    cone_edges : int
        Edges of each friction pyramid.
    infer : bool
        Decide masks from earlier solves where they can be (module docstring); False solves
        every mask (the reference the tests compare with).

    Examples
    --------
    A unit block on a floor (the table) beside a wall (neighbour 0), centre over the floor:
    the floor alone carries it, so every mask is supported, decided by one solve.

    >>> import numpy as np
    >>> points = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0.5, 0.5]])
    >>> normals = np.array([[0.0, 0, -1]] * 4 + [[1.0, 0, 0]])
    >>> contacts = PartContacts(
    ...     points, normals, np.array([-1, -1, -1, -1, 0]), np.array([0.5, 0.5, 0.5]), 1.0)
    >>> part = PartBalance(contacts, 0.0, 0.01, 8)
    >>> part.supported(0b0), part.supported(0b1), part.solves
    (True, True, 1)
    """

    contacts: PartContacts
    friction: float
    margin: float
    cone_edges: int
    infer: bool = True
    solves: int = 0
    _columns: npt.NDArray[np.int64] = field(init=False, repr=False)
    _blocks: npt.NDArray[np.float64] | None = field(init=False, repr=False)
    _memo: dict[int, bool] = field(init=False, repr=False, default_factory=dict)
    _supporting: list[int] = field(init=False, repr=False, default_factory=list)
    _failing: list[int] = field(init=False, repr=False, default_factory=list)

    def __post_init__(self) -> None:
        c = self.contacts
        edges = self.cone_edges if self.friction > 0 else 1
        self._columns = np.repeat(c.owner, edges)
        blocks = balance_blocks(
            c.points, c.normals, c.centre, c.size, self.friction, self.margin, self.cone_edges
        )
        self._blocks = None if blocks is None else np.stack(blocks)

    def supported(self, local: int) -> bool:
        """Whether the part is supported with the neighbours in bit mask ``local`` placed."""
        found = self._memo.get(local)
        if found is not None:
            return found
        if self.infer:
            if any(s & ~local == 0 for s in self._supporting):
                found = self._memo[local] = True
                return found
            if any(local & ~f == 0 for f in self._failing):
                found = self._memo[local] = False
                return found
        found = self._memo[local] = self._solve(local)
        return found

    def _solve(self, local: int) -> bool:
        """Solve the balance of ``local``, and keep what it proves about other masks."""
        self.solves += 1
        owner = self._columns
        placed = _placed(owner, local)
        blocks = self._blocks
        if blocks is None or not placed.any() or blocks[0, 2, placed].max() <= _LIFT:
            self._fail(local, None)  # nothing placed can push it up
            return False
        solved = nnls_balances(blocks[:, :, placed])
        if solved is None:  # iteration limit: the linear programme decides, alone
            return self._by_linear_programme(local)
        weights, failed = solved
        if failed is not None:
            self._fail(local, (blocks[failed[0]], failed[1]))
            return False
        carrying = np.zeros(len(owner), bool)
        for x in weights:
            carrying[np.flatnonzero(placed)[x > 0]] = True
        self._support(_mask(owner[carrying & (owner >= 0)]))
        return True

    def _by_linear_programme(self, local: int) -> bool:
        c = self.contacts
        keep = _placed(c.owner, local)
        load = least_force_balance(
            c.points[keep], c.normals[keep], c.centre, c.size,
            self.friction, self.margin, self.cone_edges,
        )  # fmt: skip
        (self._supporting if load is not None else self._failing).append(local)
        return load is not None

    def _support(self, mask: int) -> None:
        """Keep ``mask`` as supporting; drop the known supporting masks that contain it."""
        self._supporting[:] = [s for s in self._supporting if s & ~mask != 0]
        self._supporting.append(mask)

    def _fail(
        self,
        local: int,
        certificate: tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None,
    ) -> None:
        """Keep the largest failing mask that a failed solve proves.

        ``certificate``: the failing centre's full block ``(6, columns)`` and its residual
        (module docstring); None when nothing placed lifts the part, so that every
        neighbour whose forces do not lift it either can join.
        """
        owner = self._columns
        blocks = self._blocks
        if certificate is None:
            against = np.ones(len(owner), bool) if blocks is None else blocks[0, 2] <= _LIFT
        else:
            full, residual = certificate
            scale = np.linalg.norm(full, axis=0) * float(np.linalg.norm(residual))
            against = residual @ full < -_CERTAIN * scale
        neighbour = owner >= 0
        mask = local | (_mask(owner[neighbour]) & ~_mask(owner[neighbour & ~against]))
        self._failing[:] = [f for f in self._failing if f & ~mask != 0]
        self._failing.append(mask)


def _placed(owner: npt.NDArray[np.int64], local: int) -> npt.NDArray[np.bool_]:
    """Per column: its body is the table (-1) or a neighbour placed in mask ``local``."""
    bits = [(local >> b) & 1 == 1 for b in range(int(owner.max(initial=-1)) + 1)]
    return (owner < 0) | np.array([False, *bits])[owner + 1]


def _mask(bits: npt.NDArray[np.int64]) -> int:
    """Return the bit mask with the given bits set."""
    out = 0
    for b in set(bits.tolist()):
        out |= 1 << int(b)
    return out
