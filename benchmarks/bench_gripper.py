"""The gripper STEP end to end: load, component merging, relations, obstacle report, plan.

Targets (issue 7): merging bought-in components costs little against one relations pass (the
baseline, timed in the same run on the unmerged 108 parts), and the whole gripper plan stays
under 30 s. Each stage is timed on its own; the best of ``--repeat`` runs is reported, since
the machine is shared. When the model has no feasible sequence (the push rods need a manual
step, which is another package's), the plan row says so and times the obstacle report that
``asgen plan`` prints instead.

The last rows run ``asgen plan gripper.step --no-report --no-cache`` as a user does (default
``--jobs``, a fresh process), wall time from start to exit; with ``--baseline REV`` the same
command of that git revision is timed in the same run, alternating with this tree's.

Run: ``.venv/bin/python benchmarks/bench_gripper.py [--repeat 3] [--baseline REV]``
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from asgen.errors import InfeasibleError
from asgen.model import load_assembly
from asgen.planning.plan import plan
from asgen.planning.values import PlanOptions
from asgen.relations.components import merge_components
from asgen.relations.compute import compute_relations

GRIPPER = (
    Path(__file__).resolve().parents[2] / "shared" / "data" / "online_robotics_gripper"
) / "gripper.step"

ROOT = Path(__file__).resolve().parents[1]
T = TypeVar("T")


def extract(revision: str, into: Path) -> Path:
    """``git archive`` the ``src`` folder of ``revision`` into ``into``; return its src."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision, "src"], capture_output=True, check=True
    )
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into / "src"


def command_seconds(src: Path, out: Path) -> float:
    """Wall seconds of ``asgen plan GRIPPER`` run from the package in ``src``."""
    env = {**os.environ, "PYTHONPATH": str(src)}
    command = [sys.executable, "-m", "asgen", "plan", str(GRIPPER), "-o", str(out)]
    start = time.perf_counter()
    done = subprocess.run(
        [*command, "--no-report", "--no-cache", "--quiet"], env=env, capture_output=True
    )
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"{src}: asgen plan exited {done.returncode}: {done.stderr[-400:]!r}")
    return seconds


def best(repeat: int, run: Callable[[], T]) -> tuple[float, T]:
    """Fastest of ``repeat`` calls of ``run``, and its result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = run()
        times.append(time.perf_counter() - start)
    return min(times), result  # type: ignore[return-value]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", help="a git revision to time the command of, as well")
    args = parser.parse_args()
    if not GRIPPER.is_file():
        raise SystemExit(f"{GRIPPER} is not there")
    load_s, assembly = best(args.repeat, lambda: load_assembly(GRIPPER))
    merge_s, merged = best(args.repeat, lambda: merge_components(assembly))
    baseline_s, _ = best(args.repeat, lambda: compute_relations(assembly))
    relations_s, rel = best(args.repeat, lambda: compute_relations(merged))

    def planned() -> str:
        try:
            front = plan(rel, PlanOptions(seed=0, runs=10, generations=100))
        except InfeasibleError as error:
            return f"no plan: {len(error.obstacles)} locked sets named (exit 3)"
        return f"{len(front.plans)} plans"

    plan_s, outcome = best(args.repeat, planned)
    total = load_s + merge_s + relations_s + plan_s
    rows = [
        ("load STEP", load_s, f"{assembly.n} parts"),
        ("merge components", merge_s, f"{merged.n} parts, {merge_s / baseline_s:.2f} of a pass"),
        ("relations, unmerged (baseline)", baseline_s, f"{assembly.n} parts"),
        ("relations, merged", relations_s, f"{merged.n} parts"),
        ("plan 10 x 100 / obstacle report", plan_s, outcome),
        ("end to end (load+merge+relations+plan)", total, "target < 30 s"),
    ]
    with tempfile.TemporaryDirectory() as tmp:
        sources = [("this tree", ROOT / "src")]
        if args.baseline:
            sources.append((args.baseline, extract(args.baseline, Path(tmp))))
        wall: dict[str, float] = {}
        for _ in range(args.repeat):  # alternate, keep each one's fastest
            for label, src in sources:
                seconds = command_seconds(src, Path(tmp) / "out")
                wall[label] = min(wall.get(label, seconds), seconds)
    for label, seconds in wall.items():
        rows.append((f"asgen plan, {label}", seconds, "the command, default --jobs; < 30 s"))
    print(f"{'stage':40} {'best s':>8}  note")
    for stage, seconds, note in rows:
        print(f"{stage:40} {seconds:8.2f}  {note}")


if __name__ == "__main__":
    main()
