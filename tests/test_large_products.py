"""100+ parts: the GA finds and improves feasible plans (issue 7, item 5)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from asgen.planning.check import check_sequence
from asgen.planning.exact import hypervolume
from asgen.planning.fitness import reference_point
from asgen.planning.plan import plan
from asgen.planning.values import Front, PlanOptions
from asgen.relations import Relations
from asgen.synth.bolted import bolted_relations
from helpers import real_model


def assert_plans_well(rel: Relations, front: Front) -> None:
    """>= 95 % of the final chromosomes feasible, every front plan feasible by the step by
    step check, none from the feasibility search's witness, none beaten by a move, and the
    GA's front better than its start (a start-only run: 0 generations, no local search)."""
    population = front.options.population_for(rel.n)
    final = sum(int(h.feasible[-1]) for h in front.history)
    assert final >= 0.95 * population * len(front.history)
    assert all(h.best for h in front.history)
    for p in front.plans:
        report = check_sequence(rel, p.order, p.dirs, front.options.connected)
        assert bool(report.evaluation.feasible[0])
        assert p.source in ("ga", "local")
    assert front.neighbourhood.n_dominating == 0
    start = plan(
        rel,
        PlanOptions(
            generations=0,
            local_search=False,
            neighbourhood=False,
            connected=front.options.connected,
        ),
    )
    # the same objectives on both sides (with holds where they are counted)
    assert front.objectives == start.objectives
    reference = reference_point(rel, holds=len(front.objectives) == 3)
    assert hypervolume(front.points, reference) > hypervolume(start.points, reference)
    # the GA itself climbs: the runs' mean Fitness 1 ends higher than it starts
    assert np.mean([h.mean_insertion[-1] - h.mean_insertion[0] for h in front.history]) > 0


@pytest.mark.parametrize("connected", [True, False])
def test_bolted_product_of_105_parts(connected):
    rel = bolted_relations(24, np.random.default_rng(0))
    front = plan(rel, PlanOptions(connected=connected))
    assert_plans_well(rel, front)


def test_gripper_with_servos_and_push_rods_left_out(tmp_path: Path):
    """The real gripper (108 solids), planned from its STEP with an asgen.toml in a copy
    that leaves out the two servo sub-assemblies and the push rods (other work packages
    merge the servos and sequence the push rods)."""
    source = real_model("online_robotics_gripper") / "gripper.step"
    pytest.importorskip("OCP")
    from asgen.model import load_assembly
    from asgen.relations import compute_relations

    shutil.copy(source, tmp_path / "gripper.step")
    (tmp_path / "asgen.toml").write_text('exclude = ["Druckstange*", "SG90*"]\n')
    rel = compute_relations(load_assembly(tmp_path / "gripper.step"))
    assert rel.n == 100
    front = plan(rel, PlanOptions(runs=3))  # the defaults' 10 runs: test_gripper.py
    assert_plans_well(rel, front)
