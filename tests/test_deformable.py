"""Deformable parts: rings scaled in their plane until they can leave, strings by their pins."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import trimesh

from asgen.directions import DIRECTIONS
from asgen.model import Assembly, ModelConfig, Part, part_shells
from asgen.relations import RelationOptions
from asgen.relations.compute import compute_relations
from asgen.relations.deformable import (
    RingSearchOptions,
    find_end_pieces,
    ring_plane,
    scaled_geometry,
)
from asgen.relations.geometry import prepare_part
from asgen.relations.values import Deformation, Relations
from asgen.synth.drive_units import build_drive_unit, rubber_band_drive, wire_unit
from asgen.synth.sweeps import hull_centreline, torus_ring
from helpers import scale_ring_mesh

ALL_BLOCKED = [False] * 6
ONLY = {label: [d == label for d in DIRECTIONS] for label in DIRECTIONS}
ALONG_Y = [d in ("+y", "-y") for d in DIRECTIONS]
ALONG_Z = [d in ("+z", "-z") for d in DIRECTIONS]


def as_rigid(assembly: Assembly) -> Assembly:
    parts = tuple(replace(p, kind="rigid", kind_source="default") for p in assembly.parts)
    return replace(assembly, parts=parts)


def deformation(rel: Relations, name: str) -> Deformation:
    found = [d for d in rel.deformations if d.part == name]
    assert len(found) == 1, rel.deformations
    return found[0]


def free_of(rel: Relations, a: str, b: str) -> list[bool]:
    return rel.free[:, rel.index(a), rel.index(b)].tolist()


# --- a rubber band round two flanged pulleys ------------------------------------------------


@pytest.fixture(scope="module")
def band_unit() -> Assembly:
    return build_drive_unit(rubber_band_drive())


@pytest.fixture(scope="module")
def band_relations(band_unit: Assembly) -> Relations:
    return compute_relations(band_unit)


def test_rigid_band_is_caged(band_unit: Assembly) -> None:
    rel = compute_relations(as_rigid(band_unit))
    for pulley in ("pulley_1", "pulley_2"):
        # flanges block +-y, the wrap round each core blocks every in-plane translation
        assert free_of(rel, "rubber_band", pulley) == ALL_BLOCKED
    assert rel.deformations == ()


def test_band_expands_over_the_flanges(band_relations: Relations) -> None:
    rel = band_relations
    info = deformation(rel, "rubber_band")
    assert (info.kind, info.kind_source) == ("ring", "name")
    # Two equal pulleys (core 10, flange 12) about the band's centre: the band's inner contour
    # clears the flanges at s = 12 / 10 = 1.2, less the two erosions (0.065 mm each, the
    # penetration tolerance of this 161 mm model): s >= (12 - 0.13) / 10 = 1.187; the search
    # stops within its resolution above that.
    assert info.factor is not None
    assert 1.185 <= info.factor <= 1.2 + RingSearchOptions().resolution
    assert info.freed == ("+y", "-y")  # along the pulley axis
    for pulley in ("pulley_1", "pulley_2"):
        assert free_of(rel, "rubber_band", pulley) == ALONG_Y
        assert free_of(rel, pulley, "rubber_band") == ALONG_Y
    r = rel.index("rubber_band")
    assert not rel.insertion[r].any() and not rel.insertion[:, r].any()
    assert (rel.insertion_axis[r] == -1).all() and (rel.insertion_axis[:, r] == -1).all()
    # the band still touches its pulleys in the product; stretched, it is slack (C = 0)
    assert rel.contact[r].tolist() == [n.startswith("pulley") for n in rel.names]
    assert rel.C[r].tolist() == [0] * rel.n


def test_rigid_relations_are_untouched_by_the_ring(
    band_relations: Relations, band_unit: Assembly
) -> None:
    rigid = compute_relations(as_rigid(band_unit))
    r = band_relations.index("rubber_band")
    keep = [k for k in range(band_unit.n) if k != r]
    grid = np.ix_(range(6), keep, keep)
    assert np.array_equal(band_relations.free[grid], rigid.free[grid])
    assert np.array_equal(band_relations.C[np.ix_(keep, keep)], rigid.C[np.ix_(keep, keep)])


# --- O-rings ----------------------------------------------------------------------------------


def revolved(profile: list[list[float]], sections: int = 96) -> trimesh.Trimesh:
    mesh = trimesh.creation.revolve(np.array(profile + profile[:1], float), sections=sections)
    if mesh.volume < 0:
        mesh.invert()
    assert mesh.is_watertight
    return mesh


def shaft_with_groove(radius: float, groove: float, z0: float, z1: float) -> trimesh.Trimesh:
    return revolved(
        [
            [0, 0],
            [radius, 0],
            [radius, z0],
            [groove, z0],
            [groove, z1],
            [radius, z1],
            [radius, 20],
            [0, 20],
        ]
    )


def sleeve_with_groove(bore: float, groove: float, z0: float, z1: float) -> trimesh.Trimesh:
    return revolved(
        [
            [bore, 0],
            [12, 0],
            [12, 20],
            [bore, 20],
            [bore, z1],
            [groove, z1],
            [groove, z0],
            [bore, z0],
        ]
    )


def o_ring(centreline: float, tube: float) -> trimesh.Trimesh:
    # centreline polygon circumscribes its circle; a fine one so the ring sits in the groove
    return torus_ring([0, 0, 10], [0, 0, 1], centreline, tube, arc_samples=192, section_samples=16)


@pytest.mark.parametrize("groove", [4.0, 4.2, 4.4])
def test_o_ring_on_a_shaft_expands_to_leave(groove: float) -> None:
    # shaft r = 5 with a groove (bottom r = groove, z 9.2..10.8) holding a ring of section
    # r = 0.8 whose inner radius is the groove's: scaled by s its inner radius s * groove
    # passes the shaft when s * groove >= 5 - 2 e (both parts are eroded by e, the
    # penetration tolerance), so s* = (5 - 2 e) / groove: 1.25, 1.19, 1.136 less a little.
    shaft = shaft_with_groove(5.0, groove, 9.2, 10.8)
    ring = o_ring((groove + 0.8) * np.cos(np.pi / 192) + 1e-4, 0.8)
    unit = Assembly((Part("shaft", shaft), Part("o_ring", ring, kind="ring", kind_source="name")))
    rigid = compute_relations(as_rigid(unit))
    assert free_of(rigid, "o_ring", "shaft") == ALL_BLOCKED
    rel = compute_relations(unit)
    info = deformation(rel, "o_ring")
    expected = (5.0 - 2 * rel.penetration_tolerance) / groove
    assert info.factor is not None
    assert expected - 0.004 <= info.factor <= expected + RingSearchOptions().resolution + 0.004
    assert info.freed == ("+z", "-z")
    assert free_of(rel, "o_ring", "shaft") == ALONG_Z
    assert not rel.insertion.any()


@pytest.mark.parametrize("groove", [5.6, 5.8, 6.2])
def test_o_ring_in_a_bore_contracts_to_leave(groove: float) -> None:
    # bore r = 5 with a groove (bottom r = groove, z 9.2..10.8) holding a ring of section
    # r = 0.8 whose outer radius is the groove's: scaled by s its outer radius s * groove
    # passes the bore when s * groove <= 5 + 2 e, so s* = (5 + 2 e) / groove: 0.893, 0.862,
    # 0.806 plus a little; the search comes down to within its resolution of it.
    sleeve = sleeve_with_groove(5.0, groove, 9.2, 10.8)
    ring = o_ring(groove - 0.8, 0.8)
    unit = Assembly((Part("sleeve", sleeve), Part("o_ring", ring, kind="ring", kind_source="file")))
    rigid = compute_relations(as_rigid(unit))
    assert free_of(rigid, "o_ring", "sleeve") == ALL_BLOCKED
    rel = compute_relations(unit)
    info = deformation(rel, "o_ring")
    assert info.kind_source == "file"
    expected = (5.0 + 2 * rel.penetration_tolerance) / groove
    assert info.factor is not None
    assert expected - RingSearchOptions().resolution - 0.004 <= info.factor <= expected + 0.004
    assert info.freed == ("+z", "-z")
    assert free_of(rel, "o_ring", "sleeve") == ALONG_Z
    # the sleeve cages the unscaled ring: it must come first
    assert rel.precedence.tolist() == [[False, True], [False, False]]
    assert "assembled after sleeve" in info.note


def test_a_ring_no_factor_frees_is_reported() -> None:
    # a deep groove (bottom r = 2.2, shaft r = 5): the ring would have to grow by 127 %
    shaft = shaft_with_groove(5.0, 2.2, 9.2, 10.8)
    ring = o_ring(3.0 * np.cos(np.pi / 192) + 1e-4, 0.8)
    unit = Assembly((Part("shaft", shaft), Part("o_ring", ring, kind="ring", kind_source="name")))
    rel = compute_relations(unit)
    info = deformation(rel, "o_ring")
    assert info.factor is None and info.freed == ()
    assert "'shaft'" in info.note
    assert any("'o_ring'" in w and "no radial scale factor" in w for w in rel.warnings)
    assert free_of(rel, "o_ring", "shaft") == ALL_BLOCKED  # its assembled shape, caged
    assert not rel.precedence.any()  # no factor: no precedence


def test_a_ring_free_as_it_is_is_not_scaled() -> None:
    # an O-ring lying on a plate can be lifted off: factor 1, nothing newly freed
    plate = trimesh.creation.box([40, 40, 2])
    plate.apply_translation([0, 0, 8])
    ring = o_ring(8.0, 1.0)
    unit = Assembly((Part("plate", plate), Part("o_ring", ring, kind="ring", kind_source="name")))
    rel = compute_relations(unit)
    info = deformation(rel, "o_ring")
    assert (info.factor, info.freed) == (1.0, ())
    assert free_of(rel, "o_ring", "plate") == [True, True, True, True, True, False]
    assert rel.C[0, 1] == 12 - 7  # resting on a face: +-x +-y +z and the rotation about z free


def test_ring_search_stops_at_its_strain_and_resolution(band_unit: Assembly) -> None:
    """The band clears the flanges at s = 1.187 (``test_band_expands_over_the_flanges``): a
    search allowed 15 % strain finds no factor; one allowed 25 % in steps of 0.05 and a
    resolution of 0.02 stops within 0.02 above 1.187."""

    def search(**given: float) -> Relations:
        return compute_relations(band_unit, RelationOptions(ring_search=RingSearchOptions(**given)))

    short = deformation(search(max_strain=0.15, step=0.05), "rubber_band")
    assert short.factor is None and short.freed == ()
    coarse = deformation(search(max_strain=0.25, step=0.05, resolution=0.02), "rubber_band")
    assert coarse.factor is not None and 1.185 <= coarse.factor <= 1.2 + 0.02
    assert coarse.freed == ("+y", "-y")


# --- ring plane and scaling -----------------------------------------------------------------


def test_ring_centre_comes_from_the_centreline_not_the_box() -> None:
    from asgen.synth.drive_units import belt_drive

    spec = belt_drive()
    belt = build_drive_unit(spec).parts[-1].mesh
    centres = np.array([[p.x, p.z] for p in spec.pulleys])
    line = hull_centreline(
        centres, [p.r_core + spec.ring_radius for p in spec.pulleys], spec.arc_samples
    )
    seg = np.roll(line, -1, axis=0) - line
    length = np.linalg.norm(seg, axis=1)
    mid = line + seg / 2
    centroid = (mid * length[:, None]).sum(axis=0) / length.sum()
    plane = ring_plane(belt)
    assert np.allclose(plane.normal, [0, 1, 0], atol=1e-6)
    assert np.hypot(*(plane.centre[[0, 2]] - centroid)) < 0.1
    box_centre = belt.bounds.mean(axis=0)[[0, 2]]
    assert np.hypot(*(box_centre - centroid)) > 3.0
    assert plane.flatness < 0.05


def test_scaling_keeps_the_thickness_across_the_plane() -> None:
    ring = torus_ring([1.0, 2.0, 3.0], [1.0, 1.0, 0.0], 10.0, 1.0)
    plane = ring_plane(ring)
    assert np.allclose(plane.normal, np.array([1.0, 1.0, 0.0]) / np.sqrt(2), atol=1e-9)
    assert np.allclose(plane.centre, [1, 2, 3], atol=1e-9)
    base = prepare_part(ring, 0.5, np.random.default_rng(0))
    wide = scaled_geometry(base, plane, 1.25).mesh
    offset = np.asarray(base.vertices) - plane.centre
    scaled = np.asarray(wide.vertices) - plane.centre
    along = offset @ plane.normal
    assert np.allclose(scaled @ plane.normal, along)
    across = offset - np.outer(along, plane.normal)
    assert np.allclose(scaled - np.outer(along, plane.normal), 1.25 * across)
    assert wide.is_watertight and wide.volume > ring.volume


# --- a wire with pins in terminal blocks, lying across a housing -----------------------------


WIRE_PARTS = ("base", "terminal_block_1", "terminal_block_2", "housing", "wire_1")


@pytest.fixture(scope="module")
def wire_assembly() -> Assembly:
    unit = build_drive_unit(wire_unit(1))
    return Assembly(
        tuple(p for p in unit.parts if p.name in WIRE_PARTS), config=ModelConfig(up="+z")
    )


def check_wire_relations(rel: Relations) -> None:
    for block in ("terminal_block_1", "terminal_block_2"):
        w, b = rel.index("wire_1"), rel.index(block)
        # the pin sits in a blind hole, on its bottom: only up is free; it is inserted along z
        assert free_of(rel, "wire_1", block) == ONLY["+z"]
        assert rel.insertion[w, b] and rel.insertion_axis[w, b] == 2
        assert not rel.insertion[b, w]
    # the length lies on the housing but neither blocks nor is blocked: the wire may come
    # down onto it (-z) and the housing may leave upwards (+z); only the pins, either side of
    # the housing, still meet it when moved along x
    assert not rel.contact[rel.index("wire_1"), rel.index("housing")]
    assert free_of(rel, "wire_1", "housing") == [False, False, True, True, True, True]


def test_wire_acts_through_its_pins(wire_assembly: Assembly) -> None:
    rel = compute_relations(wire_assembly)
    check_wire_relations(rel)
    info = deformation(rel, "wire_1")
    assert (info.kind, info.factor) == ("string", None)
    assert len(info.end_pieces) == 2
    assert all("separate shell" in e for e in info.end_pieces)


def test_rigid_wire_would_block_the_housing(wire_assembly: Assembly) -> None:
    rel = compute_relations(as_rigid(wire_assembly))
    assert rel.contact[rel.index("wire_1"), rel.index("housing")]
    assert free_of(rel, "wire_1", "housing") == [False, False, True, True, True, False]


def test_fused_wire_finds_its_pins_from_the_tips(wire_assembly: Assembly) -> None:
    wire = wire_assembly.parts[wire_assembly.index("wire_1")]
    length, *pins = part_shells(wire.mesh)
    # fuse the pins into the length (each pushed 0.5 mm up into it), as one solid
    grown = []
    for pin in pins:
        (x0, y0, z0), (x1, y1, z1) = pin.bounds
        centre = [(x0 + x1) / 2, (y0 + y1) / 2]
        grown.append(
            trimesh.creation.cylinder(
                1.0, segment=[[*centre, z0], [*centre, z1 + 0.5]], sections=64
            )
        )
    fused = trimesh.boolean.union([length, *grown], engine="manifold")
    assert len(part_shells(fused)) == 1
    parts = tuple(replace(p, mesh=fused) if p.name == "wire_1" else p for p in wire_assembly.parts)
    unit = replace(wire_assembly, parts=parts)
    others = [(p.name, p.mesh) for p in unit.parts if p.name != "wire_1"]
    pieces, described = find_end_pieces(unit.parts[-1], others, 0.05)
    assert len(pieces) == 2
    held = sorted(d.split("held by ")[1].split()[0] for d in described)
    assert held == ["'terminal_block_1'", "'terminal_block_2'"]
    for piece in pieces:
        # the pin from the hole's bottom (z = 9) up to its mouth (z = 15), 2 mm across; the
        # mouth is found to the split faces' length (9.5 mm halved 4 times: 0.59 mm)
        assert piece.bounds[0, 2] == pytest.approx(9.0, abs=1e-6)
        assert 15.0 - 0.6 <= piece.bounds[1, 2] <= 15.0 + 0.05
        assert piece.bounds[1, 0] - piece.bounds[0, 0] == pytest.approx(2.0, abs=0.01)
    check_wire_relations(compute_relations(unit))


def test_end_pieces_named_in_the_file(wire_assembly: Assembly) -> None:
    wire = wire_assembly.parts[wire_assembly.index("wire_1")]
    named = replace(wire, end_pieces=("shell:1", "shell:-1"), kind_source="file")
    pieces, described = find_end_pieces(named, [], 0.05)
    assert [len(p.faces) for p in pieces] == [len(s.faces) for s in part_shells(wire.mesh)[1:]]
    assert described == ("shell:1 (named in asgen.toml)", "shell:-1 (named in asgen.toml)")


def test_string_without_end_pieces_is_kept_and_reported() -> None:
    hose = trimesh.creation.cylinder(1.0, 50.0)
    floor = trimesh.creation.box([60, 60, 2])
    floor.apply_translation([0, 0, -26])
    unit = Assembly((Part("floor", floor), Part("hose", hose, kind="string", kind_source="name")))
    rel = compute_relations(unit)
    info = deformation(rel, "hose")
    assert info.end_pieces == () and "no rigid end pieces" in info.note
    assert any("'hose'" in w for w in rel.warnings)
    assert rel.contact[0, 1]  # kept whole: it rests on the floor


# --- the real WRS2020 belt drive -------------------------------------------------------------


def test_wrs_belt_is_a_ring_with_a_factor(belt_drive: Relations) -> None:
    rel = belt_drive
    b = rel.index("06_belt")
    assert rel.kinds[b] == "ring"
    info = deformation(rel, "06_belt")
    assert info.kind_source == "name"
    # pulley rims 16 / 31 mm over grooves 13 / 28 mm; scaled about the belt's centre the motor
    # pulley is the last to clear, at about 1.11
    assert info.factor is not None and 1.05 < info.factor < 1.2
    assert set(info.freed) == {"+y", "-y"}  # model z, the pulley axes, in the +y-up frame
    pulleys = [rel.index(n) for n in ("05_motor_pulley", "11_output_pulley", "13_idler_pulley")]
    assert rel.contact[b].nonzero()[0].tolist() == pulleys
    for p in pulleys:
        assert rel.free[2, b, p] and rel.free[3, b, p]
    assert not rel.insertion[b].any() and not rel.insertion[:, b].any()
    assert "deform" in dict(rel.timings)  # its cost is measured in benchmarks/bench_deformable.py


def test_scaled_geometry_agrees_with_preparing_the_scaled_mesh(band_unit: Assembly) -> None:
    from asgen.relations.free import translation_free_prepared

    band = band_unit.parts[band_unit.index("rubber_band")].mesh
    pulley = band_unit.parts[band_unit.index("pulley_1")].mesh
    spacing, tol = 0.5, 0.065
    rng = np.random.default_rng(0)
    base, other = prepare_part(band, spacing, rng), prepare_part(pulley, spacing, rng)
    plane = ring_plane(band)
    for factor, expected in ((1.1, ALL_BLOCKED), (1.25, ALONG_Y)):
        derived = scaled_geometry(base, plane, factor)
        scaled = scale_ring_mesh(band, plane.centre, plane.normal, factor)
        fresh = prepare_part(scaled, spacing, np.random.default_rng(1))
        assert np.allclose(derived.vertices, fresh.vertices)
        assert np.allclose(derived.face_normals, fresh.face_normals, atol=1e-9)
        for geometry in (derived, fresh):
            got = [
                translation_free_prepared(geometry, other, v, tol)
                for v in np.repeat(np.eye(3), 2, axis=0) * np.tile([1.0, -1.0], 3)[:, None]
            ]
            assert got == expected


def test_chain_of_separate_links_slides_off_like_a_band() -> None:
    from asgen.synth.drive_units import chain_drive

    unit = build_drive_unit(replace(chain_drive(), chain_links=40))
    rel = compute_relations(unit)
    info = deformation(rel, "chain")
    # sprocket core 15, flange 18: the links' inner faces clear the flanges at s = 1.2
    assert info.factor is not None and 1.18 <= info.factor <= 1.2 + 0.0025
    assert info.freed == ("+y", "-y")
    for sprocket in ("sprocket_1", "sprocket_2"):
        assert free_of(rel, "chain", sprocket) == ALONG_Y


def test_a_support_the_band_rests_on_does_not_stop_the_stretch(band_unit: Assembly) -> None:
    # a block under the band's lower run, between the pulleys: the band rests on it (z = 38)
    support = trimesh.creation.box(bounds=[[-15.0, 7.5, 30.0], [15.0, 10.5, 38.0]])
    unit = replace(band_unit, parts=(*band_unit.parts, Part("support", support)))
    rel = compute_relations(unit)
    b, s = rel.index("rubber_band"), rel.index("support")
    assert rel.contact[b].tolist() == [n.startswith("pulley") or n == "support" for n in rel.names]
    info = deformation(rel, "rubber_band")
    assert info.factor is not None and 1.185 <= info.factor <= 1.2025
    assert "as assembled against support" in info.note
    # against the support, the band keeps its assembled shape: it can be lifted off it
    assert free_of(rel, "rubber_band", "support") == [True, True, True, True, True, False]
    assert rel.C[b, s] == 12 - 7  # resting on a face: +-x +-y +z and the rotation about z free


def test_trials_cast_rays_at_the_scaled_ring_through_the_unscaled_scene() -> None:
    from asgen.relations.geometry import RayScene
    from asgen.relations.ring_shape import ring_plane, scaled_geometry

    ring = trimesh.creation.annulus(r_min=8.0, r_max=10.0, height=2.0, sections=48)
    base = prepare_part(ring, 0.5, np.random.default_rng(0))
    plane = ring_plane(ring)
    rng = np.random.default_rng(1)
    origins = rng.uniform(-20.0, 20.0, (400, 3))
    directions = rng.uniform([-12.0, -12.0, -1.0], [12.0, 12.0, 1.0], (400, 3)) - origins
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)  # aimed at the ring
    before = base.scene.first_hit(origins, directions)
    for factor in (0.8, 1.25):
        scaled = scaled_geometry(base, plane, factor)
        built = RayScene(np.asarray(scaled.mesh.vertices), np.asarray(scaled.mesh.faces))
        hit, t = scaled.scene.first_hit(origins, directions)
        want_hit, want_t = built.first_hit(origins, directions)
        assert (hit >= 0).sum() > 50  # the rays do meet the ring
        same = hit == want_hit
        assert same.mean() > 0.99  # a ray grazing an edge may pick its neighbour
        assert np.allclose(t[same], want_t[same], atol=1e-4)
    # mapping leaves the scene it was derived from as it was
    after = base.scene.first_hit(origins, directions)
    assert np.array_equal(after[0], before[0]) and np.array_equal(after[1], before[1])
