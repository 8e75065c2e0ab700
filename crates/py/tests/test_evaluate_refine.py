"""evaluate (the report of `gagrasp eval --json`), refine and hand_points."""

import json
import os
import subprocess

import numpy as np
import pytest

import gagrasp

REPORT_KEYS = {"protocol", "steps", "n", "max_penetration_mm", "success_rate",
               "clean_success_rate", "diversity_rad", "diversity_success_rad", "penetration_mm",
               "contacts", "errors", "per_object", "per_grasp"}


def test_evaluate_returns_the_eval_report(grasps, egg):
    report = gagrasp.evaluate(grasps, egg, protocol="strict")
    assert REPORT_KEYS <= set(report)
    assert report["protocol"] == "strict" and report["n"] == len(grasps)
    assert report["errors"] == 0 and len(report["per_grasp"]) == len(grasps)
    assert 0.0 <= report["clean_success_rate"] <= report["success_rate"] <= 1.0
    assert list(report["per_object"]) == ["egg"]
    assert report["max_penetration_mm"] == 2.0
    # a looser clean bound can only admit more grasps
    loose = gagrasp.evaluate(grasps, egg, protocol="strict", max_penetration_mm=50.0)
    assert loose["clean_success_rate"] >= report["clean_success_rate"]
    assert loose["success_rate"] == report["success_rate"]


def test_evaluate_is_the_binarys_report(grasps, egg, binary, tmp_path):
    gagrasp.save_grasps(tmp_path / "g.json", grasps, objects="egg")
    done = subprocess.run([binary, "eval", "--grasps", str(tmp_path / "g.json"), "--object",
                           str(egg), "--protocol", "isaac", "--json", str(tmp_path / "r.json")],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    from_binary = json.loads((tmp_path / "r.json").read_text())
    assert gagrasp.evaluate(grasps, egg, "isaac") == from_binary
    assert gagrasp.evaluate(tmp_path / "g.json", egg, protocol="isaac") == from_binary


def test_evaluate_on_a_multidex_object(model, shared_data):
    apple = shared_data / "multidex" / "objects" / "contactdb" / "apple" / "apple.stl"
    g = model.sample(apple, n=4, seed=0)
    report = gagrasp.evaluate(g, apple, protocol="isaac", steps=20)
    assert report["steps"] == 20 and report["n"] == 4
    assert list(report["per_object"]) == ["apple"]


def test_engines_are_those_the_module_was_built_with():
    assert gagrasp.engines()[0] == "rapier"
    expected = os.environ.get("GAGRASP_ENGINES")
    if expected is not None:
        assert gagrasp.engines() == expected.split(",")


def test_evaluate_runs_on_every_engine_of_the_build(grasps, egg):
    for engine in gagrasp.engines():
        report = gagrasp.evaluate(grasps[:4], egg, "isaac", steps=20, engine=engine)
        assert report["engine"] == engine and report["n"] == 4 and report["errors"] == 0
    default = gagrasp.evaluate(grasps[:4], egg, "isaac", steps=20)
    assert default == gagrasp.evaluate(grasps[:4], egg, "isaac", steps=20, engine="rapier")


def test_an_engine_not_in_the_build_or_unknown_is_refused(grasps, egg):
    with pytest.raises(ValueError, match="engine.*rapier, mujoco"):
        gagrasp.evaluate(grasps, egg, engine="physx")
    if "mujoco" not in gagrasp.engines():
        with pytest.raises(gagrasp.InvalidInputError, match="mujoco.*not in this build"):
            gagrasp.evaluate(grasps, egg, engine="mujoco")


def test_refine_moves_the_grasps_and_keeps_their_shape(grasps, egg):
    refined = gagrasp.refine(grasps, egg, iters=3, sdf_resolution=32)
    assert refined.shape == grasps.shape and refined.dtype == np.float64
    assert np.isfinite(refined).all() and not np.allclose(refined, grasps)
    # the root moves at most 2 mm a step
    assert np.abs(refined[:, :3] - grasps[:, :3]).max() <= 3 * 2e-3 + 1e-9
    assert np.array_equal(refined, gagrasp.refine(grasps, egg, 3, sdf_resolution=32))


def test_hand_points_follow_the_grasp(grasps):
    points = gagrasp.hand_points(grasps)
    n, p, three = points.shape
    assert (n, three) == (len(grasps), 3) and p > 100
    moved = grasps.copy()
    moved[:, :3] += [0.1, -0.2, 0.05]
    assert np.allclose(gagrasp.hand_points(moved), points + [0.1, -0.2, 0.05], atol=1e-12)
    # the points lie within the hand's reach of its root (the forearm base)
    extent = np.linalg.norm(points - grasps[:, None, :3], axis=2).max()
    assert 0.05 < extent < 0.6


@pytest.mark.parametrize("bad_protocol", ["issac", ""])
def test_an_unknown_protocol_names_the_known_ones(grasps, egg, bad_protocol):
    with pytest.raises(ValueError, match="protocol.*isaac, strict"):
        gagrasp.evaluate(grasps, egg, protocol=bad_protocol)
