"""Tests of the synthetic drive units and the peg grid: closed parts, intended contacts only."""

from __future__ import annotations

import itertools
from dataclasses import replace

import fcl
import numpy as np
import pytest
import trimesh

from asgen.errors import ModelError
from asgen.model.assembly import Assembly
from asgen.synth.drive_units import (
    DriveUnitSpec,
    PulleySpec,
    belt_drive,
    build_drive_unit,
    chain_drive,
    rubber_band_drive,
    sample_drive_unit_spec,
    wire_unit,
)
from asgen.synth.peg_grid import build_peg_grid
from asgen.synth.sweeps import hull_centreline, torus_ring

TOUCH = 1e-3  # mm: closer than this is touching
OVERLAP_VOLUME = 1e-3  # mm^3: a touching pair may overlap by meshing error, never more


def _fcl(mesh: trimesh.Trimesh) -> fcl.CollisionObject:
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.faces))
    model.addSubModel(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int32))
    model.endModel()
    return fcl.CollisionObject(model)


def touching_pairs(assembly: Assembly) -> set[frozenset[str]]:
    objects = [_fcl(p.mesh) for p in assembly.parts]
    pairs = set()
    for i, j in itertools.combinations(range(assembly.n), 2):
        distance = fcl.distance(objects[i], objects[j], fcl.DistanceRequest(), fcl.DistanceResult())
        if distance < TOUCH:
            pairs.add(frozenset((assembly.names[i], assembly.names[j])))
    return pairs


def overlap_volume(a: trimesh.Trimesh, b: trimesh.Trimesh) -> float:
    common = trimesh.boolean.intersection([a, b], engine="manifold")
    t = np.asarray(common.triangles, dtype=float).reshape(-1, 3, 3)
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def expected_drive_contacts(assembly: Assembly, spec: DriveUnitSpec) -> set[frozenset[str]]:
    wheel = "sprocket" if spec.ring == "chain" else "pulley"
    pairs = {frozenset(("base", "plate"))}
    for k in range(1, len(spec.pulleys) + 1):
        pairs |= {frozenset(("plate", f"shaft_{k}")), frozenset((f"shaft_{k}", f"{wheel}_{k}"))}
        if spec.ring is not None:
            pairs.add(frozenset((f"{wheel}_{k}", str(spec.ring))))
    if spec.wires:
        pairs |= {
            frozenset(("base", b)) for b in ("terminal_block_1", "terminal_block_2", "housing")
        }
        for k in range(1, spec.wires + 1):
            for other in ("terminal_block_1", "terminal_block_2", "housing"):
                pairs.add(frozenset((f"wire_{k}", other)))
    assert all(name in assembly.names for pair in pairs for name in pair)
    return pairs


PRESETS = {
    "rubber_band": rubber_band_drive(),
    "belt": belt_drive(),
    "chain": chain_drive(),
    "wires": wire_unit(2),
}


@pytest.fixture(scope="module", params=sorted(PRESETS))
def preset(request: pytest.FixtureRequest) -> tuple[DriveUnitSpec, Assembly]:
    spec = PRESETS[request.param]
    return spec, build_drive_unit(spec)


def test_every_part_is_a_closed_solid(preset: tuple[DriveUnitSpec, Assembly]) -> None:
    _, unit = preset
    for part in unit.parts:
        assert part.mesh.is_watertight, part.name
        assert part.mesh.is_winding_consistent, part.name
        assert part.mesh.volume > 0, part.name


def test_exactly_the_intended_parts_touch(preset: tuple[DriveUnitSpec, Assembly]) -> None:
    spec, unit = preset
    assert touching_pairs(unit) == expected_drive_contacts(unit, spec)


def test_touching_parts_do_not_overlap(preset: tuple[DriveUnitSpec, Assembly]) -> None:
    _, unit = preset
    meshes = dict(zip(unit.names, (p.mesh for p in unit.parts), strict=True))
    for pair in touching_pairs(unit):
        a, b = sorted(pair)
        assert overlap_volume(meshes[a], meshes[b]) < OVERLAP_VOLUME, (a, b)


def test_kinds_come_from_the_names(preset: tuple[DriveUnitSpec, Assembly]) -> None:
    _, unit = preset
    for part in unit.parts:
        if part.name in RING_NAMES:
            assert (part.kind, part.kind_source) == ("ring", "name")
        elif part.name.startswith("wire_"):
            assert (part.kind, part.kind_source) == ("string", "name")
        else:
            assert (part.kind, part.kind_source) == ("rigid", "default")
    assert unit.units == "mm" and unit.config.up == "+z"


