"""The exact front with holds as a third objective against brute-force enumeration.

The products are the generated ones, with support geometry from the relations stage: the
hand-checked gravity products (``asgen.synth.gravity``) and sampled drive units
(``asgen.synth.drive_units``: a base, a plate, shafts, pulleys and a ring). The brute force
walks every order; alpha, beta, H and the holds depend on the order alone, the direction
changes r on the directions each step may take (Smith's test at its own step), so each order
contributes one point: its Fitness 1 with the fewest direction changes, its Fitness 2 and its
holds (``SupportChecker.holds``, step by step, not the dynamic programme's transitions).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools

import numpy as np
import pytest

from asgen.planning.exact import exact_front
from asgen.planning.holds import plan_support, support_checker
from asgen.relations import RelationOptions, compute_relations
from asgen.relations.values import Relations
from asgen.synth import gravity
from asgen.synth.drive_units import RingKind, build_drive_unit, sample_drive_unit_spec
from helpers import scalar_evaluation


def fewest_changes(choices: list[list[int]]) -> tuple[int, tuple[int, ...]]:
    """The fewest direction changes over tuples drawn from ``choices``, and one such tuple."""
    best: dict[int, tuple[int, tuple[int, ...]]] = {d: (0, (d,)) for d in choices[0]}
    for allowed in choices[1:]:
        best = {
            d: min((r + (d != prev), (*dirs, d)) for prev, (r, dirs) in best.items())
            for d in allowed
        }
    return min(best.values())


def brute_front_with_holds(rel: Relations, connected: bool) -> set[tuple[int, int, int]]:
    """Every order of ``rel``: the non-dominated (Fitness 1, Fitness 2, -holds)."""
    n = rel.n
    checker = support_checker(rel)
    assert checker is not None
    orders = np.array(list(itertools.permutations(range(n))), np.int64)
    holds = checker.holds(orders).holds
    values = set()
    for order, h in zip(orders.tolist(), holds.tolist(), strict=True):
        choices = [
            [d for d in range(6) if all(rel.free[d ^ 1, order[k], order[j]] for j in range(k))]
            for k in range(n)
        ]
        if not all(choices):
            continue
        _, dirs = fewest_changes(choices)
        feasible, *_, f1, f2 = scalar_evaluation(rel, order, dirs, connected)
        if feasible:
            values.add((int(f1), int(f2), -h))
    return {
        v
        for v in values
        if not any(all(a >= b for a, b in zip(w, v, strict=True)) and w != v for w in values)
    }


@functools.cache
def generated(name: str) -> Relations:
    """Relations of ``gravity.<builder>``, or of ``unit:<ring>:<seed>[:<up>]``: a sampled drive
    unit (``<up>``: the model axis set up, so that it stands on its plate or its side)."""
    if name.startswith("unit:"):
        _, ring, seed, *up = name.split(":")
        kind: RingKind | None = "belt" if ring == "belt" else None
        assembly = build_drive_unit(sample_drive_unit_spec(kind, np.random.default_rng(int(seed))))
        return compute_relations(assembly, RelationOptions(up=up[0]) if up else None)
    return compute_relations(getattr(gravity, name)())


def other_costs(rel: Relations, seed: int) -> Relations:
    """The same geometry, contacts and support with random C and insertions on its contacts.

    So Fitness 1 and 2 pull away from the order that needs the fewest holds, and the front
    has several points (the products' own costs agree with gravity: one point each).
    """
    rng = np.random.default_rng(seed)
    n = rel.n
    touch = np.triu(rel.contact, 1)
    C = np.where(touch, rng.integers(1, 13, (n, n)), 0)
    rigid = np.array([kind == "rigid" for kind in rel.kinds])
    insertion = touch & np.outer(rigid, rigid) & (rng.random((n, n)) < 0.4)
    flip = rng.random((n, n)) < 0.5
    insertion = (insertion & flip) | (insertion & ~flip).T
    costs = Relations.from_matrices(
        rel.names,
        rel.free,
        C + C.T,
        insertion,
        rel.contact,
        kinds=rel.kinds,
        precedence=rel.precedence,
    )
    return dataclasses.replace(costs, support=rel.support)


PRODUCTS = (
    "block_stack",
    "shaft_in_bore",
    "pin_on_tip",
    "cover_on_spacers",
    "l_stand",
    "unit::1",  # base, plate, two shafts, two pulleys
    "unit::1:+y",  # on its side: only the base touches the table
    "unit:belt:1",  # the same with a belt: seven parts, one deformable
    "unit:belt:1:-z",  # upside down: it stands on its plate
)
COSTS = (
    ("cover_on_spacers", 3),
    ("l_stand", 3),
    ("unit::1", 1),
    ("unit::1", 3),
    ("unit::1:+y", 3),
    ("unit:belt:1", 1),
    ("unit:belt:1:-z", 5),
)


def check_front(rel: Relations, connected: bool) -> int:
    """Assert the exact front with holds equals the brute force; return its point count."""
    checker = support_checker(rel)
    assert checker is not None
    front = exact_front(rel, connected, checker)
    assert front.points.shape[1] == 3
    got = {tuple(int(v) for v in p) for p in front.points}
    assert got == brute_front_with_holds(rel, connected)
    for point, order, dirs in zip(front.points, front.orders, front.dirs, strict=True):
        feasible, *_, f1, f2 = scalar_evaluation(rel, order, dirs, connected)
        assert feasible and (f1, f2) == (point[0], point[1])
        assert plan_support(checker, order).holds == -point[2]
    return len(got)


@pytest.mark.parametrize("name", PRODUCTS)
@pytest.mark.parametrize("connected", [True, False])
def test_exact_front_with_holds_equals_brute_force(name: str, connected: bool) -> None:
    check_front(generated(name), connected)


@pytest.mark.parametrize(("name", "seed"), COSTS)
def test_exact_front_trading_holds_equals_brute_force(name: str, seed: int) -> None:
    """With other costs the front trades holds against Fitness 1 and 2 (several points)."""
    rel = other_costs(generated(name), seed)
    assert check_front(rel, True) >= 2


def test_holds_shape_the_front_of_a_unit_on_its_side() -> None:
    """On its side, every order of the unit needs holds (the shafts and pulleys stick out
    sideways); the exact front's best still needs fewer than the worst order."""
    rel = generated("unit::1:+y")
    checker = support_checker(rel)
    assert checker is not None
    front = exact_front(rel, True, checker)
    orders = np.array(list(itertools.permutations(range(rel.n))), np.int64)
    assert 0 < -front.points[:, 2].max() < checker.holds(orders).holds.max()
