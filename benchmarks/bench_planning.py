"""Planner speed and quality, printed beside the paper's figures and a baseline revision.

Run: .venv/bin/python benchmarks/bench_planning.py [--quick] [--baseline REV]

With ``--baseline REV`` (a git revision of this repository, e.g. ``main`` or a commit) the
same measurements run, in the same session and alternating with this tree, on that revision's
``src`` (extracted with ``git archive`` into a temporary folder), and both columns are printed
with their ratio: a regression shows as a ratio above 1 for times, below 1 for the shares.
Times are process CPU seconds, the minimum over the repeats (the machine is shared).

Rows:
- GA, synthetic relations (asgen.synth.relations.random_relations), population n, 10 runs,
  1 / 5 / 10 / 20 / 100 generations, 33 parts (the paper's Case Study 2 size) and 100 parts;
  the bolted product of asgen.synth.bolted (105 parts) and, when present, the real gripper's
  relations (``--gripper relations.json``): time per run, feasible share of the final
  populations. The paper reports the runtime of one optimisation of its 33-part unit on an
  i9-9900KS (Table "Computation times"; see benchmarks/paper_tables.py).
- pymoo's whole NSGA2 Algorithm on the same evaluation (permutations only, every part from
  -z), with and without its duplicate elimination: why nsga.py drives the survival itself.
- the full ``plan()`` (feasibility check, GA, local search, exact front where small,
  neighbourhood) with its stage timings, and the GA's share of the exact front's hypervolume
  on 10-14 parts and the WRS belt drive, under both rules.
- with ``--grid 100,300``: the full ``plan()`` with the defaults (10 runs x 100 generations,
  population n; ``--runs``, ``--generations`` for fewer) on generated peg grids
  (``asgen.synth.peg_grid.build_peg_grid``, relations computed once by this tree), in
  ``--jobs`` processes (default: as ``asgen plan``, all cores where the GA is long enough),
  CPU seconds of all processes, wall seconds, peak memory of this process and of all of them
  (sampled every 0.2 s, psutil), with holds and, with ``--no-holds``, without them; only these
  rows run. ``--timeout`` bounds each plan.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The measurements, as a script that runs against whichever ``asgen`` is on the path; it uses
# only what every revision has (PlanOptions(generations, runs, connected), run_nsga, plan).
MEASURE = r"""
import json, sys, time
import numpy as np
from asgen.planning.exact import exact_front, hypervolume
from asgen.planning.fitness import reference_point
from asgen.planning.nsga import run_nsga
from asgen.planning.plan import plan
from asgen.planning.values import PlanOptions
from asgen.synth.relations import benchmark_instances, random_relations

task = json.loads(sys.argv[1])
out = {}

def product(name):
    if name.startswith("random"):
        n = int(name[6:])
        return random_relations(n, np.random.default_rng(n))
    if name == "bolted":
        try:
            from asgen.synth.bolted import bolted_relations
        except ImportError:
            from asgen_bench_bolted import bolted_relations
        return bolted_relations(24, np.random.default_rng(0))
    from asgen.relations.io import read_relations
    return read_relations(name)

if task["kind"] == "ga":
    rel = product(task["model"])
    options = PlanOptions(generations=task["generations"], connected=task["connected"])
    seconds, feasible = [], []
    for run in range(task["runs"]):
        t = time.process_time()
        result = run_nsga(rel, options, run)
        seconds.append(time.process_time() - t)
        feasible.append(float(result.evaluation.feasible.mean()))
    out = {"seconds": seconds, "feasible": float(np.mean(feasible))}
elif task["kind"] == "plan":
    import resource
    rel = product(task["model"])
    given = {"connected": task["connected"], **task.get("options", {})}
    if task.get("holds") is False:
        given["holds"] = False
    options = PlanOptions(**given)
    jobs = task.get("jobs")
    if jobs is None:
        jobs = 1
    elif jobs == 0:  # as the command line's default: all cores where the GA is long enough
        from asgen.planning.runs import auto_jobs
        jobs = auto_jobs(rel.n, options)
    from process_tree import TreeSampler
    tree = TreeSampler()  # the worker processes too (they are not our children)
    t, wall = time.process_time(), time.perf_counter()
    front = plan(rel, options, jobs=jobs)
    seconds, wall = time.process_time() - t, time.perf_counter() - wall
    tree.stop()
    out = {
        "seconds": seconds + tree.child_cpu(),
        "wall": wall,
        "jobs": jobs,
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "tree_mb": tree.peak_rss / 2**20,
        "best": list(front.best_plan.fitness),
        "plans": len(front.plans),
        "timings": dict(front.timings),
        "ratio": front.hypervolume_ratio,
    }
