"""A 33-part rubber-band drive unit after the paper's model #2 (the 2018 assembly challenge).

The paper's Case Study 2 plans "a rubber-band drive unit consisting of 33 parts used for an
assembly challenge" (Yokokohji et al. 2019): a base plate, an upright plate, shafts in
bearings with pulleys, a rubber band round them, and the screws, washers and nuts that hold
them. ``challenge_drive`` builds such a unit with meshes (``asgen.synth.drive_units``
primitives): 33 parts, so that the paper's figures (1024 single-part moves of the best plan)
compare one to one.

Parts (mm, z up, shafts along +y through the plate standing at ``0 <= y <= plate_t``):

- ``base`` and ``plate`` (the plate on the base), ``screw_1`` .. ``screw_6`` from below through
  holes in the base into blind holes in the plate (line-to-line), heads under the base;
- for each of 4 pulleys: ``bearing_k`` (a ring in the plate's bore), ``shaft_k`` (a head
  behind the plate, the shank through the bearing), ``spacer_k`` (a ring on the shaft between
  the bearing and the pulley), ``pulley_k`` (flanged, as ``drive_units``), ``washer_k`` and
  ``nut_k`` on the shaft's end;
- ``rubber_band`` round the four grooves (kind ring).

How it differs from the paper's unit (whose CAD model is not public): the parts are
revolved and boxed stand-ins with line-to-line fits, not the challenge's purchased parts;
there is no motor (the paper's unit has one, with its own screws), its place taken by a
fourth pulley on a shaft; the plate is held by six screws from below instead of brackets; the
nuts are round.

Examples
--------
>>> unit = challenge_drive()
>>> unit.n, unit.names[:3], unit.parts[-1].kind
(33, ('base', 'plate', 'screw_1'), 'ring')
"""

from __future__ import annotations

import numpy as np
import trimesh

from asgen.model.assembly import Assembly, Part
from asgen.model.settings import ModelConfig
from asgen.synth.drive_units import DriveUnitSpec, PulleySpec, pulley_profile, ring_part
from asgen.synth.shapes import box
from asgen.synth.sweeps import closed_solid, cut, revolve_y, rod_z

_SOURCE = "asgen.synth.challenge"


def challenge_spec() -> DriveUnitSpec:
    """Return the ring and pulleys: a rubber band round four flanged pulleys."""
    return DriveUnitSpec(
        ring="rubber_band",
        pulleys=(
            PulleySpec(-50.0, 45.0, 12.0, 14.5),
            PulleySpec(50.0, 45.0, 16.0, 19.0),
            PulleySpec(35.0, 100.0, 10.0, 12.0),
            PulleySpec(-35.0, 100.0, 10.0, 12.0),
        ),
        plate_t=8.0,
        gap=3.0,
        head_r=7.5,
        head_len=3.0,
    )


def _annulus(
    r_in: float, r_out: float, x: float, y0: float, y1: float, z: float
) -> trimesh.Trimesh:
    """Make a ring of radii ``r_in .. r_out`` along +y, ``y0 .. y1``, about ``(x, ., z)``."""
    profile = [[r_in, 0.0], [r_out, 0.0], [r_out, y1 - y0], [r_in, y1 - y0]]
    return revolve_y(profile, x, y0, z, 64)


def challenge_drive() -> Assembly:
    """Build the 33-part drive unit (see the module) in its assembled pose.

    Returns
    -------
    Assembly
        Parts ``base``, ``plate``, ``screw_1..6``, then for k = 1..4 ``bearing_k``,
        ``shaft_k``, ``spacer_k``, ``pulley_k``, ``washer_k``, ``nut_k``, then ``rubber_band``.
        Units mm, up ``+z``.
    """
    s = challenge_spec()
    shaft_r, bearing_r, spacer_r, washer_r, nut_r = 3.0, 5.5, 4.5, 6.0, 5.5
    screw_r, screw_head_r, screw_depth = 1.5, 3.0, 6.0
    xs = np.array([p.x for p in s.pulleys])
    zs = np.array([p.z for p in s.pulleys])
    rf = np.array([p.r_flange for p in s.pulleys]) + s.ring_thickness
    x_lo, x_hi = float((xs - rf).min() - s.margin), float((xs + rf).max() + s.margin)
    z_hi = float((zs + rf).max() + s.margin)
    y0 = s.plate_t + s.gap  # the pulleys' back face
    width = 2.0 * s.flange_w + s.groove_w
    washer_y = y0 + width
    nut_y = washer_y + 1.0
    shaft_end = nut_y + 3.0 + 1.0
    screw_xs = np.linspace(x_lo + 8.0, x_hi - 8.0, 6)
    screw_y = s.plate_t / 2.0
    parts: list[Part] = []

    def add(name: str, mesh: trimesh.Trimesh) -> None:
        parts.append(Part(name, mesh, source=_SOURCE))

    screw_holes = [rod_z(screw_r, float(x), screw_y, -1.0, s.base_t + 1.0, 64) for x in screw_xs]
    base = box([x_lo, -s.head_len - 10.0, 0.0], [x_hi, shaft_end + 10.0, s.base_t])
    add("base", cut(base, screw_holes, "base"))
    bores = [
        revolve_y(
            [[0.0, 0.0], [bearing_r, 0.0], [bearing_r, s.plate_t + 2.0], [0.0, s.plate_t + 2.0]],
            p.x,
            -1.0,
            p.z,
            64,
        )
        for p in s.pulleys
    ]
    blind = [
        rod_z(screw_r, float(x), screw_y, s.base_t - 1.0, s.base_t + screw_depth, 64)
        for x in screw_xs
    ]
    plate = box([x_lo, 0.0, s.base_t], [x_hi, s.plate_t, z_hi])
    add("plate", cut(plate, bores + blind, "plate"))
    for k, x in enumerate(screw_xs, start=1):
        shank = rod_z(screw_r, float(x), screw_y, 0.0, s.base_t + screw_depth, 64)
        head = rod_z(screw_head_r, float(x), screw_y, -2.5, 0.0, 64)
        screw = trimesh.boolean.union([shank, head], engine="manifold")
        add(f"screw_{k}", closed_solid(screw, "screw"))
    for k, p in enumerate(s.pulleys, start=1):
        add(f"bearing_{k}", _annulus(shaft_r, bearing_r, p.x, 0.0, s.plate_t, p.z))
        shaft = revolve_y(
            [
                [0.0, -s.head_len],
                [s.head_r, -s.head_len],
                [s.head_r, 0.0],
                [shaft_r, 0.0],
                [shaft_r, shaft_end],
                [0.0, shaft_end],
            ],
            p.x,
            0.0,
            p.z,
            64,
        )
        add(f"shaft_{k}", shaft)
        add(f"spacer_{k}", _annulus(shaft_r, spacer_r, p.x, s.plate_t, y0, p.z))
        profile = pulley_profile(p, shaft_r, s.flange_w, s.groove_w, width)
        add(f"pulley_{k}", revolve_y(profile, p.x, y0, p.z, 2 * s.arc_samples // 4))
        add(f"washer_{k}", _annulus(shaft_r, washer_r, p.x, washer_y, nut_y, p.z))
        add(f"nut_{k}", _annulus(shaft_r, nut_r, p.x, nut_y, nut_y + 3.0, p.z))
    band = ring_part(s)
    parts.append(Part("rubber_band", band.mesh, kind="ring", kind_source="name", source=_SOURCE))
    return Assembly(tuple(parts), units="mm", config=ModelConfig(up="+z"), source=_SOURCE)
