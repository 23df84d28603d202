"""Why no feasible sequence exists: parts that lock each other, or parts that touch nothing.

Feasibility is monotone: a part that can leave a set of parts along some direction can leave
every subset of it. So greedy disassembly (repeatedly take out any part that is free in some
direction against all the remaining ones) decides whether a sequence exists under the paper's
rule: read backwards, its removals are a feasible sequence. When it gets stuck, the parts left
are the largest *locked* set (every member, in every direction, hits another member); every
locked set lies inside it, and the smallest one is searched there (see ``find_locked_parts``).

Precedence (``Relations.precedence[a, b]``: a must be assembled before b) enters as blocking:
in disassembly a part can leave only once no remaining part must come after it, which keeps
feasibility monotone; so a lock may be a cycle through precedence and geometry together.

Under the connected rule each part must also touch one placed before it, i.e. every
sub-assembly on the way is connected in the contact graph. A contact graph in several groups
makes that impossible; otherwise ``find_sequence`` searches disassemblies that keep the rest
connected, backtracking when a choice leads nowhere.

Examples
--------
Two parts caged in each other:

>>> import numpy as np
>>> from asgen.relations.values import Relations
>>> free = np.ones((6, 3, 3), bool)
>>> free[:, 1, 2] = free[:, 2, 1] = False
>>> find_locked_parts(Relations.from_matrices(["a", "b", "c"], free))
(1, 2)
"""

from __future__ import annotations

import functools
import itertools
import operator
from collections.abc import Iterator

import numpy as np
import numpy.typing as npt
from scipy.sparse.csgraph import connected_components

from asgen.directions import DIRECTIONS
from asgen.errors import InfeasibleError, PlanError, shortened
from asgen.planning.lockset import _SEARCH_NODES, _bits, _masks, smallest_lock
from asgen.relations.values import Relations

_REMOVAL_ORDER = (4, 0, 1, 2, 3, 5)  # take parts out upwards first: assembled coming down (-z)


def _blockers(relations: Relations, ordered: bool = True) -> list[list[int]]:
    """``blockers[k][d]``: bitmask of the parts that part k, moved along d, would hit.

    With ``ordered``, also the parts that must come after k (``precedence[k, j]``), in every
    direction: in disassembly k can leave only once they are gone, and in assembly k cannot
    join once one of them is placed. Feasibility stays monotone.
    """
    per_direction = [_masks(~relations.free[d]) for d in range(6)]
    after = _masks(relations.precedence) if ordered else [0] * relations.n
    return [[per_direction[d][k] | after[k] for d in range(6)] for k in range(relations.n)]


def _predecessors(relations: Relations) -> list[int]:
    """``preds[k]``: bitmask of the parts that must be assembled before part k."""
    return _masks(relations.precedence.T)


def _exit_direction(blockers: list[list[int]], k: int, rest: int) -> int:
    """Return a direction in which part k leaves ``rest`` (a mask without k), or -1."""
    for d in _REMOVAL_ORDER:
        if not blockers[k][d] & rest:
            return d
    return -1


def _blocked(relations: Relations) -> npt.NDArray[np.bool_]:
    """``(6, n, n) bool``: part k moved along d hits j, or must wait for j (precedence)."""
    return np.asarray(~relations.free | relations.precedence[None], dtype=bool)


def find_locked_parts(relations: Relations) -> tuple[int, ...] | None:
    """Return a smallest set of parts none of which can leave the others, or None.

    A set L is locked when for every member k and every direction d some other member j
    blocks it (``not free[d, k, j]``). None means greedy disassembly takes every part out,
    so a feasible sequence exists under the paper's rule (the connected rule may still fail:
    see ``find_contact_groups`` and ``find_sequence``).

    The search: greedy disassembly leaves the largest locked set R (all locked sets lie in it;
    ``asgen.relations.separation.stuck_parts``). Peeling R part by part (drop a part, keep the
    largest locked set of the rest if there is one) gives an inclusion-minimal locked set, the
    first bound. Then a branch-and-bound search finds a smallest one: from each seed part of R
    (in index order, earlier seeds excluded), repeatedly take the member and direction with the
    fewest blockers not yet in the set and branch over adding each of them, pruning at the best
    size found. Branching follows only actual blockers, so it is fast for physical locks (a few
    parts, each blocked by few others). After 200 000 search nodes the best set so far is
    returned (inclusion-minimal, not necessarily smallest).

    Parameters
    ----------
    relations : Relations
        The model.

    Returns
    -------
    tuple of int or None
        Sorted part indices, or None when the parts can be taken apart one by one.

    Examples
    --------
    A part (1) caged between two others, blocked along x by one (2) and along y and z by the
    other (3), while those two can leave:

    >>> import numpy as np
    >>> from asgen.relations.values import Relations
    >>> free = np.ones((6, 4, 4), bool)
    >>> def block(k, d, j):  # part k moved along direction d hits part j
    ...     free[d, k, j] = free[d ^ 1, j, k] = False
    >>> for d, j in ((0, 2), (1, 2), (2, 3), (3, 3), (4, 3), (5, 3)):
    ...     block(1, d, j)
    >>> find_locked_parts(Relations.from_matrices(list("abcd"), free)) is None
    True

    Now 2 also hits 1 along +y and hits 3 in every other direction: the three interlock,
    though no two of them do:

    >>> block(2, 2, 1)
    >>> for d in (0, 1, 3, 4, 5):
    ...     block(2, d, 3)
    >>> find_locked_parts(Relations.from_matrices(list("abcd"), free))
    (1, 2, 3)

    References
    ----------
    Kiyokawa et al., feasibility after Smith et al. (2001); the monotonicity of
    disassembly is the classical non-directional blocking-graph argument.
    """
    return smallest_lock(_blocked(relations))


