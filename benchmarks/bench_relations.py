"""Time the relations of the WRS belt drive and of synthetic assemblies of 25-100 parts.

Run: ``.venv/bin/python benchmarks/bench_relations.py [--repeat 3] [--sizes 25 50 100]``.
Prints the machine's load, then one row per model: parts, triangles, pairs in contact,
seconds per stage and in total (wall clock, best of the repeats) and the processor seconds
of that run, the targets (WRS under 2 s, the WRS model with a 630k-triangle motor under
10 s, 100 parts under 60 s), then how the time grows with the number of parts. Models: the
WRS belt drive with every part rigid, as loaded (the belt a ring: the ``deform`` stage), and
as loaded with ``04_motor`` re-meshed to 631 808 triangles (each triangle split in four, three
times: the same shape), whose relations must equal the baseline's (checked, ``same``);
``blocks n`` (``asgen.synth.rigid.block_grid``: drilled blocks with pins on a base
plate) and ``pegs n`` (``asgen.synth.peg_grid.build_peg_grid``: blocks, pegs and
collars), if available.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from pathlib import Path

import numpy as np
import trimesh

from asgen.model import Assembly, Part
from asgen.relations import compute_relations
from asgen.synth.rigid import block_grid

ROOT = Path(__file__).resolve().parents[1]

STAGES = ("prepare", "frame", "contact", "deform", "free", "cfree", "insertion")
TARGETS = {
    "wrs2020 rigid": 2.0,
    "wrs2020 belt ring": 2.0,
    "wrs2020 motor 630k": 10.0,
    "blocks 100": 60.0,
    "pegs 100": 60.0,
}
#: The relations that must come out the same (the name of the baseline row).
SAME_AS = {"wrs2020 motor 630k": "wrs2020 belt ring"}
MATRICES = ("free", "contact", "cfree", "C", "insertion", "insertion_axis")


def _wrs() -> list[tuple[str, Assembly]]:
    from asgen.model.load import load_assembly

    path = ROOT.parent / "shared" / "data" / "wrs2020_belt_drive"
    if not path.is_dir():
        path = ROOT / "src" / "asgen" / "data" / "wrs2020_belt_drive"
    if not path.is_dir():
        return []
    loaded = load_assembly(path)
    rigid = Assembly(tuple(Part(p.name, p.mesh, source=p.source) for p in loaded.parts))
    k = loaded.names.index("04_motor")
    vertices, faces = loaded.parts[k].mesh.vertices, loaded.parts[k].mesh.faces
    for _ in range(3):
        vertices, faces = trimesh.remesh.subdivide(vertices, faces)
    motor = dataclasses.replace(
        loaded.parts[k], mesh=trimesh.Trimesh(vertices, faces, process=False)
    )
    fine = dataclasses.replace(loaded, parts=(*loaded.parts[:k], motor, *loaded.parts[k + 1 :]))
    return [("wrs2020 rigid", rigid), ("wrs2020 belt ring", loaded), ("wrs2020 motor 630k", fine)]


def _pegs(n: int) -> Assembly | None:
    try:
        from asgen.synth.peg_grid import build_peg_grid
    except ImportError:
        return None
    return build_peg_grid(n)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--sizes", type=int, nargs="*", default=[25, 50, 100])
    args = parser.parse_args()
    models = _wrs()
    models += [(f"blocks {n}", block_grid(n)) for n in args.sizes]
    models += [(f"pegs {n}", a) for n in args.sizes if (a := _pegs(n)) is not None]
    header = (
        f"{'model':18s} {'parts':>5s} {'tris':>7s} {'contacts':>8s} "
        + " ".join(f"{s:>9s}" for s in STAGES)
        + f" {'total':>7s} {'cpu':>6s}  target"
    )
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(header)
    print("-" * len(header))
    growth: dict[str, list[tuple[int, float]]] = {}
    results = {}
    for name, assembly in models:
        best: dict[str, float] = {}
        best_total = best_cpu = math.inf
        contacts = 0
        for _ in range(args.repeat):
            start, cpu = time.perf_counter(), time.process_time()
            rel = compute_relations(assembly)
            total, cpu = time.perf_counter() - start, time.process_time() - cpu
            if total < best_total:
                best_total, best_cpu, best = total, cpu, dict(rel.timings)
                contacts = int(rel.contact.sum() // 2)
        results[name] = rel
        tris = sum(len(p.mesh.faces) for p in assembly.parts)
        target = TARGETS.get(name)
        ok = "ok" if target is not None and best_total < target else "SLOW"
        verdict = "" if target is None else f"< {target:.0f} s {ok}"
        if name in SAME_AS and SAME_AS[name] in results:
            ref = results[SAME_AS[name]]
            same = all(np.array_equal(getattr(rel, m), getattr(ref, m)) for m in MATRICES)
            verdict += f", relations {'same' if same else 'DIFFER'} as {SAME_AS[name]!r}"
        stages = " ".join(f"{best[s]:9.3f}" if s in best else f"{'-':>9s}" for s in STAGES)
        row = f"{name:18s} {assembly.n:5d} {tris:7d} {contacts:8d} {stages}"
        print(f"{row} {best_total:7.2f} {best_cpu:6.2f}  {verdict}")
        family = name.split()[0]
        if family in ("blocks", "pegs"):
            growth.setdefault(family, []).append((assembly.n, best_total))
    print()
    for family, rows in growth.items():
        if len(rows) >= 2:
            (n0, t0), (n1, t1) = rows[0], rows[-1]
            slope = math.log(t1 / t0) / math.log(n1 / n0)
            print(f"growth ({family}): time ~ n^{slope:.2f} from {n0} to {n1} parts")


if __name__ == "__main__":
    main()
