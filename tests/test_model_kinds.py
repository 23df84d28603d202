"""Part kinds guessed from names by whole words, and the file overriding the name."""

from pathlib import Path

import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st

from asgen.model import classify_kind, load_assembly, split_words
from asgen.model.kinds import RIGID_WORDS, RING_WORDS, STRING_WORDS


@pytest.mark.parametrize(
    ("name", "kind"),
    [
        ("06_belt", "ring"),
        ("timing_belt", "ring"),
        ("TimingBelt", "ring"),
        ("rubber_band", "ring"),
        ("RubberBand2", "ring"),
        ("band", "ring"),
        ("drive-chain", "ring"),
        ("o-ring", "ring"),
        ("O-Ring_12x2", "ring"),
        ("o_ring", "ring"),
        ("o ring", "ring"),
        ("ORing", "ring"),
        ("oring3", "ring"),
        ("elastic", "ring"),
        ("motor_cable", "string"),
        ("USBCable", "string"),
        ("wire.2", "string"),
        ("air-hose", "string"),
        ("power cord", "string"),
        ("wire_harness", "string"),
        ("test_lead", "string"),
        ("string", "string"),
    ],
)
def test_deformable_names(name: str, kind: str) -> None:
    assert classify_kind(name) == kind


@pytest.mark.parametrize(
    "name",
    [
        "07_bearing",  # contains "ring"
        "bearing",
        "spring",  # contains "ring"
        "compression_spring",
        "ring_gear",  # "ring" alone is not a ring-shaped deformable part
        "ring gear",
        "RingGear",
        "retaining_ring",
        "ring",
        "belt_pulley",  # the head noun is rigid
        "chain_sprocket",
        "cable_gland",
        "hose_clamp",
        "lead_screw",
        "leadscrew",
        "bandage",  # whole words only
        "cabled",
        "wirefeeder",
        "01_base",
        "m6_nut",
        "",
    ],
)
def test_rigid_names_and_traps(name: str) -> None:
    assert classify_kind(name) is None


def test_string_is_not_a_ring() -> None:
    assert classify_kind("string") == "string"
    assert classify_kind("stringer_plate") is None


def test_split_words() -> None:
    assert split_words("06_TimingBelt-GT2.6mm") == ("timing", "belt", "gt", "mm")
    assert split_words("USBCable:1") == ("usb", "cable")
    assert split_words("O-Ring") == ("o", "ring")


def _box(folder: Path, name: str, x: float) -> None:
    box = trimesh.creation.box((10, 10, 10))
    box.apply_translation((x, 0, 0))
    box.export(folder / f"{name}.stl")


def test_kind_sources_and_file_override(tmp_path: Path) -> None:
    for k, name in enumerate(["06_belt", "07_bearing", "block", "motor_cable", "loop"]):
        _box(tmp_path, name, 20 * k)
    (tmp_path / "asgen.toml").write_text(
        '[parts.06_belt]\nkind = "rigid"\n'  # the file overrides the name
        '[parts.loop]\nkind = "ring"\n'  # the file says what the name does not
    )
    assembly = load_assembly(tmp_path)
    got = {p.name: (p.kind, p.kind_source) for p in assembly.parts}
    assert got == {
        "06_belt": ("rigid", "file"),
        "07_bearing": ("rigid", "default"),
        "block": ("rigid", "default"),
        "loop": ("ring", "file"),
        "motor_cable": ("string", "name"),
    }


_SEPARATORS = st.sampled_from(["_", "-", ".", " ", "2", "_07_"])
_NEUTRAL = st.sampled_from(["drive", "main", "gt", "front", "x", "small", "left"])


@given(
    prefix=st.lists(_NEUTRAL, max_size=3),
    word=st.sampled_from(sorted(RING_WORDS | STRING_WORDS)),
    suffix=st.lists(_NEUTRAL, max_size=2),
    sep=_SEPARATORS,
)
def test_deformable_word_decides_among_neutral_words(
    prefix: list[str], word: str, suffix: list[str], sep: str
) -> None:
    name = sep.join([*prefix, word, *suffix])
    assert classify_kind(name) == ("ring" if word in RING_WORDS else "string")
    assert classify_kind(name.upper()) == classify_kind(name)


@given(
    word=st.sampled_from(sorted(RING_WORDS | STRING_WORDS)),
    head=st.sampled_from(sorted(RIGID_WORDS)),
    sep=_SEPARATORS,
)
def test_rigid_head_noun_after_a_deformable_word_is_rigid(word: str, head: str, sep: str) -> None:
    assert classify_kind(f"{word}{sep}{head}") is None
    # camelCase joins split the same way
    assert classify_kind(word.capitalize() + head.capitalize()) is None