elif task["kind"] == "hv":
    if task["model"] == "wrs":
        from importlib.resources import files
        from asgen.model.load import load_assembly
        from asgen.relations.compute import compute_relations
        rel = compute_relations(load_assembly(files("asgen") / "data" / "wrs2020_belt_drive"))
    else:
        rel = benchmark_instances([int(task["model"])])[0]
    connected = task["connected"]
    ef = exact_front(rel, connected)
    ref = reference_point(rel)
    t = time.process_time()
    pts = np.concatenate([
        (ev := run_nsga(rel, PlanOptions(connected=connected), s).evaluation).points[ev.feasible]
        for s in range(10)
    ])
    out = {"ratio": hypervolume(pts, ref) / hypervolume(ef.points, ref),
           "seconds": time.process_time() - t}
print(json.dumps(out))
"""


def run(task: dict, src: Path, extra: Path | None = None, timeout: float | None = None) -> dict:
    """Run one measurement in a fresh process against the asgen in ``src``."""
    path = [str(src), str(ROOT / "benchmarks")] + ([str(extra)] if extra else [])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(path)}
    try:
        result = subprocess.run(
            [sys.executable, "-c", MEASURE, json.dumps(task)],
            capture_output=True,
            text=True,
            env=env,
            check=False,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return {"error": f"over {timeout:.0f} s"}
    if result.returncode:
        return {"error": result.stderr.strip().splitlines()[-1] if result.stderr else "failed"}
    return json.loads(result.stdout.strip().splitlines()[-1])


def extract(revision: str, into: Path) -> Path:
    """``git archive`` the ``src`` folder of ``revision`` into ``into``; return its src."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "src"], capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into / "src"


def bolted_shim(folder: Path) -> Path:
    """A module ``asgen_bench_bolted`` with this tree's bolted product, for old revisions."""
    (folder / "asgen_bench_bolted.py").write_text(
        (ROOT / "src" / "asgen" / "synth" / "bolted.py").read_text()
    )
    return folder


def best_of(task: dict, sources: list[tuple[str, Path, Path | None]], repeats: int) -> dict:
    """Alternate the sources ``repeats`` times; keep each one's minimum time."""
    results: dict[str, dict] = {}
    for _ in range(repeats):
        for label, src, extra in sources:
            r = run(task, src, extra)
            if "error" in r:
                results[label] = r
                continue
            key = min(r["seconds"]) if isinstance(r.get("seconds"), list) else r.get("seconds")
            if label not in results or key < results[label]["key"]:
                results[label] = {**r, "key": key}
    return results


def cell(r: dict, field: str = "key", fmt: str = "{:.3f}") -> str:
    if "error" in r:
        return "error"
    value = r.get(field)
    return "-" if value is None else fmt.format(value)


def pymoo_row(n: int, generations: int, eliminate_duplicates: bool) -> float:
    """One run of pymoo's whole NSGA2 Algorithm on asgen's evaluation (CPU seconds)."""
    import numpy as np
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.ox import OrderCrossover
    from pymoo.operators.mutation.inversion import InversionMutation
    from pymoo.operators.sampling.rnd import PermutationRandomSampling
    from pymoo.optimize import minimize

    from asgen.planning.fitness import evaluate
    from asgen.synth.relations import random_relations

    rel = random_relations(n, np.random.default_rng(n))

    class Sequences(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=n, n_obj=2, xl=0, xu=n - 1, vtype=int)

        def _evaluate(self, x, out, *args, **kwargs):
            orders = np.asarray(x, np.int64)
            out["F"] = -evaluate(rel, orders, np.full_like(orders, 5)).points

    algorithm = NSGA2(
        pop_size=n,
        sampling=PermutationRandomSampling(),
        crossover=OrderCrossover(),
        mutation=InversionMutation(),
        eliminate_duplicates=eliminate_duplicates,
    )
    t = time.process_time()
    minimize(Sequences(), algorithm, ("n_gen", generations), seed=0, verbose=False)
    return time.process_time() - t


