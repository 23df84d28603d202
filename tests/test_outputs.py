"""Outputs all or nothing, Ctrl-C at any moment, memory: real processes, real signals.

The publication's test hook ``ASGEN_TEST_PUBLISH`` (read by ``asgen.runtime`` only) makes the
writer send itself a signal, or fail as a full disk does, at write step K; or pause at every
step so that two writers overlap.
"""

from __future__ import annotations

import json
import os
import re
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from asgen.errors import AsgenError
from asgen.relations.io import write_relations
from asgen.runtime import STAGE_PREFIX, _recover, publish
from helpers import BUNDLED_DATA, assert_clean_error, run_asgen, stack_relations

PLAN = ("--runs", "1", "--generations", "5")
FILES = ("plan.json", "relations.json")
STEPS_INTO = 2 * len(FILES) + 1  # write each, rename each, the last check
STEPS_NEW = len(FILES) + 1  # write each, rename the folder


def asgen(
    *args: str | Path, cwd: Path, hook: str = "", hangup: signal.Handlers = signal.SIG_DFL
) -> subprocess.CompletedProcess[str]:
    """Run asgen with the publication's test hook set (``asgen.files``) where given."""
    env: dict[str, str | None] | None = {"ASGEN_TEST_PUBLISH": hook} if hook else None
    return run_asgen(*args, cwd=cwd, env=env, hangup=hangup)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones included) and its bytes."""
    return {
        str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()
    }


def leftovers(root: Path) -> list[str]:
    return [str(p) for p in root.rglob("*") if STAGE_PREFIX in p.name]


@pytest.fixture
def towers(tmp_path: Path) -> Path:
    write_relations(stack_relations(4), tmp_path / "tower.json")
    return tmp_path


def previous_run(cwd: Path) -> Path:
    """An output folder from an earlier run, with a user's own files beside asgen's."""
    out = cwd / "out"
    assert asgen("plan", "tower.json", "-o", out, *PLAN, "--seed", "1", cwd=cwd).returncode == 0
    (out / "notes.txt").write_text("mine")
    (out / "figures").mkdir()
    (out / "figures" / "a.png").write_bytes(b"\x89PNG")
    return out


def test_an_ignored_hangup_does_not_cancel_the_writing(towers: Path) -> None:
    """Under ``nohup`` (SIGHUP ignored) a hangup while the files are written is ignored, as
    it is at any other moment: the run publishes and exits 0."""
    out = previous_run(towers)  # seed 1
    for seed, k in ((2, 1), (3, STEPS_INTO)):
        result = asgen(
            "plan", "tower.json", "-o", out, *PLAN, "--seed", str(seed), cwd=towers,
            hook=f"step:{k}:HUP", hangup=signal.SIG_IGN,
        )  # fmt: skip
        assert result.returncode == 0, (k, result.stderr)
        assert json.loads((out / "plan.json").read_text())["seed"] == seed, k
        assert (out / "notes.txt").read_text() == "mine", k
        assert not leftovers(towers), k


def test_a_signal_at_any_write_step_leaves_the_old_outputs(towers: Path) -> None:
    out = previous_run(towers)
    before = snapshot(out)
    sent = [(k, "INT") for k in range(1, STEPS_INTO + 1)] + [(3, "TERM"), (4, "HUP")]
    for k, name in sent:
        result = asgen("plan", "tower.json", "-o", out, *PLAN, cwd=towers, hook=f"step:{k}:{name}")
        expected = {"INT": 130, "TERM": 143, "HUP": -signal.SIGHUP}[name]
        assert result.returncode == expected, (k, name, result.stderr)
        assert snapshot(out) == before, (k, name)
        assert not leftovers(towers), (k, name)
    # one step more than there are: the run is not interrupted, and publishes
    done = asgen(
        "plan", "tower.json", "-o", out, *PLAN, cwd=towers, hook=f"step:{STEPS_INTO + 1}:INT"
    )
    assert done.returncode == 0, done.stderr
    after = snapshot(out)
    assert after["plan.json"] != before["plan.json"]  # seed 0 now, seed 1 before
    assert {k: v for k, v in after.items() if k not in FILES} == {
        k: v for k, v in before.items() if k not in FILES
    }  # the user's files are untouched
    assert not leftovers(towers)


def test_a_signal_while_a_new_folder_is_published_leaves_nothing(towers: Path) -> None:
    out = towers / "new" / "deeper" / "out"
    for k in range(1, STEPS_NEW + 1):
        result = asgen("plan", "tower.json", "-o", out, *PLAN, cwd=towers, hook=f"step:{k}:INT")
        assert result.returncode == 130, (k, result.stderr)
        assert not (towers / "new").exists(), k  # not even the parent folders
        assert not leftovers(towers), k
    done = asgen(
        "plan", "tower.json", "-o", out, *PLAN, cwd=towers, hook=f"step:{STEPS_NEW + 1}:INT"
    )
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(FILES)


def test_a_write_that_fails_at_any_step_changes_nothing(
    towers: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A full disk at each step (in this process: the hook raises ENOSPC there)."""
    out = previous_run(towers)
    before = snapshot(out)
    new = {name: f"new {name}" for name in FILES}
    for k in range(1, STEPS_INTO + 1):
        monkeypatch.setenv("ASGEN_TEST_PUBLISH", f"step:{k}:raise")
        with pytest.raises(AsgenError, match=r"cannot write \(No space left on device\)"):
            publish(out, new)
        assert snapshot(out) == before, k
        assert not leftovers(towers), k
    for k in range(1, STEPS_NEW + 1):
        monkeypatch.setenv("ASGEN_TEST_PUBLISH", f"step:{k}:raise")
        with pytest.raises(AsgenError, match="No space left on device"):
            publish(towers / "fresh" / "out", new)
        assert not (towers / "fresh").exists() and not leftovers(towers), k
    monkeypatch.setenv("ASGEN_TEST_PUBLISH", f"step:{STEPS_INTO + 1}:raise")
    publish(out, new)
    assert {name: (out / name).read_text() for name in FILES} == new


