"""Parametric drive units with deformable parts: the paper's Case Study 3 products.

A drive unit is what the paper's Case Study 3 plans: a base plate, an upright plate, shafts
through the plate, flanged pulleys (or sprockets) on the shafts, and a ring-shaped part round
the pulley grooves -- a rubber band (model #2), a round rubber belt (#6/#7) or a chain (#8) --
optionally with wires whose rigid pins are inserted into terminal blocks while their flexible
length lies across a housing (#3).

Conventions: millimetres, z up (the base plate lies in the xy plane, its top at ``base_t``),
the upright plate stands in the xz plane at ``0 <= y <= plate_t``, shafts and pulley axes run
along +y, so every ring lies in a vertical xz plane. Every part is a closed (watertight) mesh;
a wire is one part made of three closed shells (its flexible length and the two pins).
Geometry is deterministic from the parameters; ``sample_drive_unit_spec`` draws variants from
an explicit ``rng``.

The ring's centreline is the boundary of the convex hull of the circles ``r_core + (inner
offset of the section)`` round each pulley centre (the tangent hull: a belt round three pulleys
is three arcs joined by straight tangents, not a circle), swept with the ring's section.
Circles are sampled as polygons circumscribing the exact circle, so the ring never cuts into a
groove; it touches the groove bottom to within ``r * (1 / cos(pi / arc_samples) - 1)``
(about 0.002 mm at the defaults).

References
----------
Kiyokawa, Takamatsu, Ogasawara, "Assembly Sequences Based on Multiple Criteria Against
Products with Deformable Parts", Case Study 3 (models #2, #3, #6, #7, #8).

Examples
--------
>>> unit = build_drive_unit(rubber_band_drive())
>>> unit.names
('base', 'plate', 'shaft_1', 'pulley_1', 'shaft_2', 'pulley_2', 'rubber_band')
>>> unit.parts[-1].kind, unit.parts[-1].kind_source
('ring', 'name')
>>> all(p.mesh.is_watertight for p in unit.parts)
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal, cast

import numpy as np
import numpy.typing as npt
import trimesh

from asgen.errors import ModelError
from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.shapes import box
from asgen.synth.sweeps import (
    cut,
    fillet,
    hull_centreline,
    revolve_y,
    rod_y,
    rod_z,
    round_section,
    sweep_section,
)

RingKind = Literal["rubber_band", "belt", "chain"]
RING_KINDS: tuple[str, ...] = ("rubber_band", "belt", "chain")

_Y = np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True, slots=True)
class PulleySpec:
    """One shaft with a flanged pulley (or sprocket) on it.

    Parameters
    ----------
    x, z : float
        Centre of the shaft in the plate's plane (mm).
    r_core : float
        Radius of the groove bottom, where the ring lies.
    r_flange : float
        Radius of the two flanges either side of the groove.
    """

    x: float
    z: float
    r_core: float
    r_flange: float

    def __post_init__(self) -> None:
        if not 0 < self.r_core < self.r_flange:
            raise ModelError(
                f"pulley at ({self.x}, {self.z}): need 0 < r_core < r_flange, got "
                f"r_core={self.r_core}, r_flange={self.r_flange}"
            )


@dataclass(frozen=True, slots=True)
class DriveUnitSpec:
    """Parameters of a drive unit (all lengths in mm).

    Parameters
    ----------
    ring : {"rubber_band", "belt", "chain"} or None
        The ring-shaped part round the pulleys, or None for none.
    pulleys : tuple of PulleySpec
        The shafts and pulleys, in part order.
    ring_radius : float
        Section radius of a round ring (rubber band, belt).
    chain_height, chain_width : float
        Radial height and axial width of a chain's rectangular section.
    chain_links : int
        0: the chain is one closed band. More: it is that many separate links (boxes 0.8 of
        the pitch long, each its own closed shell, not touching each other), as CAD exports
        a roller chain.
    wires : int
        Number of wires, each with a pin at both ends in two terminal blocks, lying across a
        housing between the blocks (0 for none).
    base_t, plate_t : float
        Thickness of the base plate and of the upright plate.
    shaft_r, head_r, head_len : float
        Shaft radius, radius and length of the shaft head behind the plate.
    flange_w, gap : float
        Width of each flange; gap between the plate's front face and the pulley.
    margin : float
        Plate and base extend this far beyond the pulleys.
    arc_samples, section_samples, sections : int
        Polygon resolution of the ring centreline's arcs (per full turn), of a round ring's
        section, and of revolved parts (shafts, pulleys, pins).
    """

    ring: RingKind | None = "rubber_band"
    pulleys: tuple[PulleySpec, ...] = (
        PulleySpec(-40.0, 50.0, 10.0, 12.0),
        PulleySpec(40.0, 50.0, 10.0, 12.0),
    )
    ring_radius: float = 1.0
    chain_height: float = 4.0
    chain_width: float = 3.0
    chain_links: int = 0
    wires: int = 0
    base_t: float = 5.0
    plate_t: float = 5.0
    shaft_r: float = 3.0
    head_r: float = 5.0
    head_len: float = 3.0
    flange_w: float = 2.0
    gap: float = 1.0
    margin: float = 15.0
    arc_samples: int = 256
    section_samples: int = 12
    sections: int = 64

    def __post_init__(self) -> None:
        where = "drive unit"
        if self.ring is not None and self.ring not in RING_KINDS:
            raise ModelError(
                f"{where}: unknown ring {self.ring!r}; expected one of "
                f"{', '.join(RING_KINDS)} or None"
            )
        if not self.pulleys:
            raise ModelError(f"{where}: needs at least one pulley")
        if self.wires < 0:
            raise ModelError(f"{where}: wires must be >= 0, got {self.wires}")
        if self.chain_links < 0 or 0 < self.chain_links < 8:
            raise ModelError(
                f"{where}: chain_links must be 0 or at least 8, got {self.chain_links}"
            )
        for name in (
            "ring_radius",
            "chain_height",
            "chain_width",
            "base_t",
            "plate_t",
            "shaft_r",
            "head_len",
            "flange_w",
            "margin",
        ):
            if getattr(self, name) <= 0:
                raise ModelError(f"{where}: {name} must be > 0, got {getattr(self, name)}")
        if self.head_r <= self.shaft_r or self.gap < 0:
            raise ModelError(f"{where}: need head_r > shaft_r and gap >= 0")
        if self.section_samples % 4 or self.section_samples < 4 or self.arc_samples < 16:
            raise ModelError(
                f"{where}: section_samples must be a multiple of 4 (>= 4) and arc_samples >= 16"
            )
        for k, p in enumerate(self.pulleys):
            if p.r_core <= self.shaft_r:
                raise ModelError(
                    f"{where}: pulley {k + 1} core radius {p.r_core} does not "
                    f"clear the shaft radius {self.shaft_r}"
                )
            if p.z - p.r_flange - self.ring_thickness <= self.base_t:
                raise ModelError(
                    f"{where}: pulley {k + 1} at z={p.z} is too low: its flange "
                    f"or ring would reach the base plate"
                )
            for q in self.pulleys[k + 1 :]:
                if math.hypot(p.x - q.x, p.z - q.z) <= p.r_flange + q.r_flange:
                    raise ModelError(
                        f"{where}: pulleys at ({p.x}, {p.z}) and ({q.x}, {q.z}) overlap"
                    )

    @property
    def ring_thickness(self) -> float:
        """Radial thickness of the ring section (0 without a ring)."""
        if self.ring is None:
            return 0.0
        return self.chain_height if self.ring == "chain" else 2.0 * self.ring_radius

    @property
    def groove_w(self) -> float:
        """Axial width of each pulley groove: the ring's section width."""
        return self.chain_width if self.ring == "chain" else 2.0 * self.ring_radius


