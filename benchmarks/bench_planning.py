"""Planner speed and quality, printed beside the paper's figures.

Run: .venv/bin/python benchmarks/bench_planning.py [--quick]

Rows:
- GA, synthetic relations (asgen.synth.relations.random_relations), population n, 10 runs,
  1 / 5 / 10 / 20 / 100 generations, 33 parts (the paper's Case Study 2 size) and 100 parts.
  Time per run (mean +- 2 sd over the 10 runs) and in total; the paper reports the runtime
  of one optimisation of the 33-part unit on an i9-9900KS (Table "Computation times").
- pymoo's whole NSGA2 Algorithm on the same evaluation (permutations only, every part from
  -z), with and without its duplicate elimination: why nsga.py drives the survival itself.
- the full ``plan()`` (feasibility check, GA, exact front where small, neighbourhood) with its
  stage timings, and the GA's share of the exact front's hypervolume on 10-14 parts.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from asgen.planning.exact import hypervolume
from asgen.planning.fitness import evaluate, reference_point
from asgen.planning.nsga import run_nsga
from asgen.planning.values import PlanOptions
from asgen.synth.relations import benchmark_instances, random_relations

PAPER_HOURS = {
    1: "0.336 +- 0.036 h",
    5: "0.572 +- 0.049 h",
    10: "0.848 +- 0.042 h",
    20: "1.39 +- 0.073 h",
}


def ga_row(n: int, generations: int, runs: int = 10) -> tuple[float, float, float, float]:
    rel = random_relations(n, np.random.default_rng(n))
    options = PlanOptions(generations=generations, runs=runs)
    seconds = []
    feasible = []
    for run in range(runs):
        t = time.perf_counter()
        result = run_nsga(rel, options, run)
        seconds.append(time.perf_counter() - t)
        feasible.append(result.evaluation.feasible.mean())
    s = np.array(seconds)
    return float(s.sum()), float(s.mean()), float(2 * s.std()), float(np.mean(feasible))


def pymoo_row(n: int, generations: int, eliminate_duplicates: bool) -> float:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.ox import OrderCrossover
    from pymoo.operators.mutation.inversion import InversionMutation
    from pymoo.operators.sampling.rnd import PermutationRandomSampling
    from pymoo.optimize import minimize

    rel = random_relations(n, np.random.default_rng(n))

    class Sequences(Problem):
        def __init__(self) -> None:
            super().__init__(n_var=n, n_obj=2, xl=0, xu=n - 1, vtype=int)

        def _evaluate(self, x, out, *args, **kwargs):
            orders = np.asarray(x, np.int64)
            ev = evaluate(rel, orders, np.full_like(orders, 5))
            out["F"] = -ev.points

    algorithm = NSGA2(
        pop_size=n,
        sampling=PermutationRandomSampling(),
        crossover=OrderCrossover(),
        mutation=InversionMutation(),
        eliminate_duplicates=eliminate_duplicates,
    )
    t = time.perf_counter()
    minimize(Sequences(), algorithm, ("n_gen", generations), seed=0, verbose=False)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 100-part and exact rows")
    args = parser.parse_args()

    print("GA (population n, 10 runs, synthetic relations)")
    print(
        f"{'parts':>5} {'gens':>5} {'total s':>8} {'per run s':>16} {'feasible':>8}"
        f"   paper (one run, i9-9900KS)"
    )
    for n, gens in [(33, 1), (33, 5), (33, 10), (33, 20), (33, 100)] + (
        [] if args.quick else [(100, 100)]
    ):
        total, mean, two_sd, feasible = ga_row(n, gens)
        paper = PAPER_HOURS.get(gens, "") if n == 33 else ""
        print(
            f"{n:>5} {gens:>5} {total:>8.2f} {mean:>8.3f} +- {two_sd:<5.3f} {feasible:>8.0%}"
            f"   {paper}"
        )
    print("targets: 33 parts x 100 generations x 10 runs < 3 s; 100 parts < 30 s")
    print()

    print("one run of pymoo's whole NSGA2 Algorithm, 33 parts, 100 generations (same evaluation)")
    ours = ga_row(33, 100, runs=3)[1]
    for dedup in (False, True):
        print(
            f"  eliminate_duplicates={dedup!s:5}: {pymoo_row(33, 100, dedup):.3f} s"
            f"   (asgen's loop: {ours:.3f} s per run, with duplicate removal)"
        )
    print()

    try:
        from asgen.planning.exact import exact_front
        from asgen.planning.plan import plan
    except ImportError as exc:
        print(f"plan() rows skipped: {exc}")
        return
    print("plan() stage timings (s)")
    for n in (14, 33) + (() if args.quick else (100,)):
        rel = random_relations(n, np.random.default_rng(n))
        front = plan(rel, PlanOptions())
        stages = ", ".join(f"{stage} {seconds:.2f}" for stage, seconds in front.timings)
        ratio = front.hypervolume_ratio
        print(
            f"{n:>5} parts: front {len(front.plans):>3} plans, best {front.best_plan.fitness},"
            f" HV ratio {'-' if ratio is None else f'{ratio:.4f}'}; {stages}"
        )
    if args.quick:
        return
    print()
    print("GA share of the exact hypervolume: the paper's GA and asgen's two extensions")
    print("(population n, 100 generations, 10 runs, seeds 0..9; reference fitness.reference_point)")
    variants = {
        "paper GA": PlanOptions(best_directions=False, initial_samples=0),
        "+best_directions": PlanOptions(initial_samples=0),
        "+initial_samples (default)": PlanOptions(),
    }
    instances = [(f"benchmark_instances n={rel.n}", rel) for rel in benchmark_instances()]
    try:
        instances.append(("WRS belt drive (bundled, 16 parts)", belt_drive_relations()))
    except Exception as exc:  # the geometry stages are someone else's; skip when unavailable
        print(f"  (belt drive skipped: {exc})")
    print(f"{'instance':36} {'exact pts':>9} " + " ".join(f"{name:>26}" for name in variants))
    for label, rel in instances:
        ef = exact_front(rel)
        ref = reference_point(rel)
        row = []
        for options in variants.values():
            t = time.perf_counter()
            pts = np.concatenate(
                [
                    (ev := run_nsga(rel, options, run).evaluation).points[ev.feasible]
                    for run in range(options.runs)
                ]
            )
            ratio = hypervolume(pts, ref) / hypervolume(ef.points, ref)
            row.append(f"{ratio:.3f} ({time.perf_counter() - t:.1f} s)")
        print(f"{label:36} {len(ef.points):>9} " + " ".join(f"{cell:>26}" for cell in row))


def belt_drive_relations():
    from importlib.resources import files

    from asgen.model.load import load_assembly
    from asgen.relations.compute import compute_relations

    return compute_relations(load_assembly(files("asgen") / "data" / "wrs2020_belt_drive"))


if __name__ == "__main__":
    main()
