"""What the command line says it read into a model: fasteners, manual steps, the up axis."""

from __future__ import annotations

import json
from pathlib import Path

from asgen.synth.arm import robot_arm
from asgen.synth.fasteners import bolted_joint
from asgen.synth.linkage import hooked_rod
from helpers import export, run_asgen


def test_plan_and_check_a_linkage_with_a_manual_step(tmp_path: Path) -> None:
    model = export(hooked_rod(), tmp_path / "linkage")
    (model / "asgen.toml").write_text('up = "+z"\n')
    out = tmp_path / "out"
    result = run_asgen("plan", model, "-o", out, "--runs", "2", "--generations", "5", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "manual push_rod" in result.stdout
    assert "needs a rotation to assemble: a manual step after lever" in result.stdout
    assert "up axis (model)" in result.stdout and "+z (given: --up, asgen.toml" in result.stdout
    steps = json.loads((out / "plan.json").read_text())["plans"][0]["steps"]
    assert [s["part"] for s in steps] == ["base", "lever", "push_rod"]
    assert steps[-1]["manual"] and steps[-1]["direction"] is None
    check = run_asgen("check", model, out / "plan.json", cwd=tmp_path)
    assert check.returncode == 0, check.stdout + check.stderr
    assert "manual steps (a rotation, by hand" in check.stdout
    early = tmp_path / "early.txt"
    early.write_text("push_rod manual\nbase -z\nlever -z\n")
    check = run_asgen("check", model, early, cwd=tmp_path)
    assert check.returncode == 1
    assert "must come after lever" in check.stdout


def test_summary_names_fasteners_and_fasteners_last(tmp_path: Path) -> None:
    model = export(bolted_joint(thread=True), tmp_path / "joint")
    out = tmp_path / "out"
    result = run_asgen("plan", model, "-o", out, "--runs", "2", "--generations", "5", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "3 read as fasteners: 1 screw, 1 nut, 1 washer" in result.stdout
    assert "1 screw with the thread drawn into a nut or hole" in result.stdout
    assert "fasteners last" in result.stdout
    parts = json.loads((out / "plan.json").read_text())["model"]["parts"]
    assert {p["name"]: p.get("fastener") for p in parts} == {
        "lower_plate": None,
        "upper_plate": None,
        "bolt": {"role": "screw", "why": ["name", "shape", "thread"]},
        "washer": {"role": "washer", "why": ["name"]},
        "nut": {"role": "nut", "why": ["name", "thread"]},
    }


def test_relations_prints_the_runner_up_with_its_up_option(tmp_path: Path) -> None:
    model = export(robot_arm(), tmp_path / "arm")  # STL: no up axis of its own
    result = run_asgen("relations", model, "-o", tmp_path / "r.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads((tmp_path / "r.json").read_text())
    choice = data["frame"]["choice"]
    assert choice["rule"] == "widest" and choice["native"] is None
    # the arm stands on its base plate (model +z), the widest face it stands on in its frame
    assert data["frame"]["up"] == choice["poses"][0]["up"] == "+z"
    runner = choice["runner_up"]
    assert f"runner-up {runner}" in result.stdout and f"--up {runner}" in result.stdout