def rubber_band_drive() -> DriveUnitSpec:
    """Model #2: a rubber band round two equal flanged pulleys.

    The band sits flush with the flanges: expanded by ``r_flange / r_core = 1.2`` it clears
    them and slides off along the pulley axis.
    """
    return DriveUnitSpec()


def belt_drive() -> DriveUnitSpec:
    """Models #6/#7: a 4 mm round belt round a motor pulley, an output pulley and an idler.

    The layout follows the WRS2020 belt-drive unit (pitch diameters 30, 60 and 30 mm).
    """
    return DriveUnitSpec(
        ring="belt",
        pulleys=(
            PulleySpec(60.0, 45.0, 13.0, 16.0),
            PulleySpec(-60.0, 45.0, 28.0, 31.0),
            PulleySpec(0.0, 75.0, 13.0, 16.0),
        ),
        ring_radius=2.0,
        section_samples=16,
    )


def chain_drive() -> DriveUnitSpec:
    """Model #8: a chain (one closed band of rectangular section) round two sprockets."""
    return DriveUnitSpec(
        ring="chain",
        pulleys=(PulleySpec(-45.0, 50.0, 15.0, 18.0), PulleySpec(45.0, 50.0, 15.0, 18.0)),
    )


def wire_unit(wires: int = 2) -> DriveUnitSpec:
    """Model #3: the rubber-band drive with wires whose pins go into two terminal blocks."""
    return replace(rubber_band_drive(), wires=wires)


