"""asgen.toml: parsing, validation with clear errors, and its effect on loading."""

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import trimesh

from asgen.errors import ModelError
from asgen.model import ModelConfig, PartConfig, end_piece_meshes, load_assembly, read_config
from asgen.relations.options import RelationOptions, options_of


def _write_parts(folder: Path, names: list[str]) -> None:
    for k, name in enumerate(names):
        box = trimesh.creation.box((10, 10, 10))
        box.apply_translation((10 * k, 0, 0))  # a row of touching cubes
        box.export(folder / f"{name}.stl")


def _toml(folder: Path, text: str) -> Path:
    path = folder / "asgen.toml"
    path.write_text(text)
    return path


FULL = """
units = "inch"
up = "-Y"
exclude = ["17_m4_screw", "m3_*"]

[tolerances]
contact = 0.2
penetration = 0

[tessellation]
linear_deflection = 0.05
angular_deflection = 0.3

[parts.06_belt]
kind = "ring"

[parts."motor cable"]
kind = "string"
end_pieces = ["shell:0", "shell:-1"]
"""


def test_full_file_parses(tmp_path: Path) -> None:
    config = read_config(_toml(tmp_path, FULL))
    assert config == ModelConfig(
        units="inch",
        up="-y",
        contact_tolerance=0.2,
        penetration_tolerance=0.0,
        linear_deflection=0.05,
        angular_deflection=0.3,
        exclude=("17_m4_screw", "m3_*"),
        parts=(
            PartConfig("06_belt", "ring"),
            PartConfig("motor cable", "string", ("shell:0", "shell:-1")),
        ),
        source=str(tmp_path / "asgen.toml"),
    )


def test_found_beside_model(tmp_path: Path) -> None:
    _toml(tmp_path, 'up = "auto"\nunits = "m"\n')
    # a folder: inside it; a file: in the same folder
    assert read_config(tmp_path).units == "m"
    assert read_config(tmp_path / "model.glb").units == "m"
    assert read_config(tmp_path).up is None
    (tmp_path / "sub").mkdir()
    assert read_config(tmp_path / "sub") == ModelConfig()  # a folder without asgen.toml


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("units = mm", ["not valid TOML"]),
        ("[parts.a\nkind='ring'", ["not valid TOML"]),
        ("unit = 'mm'", ["unknown key", "'unit'"]),
        ("[tolerances]\ncontcat = 0.1", ["unknown key", "tolerances.", "'contcat'"]),
        ("[parts.a]\nkidn = 'ring'", ["unknown key", "parts.a.", "'kidn'"]),
        ("[tessellation]\ndeflection = 1", ["unknown key", "tessellation."]),
        ("units = 'furlong'", ["units", "'furlong'"]),
        ("units = 3", ["units must be a string"]),
        ("up = 'up'", ["up", "'up'"]),
        ("up = '+w'", ["up", "'+w'"]),
        ("[tolerances]\ncontact = -1", ["tolerances.contact", ">= 0"]),
        ("[tolerances]\nclearance = -0.5", ["tolerances.clearance", ">= 0"]),
        ("[tolerances]\ncontact = 'small'", ["tolerances.contact must be a number"]),
        ("[tolerances]\npenetration = nan", ["tolerances.penetration", "finite"]),
        ("[tolerances]\ncontact = true", ["tolerances.contact must be a number"]),
        ("tolerances = 0.1", ["tolerances must be a table"]),
        ("[tessellation]\nlinear_deflection = 0", ["linear_deflection", "> 0"]),
        ("[tessellation]\nangular_deflection = 3", ["angular_deflection", "<= 1.5"]),
        ("exclude = [1, 2]", ["exclude must be a list of strings"]),
        ("exclude = ['']", ["exclude has an empty pattern"]),
        ("[parts.a]\nkind = 'soft'", ["parts.a.kind", "'soft'"]),
        ("parts = 'a'", ["parts must be a table"]),
        ("[parts.a]\nend_pieces = ['plug']", ["parts.a.end_pieces", "'plug'", "shell:K"]),
        ("[parts.a]\nkind = 'ring'\nend_pieces = ['shell:0']", ["end_pieces", "only for"]),
    ],
)
def test_malformed_file_names_file_and_key(tmp_path: Path, text: str, words: list[str]) -> None:
    path = _toml(tmp_path, text)
    with pytest.raises(ModelError) as caught:
        read_config(path)
    message = str(caught.value)
    assert message.startswith(str(path))
    assert "\n" not in message
    for word in words:
        assert word in message


