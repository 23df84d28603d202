"""Support under gravity of assembly steps, on products whose answer is derived by hand.

Every product is built from real meshes (``asgen.synth.gravity``) and its support geometry
comes from the relations stage (``compute_relations``: ``Relations.support``).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools

import numpy as np
import pytest
import trimesh

from asgen.errors import PlanError
from asgen.model import Assembly, GravitySettings, ModelConfig, Part
from asgen.planning.support import (
    Holds,
    StepSupport,
    SupportChecker,
    SupportOptions,
    count_holds,
)
from asgen.relations import compute_relations
from asgen.relations.support import ContactSummary, SupportGeometry
from asgen.synth import gravity


def support_of(assembly: Assembly, masses: dict[str, float] | None = None) -> SupportGeometry:
    """The support geometry the relations stage computes (masses as asgen.toml gives them)."""
    if masses:
        assembly = dataclasses.replace(
            assembly, gravity=GravitySettings(masses=tuple(masses.items()))
        )
    geometry = compute_relations(assembly).support
    assert geometry is not None
    return geometry


@functools.cache
def _model(
    name: str, masses: tuple[tuple[str, float], ...] = ()
) -> tuple[tuple[str, ...], SupportGeometry]:
    assembly = getattr(gravity, name)()
    geometry = support_of(assembly, masses=dict(masses) or None)
    return assembly.names, geometry


def _checker(
    name: str, masses: tuple[tuple[str, float], ...] = (), **options: float
) -> tuple[tuple[str, ...], SupportChecker]:
    names, geometry = _model(name, masses)
    return names, SupportChecker.of(geometry, options=SupportOptions(**options))


def _order(names: tuple[str, ...], *parts: str) -> list[int]:
    return [names.index(p) for p in parts]


def _steps(checker: SupportChecker, order: list[int]) -> list[StepSupport]:
    return [checker.step(k, order[:s]) for s, k in enumerate(order)]


# --- the cases of the issue ----------------------------------------------------------------


def test_block_on_the_table_and_a_block_on_it() -> None:
    names, checker = _checker("block_stack")
    bottom, top = _steps(checker, _order(names, "bottom", "top"))
    assert bottom == StepSupport(True, (), True)  # carried by the table
    assert top == StepSupport(True, (names.index("bottom"),), False)
    assert count_holds([_order(names, "bottom", "top")], checker).holds.tolist() == [0]


def test_block_placed_first_in_mid_air_is_a_hold() -> None:
    """``top`` placed first touches nothing fixed (10 mm above the table): it floats."""
    names, checker = _checker("block_stack")
    holds = count_holds([_order(names, "top", "bottom")], checker)
    assert holds.holds.tolist() == [1]
    assert holds.supported.tolist() == [[False, True]]
    assert holds.stable.tolist() == [[False, True]]  # nothing on the table: in the air
    assert checker.would_support(names.index("top"), []) == (names.index("bottom"),)


def test_shaft_in_a_horizontal_bore_is_supported() -> None:
    """The bore holds the shaft at both faces of the plate: a lever, though its centre of
    mass lies 10 mm outside the bore, along the axis."""
    names, checker = _checker("shaft_in_bore")
    _, shaft = _steps(checker, _order(names, "plate", "shaft"))
    assert shaft == StepSupport(True, (names.index("plate"),), False)
    first = count_holds([_order(names, "shaft", "plate")], checker)
    assert first.supported.tolist() == [[False, True]]  # placed first it floats


def test_pin_standing_on_its_tip_is_a_hold() -> None:
    """Balanced on a flat tip 0.2 mm across, straight under its centre of mass: the plain
    first-order test (margin 0) finds the balance; a shift of the centre by 1 % of the pin's
    size (0.2 mm) leaves the tip, so with the default margin it is not supported."""
    names, checker = _checker("pin_on_tip")
    order = _order(names, "plate", "pin")
    assert [s.supported for s in _steps(checker, order)] == [True, False]
    _, plain = _checker("pin_on_tip", margin=0.0)
    assert plain.step(names.index("pin"), [names.index("plate")]).supported


def test_cylinder_balanced_on_its_rim_is_a_hold() -> None:
    """Alone on the table, resting on one rim vertex straight under its centre: neither the
    part nor the whole (the same body on the same point) stands."""
    _, checker = _checker("cylinder_on_rim")
    holds = count_holds([[0]], checker)
    assert holds.supported.tolist() == [[False]] and holds.stable.tolist() == [[False]]
    assert holds.holds.tolist() == [1]


def test_cone_on_its_apex_and_cylinder_on_its_end_alone_on_the_table() -> None:
    """A cone point down touches the table at its apex vertex only: a hold. The same-sized
    cylinder standing on its flat end: supported, and the whole stands."""
    cone = trimesh.creation.cone(radius=3.0, height=20.0, sections=32)
    cone.apply_transform(trimesh.transformations.rotation_matrix(np.pi, (1, 0, 0)))
    cylinder = trimesh.creation.cylinder(radius=3.0, height=20.0, sections=32)
    for mesh, stands in ((cone, False), (cylinder, True)):
        geometry = support_of(Assembly((Part("pin", mesh),), config=ModelConfig(up="+z")))
        checker = SupportChecker.of(geometry)
        holds = count_holds([[0]], checker)
        assert holds.supported.tolist() == [[stands]]
        assert holds.stable.tolist() == [[stands]]


def test_cover_on_two_spacers() -> None:
    """Both spacers placed: the cover is carried by both. Only ``spacer_a`` (x 5..15): the
    cover's centre (x 40) overhangs it by 25 mm, a hold; ``spacer_b`` would support it."""
    names, checker = _checker("cover_on_spacers")
    both = _steps(checker, _order(names, "base", "spacer_a", "spacer_b", "cover"))
    assert all(s.supported for s in both)
    assert both[-1].parts == (names.index("spacer_a"), names.index("spacer_b"))
    early = _order(names, "base", "spacer_a", "cover", "spacer_b")
    holds = count_holds([early], checker)
    assert holds.supported.tolist() == [[True, True, False, True]]
    assert holds.holds.tolist() == [1]
    placed = early[:2]
    assert checker.would_support(names.index("cover"), placed) == (names.index("spacer_b"),)


