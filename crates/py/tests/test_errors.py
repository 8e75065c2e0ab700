"""Bad inputs raise the exception of their kind, with a message naming the input, before any work."""

import numpy as np
import pytest

import gagrasp
from gagrasp import GagraspError, InvalidInputError


def test_a_missing_mesh_is_file_not_found(model, tmp_path):
    missing = tmp_path / "nope.stl"
    with pytest.raises(FileNotFoundError, match="nope.stl"):
        model.sample(missing, n=2)
    with pytest.raises(FileNotFoundError, match="nope.stl"):
        gagrasp.evaluate(np.zeros((1, 33)), missing)
    with pytest.raises(FileNotFoundError, match="nope.json"):
        gagrasp.load_grasps(tmp_path / "nope.json")


def test_grasps_of_the_wrong_width_name_the_shape(grasps, egg):
    short = grasps[:, :32]
    for call in (lambda: gagrasp.hand_points(short), lambda: gagrasp.evaluate(short, egg),
                 lambda: gagrasp.refine(short, egg, iters=1),
                 lambda: gagrasp.save_grasps("x.json", short)):
        with pytest.raises(InvalidInputError, match=r"grasps: expected shape \(n, 33\).*\(6, 32\)"):
            call()
    with pytest.raises(ValueError, match=r"grasps.*\(33,\)"):
        gagrasp.hand_points(grasps[0])


def test_a_nan_names_its_row_and_column(grasps, egg):
    bad = grasps.copy()
    bad[2, 7] = np.nan
    with pytest.raises(ValueError, match="grasps: row 2, column 7 is NaN"):
        gagrasp.hand_points(bad)
    with pytest.raises(ValueError, match="row 2, column 7"):
        gagrasp.evaluate(bad, egg)


def test_point_clouds_that_cannot_stand_for_an_object(model):
    with pytest.raises(ValueError, match=r"mesh: the array is empty \(shape \(0, 3\)\)"):
        model.sample(np.zeros((0, 3)))
    with pytest.raises(ValueError, match=r"mesh: expected shape \(n, 3\)"):
        model.sample(np.zeros((500, 2)))
    with pytest.raises(ValueError, match="mesh: 10 points is too few"):
        model.sample(np.random.default_rng(0).normal(size=(10, 3)) * 0.03)
    with pytest.raises(TypeError, match="mesh: expected numbers"):
        model.sample(np.array([["a", "b", "c"]]))
    with pytest.raises(TypeError, match="mesh: expected numbers, got an array of dtype bool"):
        model.sample(np.ones((300, 3), dtype=bool))
    with pytest.raises(ValueError, match="guidance: physics guidance needs"):
        model.sample(np.random.default_rng(0).normal(size=(300, 3)) * 0.03, guidance=1.0)


def test_options_unknown_or_out_of_range_are_named(model, egg):
    with pytest.raises(TypeError, match="unexpected keyword argument \"guidence\""):
        model.sample(egg, guidence=1.0)
    with pytest.raises(TypeError, match="unexpected keyword argument \"frobnicate\""):
        gagrasp.evaluate(np.zeros((1, 33)), egg, frobnicate=1)
    with pytest.raises(ValueError, match="invalid eta: 2"):
        model.sample(egg, n=2, eta=2.0)
    with pytest.raises(ValueError, match="invalid n: 0"):
        model.sample(egg, n=0)
    with pytest.raises(ValueError, match="seed: -1 is negative"):
        model.sample(egg, seed=-1)
    with pytest.raises(ValueError, match="invalid guidance_clip"):
        model.sample(egg, guidance_clip=0.0)
    with pytest.raises(ValueError, match="guide_at: \"middle\" is not one of mean, x0"):
        model.sample(egg, guide_at="middle")
    with pytest.raises(TypeError, match="eta: expected a number"):
        model.sample(egg, eta="high")
    with pytest.raises(ValueError, match="invalid scale"):
        model.sample(egg, scale=-1.0)
    with pytest.raises(ValueError, match="max_penetration_mm"):
        gagrasp.evaluate(np.zeros((1, 33)), egg, max_penetration_mm=-1.0)


def test_unwritable_outputs_are_os_errors(grasps, tmp_path):
    with pytest.raises(FileNotFoundError, match="directory .*missing does not exist"):
        gagrasp.save_grasps(tmp_path / "missing" / "g.json", grasps)
    assert not (tmp_path / "missing").exists()
    (tmp_path / "file").write_text("")
    with pytest.raises(NotADirectoryError, match="is a file, not a directory"):
        gagrasp.save_grasps(tmp_path / "file" / "g.json", grasps)
    with pytest.raises(IsADirectoryError):
        gagrasp.save_grasps(tmp_path, grasps)
    with pytest.raises(ValueError, match="unsupported grasp file extension \"txt\""):
        gagrasp.save_grasps(tmp_path / "g.txt", grasps)


def test_a_corrupt_checkpoint_is_refused_naming_its_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="absent"):
        gagrasp.Model.load(tmp_path / "absent")
    with pytest.raises(InvalidInputError, match="no config.json"):
        gagrasp.Model.load(tmp_path)
    (tmp_path / "config.json").write_text("{not json")
    with pytest.raises(InvalidInputError, match="config.json: invalid config"):
        gagrasp.Model.load(tmp_path)


def test_corrupt_grasp_files_are_refused_naming_them(tmp_path):
    (tmp_path / "g.json").write_text('{"layout": "multidex33", "grasps": 3}')
    with pytest.raises(InvalidInputError, match="g.json"):
        gagrasp.load_grasps(tmp_path / "g.json")
    (tmp_path / "g.pt").write_bytes(b"not a zip")
    with pytest.raises(InvalidInputError, match="g.pt"):
        gagrasp.load_grasps(tmp_path / "g.pt")


def test_every_refusal_is_a_gagrasp_error_or_a_python_builtin(model):
    with pytest.raises(GagraspError):
        model.sample(np.zeros((0, 3)))
    assert issubclass(InvalidInputError, ValueError)
