"""The interference-guided initial population (Tariki et al.)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from asgen.errors import PlanError
from asgen.relations.values import Relations


def initial_population(
    relations: Relations,
    p: int,
    rng: np.random.Generator,
    connected: bool = True,
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]]:
    """Build ``p`` chromosomes by interference-guided construction.

    Each chromosome is built step by step: pick a random remaining part that has a direction
    free against everything placed so far, whose predecessors (``precedence``) are all placed
    (and, under the connected rule, touches a placed part), with a random such direction.
    When no remaining part qualifies, append a random remaining part with a random
    direction; that chromosome is then infeasible. All ``p`` chromosomes are built together
    (a loop over the ``n`` steps only).

    Parameters
    ----------
    relations : Relations
        ``free``, ``contact`` and ``precedence`` are used.
    p : int
        Number of chromosomes.
    rng : numpy.random.Generator
        The only source of randomness.
    connected : bool
        Also require each part after the first to touch a placed part.

    Returns
    -------
    orders : (p, n) int
        Part indices in assembly order.
    dirs : (p, n) int
        Direction index of each step.

    Examples
    --------
    >>> import numpy as np
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[5, 1, 0] = free[4, 0, 1] = False  # the lid (1) can only go on from above
    >>> rel = Relations.from_matrices(["base", "lid"], free, C=[[0, 5], [5, 0]])
    >>> orders, dirs = initial_population(rel, 3, np.random.default_rng(0))
    >>> orders.shape, bool((dirs[orders[:, 1] == 1, 1] != 4).all())
    ((3, 2), True)

    References
    ----------
    Tariki et al. (2020), chromosome initialisation, as used by Kiyokawa et al.
    """
    if p < 1:
        raise PlanError(f"population size must be at least 1, got {p}")
    n = relations.n
    rows = np.arange(p)
    # out_bits[i, j]: bit d set when part i, assembled along d, could be taken back out past
    # part j (free[opposite(d), i, j]); ok[b, i]: the directions free for i against all placed
    weights = (1 << np.arange(6)).astype(np.uint8)
    out_bits = np.tensordot(weights, relations.free[np.arange(6) ^ 1].astype(np.uint8), axes=1)
    out_bits = out_bits.astype(np.uint8)
    ok = np.full((p, n), 63, np.uint8)
    placed = np.zeros((p, n), bool)
    touch = np.zeros((p, n), bool)
    orders = np.empty((p, n), np.int64)
    dirs = np.empty((p, n), np.int64)
    bit = (1 << np.arange(6)).astype(np.uint8)
    waiting = np.broadcast_to(relations.precedence.sum(axis=0), (p, n)).astype(np.int64)
    for k in range(n):
        candidate = (ok != 0) & ~placed & (waiting == 0)
        if connected and k > 0:
            candidate &= touch
        has = np.asarray(candidate.any(axis=1), dtype=bool)
        allowed = np.where(has[:, None], candidate, ~placed)
        part = np.where(allowed, rng.random((p, n)), -1.0).argmax(axis=1)
        free_dirs = np.where(has, ok[rows, part], 63).astype(np.uint8)
        dir_allowed = (free_dirs[:, None] & bit[None, :]) != 0
        direction = np.where(dir_allowed, rng.random((p, 6)), -1.0).argmax(axis=1)
        orders[:, k] = part
        dirs[:, k] = direction
        placed[rows, part] = True
        ok &= out_bits[:, part].T
        touch |= relations.contact[part]
        waiting = waiting - relations.precedence[part]
    return orders, dirs