def test_l_stand_tips_when_a_heavy_part_is_placed_on_its_overhang() -> None:
    """Each part is supported by the one below it. With uniform density the whole keeps its
    centre over the stand's footprint (x = 33.9 of 0..40); a weight of 40 000 moves it to
    x = 53.0, past the table edge: that step is a hold, by tipping."""
    names, light = _checker("l_stand")
    order = _order(names, "stand", "arm", "weight")
    assert count_holds([order], light).holds.tolist() == [0]
    _, heavy = _checker("l_stand", masses=(("weight", 40000.0),))
    holds = count_holds([order], heavy)
    assert holds.supported.tolist() == [[True, True, True]]
    assert holds.stable.tolist() == [[True, True, False]]
    assert holds.holds.tolist() == [1]
    arm, weight = _steps(heavy, order)[1:]
    assert arm.parts == (names.index("stand"),) and weight.parts == (names.index("arm"),)
    # the exact front's view: {stand, arm} plus each part (a part already in is not re-added)
    assert heavy.stable_after([0b011]).tolist() == [[True, True, False]]
    assert heavy.stable_after([0b111]).tolist() == [[False, False, False]]


@pytest.mark.parametrize(("friction", "supported"), [(0.0, False), (0.5, False), (0.7, True)])
def test_block_on_a_30_degree_ramp(friction: float, supported: bool) -> None:
    """Without friction the block slides down; it stays when mu >= tan 30 = 0.577."""
    names, checker = _checker("block_on_ramp", friction=friction)
    ramp, block = _steps(checker, _order(names, "ramp", "block"))
    assert ramp.supported and ramp.table
    assert block.supported is supported


def test_friction_cone_is_inscribed() -> None:
    """On a 20 degree ramp (tan = 0.364): mu 0.39 holds it whatever the pyramid's turn
    (0.39 cos(22.5) = 0.360 < 0.364 at worst, 0.39 at best: decided by the turn), mu 0.40
    always holds (0.370 at worst), mu 0.35 never (0.35 at best)."""
    assembly = gravity.block_on_ramp(slope_deg=20.0)
    geometry = support_of(assembly)
    for friction, expected in ((0.35, False), (0.40, True)):
        checker = SupportChecker.of(geometry, options=SupportOptions(friction=friction))
        assert checker.step(1, [0]).supported is expected


# --- rules -------------------------------------------------------------------------------