def sample_drive_unit_spec(
    ring: RingKind | None, rng: np.random.Generator, wires: int = 0
) -> DriveUnitSpec:
    """Draw a random variant of a drive unit.

    Two or three pulleys are placed on the plate with random centres and radii (flange
    depth 15-25% of the core radius, so a ring is freed within 30% of radial scaling).

    Parameters
    ----------
    ring : {"rubber_band", "belt", "chain"} or None
        The ring-shaped part.
    rng : numpy.random.Generator
        The only source of randomness.
    wires : int
        Number of wires (see ``DriveUnitSpec``).

    Returns
    -------
    DriveUnitSpec
        A valid specification (pulleys clear each other and the base).
    """
    count = int(rng.integers(2, 4))
    pulleys: list[PulleySpec] = []
    for _ in range(10_000):
        if len(pulleys) == count:
            break
        r_core = float(rng.uniform(9.0, 22.0))
        r_flange = r_core * float(rng.uniform(1.15, 1.25))
        x = float(rng.uniform(-70.0, 70.0))
        z = float(rng.uniform(r_flange + 15.0, 95.0))
        if all(math.hypot(x - q.x, z - q.z) > r_flange + q.r_flange + 8.0 for q in pulleys):
            pulleys.append(
                PulleySpec(round(x, 3), round(z, 3), round(r_core, 3), round(r_flange, 3))
            )
    if len(pulleys) < count:
        raise ModelError(f"drive unit: could not place {count} pulleys apart on the plate")
    ring_radius = 2.0 if ring == "belt" else 1.0
    return DriveUnitSpec(ring=ring, pulleys=tuple(pulleys), ring_radius=ring_radius, wires=wires)


def pulley_profile(
    pulley: PulleySpec, bore: float, flange: float, groove: float, width: float
) -> list[list[float]]:
    """(radius, y) outline of a grooved pulley on a shaft of radius ``bore``, to revolve.

    Flanges of ``flange`` width on both sides of a groove of ``groove`` width at the core
    radius; ``width`` in all (the back flange takes the rest).
    """
    p = pulley
    return [
        [bore, 0.0],
        [p.r_flange, 0.0],
        [p.r_flange, flange],
        [p.r_core, flange],
        [p.r_core, flange + groove],
        [p.r_flange, flange + groove],
        [p.r_flange, width],
        [bore, width],
    ]


def _pulley_y0(spec: DriveUnitSpec) -> float:
    return spec.plate_t + spec.gap


def _pulley_width(spec: DriveUnitSpec) -> float:
    return 2.0 * spec.flange_w + spec.groove_w


