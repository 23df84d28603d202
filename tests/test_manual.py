"""Parts that need a rotation: detected, planned as manual steps after the parts they hook into."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from asgen.errors import InfeasibleError, ModelError, PlanError
from asgen.model import Assembly, Part, read_config
from asgen.planning import PlanOptions, check_sequence, parse_sequence, plan
from asgen.planning.io import dumps_plan, plan_from_dict
from asgen.planning.manual import MANUAL, restrict, split_manual
from asgen.planning.support_io import STEP_KEYS
from asgen.relations import RelationOptions, Relations, compute_relations
from asgen.relations.io import relations_from_json, relations_to_json
from asgen.relations.reading import ManualPart
from asgen.synth.fasteners import bolted_joint
from asgen.synth.linkage import hooked_rod
from helpers import check_identities

OPTIONS = PlanOptions(runs=2, generations=10)


@pytest.fixture(scope="module")
def linkage() -> Relations:
    return compute_relations(hooked_rod())


def test_z_bend_rod_needs_a_rotation(linkage: Relations) -> None:
    rel = linkage
    check_identities(rel)
    rod, lever = rel.index("push_rod"), rel.index("lever")
    assert not rel.free[:, rod, lever].any()  # no translation separates them
    assert rel.kinds == ("rigid", "rigid", "manual")
    (entry,) = rel.manual
    assert entry == ManualPart("push_rod", "rotation", ("lever",), ("+rx", "-rx"))
    assert rel.hooks(rod) == (lever,)


def test_rigid_set_in_the_file_is_never_taken() -> None:
    parts = list(hooked_rod().parts)
    parts[2] = Part("push_rod", parts[2].mesh, kind="rigid", kind_source="file")
    rel = compute_relations(Assembly(tuple(parts)), RelationOptions(up="+z"))
    assert rel.manual == () and "manual" not in rel.kinds
    with pytest.raises(InfeasibleError):
        plan(rel, OPTIONS)


def test_manual_set_in_the_file_settles_its_locks() -> None:
    """The rod set manual: it hooks into the lever it is locked with; the lever stays rigid."""
    parts = list(hooked_rod().parts)
    parts[2] = Part("push_rod", parts[2].mesh, kind="manual", kind_source="file")
    rel = compute_relations(Assembly(tuple(parts)), RelationOptions(up="+z"))
    assert rel.manual == (ManualPart("push_rod", "file", ("lever",)),)
    assert rel.kinds == ("rigid", "rigid", "manual")


def test_manual_kind_from_asgen_toml(tmp_path: Path) -> None:
    (tmp_path / "asgen.toml").write_text('[parts.washer]\nkind = "manual"\n')
    assert read_config(tmp_path).part("washer").kind == "manual"
    (tmp_path / "asgen.toml").write_text('[parts.washer]\nkind = "by hand"\n')
    with pytest.raises(ModelError, match="manual"):
        read_config(tmp_path)
    parts = list(bolted_joint().parts)
    parts[3] = Part("washer", parts[3].mesh, kind="manual", kind_source="file")
    rel = compute_relations(Assembly(tuple(parts)), RelationOptions(up="+z"))
    (entry,) = rel.manual
    assert entry.why == "file" and set(entry.hooks) == {"lower_plate", "bolt", "nut"}  # touches
    front = plan(rel, OPTIONS)
    for p in front.plans:
        order = p.order.tolist()
        washer = order.index(rel.index("washer"))
        assert p.dirs[washer] == MANUAL
        assert washer == max(order.index(rel.index(h)) for h in entry.hooks) + 1


def test_manual_steps_are_placed_after_their_hooks_and_stay_out_of_the_fitness(
    linkage: Relations,
) -> None:
    rel = linkage
    front = plan(rel, OPTIONS)
    split = split_manual(rel)
    assert split is not None and split.core.names == ("base", "lever")
    core = plan(split.core, OPTIONS)
    assert [p.fitness for p in front.plans] == [p.fitness for p in core.plans]
    for whole, part in zip(front.plans, core.plans, strict=True):
        assert whole.order.tolist() == [*part.order.tolist(), 2]  # right after the lever
        assert whole.dirs.tolist() == [*part.dirs.tolist(), MANUAL]
        assert whole.cstd[-1] == rel.C[2, 1]  # shown, not counted in H
        assert whole.max_cstd == part.max_cstd and whole.n == 3
        report = check_sequence(rel, whole.order, whole.dirs)
        assert report.evaluation.feasible[0] and report.steps[-1].manual
    assert front.n == 3


def test_plan_json_marks_manual_steps(linkage: Relations) -> None:
    rel = linkage
    front = plan(rel, OPTIONS)
    data = json.loads(dumps_plan(front, rel))
    steps = data["plans"][0]["steps"]
    step = {key: value for key, value in steps[-1].items() if key not in STEP_KEYS}
    assert step == {
        "part": "push_rod",
        "direction": None,
        "vector": None,
        "cstd": int(rel.C[2, 1]),
        "manual": True,
    }
    # held by what it hooks into; its weight left out of whether the whole stands
    assert steps[-1]["supported"] is True
    assert steps[-1]["supported_by"] == {"parts": ["lever"], "table": False}
    assert steps[-1]["stable"] == steps[-2]["stable"]
    assert all(s["manual"] is False for s in data["plans"][0]["steps"][:-1])
    assert data["model"]["parts"][2]["manual"] == {"why": "rotation", "hooks": ["lever"]}
    back = plan_from_dict(data)
    assert back.front.plans[0].dirs.tolist() == front.plans[0].dirs.tolist()
    bad = json.loads(json.dumps(data))
    bad["plans"][0]["steps"][-1]["direction"] = "-z"
    with pytest.raises(PlanError, match="direction"):
        plan_from_dict(bad)
    bad = json.loads(json.dumps(data))
    bad["plans"][0]["steps"][0]["manual"] = True
    with pytest.raises(PlanError, match="kind 'rigid'"):
        plan_from_dict(bad)


def test_check_says_a_manual_step_waits_for_its_hooks(linkage: Relations) -> None:
    rel = linkage
    order, dirs = parse_sequence("push_rod manual\nbase -z\nlever -z\n", rel)
    report = check_sequence(rel, order, dirs)
    assert not report.evaluation.feasible[0]
    assert report.steps[0].manual and report.steps[0].must_follow == (rel.index("lever"),)
    order, dirs = parse_sequence("base -z\nlever -z\npush_rod -x\n", rel)  # direction ignored
    report = check_sequence(rel, order, dirs)
    assert report.evaluation.feasible[0] and report.steps[2].manual
    with pytest.raises(PlanError, match="not a manual part"):
        parse_sequence("base manual\nlever -z\npush_rod manual\n", rel)


def test_placement_is_deterministic() -> None:
    """Two manual parts after the same hook in part order; one after another; none last."""
    names = ["a", "b", "m1", "m2", "m3", "m4"]
    free = np.ones((6, 6, 6), bool)
    kinds = ("rigid", "rigid", "manual", "manual", "manual", "manual")
    rel = Relations.from_matrices(names, free, kinds=kinds)
    rel = dataclasses.replace(
        rel,
        manual=(
            ManualPart("m1", "file", ("b",)),
            ManualPart("m2", "file", ("a", "b")),
            ManualPart("m3", "file", ("m1",)),
            ManualPart("m4", "file", ()),
        ),
    )
    split = split_manual(rel)
    assert split is not None
    assert split.place(np.array([1, 0])) == [1, 2, 4, 0, 3, 5]
    assert split.place(np.array([0, 1])) == [0, 1, 2, 3, 4, 5]


def test_restricted_relations_are_the_sub_matrices(linkage: Relations) -> None:
    rel = linkage
    keep = np.array([0, 1])
    sub = restrict(rel, keep)
    check_identities(sub)
    assert sub.names == ("base", "lever") and sub.manual == ()
    assert (sub.free == rel.free[:, :2, :2]).all() and (rel.C[:2, :2] == sub.C).all()


def test_relations_json_keeps_manual_parts_and_fasteners(linkage: Relations) -> None:
    back = relations_from_json(relations_to_json(linkage))
    assert back.kinds == linkage.kinds and back.manual == linkage.manual
    joint = compute_relations(bolted_joint(thread=True))
    again = relations_from_json(relations_to_json(joint))
    assert again.fasteners == joint.fasteners and (again.insertion == joint.insertion).all()
    text = relations_to_json(joint).replace('"role": "nut"', '"role": "rivet"')
    with pytest.raises(Exception, match="role 'rivet'"):
        relations_from_json(text)


def test_holds_are_counted_one_way_in_the_plan_plan_json_and_check(linkage: Relations) -> None:
    """A manual step right after a part held in the air is not a hold of its own.

    The lever placed first touches neither the table nor a placed part: a hold (the whole
    hangs in the air). The rod follows it, hooked into the lever: supported by it, and the
    whole still hangs, but that hold is the lever's. The base then goes under it, on the table,
    and carries the lever: no hold. So the core sequence ``lever, base`` needs exactly one
    hold, and so does the whole sequence ``lever, push_rod, base`` in the planner's fitness,
    in plan.json (written and read back) and in ``asgen check``.
    """
    from asgen.planning.fitness import evaluate
    from asgen.planning.holds import plan_support, support_checker
    from asgen.planning.plan import plans_from_evaluation

    rel = linkage
    split = split_manual(rel)
    assert split is not None
    core_order, core_dirs = np.array([[1, 0]]), np.array([[5, 4]])  # lever -z, base +z
    checker = support_checker(split.core)
    assert checker is not None
    ev = evaluate(split.core, core_order, core_dirs)
    (core_plan,) = plans_from_evaluation(core_order, core_dirs, ev, "ga", checker)
    core_plan = dataclasses.replace(core_plan, support=plan_support(checker, core_order[0]))
    assert core_plan.support is not None and core_plan.holds == 1 == core_plan.support.holds
    whole = split.expand(core_plan)
    assert whole.order.tolist() == [1, 2, 0]
    assert whole.support is not None
    assert whole.support.stable.tolist() == [False, False, True]
    assert whole.support.held.tolist() == [True, False, False]
    assert whole.support.holds == 1 == whole.holds
    front = plan(rel, OPTIONS)
    front = dataclasses.replace(front, plans=(whole,), best_index=0)
    data = json.loads(dumps_plan(front, rel))
    assert data["plans"][0]["holds"] == 1 == data["plans"][0]["fitness"]["holds"]
    back = plan_from_dict(data)  # fitness holds and the steps' holds agree
    assert back.front.plans[0].holds == 1
    report = check_sequence(rel, whole.order, whole.dirs)
    assert report.holds == 1
    assert [s.held for s in report.steps] == [True, False, False]
    assert report.steps[1].support is not None and report.steps[1].support.parts == (1,)
    # the rod before its hook: it floats, a hold of its own, and the sequence is infeasible
    early = check_sequence(rel, np.array([2, 1, 0]), np.array([MANUAL, 5, 4]))
    assert not early.evaluation.feasible[0]
    assert [s.held for s in early.steps] == [True, True, False]
    assert early.steps[0].would == (1,)
