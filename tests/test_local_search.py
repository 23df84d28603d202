"""The O(n^2) neighbourhood scores and the local search: no front plan beaten by one move."""

from __future__ import annotations

import numpy as np
import pytest

from asgen.planning import local_search
from asgen.planning.fitness import evaluate
from asgen.planning.local_search import improve
from asgen.planning.neighbourhood import check_neighbourhood, move_gathers, score_moves
from asgen.planning.nsga import nondominated
from asgen.planning.plan import plan
from asgen.planning.population import initial_population
from asgen.planning.values import PlanOptions
from asgen.synth.relations import random_relations
from helpers import random_precedence


def feasible_plans(count: int):
    """Random products (some with precedence) and feasible plans of them."""
    for seed in range(count):
        n = 2 + seed % 14 if seed < 40 else 20 + seed % 20
        rel = random_relations(n, np.random.default_rng(seed), insertion_rate=0.5)
        if seed % 3 == 0:
            rel = random_precedence(rel, np.random.default_rng(seed), rate=0.1)
        for connected in (False, True):
            orders, dirs = initial_population(rel, 2, np.random.default_rng(seed), connected)
            for order, direction in zip(orders, dirs, strict=True):
                if evaluate(rel, order, direction, connected).feasible[0]:
                    yield rel, order, direction, connected


def beating_moves(scores, point):
    """``(rows, cols)`` per kind (kept, redirected, turned): the feasible moves whose points
    dominate ``point``."""
    out = []
    for feasible, points in (
        (scores.feasible, scores.points),
        (scores.redirected_feasible, scores.redirected),
        (scores.turn_feasible, scores.turn_points),
    ):
        beats = (points >= point).all(axis=-1) & (points > point).any(axis=-1)
        out.append(np.nonzero(feasible & beats))
    return out


def test_scores_equal_the_evaluation_of_every_moved_sequence():
    """Every one of the n**2 moves, each part keeping its direction or the moved part
    taking its best direction, and every direction change: as ``fitness.evaluate``
    scores the sequence built out."""
    checked = 0
    for rel, order, dirs, connected in feasible_plans(50):
        n = rel.n
        scores = score_moves(rel, order, dirs, connected)
        i, j = np.nonzero(~np.eye(n, dtype=bool))
        gather = move_gathers(i, j, n)
        moved, moved_dirs = order[gather], dirs[gather]
        ev = evaluate(rel, moved, moved_dirs, connected)
        assert (ev.feasible == scores.feasible[i, j]).all()
        assert np.array_equal(ev.points, scores.points[i, j])
        best = scores.best_direction[i, j]
        turned = moved_dirs.copy()
        turned[np.arange(len(i)), j] = np.where(best >= 0, best, turned[np.arange(len(i)), j])
        ev = evaluate(rel, moved, turned, connected)
        assert (ev.feasible == scores.redirected_feasible[i, j]).all()
        assert np.array_equal(ev.points, scores.redirected[i, j])
        # the best direction makes the fewest changes among those free for the moved part
        free_f1 = np.full(len(i), -np.inf)
        for e in range(6):
            other = moved_dirs.copy()
            other[np.arange(len(i)), j] = e
            ev_e = evaluate(rel, moved, other, connected)
            free_f1 = np.where(ev_e.feasible, np.maximum(free_f1, ev_e.insertion), free_f1)
        ok = scores.redirected_feasible[i, j]
        assert np.array_equal(scores.redirected[i, j][ok, 0], free_f1[ok])
        k, e = np.nonzero(np.ones((n, 6), bool))
        turn_dirs = np.repeat(dirs[None], len(k), axis=0)
        turn_dirs[np.arange(len(k)), k] = e
        ev = evaluate(rel, np.repeat(order[None], len(k), axis=0), turn_dirs, connected)
        other = e != dirs[k]
        assert (ev.feasible[other] == scores.turn_feasible[k, e][other]).all()
        assert np.array_equal(ev.points[other], scores.turn_points[k, e][other])
        checked += 1
    assert checked > 100


@pytest.mark.parametrize("connected", [True, False])
def test_no_front_plan_is_beaten_by_one_of_its_moves(connected):
    """The property the local search guarantees, on random products and short GA runs: for
    every front plan, no single-part move (each part keeping its direction, as the paper's
    check), none with the moved part redirected and no direction change dominates it."""
    for seed in range(8):
        n = int(np.random.default_rng(seed).integers(6, 26))
        rel = random_relations(n, np.random.default_rng(100 + seed), insertion_rate=0.4)
        options = PlanOptions(
            runs=2, generations=5, connected=connected, exact_max_parts=0, seed=seed
        )
        front = plan(rel, options)
        for p in front.plans:
            hood = check_neighbourhood(rel, p.order, p.dirs, connected)
            assert not hood.dominated, (seed, p.fitness)
            scores = score_moves(rel, p.order, p.dirs, connected)
            for rows, _ in beating_moves(scores, np.array(p.fitness)):
                assert not len(rows), (seed, p.fitness)
        assert front.neighbourhood.n_dominating == 0