def find_contact_groups(relations: Relations) -> tuple[tuple[int, ...], ...]:
    """Return the groups of parts connected through contacts, each sorted, by first part.

    More than one group makes every sequence fail the connected rule.

    Examples
    --------
    >>> import numpy as np
    >>> from asgen.relations.values import Relations
    >>> C = np.zeros((4, 4), int); C[0, 2] = C[2, 0] = 5
    >>> find_contact_groups(Relations.from_matrices(list("abcd"), np.ones((6, 4, 4), bool), C))
    ((0, 2), (1,), (3,))
    """
    _, labels = connected_components(relations.contact, directed=False)
    groups: dict[int, list[int]] = {}
    for part, label in enumerate(labels.tolist()):
        groups.setdefault(label, []).append(part)
    return tuple(tuple(group) for group in groups.values())


def find_sequence(
    relations: Relations, connected: bool = True
) -> tuple[npt.NDArray[np.int64], npt.NDArray[np.int64]] | None:
    """Return one feasible sequence ``(order (n,) int, dirs (n,) int)``, or None if none exists.

    Disassembly read backwards: repeatedly take out a part free in some direction against
    the others left (any part that can go up first, so parts come down when assembled). Under the
    connected rule the parts left must stay connected in the contact graph; a choice that
    leads to a dead end is undone (depth-first search, remembering dead sets).

    Raises
    ------
    PlanError
        If the connected search visits more than 200 000 sub-assemblies without an answer.

    Examples
    --------
    >>> import numpy as np
    >>> from asgen.relations.values import Relations
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[5, 1, 0] = free[4, 0, 1] = False  # part 1 sits on part 0
    >>> order, dirs = find_sequence(Relations.from_matrices(["a", "b"], free, [[0, 5], [5, 0]]))
    >>> order.tolist(), dirs.tolist()
    ([0, 1], [5, 5])
    """
    n = relations.n
    blockers = _blockers(relations)
    touching = _masks(relations.contact)
    removed: list[tuple[int, int]] = []
    dead: set[int] = set()

    def stays_connected(mask: int) -> bool:
        start = mask & -mask
        reached, frontier = start, start
        while frontier:
            grown = 0
            for j in _bits(frontier):
                grown |= touching[j]
            frontier = grown & mask & ~reached
            reached |= frontier
        return reached == mask

    def options(mask: int) -> Iterator[tuple[int, int, int]]:
        """Yield the removals from ``mask`` worth trying, in order: (part, direction, rest)."""
        members = _bits(mask)
        tried: set[int] = set()
        for d, k in ((d, k) for d in _REMOVAL_ORDER for k in members):
            rest = mask & ~(1 << k)
            if k in tried or blockers[k][d] & rest:
                continue
            tried.add(k)
            if connected and not stays_connected(rest):
                continue
            yield k, d, rest
            if not connected:  # monotone: any removable part is as good as another
                return

    stack: list[tuple[int, Iterator[tuple[int, int, int]]]] = []

    def settle(mask: int) -> bool | None:
        """Return True or False where ``mask`` is decided at once, else None (searched)."""
        if mask.bit_count() <= 1:
            if mask:
                removed.append((_bits(mask)[0], _exit_direction(blockers, _bits(mask)[0], 0)))
            return True
        if mask in dead:
            return False
        if len(dead) > _SEARCH_NODES:
            raise PlanError(
                f"connected sequence search gave up after {_SEARCH_NODES} "
                "sub-assemblies; try connected=False"
            )
        stack.append((mask, options(mask)))
        return None

    def take_apart(whole: int) -> bool:
        """Search depth first with a stack of its own; ``removed`` holds the path.

        A product of 1,000 parts is 1,000 removals deep, past Python's recursion limit.
        """
        if (decided := settle(whole)) is not None:
            return decided
        while stack:
            mask, untried = stack[-1]
            step = next(untried, None)
            if step is None:  # every removal from mask failed
                dead.add(mask)
                stack.pop()
                if stack:
                    removed.pop()  # the removal that led to mask
                continue
            k, d, rest = step
            removed.append((k, d))
            decided = settle(rest)
            if decided:
                return True
            if decided is False:
                removed.pop()
        return False

    everything = (1 << n) - 1
    if connected and n > 1 and not stays_connected(everything):
        return None
    if not take_apart(everything):
        return None
    order = np.array([k for k, _ in reversed(removed)], np.int64)
    dirs = np.array([d ^ 1 for _, d in reversed(removed)], np.int64)
    return order, dirs


