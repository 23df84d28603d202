"""The four genetic operators over chromosomes ``(order, dirs)``, as batch kernels.

Every kernel takes ``b`` parents as ``orders (b, n)``, ``dirs (b, n)`` and returns ``b``
children of the same shape; a direction gene always travels with its part (except the one
gene mutation resamples). Each offspring comes from exactly one operator, chosen with the
paper's rates (``vary``).

References
----------
Kiyokawa et al., Table "GA parameters used in our experiments" (rates 0.2, 0.1, 0.35, 0.35);
Tariki et al. (2020) for the operators.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from asgen.errors import PlanError

IntArray = npt.NDArray[np.int64]

CROSSOVER, MUTATION, CUT_AND_PASTE, BREAK_AND_JOIN = 0, 1, 2, 3
OPERATORS: tuple[str, ...] = ("crossover", "mutation", "cut-and-paste", "break-and-join")


def _rearrange(orders: IntArray, dirs: IntArray, source: IntArray) -> tuple[IntArray, IntArray]:
    """Children whose position t holds the parent's gene at ``source[:, t]``."""
    return (np.take_along_axis(orders, source, axis=1), np.take_along_axis(dirs, source, axis=1))


def order_crossover(
    orders: IntArray,
    dirs: IntArray,
    other_orders: IntArray,
    other_dirs: IntArray,
    rng: np.random.Generator,
) -> tuple[IntArray, IntArray]:
    """Order crossover (OX): one child per pair of parents.

    The child keeps a random contiguous segment of the first parent in place; the remaining
    positions, starting after the segment and wrapping round, take the other parts in the
    order they appear in the second parent (also read from after the segment). Each part
    brings its direction gene from the parent it came from.

    Parameters
    ----------
    orders, dirs : (b, n) int
        First parents.
    other_orders, other_dirs : (b, n) int
        Second parents.
    rng : numpy.random.Generator
        Draws the segment of each pair.

    Returns
    -------
    orders, dirs : (b, n) int
        The children.

    Examples
    --------
    Parts 2, 3, 4 stay in place; the rest follow the second parent's order, read and written
    from position 5 on, wrapping round:

    >>> import numpy as np
    >>> first = np.array([[0, 1, 2, 3, 4, 5, 6]])
    >>> second = np.array([[6, 5, 4, 3, 2, 1, 0]])
    >>> class Fixed:  # a stand-in generator whose draws put the cuts at 2 and 5
    ...     def random(self, shape):
    ...         return np.array([[1, 1, 0.0, 1, 1, 0.1, 1, 1]])
    >>> child, child_dirs = order_crossover(first, first * 0, second, second * 0 + 1, Fixed())
    >>> child.tolist(), child_dirs.tolist()
    ([[6, 5, 2, 3, 4, 1, 0]], [[1, 1, 0, 0, 0, 1, 1]])
    """
    b, n = orders.shape
    if n < 2 or b == 0:
        return orders.copy(), dirs.copy()
    cuts = np.sort(np.argsort(rng.random((b, n + 1)), axis=1)[:, :2], axis=1)
    start, stop = cuts[:, :1], cuts[:, 1:]
    positions = np.arange(n)[None, :]
    in_segment = (positions >= start) & (positions < stop)  # by position, first parent
    rows = np.arange(b)[:, None]
    kept = np.zeros((b, n), bool)  # by part
    kept[rows, orders] = in_segment
    # read the second parent and fill the child both from just after the segment
    rotated = (positions + stop) % n
    from_other = np.take_along_axis(other_orders, rotated, axis=1)
    other_dir_by_part = np.empty_like(other_dirs)
    other_dir_by_part[rows, other_orders] = other_dirs
    source = np.take_along_axis(
        from_other, np.argsort(kept[rows, from_other], axis=1, kind="stable"), axis=1
    )
    target = np.take_along_axis(
        rotated,
        np.argsort(np.take_along_axis(in_segment, rotated, axis=1), axis=1, kind="stable"),
        axis=1,
    )
    fill = positions < (n - (stop - start))
    child = orders.copy()
    child_dirs = dirs.copy()
    r = np.broadcast_to(rows, (b, n))[fill]
    child[r, target[fill]] = source[fill]
    child_dirs[r, target[fill]] = other_dir_by_part[r, source[fill]]
    return child, child_dirs


def mutate(orders: IntArray, dirs: IntArray, rng: np.random.Generator) -> tuple[IntArray, IntArray]:
    """Mutation: resample one direction gene, or swap two genes, with equal chance.

    The resampled direction always differs from the old one; a swap exchanges two parts
    together with their directions. With one part only the direction is resampled.

    Parameters
    ----------
    orders, dirs : (b, n) int
        Parents.
    rng : numpy.random.Generator
        Draws the kind of mutation and its positions.

    Returns
    -------
    orders, dirs : (b, n) int
        The children.
    """
    b, n = orders.shape
    child, child_dirs = orders.copy(), dirs.copy()
    if b == 0:
        return child, child_dirs
    rows = np.arange(b)
    swap = rng.random(b) < 0.5 if n >= 2 else np.zeros(b, bool)
    at = rng.integers(0, n, size=(b,))
    other = (at + rng.integers(1, max(n, 2), size=(b,))) % n  # a different position when n >= 2
    new_dir = (dirs[rows, at] + rng.integers(1, 6, size=(b,))) % 6
    child_dirs[rows[~swap], at[~swap]] = new_dir[~swap]
    s, i, j = rows[swap], at[swap], other[swap]
    child[s, i], child[s, j] = orders[s, j], orders[s, i]
    child_dirs[s, i], child_dirs[s, j] = dirs[s, j], dirs[s, i]
    return child, child_dirs