RING_NAMES = ("rubber_band", "belt", "chain")


def test_kind_names_are_recognised_by_the_classifier() -> None:
    from asgen.model.kinds import classify_kind

    unit = build_drive_unit(wire_unit(1))
    ring_unit = build_drive_unit(chain_drive())
    for part in (*unit.parts, *ring_unit.parts):
        assert (classify_kind(part.name) or "rigid") == part.kind, part.name


def test_ring_lies_on_every_groove_bottom() -> None:
    spec = belt_drive()
    unit = build_drive_unit(spec)
    belt = unit.parts[unit.index("belt")].mesh
    for p in spec.pulleys:
        radial = np.hypot(belt.vertices[:, 0] - p.x, belt.vertices[:, 2] - p.z)
        # the innermost vertices are on the groove bottom, to the polygon's sagitta
        sagitta = (p.r_core + spec.ring_radius) * (1.0 / np.cos(np.pi / spec.arc_samples) - 1.0)
        assert p.r_core <= radial.min() <= p.r_core + sagitta + 1e-9
    # a belt round three pulleys is not a circle about its centre
    centre = belt.center_mass
    radial = np.hypot(belt.vertices[:, 0] - centre[0], belt.vertices[:, 2] - centre[2])
    assert radial.max() - radial.min() > 20.0
    # it lies in the plane y = const through the groove middle
    y_mid = spec.plate_t + spec.gap + spec.flange_w + spec.ring_radius
    assert belt.vertices[:, 1].min() == pytest.approx(y_mid - spec.ring_radius)
    assert belt.vertices[:, 1].max() == pytest.approx(y_mid + spec.ring_radius)