def test_a_kill_between_the_renames_is_undone_by_the_next_publication(towers: Path) -> None:
    """SIGKILL cannot be held back: the staging folder records the half-done step."""
    out = previous_run(towers)
    before = snapshot(out)
    for k in range(1, STEPS_INTO + 1):
        result = asgen("plan", "tower.json", "-o", out, *PLAN, cwd=towers, hook=f"step:{k}:KILL")
        assert result.returncode == -signal.SIGKILL
        _recover(out)  # what the next publication into out does first
        assert snapshot(out) == before, k
        assert not leftovers(towers), k
    killed = asgen("plan", "tower.json", "-o", out, *PLAN, cwd=towers, hook="step:4:KILL")
    assert killed.returncode == -signal.SIGKILL and leftovers(out)
    again = asgen("plan", "tower.json", "-o", out, *PLAN, cwd=towers)
    assert again.returncode == 0, again.stderr
    assert not leftovers(towers)
    plan, rel = (json.loads((out / name).read_text()) for name in FILES)
    assert plan["seed"] == 0 and [p["name"] for p in plan["model"]["parts"]] == [
        p["name"] for p in rel["parts"]
    ]


def test_two_writers_of_one_folder_never_mix(tmp_path: Path) -> None:
    """Two real processes publish to the same folder at the same time, each pausing at every
    write step (so that unserialised, their renames would interleave): the folder ends with
    the two files of one run."""
    write_relations(stack_relations(4), tmp_path / "four.json")
    a = stack_relations(5)
    write_relations(a, tmp_path / "five.json")
    out = tmp_path / "shared"
    for _ in range(2):
        runs = [
            subprocess.Popen(
                [sys.executable, "-m", "asgen", "plan", name, "-o", str(out), *PLAN],
                cwd=tmp_path,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.PIPE,
                text=True,
                env=dict(os.environ, ASGEN_TEST_PUBLISH="pause:0.15"),
            )
            for name in ("four.json", "five.json")
        ]
        for run in runs:
            assert run.wait(timeout=600) == 0, run.stderr.read() if run.stderr else ""
        plan, rel = (json.loads((out / name).read_text()) for name in FILES)
        parts = [p["name"] for p in plan["model"]["parts"]]
        assert parts == [p["name"] for p in rel["parts"]]
        assert len(parts) in (4, 5)
        assert not leftovers(tmp_path)


def demo_model() -> Path:
    return BUNDLED_DATA / "wrs2020_belt_drive"