def _two_cubes(kinds: tuple[str, ...]) -> SupportChecker:
    """By hand: cube 0 on the table, part 1 on cube 0, part 2 on part 1 (unit cubes)."""
    square = np.array([[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    up = np.tile([0.0, 0, 1], (4, 1))
    geometry = SupportGeometry(
        mass=[1.0, 1.0, 1.0],
        centre=[[0.5, 0.5, z + 0.5] for z in range(3)],
        bounds=[[[0, 0, z], [1, 1, z + 1]] for z in range(3)],
        mass_source=("solid",) * 3,
        table_height=0.0,
        table_parts=[0],
        table_contacts=(ContactSummary(square, -up, -up),),
        pairs=[[0, 1], [1, 2]],
        contacts=(
            ContactSummary(square + np.array([0, 0, 1]), up, up),
            ContactSummary(square + np.array([0, 0, 2]), up, up),
        ),
    )
    return SupportChecker.of(geometry, kinds)


def test_deformable_parts_are_supported_once_placed_and_support_nothing() -> None:
    checker = _two_cubes(("rigid", "ring", "rigid"))
    assert checker.step(1, [0]) == StepSupport(True, (0,), False)  # held by what it wraps
    assert not checker.step(1, []).supported  # touching nothing placed it is not
    assert not checker.step(2, [0, 1]).supported  # a ring carries nothing
    rigid = _two_cubes(("rigid",) * 3)
    assert rigid.step(2, [0, 1]).supported


def test_step_depends_only_on_placed_neighbours() -> None:
    checker = _two_cubes(("rigid",) * 3)
    assert checker.neighbours(2).tolist() == [1]
    assert checker.step(2, [1]) == checker.step(2, [0, 1])


def test_a_finer_pyramid_brackets_the_friction_cone() -> None:
    """With 64 edges the inscribed pyramid under-estimates friction by at most
    1 - cos(pi / 64) = 0.12 %: on the 20 degree ramp (tan = 0.36397) mu 0.3645 holds the
    block whatever the pyramid's turn (0.36406 at worst) and mu 0.3635 never (0.3635 at
    best), so the options reach the balance and the cone converges on Coulomb's."""
    geometry = support_of(gravity.block_on_ramp(slope_deg=20.0))
    for friction, expected in ((0.3635, False), (0.3645, True)):
        options = SupportOptions(friction=friction, cone_edges=64)
        assert SupportChecker.of(geometry, options=options).step(1, [0]).supported is expected


def test_holds_refuse_an_order_that_is_not_a_permutation() -> None:
    with pytest.raises(PlanError, match="permutations"):
        _two_cubes(("rigid",) * 3).holds([[0, 0, 1]])


# --- population, subsets and the memo agree ----------------------------------------------


def _by_steps(checker: SupportChecker, order: list[int]) -> tuple[list[bool], list[bool]]:
    """Supported and stable flags of each step from ``step`` and ``stable_after``."""
    supported, stable, mask = [], [], 0
    for k in order:
        supported.append(
            checker.step(k, [j for j in range(checker.n) if (mask >> j) & 1]).supported
        )
        stable.append(bool(checker.stable_after([mask])[0, k]))
        mask |= 1 << k
    return supported, stable


@pytest.mark.parametrize(
    ("name", "masses", "fewest"),
    [("cover_on_spacers", (), 0), ("l_stand", (("weight", 40000.0),), 1), ("block_stack", (), 0)],
)
def test_population_subsets_and_steps_agree(name: str, masses: tuple, fewest: int) -> None:
    """Every order of the product: ``count_holds`` of the whole population equals the
    step-by-step answers, and ``holds_after`` (the exact front's transition) sums to it.
    The fewest holds: 0 where the product can be built bottom up; 1 for the heavy L-stand,
    whose finished whole tips over (the last step of every order)."""
    names, geometry = _model(name, masses)
    orders = np.array(list(itertools.permutations(range(len(names)))))
    checker = SupportChecker.of(geometry)
    population = count_holds(orders, checker)
    assert isinstance(population, Holds) and population.holds.shape == (len(orders),)
    fresh = SupportChecker.of(geometry)
    for row, order in enumerate(orders.tolist()):
        supported, stable = _by_steps(fresh, order)
        assert population.supported[row].tolist() == supported
        assert population.stable[row].tolist() == stable
        masks = np.cumsum([0] + [1 << k for k in order[:-1]])
        transition = fresh.holds_after(masks)
        assert int(transition[np.arange(len(order)), order].sum()) == population.holds[row]
    again = count_holds(orders, checker)  # memo filled: same answers
    assert np.array_equal(again.holds, population.holds)
    assert population.holds.min() == fewest
