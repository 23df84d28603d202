"""Locked parts, contact groups and the disassembly search, against brute force."""

from __future__ import annotations

import itertools
import sys

import numpy as np
import pytest

from asgen.errors import InfeasibleError
from asgen.planning.exact import exact_front
from asgen.planning.fitness import evaluate
from asgen.planning.locks import (
    ensure_feasible,
    find_contact_groups,
    find_locked_parts,
    find_sequence,
    find_stuck_subassembly,
)
from asgen.relations import compute_relations
from asgen.relations.values import Relations
from asgen.synth.relations import lock_parts, random_relations
from asgen.synth.rigid import caged_block, stacked_boxes
from helpers import block, random_free, stack_relations


def relations(free, C=None):
    n = free.shape[1]
    return Relations.from_matrices([f"p{i}" for i in range(n)], free, C)


def is_locked(free, members):
    return all(any(not free[d, k, j] for j in members if j != k) for k in members for d in range(6))


def three_part_interlock(n=5):
    """1 is blocked along x by 2 and along y, z by 3; 2 is blocked along +y by 1 and
    otherwise by 3; so 3 is blocked by 1 (y, z) and 2 (x). No two of them lock."""
    free = np.ones((6, n, n), bool)
    for d, j in ((0, 2), (1, 2), (2, 3), (3, 3), (4, 3), (5, 3)):
        block(free, 1, d, j)
    block(free, 2, 2, 1)
    for d in (0, 1, 3, 4, 5):
        block(free, 2, d, 3)
    return free


def test_three_parts_interlocking():
    free = three_part_interlock()
    for pair in itertools.combinations((1, 2, 3), 2):
        assert not is_locked(free, pair)
    assert find_locked_parts(relations(free)) == (1, 2, 3)


def test_part_caged_in_another():
    free = np.ones((6, 4, 4), bool)
    free[:, 2, 0] = free[:, 0, 2] = False  # a ball (2) inside a closed shell (0)
    assert find_locked_parts(relations(free)) == (0, 2)


def test_part_caged_between_two_halves():
    """A ball (0) between two shell halves: the lower half (1) blocks it along -z, +-x, +-y,
    the upper half (2) along +z. The upper half sits in the lower one under a lip (blocked
    along x, y and +z by it); it could only go down, where the ball is. No two of the three
    lock: without the ball the upper half leaves downwards, without a half the ball leaves."""
    free = np.ones((6, 4, 4), bool)
    for d in (0, 1, 2, 3, 5):
        block(free, 0, d, 1)
    block(free, 0, 4, 2)
    for d in (0, 1, 2, 3, 4):
        block(free, 2, d, 1)
    for pair in itertools.combinations((0, 1, 2), 2):
        assert not is_locked(free, pair)
    assert find_locked_parts(relations(free)) == (0, 1, 2)


def test_smallest_of_two_locks_is_found():
    free = np.ones((6, 7, 7), bool)
    free[:, :5, :5] = three_part_interlock()  # parts 1, 2, 3
    free[:, 4, 6] = free[:, 6, 4] = False  # parts 4 and 6 cage each other
    assert find_locked_parts(relations(free)) == (4, 6)


@pytest.mark.parametrize("seed", range(6))
def test_feasible_products_return_none_and_give_a_sequence(seed):
    rel = random_relations(
        int(np.random.default_rng(seed).integers(5, 40)), np.random.default_rng(seed)
    )
    assert find_locked_parts(rel) is None
    ensure_feasible(rel)
    for connected in (True, False):
        order, dirs = find_sequence(rel, connected=connected)
        assert bool(evaluate(rel, order, dirs, connected=connected).feasible[0])


def sequence_exists(free):
    """Brute force over all orders: each part free, in some direction, against all earlier."""
    n = free.shape[1]
    return any(
        all(any(free[d, order[k], list(order[:k])].all() for d in range(6)) for k in range(n))
        for order in itertools.permutations(range(n))
    )


@pytest.mark.parametrize("seed", range(40))
def test_smallest_lock_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 8))
    free = random_free(n, rng, p_free=float(rng.uniform(0.2, 0.6)))
    locked_sets = [
        s
        for size in range(2, n + 1)
        for s in itertools.combinations(range(n), size)
        if is_locked(free, s)
    ]
    found = find_locked_parts(relations(free))
    if not locked_sets:
        assert found is None
    else:
        assert found is not None and is_locked(free, found)
        assert len(found) == min(len(s) for s in locked_sets)
    assert (found is None) == sequence_exists(free)


@pytest.mark.parametrize("seed", range(30))
def test_connected_sequence_search_agrees_with_exact_front(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(3, 8))
    free = random_free(n, rng, p_free=0.7)
    C = np.triu((rng.random((n, n)) < 0.45) * 5, 1)
    rel = relations(free, C + C.T)
    found = find_sequence(rel, connected=True)
    exists = len(exact_front(rel, connected=True).points) > 0
    assert (found is not None) == exists
    if found is not None:
        assert bool(evaluate(rel, *found, connected=True).feasible[0])


