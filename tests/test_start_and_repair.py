"""The feasible start (reverse disassembly) and the repair of offspring."""

from __future__ import annotations

import numpy as np
import pytest

from asgen.planning import disassembly
from asgen.planning.disassembly import Tables, rebuild
from asgen.planning.exact import exact_front
from asgen.planning.fitness import evaluate, order_terms
from asgen.planning.locks import find_sequence
from asgen.planning.operators import break_and_join, cut_and_paste, mutate, order_crossover
from asgen.planning.plan import plan
from asgen.planning.plan_json import plan_to_json
from asgen.planning.population import initial_population
from asgen.planning.repair import repair
from asgen.planning.values import PlanOptions
from asgen.relations import compute_relations
from asgen.relations.values import Relations
from asgen.synth.bolted import bolted_relations
from asgen.synth.peg_grid import build_peg_grid
from asgen.synth.relations import lock_parts, random_relations
from helpers import (
    dense_take_apart,
    random_precedence,
    random_relations_matrix,
    without_timings,
)


def small_products(count: int):
    """A family of small products, some with no feasible sequence at all: geometric boxes,
    boxes with precedence, boxes with locked parts, and unstructured random matrices."""
    rng = np.random.default_rng(20261215)
    for trial in range(count):
        n = int(rng.integers(2, 10))
        kind = trial % 4
        if kind == 0:
            rel = random_relations(n, rng, insertion_rate=0.5)
        elif kind == 1:
            rel = random_precedence(random_relations(n, rng), rng)
        elif kind == 2 and n >= 3:
            parts = rng.choice(n, size=2, replace=False).tolist()
            rel = lock_parts(random_relations(n, rng), parts, rng)
        else:
            rel = random_relations_matrix(n, rng)
        yield trial, rel


@pytest.mark.parametrize("connected", [False, True])
def test_start_is_feasible_exactly_where_a_feasible_order_exists(connected):
    """Against the exact DP's answer to "is there a feasible order": under the paper's rule
    every chromosome taken apart at random is feasible whenever one exists; under the
    connected rule too, with the feasibility search's witness for rows that dead-end."""
    exists_count = 0
    for trial, rel in small_products(160):
        exists = len(exact_front(rel, connected).points) > 0
        witness = find_sequence(rel, connected) if connected else None
        assert (witness is not None) == exists or not connected, trial
        orders, dirs = initial_population(
            rel, 40, np.random.default_rng(trial), connected, witness=witness
        )
        assert (np.sort(orders, axis=1) == np.arange(rel.n)).all()
        feasible = evaluate(rel, orders, dirs, connected).feasible
        if exists:
            exists_count += 1
            assert feasible.all(), (trial, rel.n, feasible.mean())
        else:
            assert not feasible.any(), trial
    assert exists_count > 60  # the family is mostly feasible, and not only


def test_start_draws_every_free_choice():
    """Four independent lids on a base: under the connected rule the feasible orders are
    the 24 with the base first and the 24 with one lid first and the base (from below)
    second; a random disassembly produces nearly all of the 48."""
    free = np.ones((6, 5, 5), bool)
    for lid in range(1, 5):
        free[5, lid, 0] = free[4, 0, lid] = False
    C = np.zeros((5, 5), int)
    C[0, 1:] = C[1:, 0] = 5
    rel = Relations.from_matrices(["base", "a", "b", "c", "d"], free, C=C)
    orders, dirs = initial_population(rel, 400, np.random.default_rng(1))
    assert ((orders[:, 0] == 0) | (orders[:, 1] == 0)).all()
    assert len({tuple(o) for o in orders.tolist()}) >= 44
    assert evaluate(rel, orders, dirs).feasible.all()


