"""NSGA-II (asgen.planning.nsga) and the planner (asgen.planning.plan)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from asgen.errors import InfeasibleError, PlanError
from asgen.planning.exact import exact_front, hypervolume
from asgen.planning.fitness import evaluate, reference_point
from asgen.planning.nsga import (
    nondominated,
    rank_and_crowding,
    run_nsga,
    survive,
)
from asgen.planning.plan import plan
from asgen.planning.population import initial_population
from asgen.planning.values import PlanOptions, best_index
from asgen.relations.values import Relations
from asgen.synth.relations import benchmark_instances, lock_parts, random_relations


def test_nondominated_keeps_ties_and_drops_dominated():
    points = [[5, 1], [4, 4], [4, 4], [3, 3], [1, 6], [1, 5]]
    assert nondominated(points).tolist() == [0, 1, 2, 4]


def test_hypervolume_by_hand():
    # staircase over reference (0, 0): [0,5]x[0,1] + [0,4]x[1,4] + [0,1]x[4,6] = 5 + 12 + 2
    assert hypervolume([[5, 1], [4, 4], [1, 6], [3, 3]], [0, 0]) == 19.0
    # points not better than the reference in both coordinates add nothing
    assert hypervolume([[5, 1], [6, 0]], [0, 0]) == 5.0
    assert hypervolume(np.zeros((0, 2)), [0, 0]) == 0.0


def test_rank_and_crowding_textbook_front():
    # first front (0,4) (1,3) (2,1) (4,0); (0,0) is dominated by all of them
    points = np.array([[0, 4], [1, 3], [2, 1], [4, 0], [0, 0]], float)
    rank, crowding = rank_and_crowding(points)
    assert rank.tolist() == [0, 0, 0, 0, 1]
    # interior points: neighbour gaps over each objective's range (4), averaged over both
    assert crowding[1] == pytest.approx(((2 - 0) / 4 + (4 - 1) / 4) / 2)
    assert crowding[2] == pytest.approx(((4 - 1) / 4 + (3 - 0) / 4) / 2)
    assert np.isinf(crowding[[0, 3, 4]]).all()


def test_survival_prefers_rank_then_unique():
    points = np.array([[1, 1], [5, 5], [5, 5], [3, 3], [2, 2]], float)
    unique = np.array([True, True, False, True, True])
    keep, rank, _ = survive(points, unique, 3, np.random.default_rng(0))
    assert keep.tolist() == [1, 3, 4]  # the duplicate of row 1 goes last
    assert rank.tolist() == [0, 1, 2]
    keep, _, _ = survive(points, unique, 5, np.random.default_rng(0))
    assert keep.tolist() == [1, 3, 4, 0, 2]


def test_survival_prefers_plans_from_above_among_equals():
    points = np.array([[3, 3], [3, 3], [3, 3], [1, 1]], float)
    unique = np.ones(4, bool)
    for seed in range(5):  # whatever the random tie-break draws
        keep, _, _ = survive(points, unique, 2, np.random.default_rng(seed), prefer=[0, 4, 2, 9])
        assert keep.tolist() == [1, 2]


def test_best_index_tie_break():
    assert best_index([[10, 5], [5, 10], [7, 8]]) == 1  # 15 = 15: higher constraint wins
    assert best_index([[5, 10], [5, 10]]) == 0
    assert best_index([[5, 10], [5, 10], [6, 8]], down=[2, 5, 9]) == 1


@pytest.fixture(scope="module")
def product() -> Relations:
    return random_relations(16, np.random.default_rng(4))


def test_run_is_reproducible(product):
    options = PlanOptions(generations=15)
    a, b = run_nsga(product, options, 3), run_nsga(product, options, 3)
    c = run_nsga(product, options, 4)
    assert (a.orders == b.orders).all() and (a.dirs == b.dirs).all()
    assert (a.history.mean_insertion == b.history.mean_insertion).all()
    assert not ((a.orders == c.orders).all() and (a.dirs == c.dirs).all())


def test_run_history_and_population(product):
    options = PlanOptions(generations=12, population=20)
    result = run_nsga(product, options, 0)
    assert result.orders.shape == (20, 16)
    assert (np.sort(result.orders, axis=1) == np.arange(16)).all()
    h = result.history
    assert h.mean_insertion.shape == h.mean_constraint.shape == h.feasible.shape == (13,)
    ev = result.evaluation
    assert h.feasible[-1] == ev.feasible.sum()
    assert h.mean_insertion[-1] == pytest.approx(ev.insertion.mean())
    assert h.mean_constraint[-1] == pytest.approx(ev.constraint.mean())
    # distinct chromosomes (duplicates only fill up when there are too few)
    genes = np.concatenate([result.orders, result.dirs], axis=1)
    assert len(np.unique(genes, axis=0)) == 20


def assert_valid_front(front, relations, connected=True):
    orders = np.array([p.order for p in front.plans])
    dirs = np.array([p.dirs for p in front.plans])
    ev = evaluate(relations, orders, dirs, connected)
    assert ev.feasible.all()
    assert ev.insertion.tolist() == [p.insertion for p in front.plans]
    assert ev.constraint.tolist() == [p.constraint for p in front.plans]
    points = ev.points
    assert len(nondominated(points)) == len(points)  # no member dominated by another
    keys = {p.key() for p in front.plans}
    assert len(keys) == len(front.plans)
    sums = points.sum(axis=1)
    assert sums[front.best_index] == sums.max()


def test_plan_front_is_feasible_pareto_and_reproducible(product):
    options = PlanOptions(runs=3, generations=30, exact_max_parts=0)
    front = plan(product, options)
    assert_valid_front(front, product)
    again = plan(product, options)
    assert [p.key() for p in again.plans] == [p.key() for p in front.plans]
    assert front.exact is None and front.hypervolume_ratio is None
    assert len(front.history) == 3
    assert [stage for stage, _ in front.timings] == [
        "feasibility",
        "ga",
        "local search",
        "neighbourhood",
        "total",
    ]
    assert front.neighbourhood is not None


def test_one_plan_per_point_unless_alternatives(product):
    options = PlanOptions(runs=3, generations=30, exact_max_parts=0, neighbourhood=False)
    front = plan(product, options)
    every = plan(product, replace(options, alternatives=True))
    points = [p.fitness for p in front.plans]
    assert len(set(points)) == len(points)
    assert set(points) == {p.fitness for p in every.plans}
    assert len(every.plans) >= len(front.plans)
    assert_valid_front(every, product)
    # the representative of each point comes down from above at least as often as any other
    for kept in front.plans:
        others = [p for p in every.plans if p.fitness == kept.fitness]
        assert (kept.dirs == 5).sum() == max((p.dirs == 5).sum() for p in others)


def test_plan_paper_rule(product):
    front = plan(product, PlanOptions(runs=2, generations=20, connected=False, neighbourhood=False))
    assert_valid_front(front, product, connected=False)


def test_plan_with_exact_front_merges_and_reports():
    rel = random_relations(9, np.random.default_rng(12))
    front = plan(rel, PlanOptions(runs=2, generations=10))
    assert front.exact is not None
    exact = exact_front(rel)
    # the merged front reaches every exact point (several plans may share one point)
    assert set(map(tuple, front.points.tolist())) == set(map(tuple, exact.points.tolist()))
    assert 0 < front.hypervolume_ratio <= 1
    assert_valid_front(front, rel)


def test_plan_raises_for_locked_parts():
    rel = lock_parts(
        random_relations(8, np.random.default_rng(5)), [2, 5], np.random.default_rng(6)
    )
    with pytest.raises(InfeasibleError) as err:
        plan(rel, PlanOptions(runs=1, generations=5))
    assert set(err.value.parts) == {rel.names[2], rel.names[5]}


def test_plan_rejects_empty_model():
    rel = Relations.from_matrices([], np.ones((6, 0, 0), bool))
    with pytest.raises(PlanError, match="no parts"):
        plan(rel)


def test_progress_reports_every_generation(product):
    calls = []
    plan(
        product,
        PlanOptions(runs=2, generations=4, exact_max_parts=0, neighbourhood=False),
        progress=lambda stage, done, total: calls.append((stage, done, total)),
    )
    ga = [c for c in calls if c[0] == "ga"]
    assert ga[-1] == ("ga", 8, 8)
    assert [done for _, done, _ in ga] == sorted(done for _, done, _ in ga)


@pytest.mark.parametrize("connected", [True, False])
@pytest.mark.parametrize("instance", [10, 11, 12, 13, 14, "wrs"])
def test_ga_reaches_the_exact_hypervolume(connected, instance, belt_drive):
    """The issue's yardstick: >= 99 % of the exact front's hypervolume on the benchmark
    instances (10-14 parts) and the WRS belt drive, under both rules, with the defaults
    (population n, 100 generations, 10 runs, seeds 0..9); the GA's final populations only,
    before any local search or exact plan. One test per instance, so that the workers share
    them."""
    instances = [belt_drive] if instance == "wrs" else benchmark_instances((instance,))
    for rel in instances:
        exact = exact_front(rel, connected)
        points = []
        for seed in range(10):
            ev = run_nsga(rel, PlanOptions(connected=connected), seed).evaluation
            points.append(ev.points[ev.feasible])
        ga = np.concatenate(points)
        reference = reference_point(rel)
        ratio = hypervolume(ga, reference) / hypervolume(exact.points, reference)
        assert ratio >= 0.99, (rel.n, connected, ratio)


def trap_product(traps: int) -> Relations:
    """``traps`` copies of base, peg (in a blind hole of the base), cap (on the base, over the
    hole): a copy dead-ends when its peg comes after both its base and its cap. The bases
    touch in a row, so the whole is connected."""
    n = 3 * traps
    free = np.ones((6, n, n), bool)
    C = np.zeros((n, n), int)

    def block(d, i, j):
        free[d, i, j] = False
        free[d ^ 1, j, i] = False

    for t in range(traps):
        base, peg, cap = 3 * t, 3 * t + 1, 3 * t + 2
        for d in (0, 1, 2, 3, 5):
            block(d, peg, base)
        block(5, cap, base)
        block(4, peg, cap)
        C[base, peg] = C[peg, base] = 10
        C[base, cap] = C[cap, base] = 5
        C[peg, cap] = C[cap, peg] = 4
        if t:
            C[base, base - 3] = C[base - 3, base] = 2
    names = [f"{kind}{t}" for t in range(traps) for kind in ("base", "peg", "cap")]
    return Relations.from_matrices(names, free, C=C)


def test_start_is_feasible_where_the_forward_build_dead_ended():
    """The trap product: built forwards, every one of 4 chromosomes dead-ended (a peg placed
    after its base and cap); taken apart in reverse, every one is feasible."""
    rel = trap_product(5)
    for connected in (True, False):
        orders, dirs = initial_population(rel, 200, np.random.default_rng(0), connected)
        assert evaluate(rel, orders, dirs, connected).feasible.all()


def test_dead_ended_start_rows_are_seeded_with_the_witness():
    """Two parts that touch nothing: under the connected rule every reverse disassembly
    dead-ends, so the start is copies of the sequence given as the witness."""
    rel = Relations.from_matrices(["a", "b"], np.ones((6, 2, 2), bool))
    witness = (np.array([1, 0]), np.array([5, 5]))
    options = PlanOptions(population=4, generations=0, initial_samples=0)
    result = run_nsga(rel, options, 0, witness=witness)
    assert result.history.seeded == 4 and result.witness is not None
    assert (result.orders == [1, 0]).all() and (result.dirs == 5).all()
    # under the paper's rule nothing dead-ends and nothing is seeded
    paper = run_nsga(rel, replace(options, connected=False), 0, witness=witness)
    assert paper.history.seeded == 0 and paper.witness is None
