"""The laser-cut servo gripper (../shared/data, 108 solids): fasteners, push rods, up axis."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from asgen.directions import AXES, DIRECTIONS
from asgen.model import Assembly
from asgen.relations import Relations, compute_relations
from asgen.relations.frame import choose_up
from helpers import real_model, run_asgen

pytest.importorskip("OCP")


@pytest.fixture(scope="module")
def gripper() -> tuple[Assembly, Relations]:
    from asgen.model import load_assembly

    assembly = load_assembly(real_model("online_robotics_gripper") / "gripper.step")
    return assembly, compute_relations(assembly)


def test_every_screw_moves_along_its_own_axis(gripper: tuple[Assembly, Relations]) -> None:
    _, rel = gripper
    screws = [f for f in rel.fasteners if f.role == "screw"]
    names = {f.part for f in screws}
    assert {n for n in rel.names if n.startswith(("M2x", "M3x"))} <= names
    assert len(screws) == 28  # 26 M2/M3 screws and the two M2 x 4 in the servos' shafts
    for f in screws:
        i = rel.index(f.part)
        assert f.axis is not None, f.part
        k = AXES.index(f.axis)
        touching = np.flatnonzero(rel.contact[i])
        leaves = [d for d in range(6) if rel.free[d, i, touching].all()]
        assert len(leaves) == 1 and leaves[0] // 2 == k, (f.part, [DIRECTIONS[d] for d in leaves])
        assert (rel.insertion_axis[i][rel.insertion[i]] == k).all()
        assert rel.insertion[i].any() or rel.insertion[:, i].any(), f.part


def test_threads_drawn_into_locknuts_and_servo_shafts(gripper: tuple[Assembly, Relations]) -> None:
    _, rel = gripper
    threaded = {f.part: f.threads for f in rel.fasteners if f.role == "screw" and f.threads}
    assert len(threaded) == 14
    for screw, mates in threaded.items():
        (mate,) = mates
        assert (screw.startswith("M3x20") and mate.startswith("M3 Locknut")) or (
            "M2 x 4" in screw and "SG90" in mate
        )
        # the nut is put onto the screw; the screw goes into the servo's shaft
        i, j = rel.index(screw), rel.index(mate)
        assert rel.insertion[j, i] if "Locknut" in mate else rel.insertion[i, j]
    roles = {f.part: f.role for f in rel.fasteners}
    for name in rel.names:
        if "Nut" in name or "Locknut" in name:
            assert roles[name] == "nut"
        if "Washer" in name:
            assert roles[name] == "washer"
    assert not any(name.startswith(("Laserteil", "Druckstange")) for name in roles)


def test_push_rods_are_manual_steps_after_their_horns(gripper: tuple[Assembly, Relations]) -> None:
    _, rel = gripper
    manual = {m.part: m for m in rel.manual}
    assert sorted(manual) == ["Druckstange 1:1", "Druckstange 2:1"]
    for name, entry in manual.items():
        assert rel.kinds[rel.index(name)] == "manual" and entry.why == "rotation"
        assert any(".3_Pe" in hook for hook in entry.hooks)  # the servo horn (part 3)
        assert any(hook.startswith("Laserteil") for hook in entry.hooks)
        assert entry.rotations
        i = rel.index(name)
        for hook in entry.hooks:
            assert not rel.free[:, i, rel.index(hook)].any()


def test_up_axis_is_the_pose_it_stands_in(gripper: tuple[Assembly, Relations]) -> None:
    """The hull's widest faces snap to -y (3556 mm^2, tilted 28 degrees from it) and -x
    (2949 mm^2, 9 degrees), but on the horizontal table of those frames the gripper touches
    down on four finger plates' edges (-y) or one plate's corner (-x) and tips over. The one
    pose it stands in is upside down on its two base plates, -z up (their 871 mm^2 hull
    face); so the support under gravity has a table to build on."""
    assembly, rel = gripper
    assert rel.frame.up == "-z" and rel.up_choice is not None
    assert [up for up, _ in rel.up_choice.poses] == ["-z"] and rel.up_choice.runner_up is None
    assert rel.support is not None
    assert sorted(rel.names[k] for k in rel.support.table_parts) == [
        "Laserteil 1:1",
        "Laserteil 1:2",
    ]
    meshes = [p.mesh for p in assembly.parts]
    names = assembly.names
    for drop in ("M2x10", "M2 Nut", "M3 Washer", "Druckstange"):
        kept = [m for m, n in zip(meshes, names, strict=True) if not n.startswith(drop)]
        assert choose_up(kept, "+z").up == "-z", drop
    # Counting small parts too, the screws standing out of the outline tip no other pose up.
    assert choose_up(meshes, "+z", small_part=0.0).up == "-z"


SERVO = "SG90 - Micro Servo 9g - Tower Pro"


def test_gripper_plans_end_to_end_without_settings(tmp_path: Path) -> None:
    """The whole product with asgen's defaults (10 runs of 100 generations), no asgen.toml.

    Each SG90 sub-assembly is a case, a horn and the M2 screw that holds the horn on. The
    case passes through its plate's cut-out and the horn sits on the far side, so the servo
    cannot go in as one piece (tests/test_components.py): the plan puts the case in, then
    the horn on its shaft, then the screw; each push rod, hooked into a horn and a plate, is
    a manual step right after the last of them.
    """
    step = real_model("online_robotics_gripper") / "gripper.step"
    out = tmp_path / "out"
    result = run_asgen("plan", step, "-o", out, "--no-report", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "needs a rotation to assemble" in result.stdout
    assert "read as fasteners" in result.stdout and "-z: the widest stable face" in result.stdout
    data = json.loads((out / "plan.json").read_text())
    final = sum(h["feasible"][-1] for h in data["history"])
    population = data["options"]["population"] or len(data["model"]["parts"]) - 2
    assert final >= 0.95 * population * len(data["history"])  # the GA's own plans, not a witness
    assert {p["source"] for p in data["plans"]} <= {"ga", "local"}
    for plan in data["plans"]:
        steps = [s["part"] for s in plan["steps"]]
        for step_k, s in enumerate(plan["steps"]):
            assert s["manual"] == s["part"].startswith("Druckstange")
            if s["manual"]:
                assert s["direction"] is None and s["vector"] is None
                hooks = next(p for p in data["model"]["parts"] if p["name"] == s["part"])
                last = max(steps.index(h) for h in hooks["manual"]["hooks"])
                assert step_k == last + 1
        for suffix in ("", "_2"):
            case, horn, screw = (
                steps.index(f"{SERVO}.{piece}:1{suffix}")
                for piece in ("1_Peça", "3_Peça", "6_BS EN ISO 7045 - M2 x 4 - Z - 4S")
            )
            assert case < horn < screw
    # every front plan, checked against the STEP itself (relations computed anew)
    check = run_asgen("check", step, out / "plan.json", cwd=tmp_path)
    assert check.returncode == 0, check.stdout + check.stderr
    assert check.stdout.count("feasible: Fitness 1") == len(data["plans"])
    assert "INFEASIBLE" not in check.stdout
    assert "manual steps (a rotation, by hand" in check.stdout