@pytest.mark.parametrize("connected", [False, True])
def test_rebuild_equals_taking_apart_by_testing_every_part(connected):
    """The kernel that follows the contacts (counts of blockers updated as parts leave, a
    part's candidacy re-tested only when one of its blockers, later parts or children left)
    chooses the parts the dense kernel chooses by testing every part at every step: on
    small and larger random products, with precedence, locked parts, random windows, the
    regrowing of the trees limited or not, and with the free parts joining the tree last."""
    rng = np.random.default_rng(20261223)
    products = [rel for _, rel in small_products(60)]
    products += [random_relations(n, rng) for n in (30, 60, 100)]
    products += [random_precedence(random_relations(40, rng), rng, 0.05)]
    incomplete = regrown = 0
    for trial, rel in enumerate(products):
        n, p = rel.n, 24
        orders = np.argsort(rng.random((p, n)), axis=1)
        start = rng.integers(0, n + 1, p) * (rng.random(p) < 0.5)
        stop = np.minimum(n, start + rng.integers(0, n + 1, p))
        stop[: p // 3] = n
        for free_last, regrows in ((False, None), (True, None), (False, 0), (True, 1)):
            got = rebuild(rel, orders, orders % 6, start, connected, stop, None, free_last, regrows)
            want, complete = dense_take_apart(
                Tables.of(rel), orders, start, stop, connected, free_last, regrows
            )
            assert np.array_equal(got.orders, want), (trial, free_last, regrows)
            assert np.array_equal(got.complete, complete), (trial, free_last, regrows)
            incomplete += int((~complete).sum())
            regrown += int(regrows is None and not complete.all())
    assert incomplete > 0 and regrown > 0  # the fallback and the regrown trees were reached


@pytest.mark.parametrize("kind", ["synthetic", "belt drive", "peg grid"])
def test_plan_with_the_dense_kernel_writes_the_same_plan_json(kind, belt_drive, monkeypatch):
    """A plan (start and repair by reverse disassembly) made with the kernel that tests every
    part at every step writes the same plan.json as one made with the kernel in use."""
    if kind == "synthetic":
        rel = random_relations(40, np.random.default_rng(11))
    elif kind == "belt drive":
        rel = belt_drive
    else:
        rel = compute_relations(build_peg_grid(60))
    options = PlanOptions(runs=2, generations=10, seed=3)
    kept = plan_to_json(plan(rel, options), rel)
    monkeypatch.setattr(disassembly, "_take_apart", dense_take_apart)
    dense = plan_to_json(plan(rel, options), rel)
    assert without_timings(kept) == without_timings(dense)


@pytest.mark.parametrize("connected", [False, True])
def test_rebuild_keeps_a_feasible_order(connected):
    """A feasible order is a fixed point of reverse disassembly taken latest first."""
    for trial in range(30):
        rel = random_relations(int(5 + trial % 20), np.random.default_rng(trial))
        orders, dirs = initial_population(rel, 20, np.random.default_rng(trial), connected)
        for start in (0, rel.n // 2):
            again = rebuild(rel, orders, dirs, start, connected)
            assert again.complete.all()
            assert (again.orders == orders).all() and (again.dirs == dirs).all()


@pytest.mark.parametrize("connected", [False, True])
def test_repair_maps_offspring_to_feasible_ones(connected):
    """Offspring of feasible parents by every operator: a repaired one is feasible, keeps
    its parts, and one that was feasible comes back unchanged. Under the paper's rule every
    offspring is repaired; under the connected rule (with precedence, where a sequence can
    be hard to reach) a row can dead-end, and comes back as given."""
    rng = np.random.default_rng(5)
    tried = 0
    shares = []
    for n in (12, 14, 16, 20, 24, 33):
        rel = random_precedence(random_relations(n, np.random.default_rng(n)), rng, rate=0.02)
        witness = find_sequence(rel, connected)
        if witness is None:  # the precedence drawn leaves no sequence
            continue
        tried += 1
        parents, parent_dirs = initial_population(rel, n, rng, connected, witness)
        assert evaluate(rel, parents, parent_dirs, connected).feasible.all()
        offspring = [
            cut_and_paste(parents, parent_dirs, rng),
            break_and_join(parents, parent_dirs, rng),
            mutate(parents, parent_dirs, rng),
            order_crossover(parents, parent_dirs, parents[::-1], parent_dirs[::-1], rng),
        ]
        for child, child_dirs in offspring:
            before = evaluate(rel, child, child_dirs, connected).feasible
            fixed = repair(rel, child, child_dirs, rng, connected)
            after = evaluate(rel, fixed.orders, fixed.dirs, connected)
            assert (after.feasible == fixed.complete).all()
            shares.append(fixed.complete.mean())
            if not connected:
                assert fixed.complete.all()
            failed = ~fixed.complete
            assert (fixed.orders[failed] == child[failed]).all()
            assert (np.sort(fixed.orders, axis=1) == np.arange(n)).all()
            # an order that was feasible is kept (only blocked direction genes change)
            assert (fixed.orders[before] == child[before]).all()
            assert (fixed.dirs[before] == child_dirs[before]).all()
            terms = order_terms(rel, fixed.orders)
            assert (terms.allowed == fixed.terms.allowed).all()
            assert (terms.cstd == fixed.terms.cstd).all()
    assert tried >= 3
    assert np.mean(shares) >= 0.9


def test_repair_moves_a_caged_peg_before_its_cover():
    """Base, peg in a blind hole, cap over the hole: the peg placed last cannot go in; the
    repair keeps the base first and puts the peg before the cap, cap and peg from above."""
    free = np.ones((6, 3, 3), bool)

    def block(k, d, j):
        free[d, k, j] = free[d ^ 1, j, k] = False

    for d in (0, 1, 2, 3, 5):
        block(1, d, 0)
    block(2, 5, 0)
    block(1, 4, 2)
    rel = Relations.from_matrices(
        ["base", "peg", "cap"], free, C=[[0, 10, 5], [10, 0, 4], [5, 4, 0]]
    )
    fixed = repair(rel, [[0, 2, 1]], [[5, 5, 5]], np.random.default_rng(0))
    assert fixed.orders.tolist() == [[0, 1, 2]] and fixed.dirs.tolist() == [[5, 5, 5]]


def test_repair_window_bounds_the_rebuild():
    """A row whose rebuild would be longer than the window comes back as given."""
    rel = bolted_relations(6, np.random.default_rng(0), plates=3, size=12)
    rng = np.random.default_rng(1)
    orders, dirs = initial_population(rel, 30, rng)
    child, child_dirs = break_and_join(orders, dirs, rng)
    wide = repair(rel, child, child_dirs, rng)
    narrow = repair(rel, child, child_dirs, rng, window=2)
    assert wide.complete.all()
    kept = ~narrow.complete
    assert kept.any() and (narrow.orders[kept] == child[kept]).all()


def test_bolted_product_build_order_is_feasible_and_connected():
    """The hand-derivable order: base, plates level by level, then per joint the top
    washer and the screw from above, the lower washer and the nut from below."""
    for seed in range(5):
        rel = bolted_relations(24, np.random.default_rng(seed))
        names = list(rel.names)
        assert rel.n == 105
        levels = sorted((n for n in names if n.startswith("plate")), key=lambda s: int(s[6:]))
        order, dirs = ["base", *levels], [5] * (1 + len(levels))
        for j in range(1, 25):
            order += [f"top_washer_{j}", f"screw_{j}", f"washer_{j}", f"nut_{j}"]
            dirs += [5, 5, 4, 4]
        index = [names.index(name) for name in order]
        ev = evaluate(rel, index, dirs, connected=True)
        assert ev.feasible[0], seed
        # a screw is inserted into its nut, and it cannot leave its plates sideways
        screw, nut = names.index("screw_1"), names.index("nut_1")
        assert rel.insertion[screw, nut] and rel.insertion_axis[screw, nut] == 2
        assert not rel.free[:4, screw, nut].any() and rel.free[4, screw, nut]
        assert (rel.free == rel.free[np.arange(6) ^ 1].transpose(0, 2, 1)).all()
        assert (rel.C == rel.C.T).all()