@pytest.mark.parametrize("delay", [0.05, 0.1, 0.25, 0.5, 1.0, 1.5, 2.0])
def test_ctrl_c_at_any_moment_ends_the_run_with_130_and_writes_nothing(
    tmp_path: Path, delay: float
) -> None:
    """A real Ctrl-C (SIGINT) while Python starts, while trimesh and the other geometry
    libraries import (they swallowed it), while the relations are computed, while planning."""
    run = subprocess.Popen(
        [sys.executable, "-m", "asgen", "plan", demo_model(), "-o", "out", "--generations", "3000"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(delay)
    run.send_signal(signal.SIGINT)
    _, stderr = run.communicate(timeout=600)
    if run.returncode != 130:
        # Python's own start, before asgen/__main__.py has installed the handler (about 20 ms,
        # more on a loaded machine): Python's own KeyboardInterrupt, nothing of asgen run yet
        assert delay < 0.1 and run.returncode != 0, stderr
        assert stderr.strip().endswith("KeyboardInterrupt") or not stderr, stderr
        frames = set(re.findall(r"/asgen/(\S+?\.py)", stderr))
        assert frames <= {"__main__.py", "__init__.py", "interrupts.py"}, stderr
    else:
        assert run.returncode == 130, stderr
        assert stderr.strip().splitlines()[-1] == "interrupted", stderr
        assert "Traceback" not in stderr
    assert not (tmp_path / "out").exists()
    assert not leftovers(tmp_path)


def address_space_of_a_started_asgen() -> int:
    probe = (
        "import asgen.cli, asgen.planning.io, asgen.relations.io, numpy\n"
        "print(next(l for l in open('/proc/self/status') if l.startswith('VmSize')).split()[1])"
    )
    result = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    )
    return int(result.stdout) * 1024


def limited(limit: int):
    return lambda: resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
def test_a_population_beyond_the_memory_is_refused_before_allocating(towers: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "asgen",
            "plan",
            "tower.json",
            "-o",
            "out",
            "--population",
            "5000000",
        ],
        cwd=towers,
        capture_output=True,
        text=True,
        preexec_fn=limited(2 << 30),
        timeout=600,
    )
    assert_clean_error(result, "--population", "GiB", "ulimit -v")
    assert not (towers / "out").exists()
    fine = subprocess.run(
        [sys.executable, "-m", "asgen", "plan", "tower.json", "-o", "out", *PLAN],
        cwd=towers,
        capture_output=True,
        text=True,
        preexec_fn=limited(2 << 30),
        timeout=600,
    )
    assert fine.returncode == 0, fine.stderr  # the same cap leaves room for a normal run


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
def test_running_out_of_memory_is_one_line_and_exit_2(towers: Path) -> None:
    """A 192 MiB sequence file read under a cap 96 MiB above a started asgen: a real
    MemoryError, caught at the command line's edge."""
    (towers / "big.txt").write_bytes(b"block0 -z\n" + b"x" * (192 << 20))
    limit = address_space_of_a_started_asgen() + (96 << 20)
    result = subprocess.run(
        [sys.executable, "-m", "asgen", "check", "tower.json", "big.txt"],
        cwd=towers,
        capture_output=True,
        text=True,
        preexec_fn=limited(limit),
        timeout=600,
    )
    assert_clean_error(result, "out of memory", "nothing was written")


@pytest.mark.parametrize(
    "flags",
    [("--up", "+y"), ("--contact-tolerance", "0.2"), ("--up", "+x", "--contact-tolerance", "1")],
)
def test_geometry_options_with_a_relations_json_are_an_error(towers: Path, flags) -> None:
    result = run_asgen("plan", "tower.json", "-o", "out", *flags, cwd=towers)
    assert_clean_error(result, "tower.json", flags[0], "fixed in the file")
    assert not (towers / "out").exists()


def test_a_huge_contact_tolerance_is_one_line_naming_the_key(tmp_path: Path) -> None:
    from asgen.synth.rigid import stacked_boxes
    from helpers import export

    model = export(stacked_boxes(), tmp_path / "boxes")
    (model / "asgen.toml").write_text("[tolerances]\ncontact = 1e300\n")
    result = run_asgen("relations", model, "-o", tmp_path / "r.json", cwd=tmp_path)
    assert_clean_error(result, "asgen.toml: tolerances.contact = 1e+300", "diagonal")
    assert "Warning" not in result.stderr and "overflow" not in result.stderr
    (model / "asgen.toml").write_text("")
    result = run_asgen(
        "relations", model, "-o", tmp_path / "r.json", "--contact-tolerance", "1e300", cwd=tmp_path
    )
    assert_clean_error(result, "contact_tolerance", "diagonal")
    assert not (tmp_path / "r.json").exists()


def test_long_part_names_are_shortened_in_messages(tmp_path: Path) -> None:
    import trimesh

    model = tmp_path / "twice"
    model.mkdir()
    names = ["left_" + "x" * 145, "right_" + "y" * 144]
    for name in names:
        trimesh.creation.box((10, 10, 10)).export(model / f"{name}.stl")  # the same box twice
    result = run_asgen("relations", model, "-o", tmp_path / "r.json", cwd=tmp_path)
    assert_clean_error(result, "occupy the same space", "...")
    assert not any(name in result.stderr for name in names)
    write_relations(stack_relations(3), tmp_path / "tower.json")
    (tmp_path / "seq.txt").write_text("block0 -z\n" + "z" * 5000 + " -z\n")
    result = run_asgen("check", "tower.json", "seq.txt", cwd=tmp_path)
    assert_clean_error(result, "seq.txt:2: unknown part", "...")
    assert len(result.stderr) < 300