def test_hull_centreline_of_two_circles_is_a_stadium() -> None:
    line = hull_centreline([[0.0, 0.0], [20.0, 0.0]], [5.0, 5.0], arc_samples=64)
    dist = np.hypot(line[:, 0] - np.clip(line[:, 0], 0.0, 20.0), line[:, 1])
    assert dist.min() >= 5.0 - 1e-12
    assert dist.max() <= 5.0 / np.cos(np.pi / 64) + 1e-12
    # counter-clockwise: positive signed area
    x, y = line[:, 0], line[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0


def test_torus_ring_dimensions() -> None:
    ring = torus_ring([0.0, 0.0, 5.0], [0.0, 0.0, 1.0], 10.0, 1.0, 64, 8)
    assert ring.is_watertight and ring.volume > 0
    radial = np.hypot(ring.vertices[:, 0], ring.vertices[:, 1])
    assert radial.min() == pytest.approx(10.0 / np.cos(np.pi / 64) - 1.0)
    assert ring.bounds[:, 2] == pytest.approx([4.0, 6.0])


def test_wire_is_a_length_and_two_pins() -> None:
    unit = build_drive_unit(wire_unit(1))
    wire = unit.parts[unit.index("wire_1")].mesh
    shells = sorted(wire.split(only_watertight=True), key=lambda m: m.volume)
    assert len(shells) == 3
    pins, length = shells[:2], shells[2]
    for pin in pins:
        extents = pin.bounds[1] - pin.bounds[0]
        assert extents[2] > extents[0] == pytest.approx(2.0)  # vertical pins, 2 mm diameter
    assert length.bounds[1, 0] - length.bounds[0, 0] > 100.0


def test_same_spec_same_geometry() -> None:
    a = build_drive_unit(belt_drive())
    b = build_drive_unit(belt_drive())
    for pa, pb in zip(a.parts, b.parts, strict=True):
        assert np.array_equal(pa.mesh.vertices, pb.mesh.vertices)
        assert np.array_equal(pa.mesh.faces, pb.mesh.faces)


@pytest.mark.parametrize("ring", ["rubber_band", "belt", "chain"])
def test_sampled_variants_are_valid_and_seeded(ring: str) -> None:
    first = sample_drive_unit_spec(ring, np.random.default_rng(3))  # type: ignore[arg-type]
    again = sample_drive_unit_spec(ring, np.random.default_rng(3))  # type: ignore[arg-type]
    assert first == again
    for seed in range(3):
        spec = sample_drive_unit_spec(ring, np.random.default_rng(seed))  # type: ignore[arg-type]
        unit = build_drive_unit(spec)
        assert all(p.mesh.is_watertight for p in unit.parts)
        assert touching_pairs(unit) == expected_drive_contacts(unit, spec)


def test_the_spec_refuses_pulleys_exactly_where_their_flanges_would_meet() -> None:
    """Flanges of radius 12 on centres 24.5 mm apart leave 0.5 mm between them: the unit is
    built and its pulleys touch nothing but their shafts and the band; 1 mm closer, the two
    flanges would cut into each other, and the spec names both pulleys."""
    apart = DriveUnitSpec(
        pulleys=(PulleySpec(-12.25, 50.0, 10.0, 12.0), PulleySpec(12.25, 50.0, 10.0, 12.0))
    )
    unit = build_drive_unit(apart)
    assert touching_pairs(unit) == expected_drive_contacts(unit, apart)
    with pytest.raises(ModelError, match=r"\(-11.75, 50.0\) and \(11.75, 50.0\) overlap"):
        DriveUnitSpec(
            pulleys=(PulleySpec(-11.75, 50.0, 10.0, 12.0), PulleySpec(11.75, 50.0, 10.0, 12.0))
        )


@pytest.mark.parametrize("n", [1, 2, 7, 25])
def test_peg_grid_has_exactly_n_parts(n: int) -> None:
    grid = build_peg_grid(n)
    assert grid.n == n
    assert all(p.mesh.is_watertight and p.kind == "rigid" for p in grid.parts)


def test_peg_grid_contacts() -> None:
    grid = build_peg_grid(8)  # base, two full cells, one block
    expected = {
        frozenset(p)
        for p in [
            ("base", "block_1"),
            ("block_1", "peg_1"),
            ("peg_1", "collar_1"),
            ("block_1", "collar_1"),
            ("base", "block_2"),
            ("block_2", "peg_2"),
            ("peg_2", "collar_2"),
            ("block_2", "collar_2"),
            ("base", "block_3"),
        ]
    }
    assert touching_pairs(grid) == expected
    meshes = {p.name: p.mesh for p in grid.parts}
    for pair in expected:
        a, b = sorted(pair)
        assert overlap_volume(meshes[a], meshes[b]) < OVERLAP_VOLUME
    for k in (50, 100):
        assert build_peg_grid(k).n == k


def test_chain_of_links_is_separate_shells_round_the_sprockets() -> None:
    spec = replace(chain_drive(), chain_links=40)
    unit = build_drive_unit(spec)
    chain = unit.parts[unit.index("chain")].mesh
    links = chain.split(only_watertight=True)
    assert len(links) == 40 and chain.is_watertight
    objects = [_fcl(link) for link in links]
    gaps = [
        fcl.distance(objects[k], objects[(k + 1) % 40], fcl.DistanceRequest(), fcl.DistanceResult())
        for k in range(40)
    ]
    assert min(gaps) > 0.1  # links do not touch each other
    assert touching_pairs(unit) == expected_drive_contacts(unit, spec)
    with pytest.raises(ModelError, match="chain_links"):
        replace(chain_drive(), chain_links=3)


def test_challenge_unit_has_the_papers_33_parts_and_plans():
    """Model #2 after the paper: 33 parts; every screw inserted into the base and the plate,
    every shaft into its bearing, spacer and pulley, its washer and nut (read as fasteners)
    put onto it, each bearing into the plate; the band a ring with a scale factor, put on
    after the pulleys it wraps; and a connected feasible sequence exists."""
    from asgen.planning.locks import find_sequence
    from asgen.relations import compute_relations
    from asgen.synth.challenge import challenge_drive

    unit = challenge_drive()
    assert unit.n == 33 and all(p.mesh.is_watertight for p in unit.parts)
    rel = compute_relations(unit)
    names = rel.names
    inserted = {(names[i], names[j]) for i, j in np.argwhere(rel.insertion)}
    for k in range(1, 7):
        assert {(f"screw_{k}", "base"), (f"screw_{k}", "plate")} <= inserted
    for k in range(1, 5):
        shaft = f"shaft_{k}"
        for other in ("bearing", "spacer", "pulley"):
            assert (shaft, f"{other}_{k}") in inserted
        for fastener in ("washer", "nut"):  # read as fasteners: put onto the shaft
            assert (f"{fastener}_{k}", shaft) in inserted
        assert (f"bearing_{k}", "plate") in inserted
    (band,) = rel.deformations
    assert band.part == "rubber_band" and band.factor is not None and band.factor > 1
    band_index = names.index("rubber_band")
    assert {names[a] for a in np.flatnonzero(rel.precedence[:, band_index])} >= {
        f"pulley_{k}" for k in range(1, 5)
    }
    assert find_sequence(rel, connected=True) is not None
