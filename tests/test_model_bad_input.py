"""Bad input: each case is a one-line ModelError naming the file or part and what is wrong."""

from pathlib import Path

import numpy as np
import pytest
import trimesh

from asgen.errors import ModelError
from asgen.model import load_assembly


def _good(folder: Path, name: str = "good", x: float = 20.0) -> None:
    box = trimesh.creation.box((10, 10, 10))
    box.apply_translation((x, 0, 0))
    box.export(folder / f"{name}.stl")


def _fails(path: Path, *words: str) -> str:
    with pytest.raises(ModelError) as caught:
        load_assembly(path)
    message = str(caught.value)
    assert "\n" not in message, message
    for word in words:
        assert word in message, message
    return message


def test_missing_path(tmp_path: Path) -> None:
    _fails(tmp_path / "nowhere", str(tmp_path / "nowhere"), "no such file or folder")


def test_folder_without_meshes(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("hello")
    (tmp_path / "sub").mkdir()
    _good(tmp_path / "sub")  # meshes in sub-folders do not count
    _fails(tmp_path, str(tmp_path), "no mesh files")


def test_folder_with_only_a_step_file_hints(tmp_path: Path) -> None:
    (tmp_path / "model.step").write_text("ISO-10303-21;")
    _fails(tmp_path, "no mesh files", "give the file itself")


def test_truncated_binary_stl(tmp_path: Path) -> None:
    data = trimesh.creation.box((10, 10, 10)).export(file_type="stl")
    (tmp_path / "broken.stl").write_bytes(data[: len(data) // 2])
    _good(tmp_path)
    _fails(tmp_path, str(tmp_path / "broken.stl"), "corrupt STL", "12 triangles", "truncated")


@pytest.mark.parametrize(
    "data",
    [np.random.default_rng(3).bytes(3000), b"\x00\x01garbage", b""],
    ids=["random", "short", "empty"],
)
def test_garbage_stl(tmp_path: Path, data: bytes) -> None:
    (tmp_path / "junk.stl").write_bytes(data)
    _good(tmp_path)
    message = _fails(tmp_path, str(tmp_path / "junk.stl"))
    assert "corrupt STL" in message or "empty mesh" in message


@pytest.mark.parametrize("suffix", [".obj", ".ply", ".off", ".glb"])
def test_garbage_other_formats(tmp_path: Path, suffix: str) -> None:
    (tmp_path / f"junk{suffix}").write_bytes(np.random.default_rng(5).bytes(3000))
    _good(tmp_path)
    message = _fails(tmp_path, str(tmp_path / f"junk{suffix}"))
    assert "cannot read" in message or "empty mesh" in message


def test_ascii_stl_without_triangles_is_empty(tmp_path: Path) -> None:
    (tmp_path / "hollow.stl").write_text("solid hollow\nendsolid hollow\n")
    _good(tmp_path)
    _fails(tmp_path, str(tmp_path / "hollow.stl"), "empty mesh")


def test_point_cloud_is_empty_mesh(tmp_path: Path) -> None:
    points = trimesh.PointCloud(np.random.default_rng(1).random((10, 3)))
    points.export(tmp_path / "cloud.ply")
    _good(tmp_path)
    _fails(tmp_path, str(tmp_path / "cloud.ply"), "empty mesh")


def test_only_degenerate_triangles_is_empty(tmp_path: Path) -> None:
    flat = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 1, 2]], process=False)
    flat.export(tmp_path / "flat.stl")
    _good(tmp_path)
    _fails(tmp_path, str(tmp_path / "flat.stl"), "empty mesh", "zero area")


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".ply", ".off"])
def test_nan_coordinates(tmp_path: Path, suffix: str) -> None:
    box = trimesh.creation.box((10, 10, 10))
    vertices = box.vertices.copy()
    vertices[3] = [np.nan, 0.0, np.inf]
    with np.errstate(invalid="ignore"):  # the exporter computes normals of the bad triangles
        trimesh.Trimesh(vertices, box.faces, process=False).export(tmp_path / f"bad{suffix}")
    _good(tmp_path)
    _fails(tmp_path, str(tmp_path / f"bad{suffix}"), "NaN or infinite coordinates")


def test_same_name_twice_in_a_folder(tmp_path: Path) -> None:
    _good(tmp_path, "gear", 0)
    trimesh.creation.box((1, 1, 1)).export(tmp_path / "gear.obj")
    _fails(tmp_path, str(tmp_path), "two parts are named 'gear'", "gear.obj", "gear.stl")


@pytest.mark.parametrize("name", ["model.fbx", "model.txt", "model"])
def test_unknown_format(tmp_path: Path, name: str) -> None:
    (tmp_path / name).write_text("whatever")
    _fails(tmp_path / name, str(tmp_path / name), "unknown model format")


def test_malformed_toml(tmp_path: Path) -> None:
    _good(tmp_path)
    _good(tmp_path, "other", 0)
    (tmp_path / "asgen.toml").write_text("[parts\n")
    _fails(tmp_path, str(tmp_path / "asgen.toml"), "not valid TOML")


def test_exclude_matching_nothing_only_warns(tmp_path: Path) -> None:
    _good(tmp_path)
    _good(tmp_path, "other", 0)
    (tmp_path / "asgen.toml").write_text('exclude = ["screw_*"]\n')
    assembly = load_assembly(tmp_path)
    assert assembly.n == 2
    assert any("'screw_*' matches no part" in w for w in assembly.warnings)


def test_corrupt_3mf(tmp_path: Path) -> None:
    (tmp_path / "model.3mf").write_bytes(b"PK\x03\x04 not really a zip")
    _fails(tmp_path / "model.3mf", str(tmp_path / "model.3mf"), "cannot read 3MF")


def test_excluded_file_is_not_read(tmp_path: Path) -> None:
    (tmp_path / "broken.stl").write_bytes(b"\x00" * 90)
    _good(tmp_path)
    (tmp_path / "asgen.toml").write_text('exclude = ["broken"]\n')
    assert load_assembly(tmp_path).names == ("good",)


def test_named_settings_file_missing(tmp_path: Path) -> None:
    from asgen.model import read_config

    with pytest.raises(ModelError, match=r"other\.toml: cannot read settings file"):
        read_config(tmp_path / "other.toml")
