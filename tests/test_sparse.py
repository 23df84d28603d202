"""Sparse contacts and incremental moves equal the dense definitions, and plan the same.

The planner's order terms (blocking bitsets, listed contacts: ``fitness.order_terms``) are
compared with the dense definitions over all pairs (``helpers.dense_order_terms``) on random
products of ``asgen.synth`` and on the WRS belt drive; a plan made with the dense contact
terms in place of the lists writes the same plan.json; the neighbourhood of an infeasible
plan, built batch by batch, equals the evaluation of each moved order.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from asgen.planning import fitness
from asgen.planning.fitness import PairBits, evaluate, order_terms
from asgen.planning.neighbourhood import check_neighbourhood, single_part_moves
from asgen.planning.plan import plan
from asgen.planning.plan_json import plan_to_json
from asgen.planning.population import initial_population
from asgen.planning.values import PlanOptions
from asgen.relations.values import Relations
from asgen.synth.relations import random_relations
from helpers import dense_contact_terms, dense_order_terms, without_timings


def _orders(rel: Relations, rng: np.random.Generator, p: int) -> np.ndarray:
    """Random permutations and interference-guided (mostly feasible) orders of ``rel``."""
    shuffled = np.argsort(rng.random((p, rel.n)), axis=1)
    guided, _ = initial_population(rel, p, rng)
    return np.concatenate([shuffled, guided])


def _assert_terms_equal(rel: Relations, orders: np.ndarray) -> None:
    terms = order_terms(rel, orders, PairBits.of(rel))
    allowed, touch, cstd = dense_order_terms(rel, orders)
    np.testing.assert_array_equal(terms.allowed, allowed)
    np.testing.assert_array_equal(terms.touch, touch)
    np.testing.assert_array_equal(terms.cstd, cstd)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 40),
    seed=st.integers(0, 2**32 - 1),
    insertion_rate=st.floats(0.0, 1.0),
)
def test_order_terms_equal_the_dense_definition_on_random_products(n, seed, insertion_rate):
    rng = np.random.default_rng(seed)
    rel = random_relations(n, rng, insertion_rate=insertion_rate)
    _assert_terms_equal(rel, _orders(rel, rng, 6))


def test_order_terms_equal_the_dense_definition_on_the_belt_drive(belt_drive: Relations):
    _assert_terms_equal(belt_drive, _orders(belt_drive, np.random.default_rng(0), 40))


def test_order_terms_of_many_rows_equal_them_row_by_row():
    """The chunking of the lists (``sparse._CHUNK``) does not change a row's terms."""
    rel = random_relations(60, np.random.default_rng(5))
    orders = _orders(rel, np.random.default_rng(6), 3000)
    whole = order_terms(rel, orders)
    for r in (0, 1, 2999, 4321, len(orders) - 1):
        one = order_terms(rel, orders[r])
        assert np.array_equal(whole.allowed[r], one.allowed[0])
        assert np.array_equal(whole.cstd[r], one.cstd[0])
        assert np.array_equal(whole.touch[r], one.touch[0])


@pytest.mark.parametrize("kind", ["synthetic", "belt drive"])
def test_plan_with_dense_contacts_writes_the_same_plan_json(kind, belt_drive, monkeypatch):
    rel = random_relations(30, np.random.default_rng(11)) if kind == "synthetic" else belt_drive
    options = PlanOptions(runs=2, generations=8, seed=3, holds=False)
    sparse = plan_to_json(plan(rel, options), rel)
    monkeypatch.setattr(fitness, "contact_terms", dense_contact_terms(rel))
    dense = plan_to_json(plan(rel, options), rel)
    assert without_timings(sparse) == without_timings(dense)


def test_neighbourhood_of_an_infeasible_plan_is_each_moved_order_evaluated():
    rel = random_relations(9, np.random.default_rng(4))
    rng = np.random.default_rng(8)
    for _ in range(20):  # a random order and directions: infeasible
        order, dirs = rng.permutation(9), rng.integers(0, 6, 9)
        if not evaluate(rel, order, dirs).feasible[0]:
            break
    else:  # pragma: no cover - random orders of 9 boxes are almost never feasible
        pytest.fail("no infeasible order drawn")
    hood = check_neighbourhood(rel, order, dirs)
    moves, gather = single_part_moves(9)
    ev = evaluate(rel, order[gather], dirs[gather])
    assert np.array_equal(hood.moves, moves)
    assert np.array_equal(hood.orders, order[gather]) and np.array_equal(hood.dirs, dirs[gather])
    assert np.array_equal(hood.points, ev.points) and np.array_equal(hood.feasible, ev.feasible)
