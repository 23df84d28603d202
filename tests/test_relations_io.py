"""relations.json: an exact round trip, and clear errors for every kind of damage."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from asgen.errors import RelationsError
from asgen.relations import Relations, compute_relations
from asgen.relations.io import (
    read_relations,
    relations_from_dict,
    relations_from_json,
    relations_to_dict,
    relations_to_json,
    write_relations,
)
from asgen.synth.rigid import pin_in_plate

ARRAYS = ("free", "contact", "cfree", "C", "insertion", "insertion_axis", "precedence")


def assert_same(a: Relations, b: Relations) -> None:
    assert a.names == b.names and a.kinds == b.kinds and a.frame == b.frame
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    # lengths are written with 6 significant digits
    assert np.allclose(a.contact_centroid, b.contact_centroid, equal_nan=True, rtol=1e-5)
    assert np.allclose(a.overlap, b.overlap, rtol=1e-5)
    assert a.deformations == b.deformations and a.warnings == b.warnings
    pairs = [(int(i), int(j)) for i, j in np.argwhere(a.precedence)]
    assert [a.why(*pair) for pair in pairs] == [b.why(*pair) for pair in pairs]


def test_real_model_round_trips_exactly(belt_drive: Relations, tmp_path: Path) -> None:
    write_relations(belt_drive, tmp_path / "relations.json")
    back = read_relations(tmp_path / "relations.json")
    assert_same(belt_drive, back)
    assert relations_to_json(back) == relations_to_json(belt_drive)
    data = json.loads((tmp_path / "relations.json").read_text())
    assert data["format"] == "asgen.relations/1"
    assert data["frame"]["up"] == "+y"
    assert data["frame"]["direction_vectors_model"]["+z"] == [0.0, 1.0, 0.0]
    # the belt goes on after the three pulleys it wraps
    assert {(p["before"], p["after"]) for p in data["precedence"]} == {
        (pulley, "06_belt") for pulley in ("05_motor_pulley", "11_output_pulley", "13_idler_pulley")
    }
    assert all("ring" in p["why"] for p in data["precedence"])


def test_hand_made_precedence_round_trips_and_is_optional() -> None:
    names = ["a", "b", "c"]
    before = np.zeros((3, 3), bool)
    before[0, 2] = before[1, 2] = True
    rel = Relations.from_matrices(names, np.ones((6, 3, 3), bool), precedence=before)
    data = json.loads(relations_to_json(rel))
    assert data["precedence"] == [
        {"before": "a", "after": "c", "why": "given"},
        {"before": "b", "after": "c", "why": "given"},
    ]
    assert_same(rel, relations_from_dict(data))
    del data["precedence"]  # optional on read: none
    assert not relations_from_dict(data).precedence.any()
    assert (
        json.loads(relations_to_json(Relations.from_matrices(names, np.ones((6, 3, 3), bool))))[
            "precedence"
        ]
        == []
    )  # written always


def test_precedence_cycle_is_rejected_naming_the_entries() -> None:
    rel = Relations.from_matrices(["a", "b", "c"], np.ones((6, 3, 3), bool))
    data = relations_to_dict(rel)
    data["precedence"] = [
        {"before": "a", "after": "b", "why": "x"},
        {"before": "c", "after": "a"},
        {"before": "b", "after": "c", "why": "y"},
    ]
    with pytest.raises(RelationsError) as error:
        relations_from_dict(data)
    message = str(error.value)
    assert "cycle" in message
    for words in ("precedence[0] (a before b)", "precedence[2] (b before c)", "precedence[1]"):
        assert words in message
    data["precedence"] = [{"before": "a", "after": "a"}]
    with pytest.raises(RelationsError, match=r"precedence\[0\].*'a' cannot come before itself"):
        relations_from_dict(data)
    data["precedence"] = [{"before": "a", "after": "nobody"}]
    with pytest.raises(
        RelationsError, match=r"precedence\[0\]\.after: names unknown part 'nobody'"
    ):
        relations_from_dict(data)
    data["precedence"] = [{"before": "a"}]
    with pytest.raises(RelationsError, match=r"precedence\[0\]\.after"):
        relations_from_dict(data)


def test_relations_reject_a_precedence_cycle_naming_the_parts() -> None:
    before = np.zeros((3, 3), bool)
    before[0, 1] = before[1, 2] = before[2, 0] = True
    with pytest.raises(RelationsError, match="cycle: a before b before c before a"):
        Relations.from_matrices(["a", "b", "c"], np.ones((6, 3, 3), bool), precedence=before)
    with pytest.raises(RelationsError, match="'a' cannot come before itself"):
        Relations.from_matrices(["a", "b"], np.ones((6, 2, 2), bool), precedence=np.eye(2) > 0)


def test_synthetic_model_round_trips() -> None:
    rel = compute_relations(pin_in_plate())
    assert_same(rel, relations_from_dict(json.loads(relations_to_json(rel))))


def damaged(rel: Relations, change: str) -> dict:
    data = relations_to_dict(rel)
    n = rel.n
    if change == "format":
        data["format"] = "asgen.relations/2"
    elif change == "missing parts":
        del data["parts"]
    elif change == "short row":
        data["free"]["+x"][0] = data["free"]["+x"][0][:-1]
    elif change == "bad character":
        data["contact"][0] = "2" * n
    elif change == "asymmetric free":
        row = list(data["free"]["+x"][0])
        row[1] = "0" if row[1] == "1" else "1"
        data["free"]["+x"][0] = "".join(row)
    elif change == "C out of range":
        data["C"][0][1] = data["C"][1][0] = 13
        data["contacts"][0].pop("C")
    elif change == "C not an integer":
        data["C"][n - 1][0] = True
    elif change == "C row short":
        data["C"][1] = data["C"][1][:-1]
    elif change == "row not a string":
        data["cfree"][next(iter(data["cfree"]))][n - 1] = 7
    elif change == "unknown insertion part":
        data["insertions"].append({"part": "nobody", "into": rel.names[0], "axis": "z"})
    elif change == "bad axis":
        data["insertions"][0]["axis"] = "w"
    elif change == "bad up":
        data["frame"]["up"] = "up"
    elif change == "rotation against up":
        data["frame"]["model_to_assembly"] = [[0, 1, 0], [1, 0, 0], [0, 0, -1]]
    elif change == "tolerances not an object":
        data["tolerances"] = [1, 2]
    elif change == "timings not an object":
        data["timings"] = [1, 2]
    elif change == "factor not a number":
        data["deformations"] = [{"part": rel.names[1], "kind": "ring", "factor": "big"}]
    elif change == "deformation of unknown part":
        data["deformations"] = [{"part": "nobody", "kind": "ring", "factor": 1.1}]
    elif change == "unknown kind":
        data["parts"][0]["kind"] = "banana"
    elif change == "ring with an insertion":
        data["parts"] = [{"name": name, "kind": "ring"} for name in rel.names]
    elif change == "C against cfree":
        data["C"][0][1] -= 1
        data["C"][1][0] -= 1
        data["contacts"][0].pop("C")
    elif change == "contact list against matrix":
        data["contact"] = ["0" * n] * n
        data["C"] = [[0] * n for _ in range(n)]
        data["cfree"] = {label: ["1" * n] * n for label in data["cfree"]}
        data["insertions"] = []
    elif change == "contact C against matrix":
        data["contacts"][0]["C"] = 3
    elif change == "name twice":
        data["parts"][1]["name"] = data["parts"][0]["name"]
    return data


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ("format", "format"),
        ("missing parts", "parts"),
        ("short row", 'free["+x"][0]: expected a string'),
        ("bad character", "contact[0]: expected a string"),
        ("asymmetric free", "free[+x"),
        ("C out of range", "C[0][1]: 13 is outside 0..12"),
        ("C not an integer", "C[1][0]: expected an integer, got true or false"),
        ("C row short", "C[1]: expected 2 integers, got 1"),
        ("row not a string", "[1]: expected a string, got an integer"),
        ("unknown insertion part", "nobody"),
        ("bad axis", "axis"),
        ("bad up", "up"),
        ("rotation against up", "model_to_assembly"),
        ("tolerances not an object", "tolerances"),
        ("timings not an object", "timings"),
        ("factor not a number", "factor"),
        ("deformation of unknown part", "nobody"),
        ("unknown kind", "banana"),
        ("ring with an insertion", "ring-shaped parts have no insertions"),
        ("C against cfree", "cfree gives"),
        ("contact list against matrix", "do not touch"),
        ("contact C against matrix", "contacts[0].C"),
        ("name twice", "given twice"),
    ],
)
def test_damaged_files_are_rejected_naming_what_is_wrong(change: str, words: str) -> None:
    rel = compute_relations(pin_in_plate())
    assert rel.insertion.any()  # the pin is inserted into the plate: "bad axis" has a target
    with pytest.raises(RelationsError) as error:
        relations_from_dict(damaged(rel, change))
    assert words in str(error.value)


@pytest.mark.parametrize("digits", [25, 5000])
def test_long_integers_are_refused_naming_their_field(digits: int) -> None:
    """An integer past 64 bits is named by its field, also past Python's own digit limit."""
    data = relations_to_dict(compute_relations(pin_in_plate()))
    data["C"][1][0] = 123456789  # a placeholder no other field holds
    text = json.dumps(data)
    assert text.count("123456789") == 1
    text = text.replace("123456789", "9" * digits)
    with pytest.raises(
        RelationsError, match=rf"x\.json: C\[1\]\[0\]: an integer of {digits} digits"
    ):
        relations_from_json(text, "x.json")


def test_unreadable_files_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(RelationsError, match=r"nowhere\.json"):
        read_relations(tmp_path / "nowhere.json")
    (tmp_path / "broken.json").write_text("{ not json")
    with pytest.raises(RelationsError, match=r"broken\.json: not JSON"):
        read_relations(tmp_path / "broken.json")


def test_kinds_agree_with_the_model_stage() -> None:
    from asgen.model import KINDS
    from asgen.relations.values import KINDS as RELATION_KINDS

    assert KINDS == RELATION_KINDS


def test_support_read_back_equals_the_computed_one(belt_drive: Relations, tmp_path: Path) -> None:
    """relations.json keeps the support geometry to six digits; the computed relations hold
    the same numbers, so planning from the model and from its relations.json agree."""
    from asgen.planning import PlanOptions, plan
    from asgen.planning.io import plan_to_dict

    assert belt_drive.support is not None
    path = tmp_path / "relations.json"
    write_relations(belt_drive, path)
    again = read_relations(path)
    assert again.support == belt_drive.support
    options = PlanOptions(runs=2, generations=10, seed=4)
    ours, theirs = (plan_to_dict(plan(r, options), r) for r in (belt_drive, again))
    ours.pop("timings"), theirs.pop("timings")
    assert ours == theirs