def ring_part(spec: DriveUnitSpec) -> Part:
    """Make the ring (kind ring) of ``spec`` round its pulleys' grooves, in the assembled pose."""
    centres = np.array([[p.x, p.z] for p in spec.pulleys])
    y_mid = _pulley_y0(spec) + spec.flange_w + spec.groove_w / 2.0
    if spec.ring == "chain":
        h, w = spec.chain_height, spec.chain_width
        offset = h / 2.0
        section = np.array([[-h / 2, -w / 2], [h / 2, -w / 2], [h / 2, w / 2], [-h / 2, w / 2]])
    else:
        offset = spec.ring_radius
        section = round_section(spec.ring_radius, spec.section_samples)
    radii = np.array([p.r_core for p in spec.pulleys]) + offset
    line2 = hull_centreline(centres, radii, spec.arc_samples)
    # plane (x, z) with normal +y is counter-clockwise seen from -y; flip to see it from +y.
    line2 = line2[::-1]
    line3 = np.column_stack([line2[:, 0], np.full(len(line2), y_mid), line2[:, 1]])
    if spec.ring == "chain" and spec.chain_links:
        mesh = _chain_links(line3, spec.chain_links, spec.chain_height, spec.chain_width)
    else:
        mesh = sweep_section(line3, section, _Y)
    name = str(spec.ring)
    return Part(name, mesh, kind="ring", kind_source="name", source="asgen.synth.drive_units")


def _chain_links(
    line: npt.NDArray[np.float64], links: int, height: float, width: float
) -> trimesh.Trimesh:
    """Boxes along a closed centreline (in a plane of normal +y), one per chain pitch."""
    closed = np.vstack([line, line[:1]])
    step = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    arc = np.concatenate([[0.0], np.cumsum(step)])
    pitch = arc[-1] / links
    at = (np.arange(links) + 0.5) * pitch
    centres = np.column_stack([np.interp(at, arc, closed[:, k]) for k in range(3)])
    ahead = np.column_stack([np.interp(at + 1e-3 * pitch, arc, closed[:, k]) for k in range(3)])
    behind = np.column_stack([np.interp(at - 1e-3 * pitch, arc, closed[:, k]) for k in range(3)])
    boxes = []
    for centre, a, b in zip(centres, ahead, behind, strict=True):
        tangent = (a - b) / np.linalg.norm(a - b)
        outward = np.cross(tangent, _Y)
        frame = np.eye(4)
        frame[:3, :3] = np.column_stack([tangent, _Y, outward])
        frame[:3, 3] = centre
        boxes.append(trimesh.creation.box(extents=(0.8 * pitch, width, height), transform=frame))
    return cast(trimesh.Trimesh, trimesh.util.concatenate(boxes))


