"""Cost of the deformable stage against one relations pass.

The target (issue 4): the ring search adds at most the time of one relations pass per ring part
on the WRS2020 belt drive. The "deform" stage of ``compute_relations`` is timed against the
other stages of the same call (frame, prepare, contact, free, cfree, insertion: one pass);
the best of ``--repeat`` runs of each is reported, since the machine is shared.

Run: ``.venv/bin/python benchmarks/bench_deformable.py [--repeat 5]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

from asgen.model import Assembly, load_assembly
from asgen.relations.compute import compute_relations
from asgen.synth.drive_units import (
    belt_drive,
    build_drive_unit,
    chain_drive,
    rubber_band_drive,
    wire_unit,
)

WRS = Path(__file__).resolve().parents[2] / "shared" / "data" / "wrs2020_belt_drive"


def measure(assembly: Assembly, repeat: int) -> tuple[float, float, str]:
    deform, rest = [], []
    note = ""
    for _ in range(repeat):
        rel = compute_relations(assembly)
        seconds = dict(rel.timings)
        deform.append(seconds.get("deform", 0.0))
        rest.append(sum(v for k, v in seconds.items() if k != "deform"))
        note = ", ".join(f"{d.part} x{d.factor:g}" for d in rel.deformations if d.factor)
    return min(deform), min(rest), note


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    models: list[tuple[str, Assembly]] = []
    if WRS.is_dir():
        models.append(("wrs2020_belt_drive", load_assembly(WRS)))
    models += [
        ("synth rubber band (#2)", build_drive_unit(rubber_band_drive())),
        ("synth belt (#6/#7)", build_drive_unit(belt_drive())),
        ("synth chain (#8)", build_drive_unit(chain_drive())),
        ("synth wires (#3)", build_drive_unit(wire_unit(2))),
    ]
    print(
        f"{'model':26} {'parts':>5} {'rings':>5} {'deform s':>9} {'pass s':>8} "
        f"{'ratio/ring':>10}  factors"
    )
    for name, assembly in models:
        deform, rest, note = measure(assembly, args.repeat)
        rings = sum(k == "ring" for k in assembly.kinds)
        ratio = deform / rest / max(rings, 1)
        print(
            f"{name:26} {assembly.n:5d} {rings:5d} {deform:9.3f} {rest:8.3f} {ratio:10.2f}  {note}"
        )


if __name__ == "__main__":
    main()
