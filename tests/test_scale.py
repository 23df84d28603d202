"""Scale: the GA's runs in parallel processes, the relations cache, batches of models."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

import asgen
from asgen.model import Assembly
from asgen.planning.io import dumps_plan
from asgen.planning.plan import plan
from asgen.planning.values import PlanOptions
from asgen.relations import RelationOptions, Relations, compute_relations
from asgen.relations.cache import RelationsCache, cache_key, cached_relations
from asgen.relations.io import relations_to_json
from asgen.synth.gravity import cover_on_spacers
from asgen.synth.relations import random_relations
from helpers import export, run_asgen, without_timings


@pytest.mark.parametrize("holds", [False, True])
def test_jobs_give_the_same_plan(holds: bool) -> None:
    """Two worker processes give plan.json byte-equal (apart from timings) to one process."""
    if holds:  # a product with support data: holds as the third objective, in the workers
        rel = compute_relations(cover_on_spacers())
        assert rel.support is not None
    else:
        rel = random_relations(14, np.random.default_rng(5))
    options = PlanOptions(runs=3, generations=6, seed=11)
    one = dumps_plan(plan(rel, options, jobs=1), rel)
    two = dumps_plan(plan(rel, options, jobs=2), rel)
    assert without_timings(one) == without_timings(two)
    assert ("holds" in json.loads(one)["objectives"]) == holds


@pytest.fixture(scope="module")
def boxes() -> Assembly:
    """Four boxes: a cover on two spacers on a base (``asgen.synth.gravity``)."""
    return cover_on_spacers()


def relations_text(rel: Relations) -> str:
    """Return ``relations.json`` of ``rel`` without its timings (seconds per stage)."""
    data = json.loads(relations_to_json(rel))
    data.pop("timings", None)
    return json.dumps(data, sort_keys=True)


def test_cache_hit_returns_the_computed_relations(boxes: Assembly, tmp_path: Path) -> None:
    """A second look-up is a hit: equal relations, no geometry stage in its timings."""
    cache = RelationsCache(tmp_path / "cache")
    first, _, hit_first = cached_relations(boxes, RelationOptions(), cache)
    assert not hit_first and len(cache.entries()) == 1
    assert "contact" in dict(first.timings)
    second, assembly, hit_second = cached_relations(boxes, RelationOptions(), cache)
    assert hit_second and assembly is boxes
    assert [stage for stage, _ in second.timings] == ["cache"]
    assert relations_text(second) == relations_text(first)
    assert np.array_equal(second.C, first.C) and not second.C.flags.writeable
    assert second.support is not None and first.support is not None
    assert np.array_equal(second.support.mass, first.support.mass)


def test_cache_misses_on_a_changed_mesh_option_or_version(
    boxes: Assembly, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The key follows the geometry (one vertex moved), the options, asgen.toml and version."""
    options = RelationOptions()
    key = cache_key(boxes, options)
    assert cache_key(cover_on_spacers(), options) == key  # the same content, built again
    part = boxes.parts[3]
    vertices = np.array(part.mesh.vertices)
    vertices[0, 2] += 1e-9
    moved = trimesh.Trimesh(vertices, part.mesh.faces, process=False)
    changed = dataclasses.replace(
        boxes, parts=(*boxes.parts[:3], dataclasses.replace(part, mesh=moved))
    )
    assert cache_key(changed, options) != key
    assert cache_key(boxes, RelationOptions(contact_tolerance=0.2)) != key
    assert cache_key(boxes, RelationOptions(up="+x")) != key
    assert cache_key(boxes, options, b"[support]\nfriction = 0.5\n") != key
    # settings given in code, with no file: they reach the key through Assembly.config
    tighter = dataclasses.replace(boxes.config, contact_tolerance=0.2)
    assert cache_key(dataclasses.replace(boxes, config=tighter), options) != key
    monkeypatch.setattr(asgen, "__version__", asgen.__version__ + ".post1")
    assert cache_key(boxes, options) != key


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage", "other-key"])
def test_corrupt_cache_entry_is_a_miss(boxes: Assembly, tmp_path: Path, damage: str) -> None:
    """A damaged entry is recomputed (and replaced), never an error."""
    cache = RelationsCache(tmp_path / "cache")
    first, _, _ = cached_relations(boxes, RelationOptions(), cache)
    (entry,) = cache.entries()
    data = entry.read_bytes()
    if damage == "truncate":
        entry.write_bytes(data[: len(data) // 2])
    elif damage == "flip":
        entry.write_bytes(data[:-10] + bytes([data[-10] ^ 0xFF]) + data[-9:])
    elif damage == "garbage":
        entry.write_bytes(b"not a cache entry at all")
    else:  # a valid entry of another key copied over this one
        head, _, payload = data.partition(b"\n")
        entry.write_bytes(head.replace(entry.stem.encode(), b"0" * 64) + b"\n" + payload)
    assert cache.get(entry.stem) is None
    again, _, hit = cached_relations(boxes, RelationOptions(), cache)
    assert not hit and relations_text(again) == relations_text(first)
    assert cache.get(entry.stem) is not None  # stored anew


def test_cli_replans_from_the_cache_and_clears_it(boxes: Assembly, tmp_path: Path) -> None:
    """`asgen plan` twice: the second reads the relations from the cache (same plan.json);
    --no-cache computes; `asgen cache clear` empties the folder."""
    model = export(boxes, tmp_path / "model")
    cache = tmp_path / "cache"
    texts = []
    for k, extra in enumerate([(), (), ("--no-cache",)]):
        result = run_asgen(
            "plan",
            model,
            "-o",
            tmp_path / f"out{k}",
            "--runs",
            "2",
            "--generations",
            "5",
            "--cache-dir",
            cache,
            "--no-report",
            *extra,
            cwd=tmp_path,
        )
        assert result.returncode == 0, result.stderr
        rel = json.loads((tmp_path / f"out{k}" / "relations.json").read_text())
        stages = list(rel["timings"])
        assert (stages == ["cache"]) == (k == 1), stages
        texts.append(without_timings((tmp_path / f"out{k}" / "plan.json").read_text()))
    assert texts[0] == texts[1] == texts[2]
    assert len(RelationsCache(cache).entries()) == 1
    result = run_asgen("cache", "clear", "--cache-dir", cache, cwd=tmp_path)
    assert result.returncode == 0 and "removed 1 entries" in result.stdout
    assert RelationsCache(cache).entries() == []
