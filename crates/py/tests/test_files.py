"""load_grasps / save_grasps round trips, the package's typing files."""

import json
import pathlib

import numpy as np
import pytest

import gagrasp


@pytest.mark.parametrize("ext", ["json", "npz", "pt"])
def test_saved_grasps_load_back(grasps, tmp_path, ext):
    path = tmp_path / f"grasps.{ext}"
    gagrasp.save_grasps(path, grasps, objects=[f"obj{i}" for i in range(len(grasps))])
    loaded = gagrasp.load_grasps(path)
    assert loaded.shape == grasps.shape and loaded.dtype == np.float64
    if ext == "pt":  # MultiDex's .pt stores float32
        assert np.allclose(loaded, grasps, rtol=0, atol=1e-6)
    else:
        assert np.array_equal(loaded, grasps)


def test_the_json_file_names_joints_and_objects(grasps, model, tmp_path):
    gagrasp.save_grasps(str(tmp_path / "g.json"), grasps)
    file = json.loads((tmp_path / "g.json").read_text())
    assert file["layout"] == "multidex33"
    assert file["joint_names"] == model.joint_names
    assert file["objects"] == ["object"] * len(grasps)


def test_a_file_with_its_joints_in_another_order_loads_in_the_hands_order(grasps, tmp_path):
    gagrasp.save_grasps(tmp_path / "g.json", grasps)
    file = json.loads((tmp_path / "g.json").read_text())
    order = list(reversed(range(24)))
    file["joint_names"] = [file["joint_names"][k] for k in order]
    file["grasps"] = [row[:9] + [row[9 + k] for k in order] for row in file["grasps"]]
    (tmp_path / "shuffled.json").write_text(json.dumps(file))
    assert np.array_equal(gagrasp.load_grasps(tmp_path / "shuffled.json"), grasps)


def test_the_package_ships_its_type_stubs():
    package = pathlib.Path(gagrasp.__file__).parent
    assert (package / "py.typed").is_file()
    stub = (package / "_gagrasp.pyi").read_text()
    for name in gagrasp.__all__:
        if not name.startswith("_") and name not in ("GagraspError", "InvalidInputError"):
            assert f"def {name}" in stub or f"class {name}" in stub, name