def cut_and_paste(
    orders: IntArray, dirs: IntArray, rng: np.random.Generator
) -> tuple[IntArray, IntArray]:
    """Cut-and-paste: move a random contiguous block of genes to another place.

    The block has 1 to ``n - 1`` genes and always lands at a different start position;
    the other genes keep their relative order.

    Parameters
    ----------
    orders, dirs : (b, n) int
        Parents.
    rng : numpy.random.Generator
        Draws block length, block start and the new start.

    Returns
    -------
    orders, dirs : (b, n) int
        The children.

    Examples
    --------
    >>> import numpy as np
    >>> child, _ = cut_and_paste(np.array([[0, 1, 2, 3, 4]]), np.zeros((1, 5), np.int64),
    ...                          np.random.default_rng(1))
    >>> sorted(child[0].tolist()) == [0, 1, 2, 3, 4], child[0].tolist() != [0, 1, 2, 3, 4]
    (True, True)
    """
    b, n = orders.shape
    if n < 2 or b == 0:
        return orders.copy(), dirs.copy()
    length = rng.integers(1, n, size=(b, 1))  # 1 .. n-1
    slots = n - length + 1  # possible block starts, >= 2
    start = (rng.random((b, 1)) * slots).astype(np.int64)
    new_start = (start + 1 + (rng.random((b, 1)) * (slots - 1)).astype(np.int64)) % slots
    x = np.arange(n)[None, :]
    in_block = (x >= start) & (x < start + length)
    rest = np.where(x < start, x, x - length)  # rank among the genes outside the block
    key = np.where(
        in_block, new_start + (x - start), np.where(rest < new_start, rest, rest + length)
    )
    return _rearrange(orders, dirs, np.argsort(key, axis=1))


def break_and_join(
    orders: IntArray, dirs: IntArray, rng: np.random.Generator
) -> tuple[IntArray, IntArray]:
    """Break-and-join: cut the chromosome once and swap the two halves.

    Parameters
    ----------
    orders, dirs : (b, n) int
        Parents.
    rng : numpy.random.Generator
        Draws the cut (1 .. n-1).

    Returns
    -------
    orders, dirs : (b, n) int
        The children.

    Examples
    --------
    >>> import numpy as np
    >>> child, _ = break_and_join(np.array([[0, 1, 2, 3]]), np.zeros((1, 4), np.int64),
    ...                           np.random.default_rng(0))
    >>> child.tolist()  # cut after 3 genes
    [[3, 0, 1, 2]]
    """
    b, n = orders.shape
    if n < 2 or b == 0:
        return orders.copy(), dirs.copy()
    cut = rng.integers(1, n, size=(b, 1))
    return _rearrange(orders, dirs, (np.arange(n)[None, :] + cut) % n)


def choose_operators(
    k: int, rates: tuple[float, float, float, float], rng: np.random.Generator
) -> IntArray:
    """Draw the operator of each of ``k`` offspring, ``(k,) int`` in 0..3, with ``rates``."""
    r = np.asarray(rates, dtype=float)
    if r.shape != (4,) or (r < 0).any() or abs(r.sum() - 1) > 1e-9:
        raise PlanError(f"operator rates must be 4 non-negative numbers summing to 1, got {rates}")
    return np.minimum(np.searchsorted(np.cumsum(r), rng.random(k), side="right"), 3)


def vary(
    orders: IntArray,
    dirs: IntArray,
    first: IntArray,
    second: IntArray,
    rates: tuple[float, float, float, float],
    rng: np.random.Generator,
) -> tuple[IntArray, IntArray, IntArray]:
    """Make one offspring per entry of ``first``, each by exactly one operator.

    Parameters
    ----------
    orders, dirs : (p, n) int
        The population.
    first : (k,) int
        Parent of each offspring (the first parent for crossover).
    second : (k,) int
        Second parent, used by crossover only.
    rates : tuple of 4 float
        Chances of crossover, mutation, cut-and-paste, break-and-join.
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    orders, dirs : (k, n) int
        The offspring.
    operator : (k,) int
        The operator that made each (index into ``OPERATORS``).
    """
    k = len(first)
    operator = choose_operators(k, rates, rng)
    child = orders[first].copy()
    child_dirs = dirs[first].copy()
    for op in range(4):
        sel = np.nonzero(operator == op)[0]
        if len(sel) == 0:
            continue
        a, da = orders[first[sel]], dirs[first[sel]]
        if op == CROSSOVER:
            out = order_crossover(a, da, orders[second[sel]], dirs[second[sel]], rng)
        elif op == MUTATION:
            out = mutate(a, da, rng)
        elif op == CUT_AND_PASTE:
            out = cut_and_paste(a, da, rng)
        else:
            out = break_and_join(a, da, rng)
        child[sel], child_dirs[sel] = out
    return child, child_dirs, operator
