"""Paper mode: the paper's GA reproduced (Case Studies 2 and 3), and what the summary says."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from asgen.planning.io import dumps_plan, plan_from_dict
from asgen.planning.plan import plan
from asgen.planning.values import PlanOptions
from asgen.relations import Relations, compute_relations
from asgen.relations.io import relations_to_json
from asgen.synth.challenge import challenge_drive
from asgen.synth.drive_units import (
    DriveUnitSpec,
    belt_drive,
    build_drive_unit,
    chain_drive,
    wire_unit,
)
from asgen.synth.relations import random_relations
from helpers import belt_drive_relations
from helpers import run_asgen as asgen

UNITS: dict[str, DriveUnitSpec | None] = {
    "#2 rubber band": None,  # the 33-part unit of asgen.synth.challenge
    "#3 wires": wire_unit(2),
    "#6/#7 belt": belt_drive(),
    "#8 chain": chain_drive(),
}


@pytest.fixture(scope="module")
def models() -> dict[str, Relations]:
    """The WRS belt drive, the generated drive units and a 33-part generated product."""
    out = {
        "WRS belt drive": belt_drive_relations(),
        "33 parts": random_relations(33, np.random.default_rng(33)),
    }
    out.update(
        {
            name: compute_relations(challenge_drive() if spec is None else build_drive_unit(spec))
            for name, spec in UNITS.items()
        }
    )
    return out


@pytest.mark.parametrize(
    "name", ["WRS belt drive", "33 parts", "#2 rubber band", "#3 wires", "#6/#7 belt", "#8 chain"]
)
def test_paper_mode_every_run_ends_feasible(models, name):
    """Case Studies 2 and 3: with every extension off, each of 10 runs (seeds 0-9) ends
    with a feasible plan and >= 95 % of the final chromosomes are feasible (the paper:
    100 %); the start is feasible by construction, so every generation is."""
    rel = models[name]
    front = plan(rel, PlanOptions.paper(neighbourhood=False))
    assert front.options.mode == "paper" and len(front.history) == 10
    assert [h.seed for h in front.history] == list(range(10))
    assert all(h.best for h in front.history), name
    population = front.options.population_for(rel.n)
    final = sum(int(h.feasible[-1]) for h in front.history)
    assert final >= 0.95 * population * len(front.history), (name, final)
    assert all(int(h.feasible[0]) == population for h in front.history)
    assert all(p.source == "ga" for p in front.plans)  # no exact merge, no local search


def test_paper_options_switch_every_extension_off():
    paper = PlanOptions.paper(seed=4, runs=3)
    assert (paper.connected, paper.best_directions, paper.initial_samples) == (False, False, 0)
    assert (paper.repair, paper.local_search, paper.merge_exact, paper.tie_breaks) == (
        False,
        False,
        False,
        False,
    )
    assert paper.precedence and paper.seed == 4 and paper.runs == 3
    assert paper.mode == "paper" and PlanOptions().mode == "asgen"
    assert PlanOptions(connected=False).mode == "custom"
    assert PlanOptions.paper(precedence=False).mode == "paper"


def test_plan_json_records_the_mode_and_each_runs_best():
    rel = random_relations(12, np.random.default_rng(2))
    for options in (PlanOptions(runs=3, generations=10), PlanOptions.paper(runs=3, generations=10)):
        front = plan(rel, options)
        data = json.loads(dumps_plan(front, rel))
        assert data["mode"] == options.mode
        bests = [h["best"] for h in data["history"]]
        assert all(set(b) == {"insertion", "constraint"} for b in bests)
        assert [tuple(b.values()) for b in bests] == [h.best for h in front.history]
        # each run's best is the best of that run's final population
        for h in front.history:
            assert h.best[0] + h.best[1] <= max(p.insertion + p.constraint for p in front.plans)
        back = plan_from_dict(data).front
        assert [h.best for h in back.history] == [h.best for h in front.history]
        data["mode"] = "asgen" if options.mode == "paper" else "paper"
        with pytest.raises(Exception, match="mode"):
            plan_from_dict(data)


def test_precedence_switch_plans_as_if_there_were_none():
    """Precedence taken from a feasible order (so a sequence exists), against its reverse:
    with the switch off, orders that break it are feasible and found."""
    from dataclasses import replace

    from asgen.planning.fitness import evaluate
    from asgen.planning.population import initial_population

    rel = random_relations(10, np.random.default_rng(3))
    order, _ = initial_population(rel, 1, np.random.default_rng(3), connected=False)
    precedence = np.zeros((10, 10), bool)
    precedence[order[0, :-1], order[0, 1:]] = True  # the whole order is prescribed
    ruled = replace(rel, precedence=precedence, precedence_why=())
    on = plan(ruled, PlanOptions(runs=2, generations=10, connected=False))
    assert {tuple(p.order) for p in on.plans} == {tuple(order[0])}
    off = plan(ruled, PlanOptions(runs=2, generations=10, connected=False, precedence=False))
    assert not off.options.precedence
    assert any(tuple(p.order) != tuple(order[0]) for p in off.plans)
    for p in off.plans:
        assert evaluate(rel, p.order, p.dirs, connected=False).feasible[0]


def _summary_number(text: str, pattern: str) -> str:
    match = re.search(pattern, text)
    assert match, (pattern, text)
    return match.group(1)


@pytest.mark.parametrize("paper", [True, False])
def test_summary_counts_the_dominating_moves_as_plan_json(tmp_path: Path, paper: bool):
    """The summary prints the real number of dominating single-part moves of the best plan,
    the one plan.json holds; and each run's best as mean +- 2 sd over the runs."""
    rel = random_relations(33, np.random.default_rng(33))
    model = tmp_path / "relations.json"
    model.write_text(relations_to_json(rel))
    args = ["plan", model, "-o", tmp_path / "out", "--runs", "4"] + (["--paper"] if paper else [])
    result = asgen(*args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads((tmp_path / "out" / "plan.json").read_text())
    hood = data["neighbourhood"]
    assert hood["dominating_moves"] == len(hood["dominating"])
    text = " ".join(result.stdout.split())
    said = _summary_number(text, r"feasible \([0-9.]+%\); (none|\d+) dominates? it")
    assert (0 if said == "none" else int(said)) == hood["dominating_moves"]
    if not paper:
        assert hood["dominating_moves"] == 0
    assert ("mode paper" in text) == paper and data["mode"] == ("paper" if paper else "asgen")
    bests = np.array([[h["best"]["insertion"], h["best"]["constraint"]] for h in data["history"]])
    expected = f"Fitness 1 {bests[:, 0].mean():.4g} +- {2 * bests[:, 0].std():.3g}"
    assert expected in text, (expected, text)
    assert f"over {len(bests)} of 4 runs" in text


def test_a_custom_mode_names_the_switches_that_are_on():
    """The summary's mode line of a mix: every on/off extension that is on, in order."""
    from asgen.cli.front import _describe_mode

    assert _describe_mode(PlanOptions(connected=False, holds=False)) == (
        "custom: on best_directions, repair, local_search, merge_exact, tie_breaks"
    )
    assert _describe_mode(PlanOptions.paper(tie_breaks=True, precedence=False)) == (
        "custom: on tie_breaks; ring precedence off"
    )