def test_malformed_file_stops_loading(tmp_path: Path) -> None:
    _write_parts(tmp_path, ["a", "b"])
    _toml(tmp_path, "unknown_key = 1\n")
    with pytest.raises(ModelError, match=r"asgen\.toml: unknown key 'unknown_key'"):
        load_assembly(tmp_path)


def test_not_utf8(tmp_path: Path) -> None:
    path = tmp_path / "asgen.toml"
    path.write_bytes(b"units = '\xff'\n")
    with pytest.raises(ModelError, match="not UTF-8"):
        read_config(path)


def test_settings_reach_the_assembly(tmp_path: Path) -> None:
    _write_parts(tmp_path, ["01_base", "02_plate", "m3_screw_a", "m3_screw_b", "m30_stud"])
    _toml(
        tmp_path,
        'units = "cm"\nup = "z"\nexclude = ["m3_*", "17_m4_screw"]\n'
        "[tolerances]\ncontact = 0.25\npenetration = 0.125\n"
        '[parts.02_plate]\nkind = "ring"\n',
    )
    assembly = load_assembly(tmp_path)
    assert assembly.names == ("01_base", "02_plate", "m30_stud")  # m3_* is not m30_*
    assert assembly.units == "cm"
    options = RelationOptions.from_config(assembly.config)
    assert (options.up, options.contact_tolerance, options.penetration_tolerance) == (
        "+z",
        0.25,
        0.125,
    )
    # a flag given on the command line wins over the file; one not given leaves it
    flagged = RelationOptions.from_config(assembly.config, up="-y", contact_tolerance=None)
    assert (flagged.up, flagged.contact_tolerance) == ("-y", 0.25)
    # options given in code: each one set wins, the file fills the rest
    given = options_of(assembly, RelationOptions(contact_tolerance=0.1))
    assert (given.up, given.contact_tolerance, given.penetration_tolerance) == ("+z", 0.1, 0.125)
    with pytest.raises(ValueError, match="no relation option contact"):
        RelationOptions.from_config(assembly.config, contact=0.1)
    assert assembly.parts[1].kind == "ring"
    assert assembly.parts[1].kind_source == "file"
    # the pattern that matched nothing is a warning, not an error
    assert [w for w in assembly.warnings if "17_m4_screw" in w] == [
        f"{tmp_path / 'asgen.toml'}: exclude pattern '17_m4_screw' matches no part"
    ]
    # the meshes are not rescaled: model units stay as the file has them
    assert np.allclose(assembly.parts[0].mesh.bounds, [[-5, -5, -5], [5, 5, 5]])


def test_a_huge_tolerance_set_in_code_names_its_source() -> None:
    from asgen.relations.options import assembly_tolerances
    from asgen.synth.rigid import stacked_boxes

    boxes = stacked_boxes()
    huge = dataclasses.replace(
        boxes, config=ModelConfig(penetration_tolerance=1e9, source="m.toml")
    )
    with pytest.raises(ModelError, match=r"^m\.toml: tolerances\.penetration = 1e\+09 is more"):
        assembly_tolerances(huge, options_of(huge))
    with pytest.raises(ModelError, match=r"^relation option penetration_tolerance = 2e\+09"):
        assembly_tolerances(huge, options_of(huge, RelationOptions(penetration_tolerance=2e9)))


def test_defaults_without_file(tmp_path: Path) -> None:
    _write_parts(tmp_path, ["a", "b"])
    assembly = load_assembly(tmp_path)
    assert assembly.units == "mm"
    assert RelationOptions.from_config(assembly.config) == RelationOptions()


