"""Exact Pareto front: time and peak memory against the number of parts.

Run: .venv/bin/python benchmarks/bench_exact.py [--max-worst 19] [--max-synthetic 24]

Families:
- ga-test: `benchmark_instances()`, the fixed 10-14 part instances of the GA >= 99 % test;
- synthetic: `asgen.synth.relations.random_relations(n, default_rng(n))`, box products built
  part by part (realistic: few feasible sub-assemblies);
- worst: every part free in every direction and touching every other (C 1..12), so every one
  of the 2**n subsets is a feasible sub-assembly and CSTD takes many values — the bound for
  automatic use (EXACT_MAX_PARTS).
Memory is the tracemalloc peak (numpy reports its buffers to it).
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from asgen.planning.exact import EXACT_MAX_PARTS, exact_front
from asgen.relations.values import Relations
from asgen.synth.relations import benchmark_instances, random_relations


def worst_case(n: int, rng: np.random.Generator) -> Relations:
    C = np.triu(rng.integers(1, 13, size=(n, n)), 1)
    return Relations.from_matrices([f"p{i}" for i in range(n)], np.ones((6, n, n), bool), C + C.T)


def measure(rel: Relations) -> tuple[float, float, int, int]:
    tracemalloc.start()
    start = time.perf_counter()
    front = exact_front(rel)
    seconds = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    return seconds, peak, front.states, len(front.points)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--max-worst", type=int, default=19)
    parser.add_argument("--max-synthetic", type=int, default=24)
    parser.add_argument("--stop-after", type=float, default=60.0, help="seconds per family")
    args = parser.parse_args()
    print(f"EXACT_MAX_PARTS = {EXACT_MAX_PARTS}; target: a 15-part model under 10 s")
    print(f"{'family':<10} {'n':>3} {'states':>9} {'front':>5} {'seconds':>8} {'peak MB':>8}")
    for rel in benchmark_instances():
        seconds, peak, states, size = measure(rel)
        print(f"{'ga-test':<10} {rel.n:>3} {states:>9} {size:>5} {seconds:>8.2f} {peak:>8.1f}")
    for family, top in (("synthetic", args.max_synthetic), ("worst", args.max_worst)):
        for n in range(8, top + 1):
            rng = np.random.default_rng(n)
            rel = random_relations(n, rng) if family == "synthetic" else worst_case(n, rng)
            seconds, peak, states, size = measure(rel)
            print(
                f"{family:<10} {n:>3} {states:>9} {size:>5} {seconds:>8.2f} {peak:>8.1f}",
                flush=True,
            )
            if seconds > args.stop_after:
                break


if __name__ == "__main__":
    main()
