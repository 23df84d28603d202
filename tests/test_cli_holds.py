"""Holds on the command line: ``asgen plan``'s summary and plan.json, ``asgen check``, --paper.

On the real WRS models (tests/test_support_wrs.py derives their support by hand): the
base stands on the table and everything up to the end cap hangs on what it is mounted on,
but the idler spacer and the idler pulley touch only vertical faces until the idler pin is
through them, so a feasible plan needs two holds, each carried by the pin placed earlier.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from helpers import real_model
from helpers import run_asgen as asgen

#: Short runs: the exact front (merged in) makes the best plan that of the whole front.
QUICK = ("--runs", "2", "--generations", "20", "--no-report")


@pytest.fixture(scope="module", params=["wrs2020_belt_drive", "wrs2019_surprise"])
def planned(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, str, dict[str, Any]]:
    """``asgen plan`` of a WRS model: the output folder, the summary, plan.json."""
    out = tmp_path_factory.mktemp("holds") / "out"
    result = asgen("plan", real_model(request.param), "-o", out, *QUICK, cwd=out.parent)
    assert result.returncode == 0, result.stderr
    return out, result.stdout, json.loads((out / "plan.json").read_text())


def _best(data: dict[str, Any]) -> dict[str, Any]:
    plan: dict[str, Any] = data["plans"][data["best"]]
    return plan


def _flat(text: str) -> str:
    """The summary with rich's table wrapping undone (cells continue on the next line)."""
    return " ".join(line.strip(" │") for line in text.splitlines())


def test_best_plan_puts_the_base_first_on_the_table(planned) -> None:
    _, _, data = planned
    assert data["objectives"] == ["insertion", "constraint", "holds"]
    steps = _best(data)["steps"]
    assert steps[0]["part"] == "01_base"
    assert steps[0]["supported"] is True
    assert steps[0]["supported_by"] == {"parts": [], "table": True}
    assert all(step["stable"] for step in steps)  # the whole stands on the base throughout


def test_plan_json_says_what_supports_each_step(planned) -> None:
    _, _, data = planned
    names = [p["name"] for p in data["model"]["parts"]]
    for plan in data["plans"]:
        placed: list[str] = []
        held = 0
        for step in plan["steps"]:
            if step["supported"]:
                assert "would_be_supported_by" not in step
                assert set(step["supported_by"]["parts"]) <= set(placed)
                assert step["supported_by"]["parts"] or step["supported_by"]["table"]
            else:
                assert "supported_by" not in step
                assert set(step["would_be_supported_by"]) <= set(names) - set(placed)
            held += not (step["supported"] and step["stable"])
            placed.append(step["part"])
        assert plan["holds"] == held == plan["fitness"]["holds"]
    floating = [s for s in _best(data)["steps"] if not s["supported"]]
    assert sorted(s["part"] for s in floating) == ["12_idler_spacer", "13_idler_pulley"]
    assert all(s["would_be_supported_by"] == ["14_idler_pin"] for s in floating)


def test_summary_names_each_hold_and_what_would_support_it(planned) -> None:
    _, stdout, data = planned
    text = _flat(stdout)
    steps = _best(data)["steps"]
    assert f"holds {_best(data)['holds']}" in text
    assert f"{_best(data)['holds']} steps need a hold or fixture:" in text
    for k, step in enumerate(steps):
        if not step["supported"]:
            (carrier,) = step["would_be_supported_by"]
            line = f"step {k + 1} {step['part']} floats: {carrier} would support it if placed"
            assert line in text
    assert "the fewest holds any feasible sequence needs: 2 (exact front)" in text


def test_check_prints_the_holds_of_a_users_sequence(planned) -> None:
    """The demo's plan before holds (issue 10): the idler pulley first, in mid-air; the pin
    through it; the spacer; the bearing panel, which slides down the pin in its slot; only
    at step 5 does the base reach the table. Four holds: steps 1 and 4 float (the base would
    carry the panel), steps 2 and 3 hang in the air with the parts placed before them."""
    out, _, data = planned
    present = {p["name"] for p in data["model"]["parts"]}
    sequence = out / "by_hand.txt"
    parts = (
        *("13_idler_pulley", "14_idler_pin", "12_idler_spacer", "03_panel_bearing", "01_base"),
        *("02_panel_motor", "04_motor", "16_m6_washer", "07_bearing", "08_shaft"),
        *("10_bearing_spacer", "11_output_pulley", "05_motor_pulley", "06_belt", "15_m6_nut"),
        "09_end_cap",
    )
    sequence.write_text("".join(f"{name} -z\n" for name in parts if name in present))
    result = asgen("check", out / "relations.json", sequence, cwd=out)
    assert result.returncode in (0, 1), result.stderr  # 1: infeasible; the holds still print
    text = _flat(result.stdout)
    assert "holds: 4 steps need a hold or fixture:" in text
    assert "step 1 13_idler_pulley floats" in text
    assert "step 2 14_idler_pin: none of the parts placed so far rests on the table" in text
    assert "step 3 12_idler_spacer: none of the parts placed so far rests on the table" in text
    assert "step 4 03_panel_bearing floats:" in text
    line = text[text.index("step 4 03_panel_bearing floats:") :]
    assert "01_base" in line[: line.index("would support it")]
    # and the planner's own plans, checked, say the same holds as plan.json
    again = asgen("check", out / "relations.json", out / "plan.json", cwd=out)
    assert again.returncode == 0, again.stdout + again.stderr
    assert _flat(again.stdout).count("holds: 2 steps need a hold or fixture:") >= 1


def test_paper_switches_holds_off(tmp_path: Path, planned) -> None:
    """With --paper the objectives are the paper's two; each step still says what carries
    it (the support data are there), and the plan's holds are counted, not minimised."""
    out, _, _ = planned
    result = asgen("plan", out / "relations.json", "-o", tmp_path, "--paper", *QUICK, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    data = json.loads((tmp_path / "plan.json").read_text())
    assert data["objectives"] == ["insertion", "constraint"]
    assert data["options"]["holds"] is False
    for plan in data["plans"]:
        assert set(plan["fitness"]) == {"insertion", "constraint"}
        assert isinstance(plan["holds"], int)
        assert all("supported" in step for step in plan["steps"])
    if data["exact"] is not None:
        assert all(len(point) == 2 for point in data["exact"]["points"])
    assert "holds (not an objective)" in _flat(result.stdout)
