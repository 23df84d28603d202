"""Random but geometry-like ``Relations`` for tests and benchmarks, deterministic from ``rng``.

A product is built part by part from axis-aligned boxes on an integer grid: each new part
arrives along one of the six directions (mostly ``-z``, coming down) and stops against the
face of an earlier part, its *parent*; it must not overlap any box already placed and must be
able to leave again the way it came. ``free`` then follows from box sweeps, so the identity
``free[d, i, j] == free[opposite(d), j, i]`` holds by construction, and the build order is a
feasible, connected sequence. Some parent-child pairs become insertions (the child into the
parent, or the parent into the child as a sleeve put over a peg): the inserted part is then
blocked laterally relative to the other. Part labels are shuffled at the end, so index order
is not a plan.

Examples
--------
>>> import numpy as np
>>> rel = random_relations(8, np.random.default_rng(0))
>>> rel.n, rel.names[0]
(8, 'part00')
>>> bool((rel.C == rel.C.T).all())
True
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt

from asgen.errors import RelationsError
from asgen.relations.values import Relations

_DIRECTION_WEIGHTS = np.array([0.1, 0.1, 0.1, 0.1, 0.05, 0.55])  # +x -x +y -y +z -z
_MAX_TRIES = 200


def box_free(lo: npt.ArrayLike, hi: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """Return ``free (6, n, n) bool`` of axis-aligned boxes with disjoint interiors.

    Box i translated along direction d hits box j iff j lies ahead of i along d's axis and
    their projections across that axis overlap with positive area (touching is allowed).

    Parameters
    ----------
    lo, hi : (n, 3) int or float
        Lower and upper corners.

    Examples
    --------
    >>> free = box_free([[0, 0, 0], [0, 0, 1]], [[1, 1, 1], [1, 1, 2]])  # 1 sits on 0
    >>> free[4, 0, 1], free[5, 1, 0], free[0, 0, 1]
    (np.False_, np.False_, np.True_)
    """
    lo = np.asarray(lo)
    hi = np.asarray(hi)
    n = len(lo)
    # overlap[a, i, j]: open intervals of i and j on axis a overlap
    overlap = (lo.T[:, :, None] < hi.T[:, None, :]) & (lo.T[:, None, :] < hi.T[:, :, None])
    free = np.ones((6, n, n), bool)
    for a in range(3):
        across = overlap[[b for b in range(3) if b != a]].all(axis=0)
        ahead = lo[None, :, a] >= hi[:, None, a]  # j ahead of i along +a
        behind = hi[None, :, a] <= lo[:, None, a]
        free[2 * a] = ~(across & ahead)
        free[2 * a + 1] = ~(across & behind)
    free[:, np.arange(n), np.arange(n)] = True
    return free


def box_contact(lo: npt.ArrayLike, hi: npt.ArrayLike) -> npt.NDArray[np.bool_]:
    """Return ``contact (n, n) bool``: boxes sharing a face patch of positive area.

    Examples
    --------
    >>> box_contact([[0, 0, 0], [0, 0, 1], [5, 5, 5]], [[1, 1, 1], [1, 1, 2], [6, 6, 6]]).tolist()
    [[False, True, False], [True, False, False], [False, False, False]]
    """
    lo = np.asarray(lo)
    hi = np.asarray(hi)
    n = len(lo)
    overlap = (lo.T[:, :, None] < hi.T[:, None, :]) & (lo.T[:, None, :] < hi.T[:, :, None])
    contact = np.zeros((n, n), bool)
    for a in range(3):
        across = overlap[[b for b in range(3) if b != a]].all(axis=0)
        touch = (hi[:, None, a] == lo[None, :, a]) | (lo[:, None, a] == hi[None, :, a])
        contact |= across & touch
    contact[np.arange(n), np.arange(n)] = False
    return contact


def _place(
    lo: npt.NDArray[np.int64], hi: npt.NDArray[np.int64], k: int, rng: np.random.Generator
) -> tuple[int, int, npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Find a parent, direction and box for part k that fits and can leave the way it came."""
    for _ in range(_MAX_TRIES):
        parent = int(rng.integers(k))
        d = int(rng.choice(6, p=_DIRECTION_WEIGHTS))
        a, moving_up = d // 2, d % 2 == 0
        size = rng.integers(1, 5, size=3)
        box_lo = np.empty(3, np.int64)
        for b in range(3):
            if b != a:  # a face patch of positive area on the parent
                box_lo[b] = rng.integers(lo[parent, b] - size[b] + 1, hi[parent, b])
        # arriving along +a it stops below the parent; along -a it stops on top
        box_lo[a] = lo[parent, a] - size[a] if moving_up else hi[parent, a]
        box_hi = box_lo + size
        inside = (box_lo[None] < hi[:k]) & (lo[:k] < box_hi[None])
        if inside.all(axis=1).any():
            continue
        free = box_free(np.vstack([lo[:k], box_lo]), np.vstack([hi[:k], box_hi]))
        if free[d ^ 1, k, :k].all():
            return parent, d, box_lo, box_hi
    raise RelationsError(f"could not place synthetic part {k} after {_MAX_TRIES} tries")