def test_config_argument_replaces_file(tmp_path: Path) -> None:
    _write_parts(tmp_path, ["a", "b"])
    _toml(tmp_path, "this is not toml")
    assembly = load_assembly(tmp_path, ModelConfig(up="-x", exclude=("b",)))
    assert assembly.names == ("a",)
    assert RelationOptions.from_config(assembly.config).up == "-x"


def test_part_named_in_file_must_exist(tmp_path: Path) -> None:
    _write_parts(tmp_path, ["06_belt", "07_bearing"])
    _toml(tmp_path, '[parts.06_blet]\nkind = "ring"\n')
    with pytest.raises(
        ModelError, match=r"\[parts.06_blet\] names no part.*did you mean '06_belt'"
    ):
        load_assembly(tmp_path)


def test_exclude_everything_is_an_error(tmp_path: Path) -> None:
    _write_parts(tmp_path, ["a", "b"])
    _toml(tmp_path, 'exclude = ["*"]\n')
    with pytest.raises(ModelError, match="exclude leaves out every part"):
        load_assembly(tmp_path)


def _cable(folder: Path) -> None:
    # plug, flexible length, plug: three shells in this order in the file
    plug_a = trimesh.creation.box((4, 4, 4))
    length = trimesh.creation.cylinder(radius=1, height=40)
    length.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0, 1, 0)))
    length.apply_translation((22, 0, 0))
    plug_b = trimesh.creation.box((6, 6, 6))
    plug_b.apply_translation((45, 0, 0))
    trimesh.util.concatenate([plug_a, length, plug_b]).export(folder / "motor_cable.stl")
    block = trimesh.creation.box((10, 10, 10))
    block.apply_translation((60, 0, 0))
    block.export(folder / "block.stl")


def test_end_pieces_resolve_to_shells(tmp_path: Path) -> None:
    _cable(tmp_path)
    _toml(tmp_path, '[parts.motor_cable]\nend_pieces = ["shell:0", "shell:-1"]\n')
    assembly = load_assembly(tmp_path)
    cable = assembly.parts[assembly.index("motor_cable")]
    assert (cable.kind, cable.kind_source) == ("string", "name")
    assert cable.end_pieces == ("shell:0", "shell:-1")
    first, last = end_piece_meshes(cable)
    assert first.volume == pytest.approx(64.0)
    assert last.volume == pytest.approx(216.0)
    assert np.allclose(last.bounds, [[42, -3, -3], [48, 3, 3]])


def test_end_piece_out_of_range(tmp_path: Path) -> None:
    _cable(tmp_path)
    _toml(tmp_path, '[parts.motor_cable]\nend_pieces = ["shell:3"]\n')
    with pytest.raises(
        ModelError, match=r"part 'motor_cable'.*'shell:3' is out of range.*3 shells"
    ):
        load_assembly(tmp_path)


def test_end_pieces_need_a_string_part(tmp_path: Path) -> None:
    _cable(tmp_path)
    _toml(tmp_path, '[parts.block]\nend_pieces = ["shell:0"]\n')
    with pytest.raises(ModelError, match=r"part 'block'.*only for string-like parts"):
        load_assembly(tmp_path)


def test_clearance_tolerance_reaches_the_relations(tmp_path):
    import trimesh

    from asgen.model import load_assembly
    from asgen.relations import compute_relations

    trimesh.creation.box((10, 10, 10)).export(tmp_path / "a.stl")
    (tmp_path / "asgen.toml").write_text("[tolerances]\nclearance = 0\n")
    assembly = load_assembly(tmp_path)
    assert RelationOptions.from_config(assembly.config).clearance_limit == 0.0
    assert compute_relations(assembly).clearance_limit == 0.0
    (tmp_path / "asgen.toml").write_text("[tolerances]\nclearance = 0.7\n")
    assert compute_relations(load_assembly(tmp_path)).clearance_limit == 0.7