def _can_join(
    blockers: list[list[int]], touching: list[int], preds: list[int], k: int, placed: int
) -> bool:
    """Whether part k can be added to ``placed`` under the connected rule."""
    return (
        bool(touching[k] & placed)
        and not preds[k] & ~placed
        and _exit_direction(blockers, k, placed) >= 0
    )


def find_stuck_subassembly(
    relations: Relations, limit: int = _SEARCH_NODES // 4
) -> tuple[tuple[int, ...], bool]:
    """Return a largest sub-assembly that can be built under the connected rule.

    The sub-assemblies that can be built (each part free in some direction against the parts
    before it, placed after every part that must come before it, and touching one of them)
    are searched depth first from every single part, each visited once. When the model has
    no connected sequence, the parts outside the largest one are the parts that can never
    join. After ``limit`` sub-assemblies the largest found so far is taken and grown while
    some part can still join, so it is always one that no part can join.

    Parameters
    ----------
    relations : Relations
        The model.
    limit : int
        The most sub-assemblies to visit.

    Returns
    -------
    parts : tuple of int
        The sub-assembly's parts, sorted (all parts when a connected sequence exists).
    complete : bool
        Whether the search visited every buildable sub-assembly (so no larger one exists).

    Examples
    --------
    A chain of contacts a-b-c. Part c clears a only moving along +x, where it hits b; a
    clears c only along -x, where it hits b. So whichever of a and c comes last is blocked,
    and a and c cannot go first together (they do not touch); with the paper's rule a, c, b
    is a sequence:

    >>> import numpy as np
    >>> from asgen.relations.values import Relations
    >>> free = np.ones((6, 3, 3), bool)
    >>> def block(k, d, j):  # part k moved along direction d hits part j
    ...     free[d, k, j] = free[d ^ 1, j, k] = False
    >>> for d in (1, 2, 3, 4, 5):
    ...     block(2, d, 0)
    >>> block(2, 0, 1); block(0, 1, 1)
    >>> rel = Relations.from_matrices(list("abc"), free, [[0, 5, 0], [5, 0, 5], [0, 5, 0]])
    >>> find_stuck_subassembly(rel)
    ((0, 1), True)
    >>> find_sequence(rel, connected=True) is None, find_sequence(rel, connected=False)[0]
    (True, array([0, 2, 1]))
    """
    n = relations.n
    blockers = _blockers(relations)
    touching = _masks(relations.contact)
    preds = _predecessors(relations)
    everything = (1 << n) - 1
    seen: set[int] = set()
    best = next((1 << k for k in range(n) if not preds[k]), 0)
    complete = True
    stack = [1 << k for k in reversed(range(n)) if not preds[k]]
    while stack and best != everything:
        mask = stack.pop()
        if mask in seen:
            continue
        if len(seen) >= limit:
            complete = False
            break
        seen.add(mask)
        if mask.bit_count() > best.bit_count():
            best = mask
        near = 0
        for j in _bits(mask):
            near |= touching[j]
        for k in reversed(_bits(near & ~mask)):
            if not preds[k] & ~mask and _exit_direction(blockers, k, mask) >= 0:
                stack.append(mask | 1 << k)
    grown = True
    while grown:
        grown = False
        for k in _bits(everything & ~best):
            if _can_join(blockers, touching, preds, k, best):
                best |= 1 << k
                grown = True
    return tuple(_bits(best)), complete