def grid_rows(
    sizes: str,
    sources: list[tuple[str, Path, Path | None]],
    holds: bool,
    timeout: float | None,
    folder: Path,
    jobs: int,
    shape: dict[str, int],
) -> None:
    """Plan generated peg grids with the defaults at every source, one after the other."""
    from asgen.relations import RelationOptions
    from asgen.relations.cache import cached_relations
    from asgen.relations.io import write_relations
    from asgen.synth.peg_grid import build_peg_grid

    plan_shape = f"{shape.get('runs', 10)} x {shape.get('generations', 100)}"
    print(f"plan() of peg grids, {plan_shape}, population n, holds {holds}, jobs {jobs or 'auto'}:")
    print("CPU s (all processes), wall s, peak MB (this process; all processes, sampled), best")
    for n in (int(size) for size in sizes.split(",")):
        rel, _, _ = cached_relations(build_peg_grid(n), RelationOptions(), None)
        path = write_relations(rel, folder / f"grid{n}.json")
        task = {"kind": "plan", "model": str(path), "connected": True, "holds": holds}
        task |= {"jobs": jobs, "options": shape}
        for label, src, extra in sources:
            r = run(task, src, extra, timeout)
            if "error" in r:
                print(f"  {n:>5} parts {label:>10}: {r['error']}", flush=True)
                continue
            stages = ", ".join(f"{k} {v:.1f}" for k, v in r["timings"].items())
            print(
                f"  {n:>5} parts {label:>10}: {r['seconds']:.1f} s CPU, {r['wall']:.1f} s wall,"
                f" {r['peak_mb']:.0f} MB; {r['tree_mb']:.0f} MB, {r['jobs']} jobs,"
                f" best {tuple(r['best'])}; {stages}",
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer rows and repeats")
    parser.add_argument("--baseline", help="a git revision to compare against")
    parser.add_argument("--gripper", type=Path, help="a relations.json of the real gripper")
    parser.add_argument("--grid", help="peg-grid sizes to plan, comma separated (only these)")
    parser.add_argument("--no-holds", action="store_true", help="grid plans without holds")
    parser.add_argument("--timeout", type=float, default=None, help="seconds per grid plan")
    parser.add_argument(
        "--jobs", type=int, default=0, help="grid plans' processes (0: as asgen plan's default)"
    )
    parser.add_argument("--runs", type=int, help="grid plans' runs (default: the plan's, 10)")
    parser.add_argument("--generations", type=int, help="grid plans' generations (default 100)")
    args = parser.parse_args()
    repeats = 1 if args.quick else 2
    with tempfile.TemporaryDirectory() as tmp:
        sources: list[tuple[str, Path, Path | None]] = [("this tree", ROOT / "src", None)]
        if args.baseline:
            base = extract(args.baseline, Path(tmp))
            sources.insert(0, (args.baseline, base, bolted_shim(Path(tmp))))
        labels = [label for label, _, _ in sources]
        if args.grid:
            shape = {"runs": args.runs, "generations": args.generations}
            shape = {k: v for k, v in shape.items() if v is not None}
            grid_rows(
                args.grid, sources, not args.no_holds, args.timeout, Path(tmp), args.jobs, shape
            )
            return

        print("GA, population n: CPU seconds per run (min over runs and repeats), feasible share")
        print(f"{'model':>14} {'rule':>9} {'gens':>4} " + " ".join(f"{x:>22}" for x in labels))
        rows = [("random33", g) for g in (1, 5, 10, 20, 100)]
        rows += [] if args.quick else [("random100", 100), ("bolted", 100)]
        if args.gripper:
            rows.append((str(args.gripper), 100))
        for model, gens in rows:
            for connected in (True, False):
                runs = 3 if gens == 100 else 5
                task = {"kind": "ga", "model": model, "generations": gens, "runs": runs}
                task["connected"] = connected
                res = best_of(task, sources, repeats)
                cells = [
                    f"{cell(res[x])} s {cell(res[x], 'feasible', '{:.0%}'):>5}" for x in labels
                ]
                name = Path(model).parent.name if model.endswith(".json") else model
                rule = "connected" if connected else "paper"
                print(f"{name:>14} {rule:>9} {gens:>4} " + " ".join(f"{c:>22}" for c in cells))
        print("targets: 33 parts x 100 generations x 10 runs < 3 s; 100 parts < 30 s")
        print()
        print("one run of pymoo's whole NSGA2 Algorithm, 33 parts, 100 generations (this tree's")
        print("evaluation, permutations only): why nsga.py drives the survival itself")
        for dedup in (False, True):
            print(f"  eliminate_duplicates={dedup!s:5}: {pymoo_row(33, 100, dedup):.3f} s")
        print()

        print("plan() with the defaults: CPU seconds, best plan, stage timings")
        for model in ("random33",) + (() if args.quick else ("random100", "bolted")):
            for connected in (True, False):
                task = {"kind": "plan", "model": model, "connected": connected}
                res = best_of(task, sources, 1)
                for label in labels:
                    r = res[label]
                    if "error" in r:
                        print(f"  {model} connected={connected} {label}: {r['error']}")
                        continue
                    stages = ", ".join(f"{k} {v:.2f}" for k, v in r["timings"].items())
                    print(
                        f"  {model:>9} {'connected' if connected else 'paper':>9} {label:>10}:"
                        f" {r['key']:.2f} s, best {tuple(r['best'])}, {r['plans']} plans; {stages}"
                    )
        print()
        if args.quick:
            return
        print("GA share of the exact hypervolume (10 runs, 100 generations, defaults)")
        print(f"{'instance':>10} {'rule':>9} " + " ".join(f"{x:>22}" for x in labels))
        for model in ("10", "11", "12", "13", "14", "wrs"):
            for connected in (True, False):
                task = {"kind": "hv", "model": model, "connected": connected}
                res = best_of(task, sources, 1)
                cells = [
                    f"{cell(res[x], 'ratio', '{:.4f}')} ({cell(res[x], 'seconds', '{:.1f}')} s)"
                    for x in labels
                ]
                rule = "connected" if connected else "paper"
                print(f"{model:>10} {rule:>9} " + " ".join(f"{c:>22}" for c in cells))


if __name__ == "__main__":
    main()
