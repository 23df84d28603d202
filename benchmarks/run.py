"""One benchmark table: wall time and peak memory per stage for real and generated products.

Run: .venv/bin/python benchmarks/run.py [--quick] [--json OUT.json] [--plot OUT.png]
     [--sizes 10,33,100] [--budget SECONDS]

Each product runs in a process of its own (so its peak memory is its own), stage after stage:
``load`` (reading the model, or building the generated peg grid of ``asgen.synth``),
``relations`` (``cached_relations`` without a cache: the geometry), ``plan`` (``plan()`` with
the default options, 10 runs x 100 generations and population n, or 2 x 10 with
``--quick``; ``--jobs`` processes) and ``report`` (``report_files`` without the storyboard).
Peak memory is the process's peak resident set after each stage (``ru_maxrss``, so it never
falls), and beside it the peak of the process with its descendants (the GA's worker
processes with ``--jobs``; sampled every 0.2 s with psutil, where installed).
Products: the WRS 2020 belt drive and WRS 2019 surprise box, the online robotics gripper
(STEP, not in ``--quick``), and generated peg grids (``build_peg_grid``) of 10, 33, 100, 300
and 1000 parts; a size is skipped once the previous one's plan took longer than
``--budget`` seconds (its growth says the next would not fit). The growth exponent of each
stage's time against the parts is fitted over the generated sizes (least squares in log-log).

The paper's figure beside ours: its 33-part unit took 0.336 h for 1 generation, 0.572 h for
5, 0.848 h for 10 and 1.39 h for 20 (10 runs, i9-9900KS; ``benchmarks/paper_tables.py``);
our 33-part peg grid's plan time is printed next to it, scaled to 20 generations.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
PAPER_HOURS = {1: 0.336, 5: 0.572, 10: 0.848, 20: 1.39}

MEASURE = r"""
import json, resource, sys, time
from pathlib import Path
from process_tree import TreeSampler
task = json.loads(sys.argv[1])
out = {"stages": {}}
tree = TreeSampler()  # this process and its descendants (the GA's workers)
def peak():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
def stage(name, start):
    seconds = round(time.perf_counter() - start, 3)
    out["stages"][name] = {
        "seconds": seconds,
        "peak_mb": round(peak(), 1),
        "tree_peak_mb": round(max(tree.peak_rss / 2**20, peak()), 1),
    }
t = time.perf_counter()
if task["kind"] == "grid":
    from asgen.synth.peg_grid import build_peg_grid
    assembly = build_peg_grid(task["n"])
else:
    from asgen.model import load_assembly
    assembly = load_assembly(task["path"])
stage("load", t)
from asgen.relations import RelationOptions
from asgen.relations.cache import cached_relations
t = time.perf_counter()
rel, merged, _ = cached_relations(assembly, RelationOptions(), None)
stage("relations", t)
out["parts"] = rel.n
from asgen.planning.plan import plan
from asgen.planning.values import PlanOptions
options = PlanOptions(runs=task["runs"], generations=task["generations"])
t = time.perf_counter()
front = plan(rel, options, jobs=task["jobs"])
stage("plan", t)
out["plan_stages"] = {k: round(v, 3) for k, v in front.timings}
best = front.best_plan
out["best"] = [best.insertion, best.constraint, best.holds]
t = time.perf_counter()
try:
    from asgen.report.adapt import report_inputs
    from asgen.report.build import report_files
    report_files(report_inputs(merged, rel, front), storyboard=False)
    stage("report", t)
except Exception as error:  # the report's own failure: recorded, the table goes on
    out["report_error"] = f"{type(error).__name__}: {error}"[:200]
print("RESULT " + json.dumps(out))
"""


def measure(task: dict[str, object], timeout: float) -> dict[str, object]:
    """Run one product in its own process; return its stages (or the error)."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT / "src"), str(ROOT / "benchmarks")]),
    }
    try:
        done = subprocess.run(
            [sys.executable, "-c", MEASURE, json.dumps(task)],
            capture_output=True,
            text=True,
            timeout=timeout,
            env=env,
            check=False,
        )
    except subprocess.TimeoutExpired:
        return {"error": f"over {timeout:.0f} s"}
    for line in done.stdout.splitlines():
        if line.startswith("RESULT "):
            result: dict[str, object] = json.loads(line[7:])
            return result
    tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
    return {"error": tail[:200]}