def ensure_feasible(relations: Relations, connected: bool = True) -> None:
    """Raise ``InfeasibleError`` naming the parts at fault when no feasible sequence exists.

    Three cases, in this order: parts that lock each other (every such set at once,
    ``obstacles.find_obstacles``, counting precedence as blocking; the error's ``obstacles`` are
    those sets with their causes, its ``parts`` the names of their parts, and the message names
    each set, its cause and the precedence rules among it); under the connected rule, a contact
    graph in several groups (``parts``: every group but the largest); or no disassembly that
    keeps the rest connected: then ``find_stuck_subassembly`` gives a largest sub-assembly that
    can be built under the connected rule, and the message names the parts that cannot join it
    and, for each direction, the placed parts each one hits coming in (``parts``: those parts
    and, for each, a smallest set of placed parts that blocks every direction; in index order).

    Examples
    --------
    >>> import numpy as np
    >>> from asgen.relations.values import Relations
    >>> free = np.ones((6, 2, 2), bool)
    >>> free[:, 0, 1] = free[:, 1, 0] = False
    >>> rel = Relations.from_matrices(["ring_a", "ring_b"], free, [[0, 6], [6, 0]])
    >>> ensure_feasible(rel)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    asgen.errors.InfeasibleError: no feasible assembly sequence: parts ring_a, ring_b lock ...
    """
    from asgen.planning.obstacles import describe_obstacle, find_obstacles  # uses this module

    names = relations.names
    shown = tuple(map(shortened, names))  # for the messages
    obstacles = find_obstacles(relations)
    if obstacles:
        parts = tuple(dict.fromkeys(names[k] for o in obstacles for k in o.parts))
        if len(obstacles) == 1:
            (only,) = obstacles
            message = (
                f"no feasible assembly sequence: parts {', '.join(shown[k] for k in only.parts)} "
                "lock each other (none of them can move out in any of the six directions "
                f"without hitting another of them): {describe_obstacle(relations, only)}"
            )
        else:
            message = (
                f"no feasible assembly sequence: {len(obstacles)} sets of parts lock each other "
                "(in each, none can move out in any of the six directions without hitting "
                "another of the set); with each resolved, the rest can be taken apart:"
            ) + "".join(
                f"\n  {k}. parts {', '.join(shown[j] for j in o.parts)}: "
                + describe_obstacle(relations, o)
                for k, o in enumerate(obstacles, start=1)
            )
        raise InfeasibleError(message, parts=parts, obstacles=obstacles)
    if not connected:
        return
    groups = find_contact_groups(relations)
    if len(groups) > 1:
        largest = max(range(len(groups)), key=lambda g: len(groups[g]))
        text = "; ".join("{" + ", ".join(shown[k] for k in group) + "}" for group in groups)
        loose = tuple(names[k] for g, group in enumerate(groups) if g != largest for k in group)
        raise InfeasibleError(
            f"no connected assembly sequence: the parts form {len(groups)} groups that touch "
            f"nothing of each other: {text}. Check the contact tolerance, or plan with the "
            "paper's rule (PlanOptions(connected=False), asgen plan --paper-rule)",
            parts=loose,
        )
    if find_sequence(relations, connected=True) is None:
        built, complete = find_stuck_subassembly(relations)
        placed = sum(1 << k for k in built)
        blockers = _blockers(relations)
        touching = _masks(relations.contact)
        preds = _predecessors(relations)
        at_fault = 0
        reasons = []
        for k in range(relations.n):
            if placed >> k & 1:
                continue
            at_fault |= 1 << k
            if preds[k] & ~placed:
                first = ", ".join(shown[j] for j in _bits(preds[k] & ~placed))
                reasons.append(f"{shown[k]} must come after {first}, which cannot join")
                continue
            if not touching[k] & placed:
                reasons.append(f"{shown[k]} touches none of them")
                continue
            # coming in along d, part k sweeps the way it would leave along opposite(d)
            hits = [blockers[k][d ^ 1] & placed for d in range(6)]
            at_fault |= _smallest_hitting_set(hits)
            ways = "; ".join(
                f"{DIRECTIONS[d]} hits {', '.join(shown[j] for j in _bits(hit))}"
                for d, hit in enumerate(hits)
            )
            reasons.append(f"{shown[k]} cannot come in along any direction ({ways})")
        which = "the largest" if complete else "the largest found"
        raise InfeasibleError(
            "no connected assembly sequence: keeping every part touching one placed before "
            f"it, {which} sub-assembly that can be built has {len(built)} of the "
            f"{relations.n} parts ({', '.join(shown[k] for k in built)}) and none of the "
            "others can join it: "
            + "; ".join(reasons)
            + ". A sequence exists with the connected rule off (PlanOptions(connected=False), "
            "asgen plan --paper-rule)",
            parts=tuple(names[k] for k in _bits(at_fault)),
        )


def _smallest_hitting_set(sets: list[int]) -> int:
    """Return a smallest mask meeting every non-empty mask of ``sets`` (greedy beyond 12 bits)."""
    sets = [hit for hit in sets if hit]
    pool = _bits(functools.reduce(operator.or_, sets, 0))
    if len(pool) <= 12:
        for size in range(1, len(pool) + 1):
            for chosen in itertools.combinations(pool, size):
                mask = sum(1 << j for j in chosen)
                if all(hit & mask for hit in sets):
                    return mask
    mask = 0
    while not all(hit & mask for hit in sets):
        best = max(pool, key=lambda j: sum(1 for hit in sets if hit >> j & 1 and not hit & mask))
        mask |= 1 << best
    return mask