def test_planted_locks_are_found():
    for seed, members in enumerate(([0, 3], [1, 2, 5], [0, 4, 6, 7])):
        rel = lock_parts(
            random_relations(9, np.random.default_rng(seed)), members, np.random.default_rng(seed)
        )
        found = find_locked_parts(rel)
        assert found is not None and set(found) <= set(members)
        assert is_locked(rel.free, found)
        assert find_sequence(rel, connected=False) is None
        with pytest.raises(InfeasibleError) as err:
            ensure_feasible(rel)
        # the smallest lock first; once it is merged, others may lock with it (test_obstacles)
        assert err.value.parts[: len(found)] == tuple(rel.names[k] for k in found)
        assert err.value.obstacles[0].parts == found
        assert "lock each other" in str(err.value)


def test_disconnected_contact_graph_is_reported_as_groups():
    free = np.ones((6, 5, 5), bool)
    C = np.zeros((5, 5), int)
    for i, j in ((0, 1), (1, 2), (3, 4)):
        C[i, j] = C[j, i] = 5
    rel = relations(free, C)
    assert find_contact_groups(rel) == ((0, 1, 2), (3, 4))
    assert find_locked_parts(rel) is None
    ensure_feasible(rel, connected=False)
    assert find_sequence(rel, connected=True) is None
    with pytest.raises(InfeasibleError, match=r"2 groups .*\{p0, p1, p2\}; \{p3, p4\}") as err:
        ensure_feasible(rel, connected=True)
    assert err.value.parts == ("p3", "p4")


def connected_orders(rel):
    """Brute force: the orders in which every part is free (some direction) against all
    earlier ones and touches one of them."""
    n = rel.n
    return [
        order
        for order in itertools.permutations(range(n))
        if all(
            any(rel.free[d, order[k], list(order[:k])].all() for d in range(6))
            and (k == 0 or rel.contact[order[k], list(order[:k])].any())
            for k in range(n)
        )
    ]


def test_connected_search_backtracks_out_of_a_dead_end():
    """Found by search. Contacts 0-1, 0-2, 0-4, 1-2, 1-3, 2-3; part 1 is free upwards, so
    disassembly tries it first, leaving the path 4-0-2-3 whose ends 4 and 3 are both stuck
    (and 0, 2 would cut it): no connected sequence ends with part 1. Removing 2 first works."""
    blocked_by = {  # (part, direction): parts it hits
        (0, 0): (1, 2, 3, 4),
        (0, 1): (4,),
        (0, 2): (2, 3),
        (0, 3): (2, 3),
        (0, 5): (2,),
        (1, 0): (2, 4),
        (1, 1): (0,),
        (1, 3): (2, 3, 4),
        (2, 1): (0, 1, 3),
        (2, 2): (0, 1, 4),
        (2, 3): (0, 4),
        (2, 4): (0,),
        (3, 0): (2, 4),
        (3, 1): (0, 4),
        (3, 2): (0, 1),
        (3, 3): (0,),
        (3, 4): (4,),
        (3, 5): (4,),
        (4, 0): (0, 3),
        (4, 1): (0, 1, 3),
        (4, 2): (1, 2),
        (4, 3): (2,),
        (4, 4): (3,),
        (4, 5): (3,),
    }
    free = np.ones((6, 5, 5), bool)
    for (k, d), parts in blocked_by.items():
        for j in parts:
            block(free, k, d, j)
    C = np.zeros((5, 5), int)
    for i, j in ((0, 1), (0, 2), (0, 4), (1, 2), (1, 3), (2, 3)):
        C[i, j] = C[j, i] = 5
    rel = relations(free, C)
    orders = connected_orders(rel)
    assert orders and not any(order[-1] == 1 for order in orders)
    assert free[4, 1].all()  # 1 could leave upwards
    order, dirs = find_sequence(rel, connected=True)
    assert tuple(order) in orders
    assert bool(evaluate(rel, order, dirs).feasible[0])


def test_real_geometry_block_in_a_closed_cage_is_locked():
    """Meshes through the relations stage: a cube filling the cavity of a closed cage (two
    shells, one part) can leave in no direction; a cube resting on a plate can."""
    caged = compute_relations(caged_block())
    assert find_locked_parts(caged) == (0, 1)
    with pytest.raises(InfeasibleError) as err:
        ensure_feasible(caged)
    assert err.value.parts == ("cage", "block")
    stacked = compute_relations(stacked_boxes())
    assert find_locked_parts(stacked) is None
    order, dirs = find_sequence(stacked)
    assert order.tolist() == [0, 1] and dirs.tolist() == [5, 5]  # top comes down on bottom