def growth(points: list[tuple[int, float]]) -> float | None:
    """Least-squares slope of log(seconds) against log(parts), or None for too few points."""
    import numpy as np

    usable = [(n, s) for n, s in points if s > 0]
    if len(usable) < 2:
        return None
    x = np.log([n for n, _ in usable])
    y = np.log([s for _, s in usable])
    return float(np.polyfit(x, y, 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a one-minute subset")
    parser.add_argument("--json", type=Path, default=Path("benchmark.json"))
    parser.add_argument("--plot", type=Path, default=Path("benchmark.png"))
    parser.add_argument("--sizes", default=None, help="generated sizes, comma separated")
    parser.add_argument("--budget", type=float, default=None, help="plan seconds per size")
    parser.add_argument("--jobs", type=int, default=1, help="processes for the GA's runs")
    args = parser.parse_args()
    runs, generations = (2, 10) if args.quick else (10, 100)
    sizes = [10, 33, 100] if args.quick else [10, 33, 100, 300, 1000]
    if args.sizes:
        sizes = [int(s) for s in args.sizes.split(",")]
    budget = args.budget if args.budget is not None else (20.0 if args.quick else 300.0)
    timeout = 10 * budget + 120
    common = {"runs": runs, "generations": generations, "jobs": args.jobs}
    products: list[tuple[str, dict[str, object]]] = [
        ("wrs2020_belt_drive", {"kind": "path", "path": str(DATA / "wrs2020_belt_drive")}),
        ("wrs2019_surprise", {"kind": "path", "path": str(DATA / "wrs2019_surprise")}),
    ]
    if not args.quick:
        gripper = DATA / "online_robotics_gripper" / "gripper.step"
        products.append(("gripper", {"kind": "path", "path": str(gripper)}))
    rows: dict[str, dict[str, object]] = {}
    for name, task in products:
        if not Path(str(task["path"])).exists():
            rows[name] = {"error": "model not present"}
            continue
        rows[name] = measure({**task, **common}, timeout)
        print_row(name, rows[name])
    skip = False
    for n in sizes:
        name = f"grid{n}"
        if skip:
            rows[name] = {"error": "skipped: the previous size's plan was over the budget"}
            print_row(name, rows[name])
            continue
        rows[name] = measure({"kind": "grid", "n": n, **common}, timeout)
        print_row(name, rows[name])
        stages = rows[name].get("stages")
        if isinstance(stages, dict) and stages.get("plan", {}).get("seconds", 0) > budget:
            skip = True
    exponents = {}
    for stage in ("load", "relations", "plan", "report"):
        points = [
            (int(r["parts"]), float(r["stages"][stage]["seconds"]))  # type: ignore[index]
            for key, r in rows.items()
            if key.startswith("grid") and "stages" in r and stage in r["stages"]  # type: ignore[operator]
        ]
        exponents[stage] = growth(points)
    print("\ngrowth exponents over the generated sizes (seconds ~ parts^k):")
    for stage, k in exponents.items():
        print(f"  {stage:<10} {'-' if k is None else f'{k:.2f}'}")
    paper = {}
    grid33 = rows.get("grid33", {})
    if "stages" in grid33:
        seconds = float(grid33["stages"]["plan"]["seconds"])  # type: ignore[index]
        per_generation = seconds / generations
        print(f"\n33 parts, {runs} runs: the paper (i9-9900KS) against ours (this machine)")
        for g, hours in PAPER_HOURS.items():
            ours = per_generation * g * 10 / runs
            paper[g] = {"paper_hours": hours, "ours_seconds_10_runs": round(ours, 2)}
            print(f"  {g:>3} generations: paper {hours * 3600:>6.0f} s, ours {ours:8.2f} s")
    result = {
        "quick": args.quick,
        "runs": runs,
        "generations": generations,
        "jobs": args.jobs,
        "products": rows,
        "growth_exponents": exponents,
        "paper_33_parts": paper,
    }
    args.json.write_text(json.dumps(result, indent=1) + "\n")
    print(f"\nwrote {args.json}")
    plot(rows, args.plot)


def print_row(name: str, row: dict[str, object]) -> None:
    """Print one product's line: parts, then seconds and peak MB per stage."""
    if "error" in row:
        print(f"{name:<20} {row['error']}")
        return
    stages = row["stages"]
    assert isinstance(stages, dict)
    cells = "  ".join(
        f"{stage} {values['seconds']:8.2f} s {values['peak_mb']:7.0f} MB"
        + (f" ({values['tree_peak_mb']:.0f} all)" if stage == "plan" else "")
        for stage, values in stages.items()
    )
    note = f"  (report: {row['report_error']})" if "report_error" in row else ""
    print(f"{name:<20} {row['parts']:>5} parts  {cells}{note}", flush=True)


def plot(rows: dict[str, dict[str, object]], path: Path) -> None:
    """Draw each stage's time against the parts (log-log): peg grids joined, real models open."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6, 4))
    stages = (("load", "s"), ("relations", "^"), ("plan", "o"), ("report", "d"))
    for (stage, marker), colour in zip(stages, ("C0", "C1", "C2", "C3"), strict=True):
        for generated in (True, False):  # the peg grids as a line, the real models as dots
            points = sorted(
                (int(r["parts"]), float(r["stages"][stage]["seconds"]))  # type: ignore[index]
                for name, r in rows.items()
                if name.startswith("grid") == generated and "stages" in r and stage in r["stages"]  # type: ignore[operator]
            )
            if points:
                axes.plot(
                    *zip(*points, strict=True),
                    marker=marker,
                    color=colour,
                    linestyle="-" if generated else "none",
                    fillstyle="full" if generated else "none",
                    label=stage if generated else f"{stage}, real models",
                )
    axes.set_xscale("log")
    axes.set_yscale("log")
    axes.set_xlabel("parts")
    axes.set_ylabel("wall seconds")
    axes.legend()
    axes.grid(True, which="both", alpha=0.3)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