def test_without_the_local_search_the_paper_check_can_find_dominating_moves():
    """The paper's GA on 33 parts (issue 9's instance): its best plan is beaten by single-
    part moves, which the neighbourhood check counts; asgen's local search removes them."""
    rel = random_relations(33, np.random.default_rng(33))
    paper = plan(rel, PlanOptions.paper(runs=3))
    assert paper.neighbourhood.n_dominating > 0
    assert paper.neighbourhood.n_dominating == len(paper.neighbourhood.dominating)
    asgen = plan(rel, PlanOptions(runs=3))
    assert asgen.neighbourhood.n_dominating == 0


def test_improve_keeps_a_non_dominated_feasible_front():
    rel = random_relations(20, np.random.default_rng(7), insertion_rate=0.5)
    orders, dirs = initial_population(rel, 30, np.random.default_rng(7))
    given = evaluate(rel, orders, dirs).points
    out = improve(rel, orders, dirs, best_directions=True)
    ev = evaluate(rel, out.orders, out.dirs)
    assert ev.feasible.all() and np.array_equal(ev.points, out.points)
    assert len(nondominated(out.points)) == len(out.points)
    # every given point is weakly dominated by the improved front
    assert all(((out.points >= g).all(axis=1)).any() for g in given)
    assert out.found.any() and out.scored >= len(out.points)


def improving_start(n: int, seed: int):
    """A random product of ``n`` parts and a feasible start plan, far from a local optimum."""
    rel = random_relations(n, np.random.default_rng(seed), insertion_rate=0.5)
    orders, dirs = initial_population(rel, 4, np.random.default_rng(seed))
    ok = evaluate(rel, orders, dirs).feasible
    return rel, orders[ok][:1], dirs[ok][:1]


@pytest.mark.parametrize("seed", range(6))
def test_a_compound_move_is_several_moves_that_together_dominate_the_plan(seed):
    """``_compound`` makes two or more of the plan's dominating moves: its result is a
    feasible plan whose exact evaluation dominates the plan, and no single move gives it."""
    rel, orders, dirs = improving_start(60 + 10 * seed, seed)
    order, direction = orders[0], dirs[0]
    n = rel.n
    own = evaluate(rel, order, direction).points[0]
    scores = score_moves(rel, order, direction)
    kinds, firsts, seconds, points = [], [], [], []
    sources = (scores.points, scores.redirected, scores.turn_points)
    for kind, (pts, (a, b)) in enumerate(zip(sources, beating_moves(scores, own), strict=True)):
        kinds += [kind] * len(a)
        firsts += a.tolist()
        seconds += b.tolist()
        points += pts[a, b].tolist()
    moves = np.array([kinds, firsts, seconds]).T.reshape(-1, 3)
    assert len(moves) >= 2  # the random start has many improving moves
    made = local_search._compound(
        rel, order, direction, scores, moves, np.array(points), own, True, None
    )
    assert made is not None
    new_order, new_dirs = made
    assert sorted(new_order.tolist()) == list(range(n))
    ev = evaluate(rel, new_order, new_dirs)
    assert ev.feasible[0]
    point = ev.points[0]
    assert (point >= own).all() and (point > own).any()
    # not one move away: differs from the plan in more than one part's place or direction
    singles = {
        local_search._key(*local_search._apply(order, direction, tuple(m), scores))
        for m in moves.tolist()
    }
    assert local_search._key(new_order, new_dirs) not in singles


def test_compound_moves_reach_a_local_optimum_in_fewer_rounds(monkeypatch):
    """With compound moves the search scores fewer neighbourhoods on a 150-part product
    than with one move per round, and both end where no neighbour joins the front."""
    rel, orders, dirs = improving_start(150, 3)
    compound = improve(rel, orders, dirs)
    monkeypatch.setattr(local_search, "COMPOUND_MOVES", 1)
    single = improve(rel, orders, dirs)
    assert compound.rounds < single.rounds / 2, (compound.rounds, single.rounds)
    for out in (compound, single):
        for order, direction, point in zip(out.orders, out.dirs, out.points, strict=True):
            scores = score_moves(rel, order, direction)
            assert not any(len(rows) for rows, _ in beating_moves(scores, point))