def connected_only_chain():
    """Contacts p0-p1-p2. p2 clears p0 only moving along +x, where it hits p1; p0 clears p2
    only along -x, where it hits p1. Whichever of p0 and p2 comes last is blocked, and they
    cannot go first together (they do not touch); the paper's rule allows p0, p2, p1."""
    free = np.ones((6, 3, 3), bool)
    for d in (1, 2, 3, 4, 5):
        block(free, 2, d, 0)
    block(free, 2, 0, 1)
    block(free, 0, 1, 1)
    C = np.zeros((3, 3), int)
    C[0, 1] = C[1, 0] = C[1, 2] = C[2, 1] = 5
    return relations(free, C)


def test_connected_rule_alone_names_the_parts_that_cannot_join():
    rel = connected_only_chain()
    assert find_locked_parts(rel) is None and len(find_contact_groups(rel)) == 1
    assert find_sequence(rel, connected=False) is not None
    assert not connected_orders(rel)
    assert find_stuck_subassembly(rel) == ((0, 1), True)
    ensure_feasible(rel, connected=False)
    with pytest.raises(InfeasibleError) as err:
        ensure_feasible(rel, connected=True)
    message = str(err.value)
    assert "has 2 of the 3 parts (p0, p1)" in message
    assert "p2 cannot come in along any direction (+x hits p0; -x hits p1; +y hits p0;" in message
    assert "connected rule off" in message
    # p2 cannot join; p0 and p1 together block it (neither alone does)
    assert err.value.parts == ("p0", "p1", "p2")


def buildable_prefix(rel, order):
    """How many leading parts of ``order`` can be assembled under the connected rule."""
    for k in range(len(order)):
        placed = list(order[:k])
        joins = any(rel.free[d, order[k], placed].all() for d in range(6))
        if not joins or (k and not rel.contact[order[k], placed].any()):
            return k
    return len(order)


def test_stuck_subassembly_against_brute_force():
    """Random 5-part models that only the connected rule makes infeasible: the sub-assembly
    is as large as the longest buildable prefix of any order, can be built, and no part
    outside it can join; the error names every outside part and parts blocking each one."""
    rng = np.random.default_rng(3)
    n, found = 5, 0
    for _ in range(3000):
        free = np.ones((6, n, n), bool)
        for d in range(0, 6, 2):
            f = rng.random((n, n)) < 0.55
            free[d], free[d + 1] = f, f.T
        free[:, range(n), range(n)] = True
        C = np.zeros((n, n), int)
        for i, j in itertools.combinations(range(n), 2):
            if j == i + 1 or rng.random() < 0.2:
                C[i, j] = C[j, i] = 5
        rel = relations(free, C)
        if find_sequence(rel, connected=False) is None or find_sequence(rel) is not None:
            continue
        assert not connected_orders(rel)
        found += 1
        built, complete = find_stuck_subassembly(rel)
        assert complete
        longest = max(buildable_prefix(rel, o) for o in itertools.permutations(range(n)))
        assert len(built) == longest < n
        assert any(buildable_prefix(rel, o) == len(built) for o in itertools.permutations(built))
        outside = [k for k in range(n) if k not in built]
        for k in outside:
            assert not rel.contact[k, list(built)].any() or not any(
                rel.free[d, k, list(built)].all() for d in range(6)
            )
        with pytest.raises(InfeasibleError) as err:
            ensure_feasible(rel)
        parts = [rel.index(name) for name in err.value.parts]
        assert parts == sorted(parts) and set(outside) <= set(parts)
        blocking = [j for j in parts if j in built]
        for k in outside:
            if rel.contact[k, list(built)].any():
                assert not any(rel.free[d, k, blocking].all() for d in range(6))
        # a search cut short still returns a sub-assembly no part can join
        short, complete = find_stuck_subassembly(rel, limit=1)
        assert not complete
        for k in (k for k in range(n) if k not in short):
            assert not rel.contact[k, list(short)].any() or not any(
                rel.free[d, k, list(short)].all() for d in range(6)
            )
        if found == 12:
            break
    assert found == 12


@pytest.mark.parametrize("connected", [False, True])
def test_sequence_search_is_not_bounded_by_the_recursion_limit(connected):
    """A tower is as many removals deep as it has blocks (the search once recursed once per
    removal and ended in a RecursionError past 1,000 parts). With Python's recursion limit
    set 200 frames above the test's own depth, a tower of 400 blocks is planned bottom to
    top, every step -z."""
    depth, frame = 0, sys._getframe()
    while frame is not None:
        depth, frame = depth + 1, frame.f_back
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(depth + 200)
    try:
        found = find_sequence(stack_relations(400), connected)
    finally:
        sys.setrecursionlimit(limit)
    assert found is not None
    order, dirs = found
    assert order.tolist() == list(range(400)) and (dirs == 5).all()
