"""The command line as a user runs it: real processes, real files, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from asgen.relations.io import read_relations, write_relations
from asgen.synth.rigid import caged_block, stacked_boxes
from helpers import assert_clean_error, export, stack_relations
from helpers import run_asgen as asgen


@pytest.mark.parametrize("command", ["relations", "plan"])
def test_missing_path_is_one_line_exit_2_and_no_output(tmp_path: Path, command: str) -> None:
    result = asgen(command, tmp_path / "nowhere", "-o", tmp_path / "out", cwd=tmp_path)
    assert_clean_error(result, "nowhere")
    assert not (tmp_path / "out").exists()


def test_bad_models_are_one_line_errors_naming_the_file(tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    assert_clean_error(asgen("relations", empty, "-o", tmp_path / "r.json", cwd=tmp_path), "empty")
    corrupt = export(stacked_boxes(), tmp_path / "corrupt")
    (corrupt / "top.stl").write_bytes(b"solid top\n facet normal 0 0 1\n garbage")
    assert_clean_error(
        asgen("relations", corrupt, "-o", tmp_path / "r.json", cwd=tmp_path), "top.stl"
    )
    config = export(stacked_boxes(), tmp_path / "config")
    (config / "asgen.toml").write_text("units = 'mm'\nupp = '+z'\n")
    assert_clean_error(
        asgen("relations", config, "-o", tmp_path / "r.json", cwd=tmp_path), "asgen.toml", "upp"
    )
    assert not (tmp_path / "r.json").exists()


def test_relations_command_writes_valid_relations_and_a_summary(tmp_path: Path) -> None:
    model = export(stacked_boxes(), tmp_path / "boxes")
    result = asgen("relations", model, "-o", tmp_path / "rel.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    rel = read_relations(tmp_path / "rel.json")
    assert rel.names == ("bottom", "top")
    top, bottom = rel.index("top"), rel.index("bottom")
    assert not rel.free[5, top, bottom] and rel.free[4, top, bottom]
    assert rel.C[top, bottom] == 5
    assert "pairs in contact" in result.stdout and "up axis" in result.stdout


def test_plan_then_check_agree_and_plan_is_deterministic(tmp_path: Path) -> None:
    write_relations(stack_relations(5), tmp_path / "tower.json")
    first = asgen(
        "plan", "tower.json", "-o", "a", "--runs", "3", "--generations", "20", cwd=tmp_path
    )
    assert first.returncode == 0, first.stderr
    second = asgen(
        "plan", "tower.json", "-o", "b", "--runs", "3", "--generations", "20", cwd=tmp_path
    )
    assert second.returncode == 0, second.stderr
    a = json.loads((tmp_path / "a" / "plan.json").read_text())
    b = json.loads((tmp_path / "b" / "plan.json").read_text())
    a.pop("timings"), b.pop("timings")
    assert a == b
    best = a["plans"][a["best"]]
    assert [s["part"] for s in best["steps"]] == [f"block{k}" for k in range(5)]
    # the blocks may come down or slide in, but all the same way (no direction change)
    directions = {s["direction"] for s in best["steps"]}
    assert len(directions) == 1 and "+z" not in directions
    assert "block4" in first.stdout and "hypervolume" in first.stdout
    checked = asgen("check", "tower.json", "a/plan.json", cwd=tmp_path)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "INFEASIBLE" not in checked.stdout


def test_check_names_the_blocking_parts_of_a_bad_sequence(tmp_path: Path) -> None:
    write_relations(stack_relations(3), tmp_path / "tower.json")
    (tmp_path / "seq.txt").write_text("block0 -z\nblock2 -z  # skips block1\nblock1 +z\n")
    result = asgen("check", "tower.json", "seq.txt", cwd=tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    rows = result.stdout.splitlines()
    floating = next(row for row in rows if "block2" in row and "-z" in row)
    assert "touches no placed part" in floating  # block1 is not there yet
    from_below = next(row for row in rows if "block1" in row and "+z" in row)
    assert "block0" in from_below and "block2" not in from_below  # it comes up through block0
    assert "INFEASIBLE" in result.stdout


def test_check_rejects_a_sequence_with_an_unknown_part(tmp_path: Path) -> None:
    write_relations(stack_relations(3), tmp_path / "tower.json")
    (tmp_path / "seq.txt").write_text("block0 -z\nblock9 -z\nblock1 -z\n")
    assert_clean_error(asgen("check", "tower.json", "seq.txt", cwd=tmp_path), "seq.txt:2", "block9")


def test_plan_of_a_locked_model_names_the_parts_and_writes_nothing(tmp_path: Path) -> None:
    model = export(caged_block(), tmp_path / "caged")
    result = asgen("plan", model, "-o", tmp_path / "out", cwd=tmp_path)
    assert result.returncode == 3, result.stdout + result.stderr
    assert "cage" in result.stderr and "block" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_check_uses_the_rule_the_plan_was_made_with(tmp_path: Path) -> None:
    """Two boxes apart: only the paper's rule plans them; check must read the plan that way."""
    apart = stacked_boxes()
    top = apart.parts[1].mesh.copy()
    top.vertices.flags.writeable = True
    top.apply_translation([100, 0, 0])
    model = tmp_path / "apart"
    model.mkdir()
    apart.parts[0].mesh.export(model / "bottom.stl")
    top.export(model / "top.stl")
    assert asgen("plan", model, "-o", "out", cwd=tmp_path).returncode == 3
    planned = asgen(
        "plan", model, "-o", "out", "--paper-rule", "--runs", "2", "--no-report", cwd=tmp_path
    )
    assert planned.returncode == 0, planned.stderr
    checked = asgen("check", model, "out/plan.json", cwd=tmp_path)
    assert checked.returncode == 0, checked.stdout
    assert "paper's rule" in checked.stdout
    strict = asgen("check", model, "out/plan.json", "--connected", cwd=tmp_path)
    assert strict.returncode == 1 and "touches no placed part" in strict.stdout


def test_outputs_are_written_whole_with_normal_permissions_or_not_at_all(tmp_path: Path) -> None:
    write_relations(stack_relations(3), tmp_path / "tower.json")
    (tmp_path / "a_file").write_text("not a folder")
    result = asgen("plan", "tower.json", "-o", "a_file", "--runs", "1", cwd=tmp_path)
    assert_clean_error(result, "a_file")
    (tmp_path / "out" / "plan.json").mkdir(parents=True)  # plan.json cannot be written
    result = asgen("plan", "tower.json", "-o", "out", "--runs", "1", cwd=tmp_path)
    assert_clean_error(result, "plan.json")
    assert not (tmp_path / "out" / "relations.json").exists()  # nothing half-written
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["plan.json"]
    good = asgen("plan", "tower.json", "-o", "good", "--runs", "1", cwd=tmp_path)
    assert good.returncode == 0, good.stderr
    mode = (tmp_path / "good" / "plan.json").stat().st_mode & 0o777
    assert mode == 0o666 & ~current_umask()


def current_umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_bad_geometry_flags_are_one_line_errors_and_write_nothing(tmp_path: Path) -> None:
    """The values the relation options refuse reach a user of the command line as one line
    naming the option and the value, exit 2, and no relations.json."""
    model = export(stacked_boxes(), tmp_path / "boxes")
    out = tmp_path / "r.json"
    for flags, words in [
        (("--up", "+w"), ("up", "'+w'")),
        (("--contact-tolerance", "-1"), ("contact_tolerance", "-1")),
    ]:
        assert_clean_error(asgen("relations", model, "-o", out, *flags, cwd=tmp_path), *words)
        assert not out.exists()