def random_relations(
    n: int,
    rng: np.random.Generator,
    *,
    insertion_rate: float = 0.3,
    up: str = "+z",
) -> Relations:
    """Return relations of a random product of ``n`` box parts that has a feasible sequence.

    Parameters
    ----------
    n : int
        Number of parts, at least 1.
    rng : numpy.random.Generator
        The only source of randomness.
    insertion_rate : float
        Probability that a part and its parent form an insertion pair (axis: the arrival
        axis; the inserted part is blocked in the four lateral directions relative to the other).
    up : str
        The frame's up axis (recorded only).

    Returns
    -------
    Relations
        ``C`` is 3..6 for face contacts and 8..10 for insertion pairs, 0 elsewhere.
        The (hidden, shuffled) build order with its arrival directions is feasible and
        connected.

    Examples
    --------
    >>> import numpy as np
    >>> a = random_relations(12, np.random.default_rng(3))
    >>> b = random_relations(12, np.random.default_rng(3))
    >>> bool((a.free == b.free).all() and (a.C == b.C).all())
    True
    """
    if n < 1:
        raise RelationsError(f"a synthetic product needs at least 1 part, got {n}")
    if not 0.0 <= insertion_rate <= 1.0:
        raise RelationsError(f"insertion_rate must lie in [0, 1], got {insertion_rate}")
    lo = np.zeros((n, 3), np.int64)
    hi = np.zeros((n, 3), np.int64)
    hi[0] = rng.integers(2, 7, size=3)
    parents = np.full(n, -1)
    arrival = np.full(n, -1)
    for k in range(1, n):
        parents[k], arrival[k], lo[k], hi[k] = _place(lo, hi, k, rng)
    free = box_free(lo, hi)
    contact = box_contact(lo, hi)
    C = np.where(contact, rng.integers(3, 7, size=(n, n)), 0)
    insertion = np.zeros((n, n), bool)
    axis = np.full((n, n), -1)
    for k in range(1, n):
        if rng.random() >= insertion_rate:
            continue
        p, a = int(parents[k]), int(arrival[k]) // 2
        peg, hole = (k, p) if rng.random() < 0.5 else (p, k)
        insertion[peg, hole] = True
        axis[peg, hole] = a
        lateral = [d for d in range(6) if d // 2 != a]
        free[lateral, peg, hole] = False
        free[np.array(lateral) ^ 1, hole, peg] = False
        C[peg, hole] = C[hole, peg] = rng.integers(8, 11)
    C = np.triu(C, 1) + np.triu(C, 1).T
    perm = rng.permutation(n)  # new label of old part i is perm[i]
    inv = np.argsort(perm)
    rel = Relations.from_matrices(
        [f"part{i:02d}" for i in range(n)],
        free[:, inv][:, :, inv],
        C=C[inv][:, inv],
        insertion=insertion[inv][:, inv],
        up=up,
    )
    return replace(rel, insertion_axis=axis[inv][:, inv])


def lock_parts(
    relations: Relations, parts: tuple[int, ...] | list[int], rng: np.random.Generator
) -> Relations:
    """Return a copy of ``relations`` in which ``parts`` lock each other.

    For every member k and direction d, one other member j (chosen by ``rng``) is made to
    block k: ``free[d, k, j] = free[opposite(d), j, k] = False``. No member can then leave the
    others, so no sequence exists. The members are also put in contact (``C`` 5) where they
    were not, as locking parts touch.

    Parameters
    ----------
    relations : Relations
        The product to modify.
    parts : sequence of int
        At least two distinct part indices.
    rng : numpy.random.Generator
        Chooses the blocking member of each (part, direction).

    Examples
    --------
    >>> import numpy as np
    >>> rel = random_relations(6, np.random.default_rng(1))
    >>> locked = lock_parts(rel, [1, 4], np.random.default_rng(2))
    >>> bool(locked.free[:, 1, 4].any() or locked.free[:, 4, 1].any())
    False
    """
    members = np.array(sorted(set(int(k) for k in parts)), dtype=np.int64)
    if len(members) < 2 or len(members) != len(parts):
        raise RelationsError(f"a lock needs at least two distinct parts, got {list(parts)}")
    if members.min() < 0 or members.max() >= relations.n:
        raise RelationsError(f"lock parts {list(parts)} outside 0..{relations.n - 1}")
    free = relations.free.copy()
    for k in members:
        others = members[members != k]
        blockers = rng.choice(others, size=6)
        for d in range(6):
            free[d, k, blockers[d]] = False
            free[d ^ 1, blockers[d], k] = False
    C = relations.C.copy()
    block = np.ix_(members, members)
    C[block] = np.where(C[block] > 0, C[block], 5)
    C[members, members] = 0
    contact = C > 0
    return replace(relations, free=free, C=C, contact=contact)


BENCHMARK_SEEDS: dict[int, int] = {10: 289, 11: 272, 12: 40, 13: 71, 14: 83}
"""Seeds of ``benchmark_instances``: for each size, the seed in 0..299 (insertion rate 0.5)
whose exact front has the most points (4, 5, 4, 4, 5), so the GA has trade-offs to find."""


def benchmark_instances(sizes: tuple[int, ...] | range = range(10, 15)) -> tuple[Relations, ...]:
    """Return the fixed synthetic instances for GA-versus-exact comparisons, one per size.

    Instance of size n is ``random_relations(n, default_rng(seed), insertion_rate=0.5)``
    with ``seed = BENCHMARK_SEEDS[n]`` for 10..14 parts, else ``1000 * n``.

    Examples
    --------
    >>> [rel.n for rel in benchmark_instances()]
    [10, 11, 12, 13, 14]
    """
    return tuple(
        random_relations(
            n, np.random.default_rng(BENCHMARK_SEEDS.get(n, 1000 * n)), insertion_rate=0.5
        )
        for n in sizes
    )
