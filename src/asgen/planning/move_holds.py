"""Holds of every single-part move of a plan, from the plan's own prefix sets.

Moving the part at position ``i`` to position ``j`` changes only the steps between them, and
each of those steps differs from a step of the plan by that one part:

- ``j > i``: for ``i <= t < j`` the placed set is the plan's set after step ``t + 1`` without
  the moved part, and the part placed is the plan's ``t + 1``, which loses the moved part
  from the parts before it; at ``j`` the moved part is placed onto the plan's set after
  step ``j`` (less itself).
- ``j < i``: the moved part is placed at ``j`` onto the plan's set before step ``j``; for
  ``j < t <= i`` the placed set is the plan's set after step ``t - 1`` with the moved part
  added, and the part placed (the plan's ``t - 1``) gains it.

So with ``X[i, s]``, the stability of the plan's set after step ``s`` with the part at ``i``
toggled (n x (n + 1) sets instead of n steps of n**2 moves), the support of each step with
that part toggled (which changes only for its neighbours), and prefix sums over ``s``, each
move's count is a few lookups: n**2 moves cost about n**2 work, not n**3. Stability is exact
in the set (``asgen.planning.stability.FixedMass``), so the counts equal those of the moved
orders themselves (``SupportChecker.holds``), which the tests check.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from asgen.planning.neighbour_table import MASK_BITS
from asgen.planning.stability import diagonal
from asgen.planning.support import SupportChecker


def move_holds(
    checker: SupportChecker, order: npt.ArrayLike, i: npt.ArrayLike, j: npt.ArrayLike
) -> npt.NDArray[np.int64]:
    """``(m,) int``: the holds of ``order`` with the part at ``i[l]`` moved to ``j[l]``.

    Parameters
    ----------
    checker : SupportChecker
        The model's support checker.
    order : (n,) int
        The plan's order.
    i, j : (m,) int
        Old and new positions of each move (``i != j``).

    Examples
    --------
    A unit cube on the table (part 0) and one on top of it (part 1), and the first cube of
    the tower moved behind the second: the top cube floats at the first step.

    >>> import numpy as np
    >>> from asgen.relations.support import ContactSummary, SupportGeometry
    >>> square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    >>> up = np.tile([0.0, 0, 1], (4, 1))
    >>> geometry = SupportGeometry(
    ...     mass=[1.0, 1.0], centre=[[0.5, 0.5, 0.5], [0.5, 0.5, 1.5]],
    ...     bounds=[[[0, 0, 0], [1, 1, 1]], [[0, 0, 1], [1, 1, 2]]], mass_source=("solid",) * 2,
    ...     table_height=0.0, table_parts=[0],
    ...     table_contacts=(ContactSummary(square, -up, -up),),
    ...     pairs=[[0, 1]], contacts=(ContactSummary(square + [0, 0, 1], up, up),))
    >>> checker = SupportChecker.of(geometry)
    >>> move_holds(checker, [0, 1], [0, 1], [1, 0]).tolist()
    [1, 1]
    >>> checker.holds([[1, 0]]).holds.tolist()
    [1]
    """
    o = np.asarray(order, np.int64)
    n = len(o)
    i_, j_ = np.asarray(i, np.int64).reshape(-1), np.asarray(j, np.int64).reshape(-1)
    plan = checker.holds(o[None])
    supported, stable = plan.supported[0], plan.stable[0]
    held = (~supported | ~stable).astype(np.int64)
    before = np.concatenate([[0], np.cumsum(held)])  # before[t]: holds of steps < t
    position = np.empty(n, np.int64)  # the step of each part
    position[o] = np.arange(n)
    toggled = _toggled_stability(checker, o)  # (n, n + 1): column s + 1 is set s
    lost = _toggled_support(checker, o, position, supported)  # (n, n): part i toggled
    z = (~lost | ~toggled[:, 1:]).astype(np.int64)
    np.fill_diagonal(z, 0)
    run = np.concatenate([np.zeros((n, 1), np.int64), np.cumsum(z, axis=1)], axis=1)
    own = _own_support(checker, o, position)  # (n, n + 1): o[i] onto its neighbours in o[:q]
    up = j_ > i_
    lo, hi = np.minimum(i_, j_), np.maximum(i_, j_)
    # j > i: steps i..j-1 are the plan's i+1..j toggled; the moved part lands on set j
    k_up = ~own[i_, j_ + 1] | ~stable[j_]
    # j < i: the moved part lands on set j - 1; steps j+1..i are the plan's j..i-1 toggled
    k_down = ~own[i_, j_] | ~toggled[i_, j_]
    middle = np.where(up, run[i_, j_ + 1] - run[i_, i_ + 1], run[i_, i_] - run[i_, j_])
    moved = np.where(up, k_up, k_down).astype(np.int64)
    return before[lo] + middle + moved + (before[n] - before[hi + 1])


def _toggled_stability(checker: SupportChecker, o: npt.NDArray[np.int64]) -> npt.NDArray[np.bool_]:
    """``(n, n + 1)``: the plan's set after step s, with part ``o[i]`` toggled, stands.

    Column ``s + 1`` is set s (column 0: nothing placed); the part is added where ``s < i``
    and taken out where ``s >= i``.
    """
    stability = checker.stability
    g = checker.geometry
    fixed = stability.masses()
    n = len(o)
    s = np.arange(-1, n)[None, :]  # (1, n + 1)
    pos = np.arange(n)[:, None]  # (n, 1)
    adding = s < pos
    mass = np.concatenate([[0], np.cumsum(fixed.mass[o])])
    moment = np.concatenate([np.zeros((1, 2), np.int64), np.cumsum(fixed.moment[o], axis=0)])
    sign = np.where(adding, 1, -1)
    set_mass = mass[None, :] + sign * fixed.mass[o][:, None]
    set_moment = moment[None, :, :] + sign[..., None] * fixed.moment[o][:, None, :]
    com = fixed.centre(set_mass, set_moment)
    lo_k, hi_k = g.bounds[o, 0], g.bounds[o, 1]  # (n, 3)
    inf = np.full((1, 3), np.inf)
    prefix_lo = np.concatenate([inf, np.minimum.accumulate(lo_k, axis=0)])  # (n + 1, 3)
    prefix_hi = np.concatenate([-inf, np.maximum.accumulate(hi_k, axis=0)])
    # taken out of set s >= i: the first i parts, and those at i+1..s (the run after i)
    later = np.arange(n)[None, :] > pos  # (n, n): position t comes after i
    run_lo = np.minimum.accumulate(np.where(later[..., None], lo_k[None], np.inf), axis=1)
    run_hi = np.maximum.accumulate(np.where(later[..., None], hi_k[None], -np.inf), axis=1)
    removed_lo = np.minimum(prefix_lo[:n, None, :], run_lo)  # (n, n, 3), [i, s]
    removed_hi = np.maximum(prefix_hi[:n, None, :], run_hi)
    added_lo = np.minimum(prefix_lo[None, :, :], lo_k[:, None, :])  # (n, n + 1, 3)
    added_hi = np.maximum(prefix_hi[None, :, :], hi_k[:, None, :])
    # column 0 (set -1) is always an addition
    set_lo = np.where(adding[..., None], added_lo, np.concatenate([added_lo[:, :1], removed_lo], 1))
    set_hi = np.where(adding[..., None], added_hi, np.concatenate([added_hi[:, :1], removed_hi], 1))
    bits = stability._bits()[o]
    key_prefix = np.concatenate([[0], np.bitwise_or.accumulate(bits)])
    run_key = np.bitwise_or.accumulate(np.where(later, bits[None, :], 0), axis=1)
    removed_key = key_prefix[:n, None] | run_key  # (n, n), [i, s]
    added_key = key_prefix[None, :] | bits[:, None]
    set_key = np.where(adding, added_key, np.concatenate([added_key[:, :1], removed_key], 1))
    empty = set_mass == 0  # the part alone, taken out: nothing placed
    set_key = np.where(empty, 0, set_key)
    size = diagonal(np.where(empty[..., None], 0.0, set_hi - set_lo))
    out = stability.stands(com.reshape(-1, 2), size.reshape(-1), set_key.reshape(-1))
    return out.reshape(n, n + 1)


def _toggled_support(
    checker: SupportChecker,
    o: npt.NDArray[np.int64],
    position: npt.NDArray[np.int64],
    supported: npt.NDArray[np.bool_],
) -> npt.NDArray[np.bool_]:
    """``(n, n)``: step s's part supported, with part ``o[i]`` toggled before it.

    ``position`` is the step of each part. Only the neighbours of ``o[i]`` change; elsewhere
    (and on the diagonal) it is the plan's.
    """
    n = len(o)
    flat = checker.table
    placed = position[flat.neighbour] < position[flat.part]
    keys = flat.keys(placed[None, :])[0]  # (n,) each part's mask in the plan
    out = np.broadcast_to(supported[None, :], (n, n)).copy()
    toggled = keys[flat.part] ^ np.left_shift(1, np.minimum(flat.bit, MASK_BITS))
    wide = flat.degree[flat.part] > MASK_BITS  # masks too long for int64: part by part
    flags = np.zeros(len(flat.part), bool)
    flags[~wide] = checker.supported_masks(flat.part[~wide], toggled[~wide])
    for m in np.unique(flat.part[wide]).tolist():
        before = set(o[: position[m]].tolist())
        for c in np.flatnonzero(flat.part == m).tolist():
            flags[c] = checker.supported(m, before ^ {int(flat.neighbour[c])})
    out[position[flat.neighbour], position[flat.part]] = flags
    return out


def _own_support(
    checker: SupportChecker, o: npt.NDArray[np.int64], position: npt.NDArray[np.int64]
) -> npt.NDArray[np.bool_]:
    """``(n, n + 1)``: part ``o[i]`` supported onto its neighbours among ``o[:q]``.

    ``position`` is the step of each part.
    """
    n = len(o)
    flat = checker.table
    adds = np.zeros((n, n + 1), np.int64)  # bit of each neighbour, at the step after it
    np.add.at(
        adds,
        (position[flat.part], position[flat.neighbour] + 1),
        np.left_shift(1, np.minimum(flat.bit, MASK_BITS)),
    )
    masks = np.cumsum(adds, axis=1)
    out = np.zeros((n, n + 1), bool)
    fit = flat.degree[o] <= MASK_BITS
    parts = np.broadcast_to(o[fit, None], (int(fit.sum()), n + 1))
    out[fit] = checker.supported_masks(parts.reshape(-1), masks[fit].reshape(-1)).reshape(-1, n + 1)
    for i in np.flatnonzero(flat.degree[o] > MASK_BITS).tolist():  # too long for int64
        k = int(o[i])
        joins = np.sort(position[checker.neighbours(k)])  # where each neighbour is placed
        placed: set[int] = set()
        q = 0
        for at in [*joins.tolist(), n]:  # the mask is the same until the next neighbour
            out[i, q : at + 1] = checker.supported(k, placed)
            if at < n:
                placed.add(int(o[at]))
            q = at + 1
    return out
