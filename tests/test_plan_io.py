"""plan.json and text sequences (asgen.planning.io)."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest

from asgen.errors import PlanError
from asgen.planning.fitness import evaluate
from asgen.planning.io import (
    FORMAT,
    dumps_plan,
    parse_sequence,
    plan_from_dict,
    plan_to_dict,
    read_plan,
    read_sequence,
    sequences_for,
    write_plan,
)
from asgen.planning.plan import plan
from asgen.planning.values import PlanOptions
from asgen.relations.values import Relations
from asgen.synth.relations import random_relations


@pytest.fixture(scope="module")
def product() -> Relations:
    # up +y, as the WRS models: assembly -z is model -y
    rel = random_relations(11, np.random.default_rng(8), up="+y")
    return rel


@pytest.fixture(scope="module")
def front(product):
    return plan(product, PlanOptions(runs=2, generations=25, seed=5))


def without_timings(text: str) -> dict:
    data = json.loads(text)
    del data["timings"]
    return data


def test_same_seed_same_file(product, front, tmp_path):
    again = plan(product, PlanOptions(runs=2, generations=25, seed=5))
    a = write_plan(tmp_path / "a.json", front, product).read_text()
    b = write_plan(tmp_path / "b.json", again, product).read_text()
    # byte for byte up to the timings block (seconds per stage), the last one of the file
    assert list(json.loads(a))[-1] == "timings"
    assert a.split('\n  "timings"')[0] == b.split('\n  "timings"')[0]
    assert without_timings(a) == without_timings(b)
    other = plan(product, PlanOptions(runs=2, generations=25, seed=6))
    assert without_timings(dumps_plan(other, product))["seed"] == 6


def test_fields_and_vectors(product, front):
    data = plan_to_dict(front, product)
    assert data["format"] == FORMAT == "asgen.plan/1"
    assert [p["name"] for p in data["model"]["parts"]] == list(product.names)
    assert data["frame"] == {"up": "+y", "model_to_assembly": [[1, 0, 0], [0, 0, -1], [0, 1, 0]]}
    # assembly -z (down) is model -y; assembly +y is model -z for up +y
    assert data["directions"]["-z"] == [0, -1, 0]
    assert data["directions"]["+y"] == [0, 0, -1]
    assert set(data["definitions"]) >= {"alpha", "beta", "insertion", "constraint"}
    assert "asgen's definition" in data["definitions"]["alpha"]
    assert data["best"] == front.best
    assert data["options"]["seed"] == data["seed"] == 5
    for entry, p in zip(data["plans"], front.plans, strict=True):
        assert [s["part"] for s in entry["steps"]] == [product.names[i] for i in p.order]
        for step in entry["steps"]:
            assert step["vector"] == data["directions"][step["direction"]]
        assert entry["fitness"] == {"insertion": p.insertion, "constraint": p.constraint}
        assert entry["feasible"] is True
        assert entry["max_cstd"] == max(s["cstd"] for s in entry["steps"])
    assert len(data["history"]) == 2 and len(data["history"][0]["mean_insertion"]) == 26


def test_round_trip_and_every_plan_feasible_when_checked(product, front, tmp_path):
    path = write_plan(tmp_path / "plan.json", front, product)
    loaded = read_plan(path)
    assert loaded.names == product.names and loaded.frame.up == "+y"
    assert [p.key() for p in loaded.front.plans] == [p.key() for p in front.plans]
    assert loaded.front.best == front.best
    assert loaded.front.options == front.options
    assert (loaded.front.history[1].feasible == front.history[1].feasible).all()
    # what `asgen check` does with a plan.json: re-evaluate every plan from the relations
    orders, dirs = sequences_for(loaded, product)
    ev = evaluate(product, orders, dirs)
    assert ev.feasible.all()
    assert ev.insertion.tolist() == [p.insertion for p in loaded.front.plans]
    assert ev.constraint.tolist() == [p.constraint for p in loaded.front.plans]
    assert ev.cstd.tolist() == [p.cstd.tolist() for p in loaded.front.plans]


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("format"), "format: missing"),
        (lambda d: d.update(format="asgen.plan/9"), "format: expected 'asgen.plan/1'"),
        (lambda d: d["plans"][0].update(alpha="2"), r"plans\[0\].alpha: expected an integer"),
        (
            lambda d: d["plans"][1]["steps"][0].update(part="nope"),
            r"plans\[1\].steps\[0\].part: unknown part 'nope'",
        ),
        (
            lambda d: d["plans"][0]["steps"][2].update(direction="up"),
            r"plans\[0\].steps\[2\].direction",
        ),
        (lambda d: d["plans"][0]["steps"].pop(), r"plans\[0\].steps: expected 11 steps"),
        (
            lambda d: d["plans"][0]["fitness"].pop("constraint"),
            r"plans\[0\].fitness.constraint: missing",
        ),
        (lambda d: d.update(best=99), "best: 99 is not an index"),
        (lambda d: d["options"].update(runs=0), "options: runs must be at least 1"),
        (lambda d: d["options"].update(colour="red"), "options: unknown option"),
        (lambda d: d["history"][0].update(feasible=[1, 2]), r"history\[0\].feasible: expected"),
        (lambda d: d["frame"].update(up="up"), "frame.up"),
    ],
)
def test_validation_names_the_field(product, front, edit, message):
    data = copy.deepcopy(plan_to_dict(front, product))
    if len(data["plans"]) < 2:
        data["plans"].append(copy.deepcopy(data["plans"][0]))
    edit(data)
    with pytest.raises(PlanError, match=message):
        plan_from_dict(data, source="x/plan.json")


def test_unreadable_files(tmp_path):
    with pytest.raises(PlanError, match="cannot read"):
        read_plan(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(PlanError, match="not JSON"):
        read_plan(bad)


def test_sequences_for_other_model(product, front):
    loaded = plan_from_dict(plan_to_dict(front, product))
    other = Relations.from_matrices(["a", "b"], np.ones((6, 2, 2), bool))
    with pytest.raises(PlanError, match="missing a, b"):
        sequences_for(loaded, other)


def test_text_sequence(tmp_path):
    rel = Relations.from_matrices(["base", "peg", "lid"], np.ones((6, 3, 3), bool))
    path = tmp_path / "seq.txt"
    path.write_text("# my order\nbase  -z\n\npeg +Z   # in from below\nlid x\n")
    order, dirs = read_sequence(path, rel)
    assert order.tolist() == [0, 1, 2] and dirs.tolist() == [5, 4, 0]
    cases = [
        ("base -z\npeg -z\nlid -z\nbase -z\n", r":4: part 'base' already placed at line 1"),
        ("base -z\npeg sideways\nlid -z\n", r":2: unknown direction 'sideways'"),
        ("base -z\nbolt -z\n", r":2: unknown part 'bolt'"),
        ("base -z peg\n", r":1: expected 'part direction'"),
        ("base -z\n", r"leaves out peg, lid"),
    ]
    for text, message in cases:
        with pytest.raises(PlanError, match=message):
            parse_sequence(text, rel, source="seq.txt")