def build_drive_unit(spec: DriveUnitSpec) -> Assembly:
    """Build the parts of a drive unit in their assembled pose.

    Parameters
    ----------
    spec : DriveUnitSpec
        The parameters.

    Returns
    -------
    Assembly
        Parts in this order: ``base``, ``plate``, then ``shaft_k`` and ``pulley_k`` (or
        ``sprocket_k`` for a chain) for each pulley, the ring (``rubber_band``, ``belt`` or
        ``chain``, kind ring), then, with wires, ``terminal_block_1``, ``terminal_block_2``,
        ``housing`` and ``wire_k`` (kind string). Units mm, up ``+z``.

    Notes
    -----
    Contacts by construction: base--plate (plate on the base top), plate--shaft (shaft in a
    line-to-line hole, head against the plate's back), shaft--pulley (bore), pulley--ring
    (groove bottom and both groove sides), base--terminal blocks, base--housing,
    block--wire (each pin in a blind hole, resting on its bottom), housing--wire (the length
    lies on the housing's top). Nothing else touches.
    """
    source = "asgen.synth.drive_units"
    s = spec
    xs = np.array([p.x for p in s.pulleys])
    zs = np.array([p.z for p in s.pulleys])
    rf = np.array([p.r_flange for p in s.pulleys]) + s.ring_thickness
    x_lo, x_hi = float((xs - rf).min() - s.margin), float((xs + rf).max() + s.margin)
    z_hi = float((zs + rf).max() + s.margin)
    y0 = _pulley_y0(s)
    width = _pulley_width(s)
    shaft_end = y0 + width + 2.0
    wire_zone = 40.0 if s.wires else 0.0
    y_back = -s.head_len - 5.0
    y_front = shaft_end + 5.0 + wire_zone

    parts: list[Part] = []

    def add(name: str, mesh: trimesh.Trimesh) -> None:
        parts.append(Part(name, mesh, source=source))

    add("base", box([x_lo, y_back, 0.0], [x_hi, y_front, s.base_t]))
    holes = [rod_y(s.shaft_r, p.x, -1.0, s.plate_t + 1.0, p.z, s.sections) for p in s.pulleys]
    plate = cut(box([x_lo, 0.0, s.base_t], [x_hi, s.plate_t, z_hi]), holes, "plate")
    add("plate", plate)
    wheel = "sprocket" if s.ring == "chain" else "pulley"
    for k, p in enumerate(s.pulleys, start=1):
        fw, gw = s.flange_w, s.groove_w
        shaft = revolve_y(
            [
                [0.0, -s.head_len],
                [s.head_r, -s.head_len],
                [s.head_r, 0.0],
                [s.shaft_r, 0.0],
                [s.shaft_r, shaft_end],
                [0.0, shaft_end],
            ],
            p.x,
            0.0,
            p.z,
            s.sections,
        )
        add(f"shaft_{k}", shaft)
        profile = pulley_profile(p, s.shaft_r, fw, gw, width)
        sections = max(s.sections, 2 * s.arc_samples // 4)
        add(f"{wheel}_{k}", revolve_y(profile, p.x, y0, p.z, sections))
    if s.ring is not None:
        parts.append(ring_part(s))
    if s.wires:
        parts.extend(_wire_parts(s, x_lo, x_hi, shaft_end + 5.0, y_front))
    return Assembly(tuple(parts), units="mm", config=ModelConfig(up="+z"), source=source)


def _wire_parts(s: DriveUnitSpec, x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> list[Part]:
    """Terminal blocks, a housing between them and wires with a pin at each end."""
    source = "asgen.synth.drive_units"
    pin_r, hole_depth, pin_out, wire_r = 1.0, 6.0, 3.0, 0.8
    block_h, housing_h = 10.0, 16.0
    top = s.base_t + block_h
    xa, xb = x_lo + 12.0, x_hi - 12.0
    ys = (
        np.linspace(y_lo + 8.0, y_hi - 8.0, s.wires)
        if s.wires > 1
        else np.array([(y_lo + y_hi) / 2.0])
    )
    blocks = []
    for x_c in (xa, xb):
        body = box([x_c - 8.0, y_lo + 2.0, s.base_t], [x_c + 8.0, y_hi - 2.0, top])
        tools = [rod_z(pin_r, x_c, float(y), top - hole_depth, top + 1.0, s.sections) for y in ys]
        blocks.append(cut(body, tools, "terminal block"))
    housing = box([xa + 20.0, y_lo + 2.0, s.base_t], [xb - 20.0, y_hi - 2.0, s.base_t + housing_h])
    parts = [
        Part("terminal_block_1", blocks[0], source=source),
        Part("terminal_block_2", blocks[1], source=source),
        Part("housing", housing, source=source),
    ]
    z_top = top + pin_out
    z_over = s.base_t + housing_h + wire_r
    for k, y in enumerate(ys, start=1):
        pins = [
            rod_z(pin_r, x_c, float(y), top - hole_depth, z_top, s.sections) for x_c in (xa, xb)
        ]
        path = fillet([[xa, z_top], [xa, z_over], [xb, z_over], [xb, z_top]], 4.0, 12)
        line3 = np.column_stack([path[:, 0], np.full(len(path), y), path[:, 1]])
        # the section has vertices straight below the path, so the length rests on the
        # housing's top along a line.
        tube = sweep_section(line3, round_section(wire_r, 12), -_Y, closed=False)
        mesh = cast(trimesh.Trimesh, trimesh.util.concatenate([tube, *pins]))
        parts.append(Part(f"wire_{k}", mesh, kind="string", kind_source="name", source=source))
    return parts
