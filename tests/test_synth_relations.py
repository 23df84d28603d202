"""Synthetic relations: the identities, a feasible sequence, locks, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from asgen.errors import RelationsError
from asgen.planning.exact import exact_front
from asgen.planning.fitness import evaluate
from asgen.planning.locks import find_locked_parts, find_sequence
from asgen.synth.relations import (
    benchmark_instances,
    box_contact,
    box_free,
    lock_parts,
    random_relations,
)


def test_box_sweeps_by_hand():
    """0: unit cube at the origin; 1 on top of it; 2 beside 0 along +x, touching; 3 far
    above 2 but overlapping its footprint."""
    lo = [[0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 5]]
    hi = [[1, 1, 1], [1, 1, 2], [2, 1, 1], [2, 1, 6]]
    free = box_free(lo, hi)
    blocked = {(d, i, j) for d, i, j in zip(*np.nonzero(~free), strict=True)}
    assert blocked == {(4, 0, 1), (5, 1, 0), (0, 0, 2), (1, 2, 0), (4, 2, 3), (5, 3, 2)}
    contact = box_contact(lo, hi)
    assert {(int(i), int(j)) for i, j in zip(*np.nonzero(np.triu(contact)), strict=True)} == {
        (0, 1),
        (0, 2),
    }


@pytest.mark.parametrize("n", [5, 12, 33, 100])
def test_identities_and_a_feasible_connected_sequence(n):
    rel = random_relations(n, np.random.default_rng(n))
    opposite = np.arange(6) ^ 1
    assert (rel.free == rel.free[opposite].transpose(0, 2, 1)).all()
    assert (rel.C == rel.C.T).all() and rel.C.min() >= 0 and rel.C.max() <= 12
    assert (rel.C[~rel.contact] == 0).all() and (rel.C[rel.contact] > 0).all()
    assert (rel.insertion <= rel.contact).all()
    assert ((rel.insertion_axis >= 0) == rel.insertion).all()
    for i, j in zip(*np.nonzero(rel.insertion), strict=True):
        a = rel.insertion_axis[i, j]
        lateral = [d for d in range(6) if d // 2 != a]
        assert not rel.free[lateral, i, j].any()  # the peg is held sideways by the hole
        assert rel.free[[2 * a, 2 * a + 1], i, j].any()  # and leaves along the axis
    assert find_locked_parts(rel) is None
    order, dirs = find_sequence(rel, connected=True)
    assert bool(evaluate(rel, order, dirs, connected=True).feasible[0])


def test_labels_are_shuffled_so_index_order_is_not_always_a_plan():
    infeasible = 0
    for seed in range(10):
        rel = random_relations(12, np.random.default_rng(seed))
        order = np.arange(12)
        dirs = np.full(12, 5)
        infeasible += not bool(evaluate(rel, order, dirs).feasible[0])
    assert infeasible >= 5


def test_deterministic_from_rng_and_varied_across_seeds():
    a = random_relations(20, np.random.default_rng(7))
    b = random_relations(20, np.random.default_rng(7))
    c = random_relations(20, np.random.default_rng(8))
    assert (a.free == b.free).all() and (a.C == b.C).all()
    assert (a.insertion == b.insertion).all()
    assert not ((a.free == c.free).all() and (a.C == c.C).all())


def test_insertion_rate_controls_insertions():
    none = random_relations(15, np.random.default_rng(0), insertion_rate=0.0)
    every = random_relations(15, np.random.default_rng(0), insertion_rate=1.0)
    assert none.insertion.sum() == 0
    assert every.insertion.sum() == 14  # one pair per part and its parent
    assert (every.C[every.insertion] >= 8).all()


@pytest.mark.parametrize("members", [(0, 1), (2, 5, 7), (1, 3, 4, 8)])
def test_lock_parts_blocks_every_member_in_every_direction(members):
    rel = lock_parts(
        random_relations(10, np.random.default_rng(3)), members, np.random.default_rng(4)
    )
    m = list(members)
    for k in m:
        others = [j for j in m if j != k]
        assert (~rel.free[:, k, others]).any(axis=1).all()
    assert rel.contact[np.ix_(m, m)].sum() == len(m) * (len(m) - 1)
    found = find_locked_parts(rel)
    assert found is not None and set(found) <= set(members)
    assert find_sequence(rel, connected=False) is None


def test_bad_arguments():
    with pytest.raises(RelationsError, match="at least 1 part"):
        random_relations(0, np.random.default_rng(0))
    with pytest.raises(RelationsError, match="insertion_rate"):
        random_relations(5, np.random.default_rng(0), insertion_rate=1.5)
    rel = random_relations(5, np.random.default_rng(0))
    with pytest.raises(RelationsError, match="at least two distinct"):
        lock_parts(rel, [2], np.random.default_rng(0))
    with pytest.raises(RelationsError, match="outside"):
        lock_parts(rel, [1, 9], np.random.default_rng(0))


def test_benchmark_instances_are_fixed():
    first = benchmark_instances()
    again = benchmark_instances()
    assert [r.n for r in first] == [10, 11, 12, 13, 14]
    assert [len(exact_front(r).points) for r in first] == [4, 5, 4, 4, 5]
    assert all(
        (a.free == b.free).all() and (a.C == b.C).all() for a, b in zip(first, again, strict=True)
    )
