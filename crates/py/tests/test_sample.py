"""Model.sample: shapes, determinism, options, and the same grasps as the `gagrasp` binary."""

import json
import re
import subprocess
import threading
import time

import numpy as np

import gagrasp


def run_binary(binary, *args):
    done = subprocess.run([binary, *map(str, args)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done


def test_the_shipped_model_loads_with_the_hands_joints(model):
    assert len(model.joint_names) == 24
    assert len(set(model.joint_names)) == 24 and "WRJ2" in model.joint_names
    assert model.cloud_points == 2048
    assert (gagrasp.Model.load(model.checkpoint).joint_names) == model.joint_names


def test_sampling_gives_n_finite_float64_grasps(model, egg):
    g = model.sample(egg, n=5, seed=2)
    assert g.shape == (5, 33) and g.dtype == np.float64
    assert np.isfinite(g).all()
    # the hand's root (its wrist base) sits within half a metre of the egg, and each rotation's
    # 6D columns are unit vectors
    assert (np.linalg.norm(g[:, :3], axis=1) < 0.5).all()
    assert np.allclose(np.linalg.norm(g[:, 3:6], axis=1), 1.0, atol=0.05)


def test_the_same_seed_gives_the_same_grasps_and_another_seed_others(model, egg):
    a = model.sample(egg, n=4, seed=11)
    assert np.array_equal(a, model.sample(egg, 4, 11))
    assert not np.allclose(a, model.sample(egg, n=4, seed=12))


def test_a_point_cloud_file_and_the_same_array_give_the_same_grasps(model, egg_cloud, tmp_path):
    np.save(tmp_path / "cloud.npy", egg_cloud)
    from_array = model.sample(egg_cloud, n=3, seed=5)
    assert from_array.shape == (3, 33)
    assert np.array_equal(from_array, model.sample(cloud=tmp_path / "cloud.npy", n=3, seed=5))
    # a cloud in millimetres, scaled back, is the same object
    assert np.allclose(from_array, model.sample(egg_cloud * 1000, n=3, seed=5, scale=0.001))


def test_each_default_passed_explicitly_changes_nothing(model, egg):
    defaults = gagrasp.sampler_defaults()
    assert defaults["n"] == 64 and defaults["seed"] == 0
    explicit = {k: v for k, v in defaults.items() if k not in ("n", "seed")}
    assert np.array_equal(
        model.sample(egg, n=3, seed=4), model.sample(egg, n=3, seed=4, **explicit)
    )


def test_options_change_the_samples(model, egg):
    base = model.sample(egg, n=3, seed=4)
    assert not np.allclose(base, model.sample(egg, n=3, seed=4, eta=0.0))
    guided = model.sample(egg, n=3, seed=4, guidance=1.0)
    assert guided.shape == (3, 33) and not np.allclose(base, guided)


def test_python_and_the_binary_sample_the_same_grasps(model, egg, egg_cloud, binary, tmp_path):
    run_binary(binary, "sample", "--object", egg, "--n", 6, "--seed", 7, "--eta", 0.5,
               "--batch", 4, "--out", tmp_path / "mesh")
    written = json.loads((tmp_path / "mesh" / "grasps.json").read_text())
    assert written["joint_names"] == model.joint_names
    from_python = model.sample(egg, n=6, seed=7, eta=0.5, batch=4)
    assert np.array_equal(np.asarray(written["grasps"]), from_python)
    # a point cloud, as a file for the binary and as an array here
    np.save(tmp_path / "cloud.npy", egg_cloud)
    run_binary(binary, "sample", "--cloud", tmp_path / "cloud.npy", "--n", 4, "--seed", 3,
               "--out", tmp_path / "cloud")
    written = gagrasp.load_grasps(tmp_path / "cloud" / "grasps.json")
    assert np.array_equal(written, model.sample(egg_cloud, n=4, seed=3))


def test_the_defaults_are_those_of_gagrasp_sample(binary):
    help_text = run_binary(binary, "sample", "--help").stdout
    for name, value in gagrasp.sampler_defaults().items():
        flag = "--" + name.replace("_", "-")
        shown = re.search(r"^\s+" + re.escape(flag) + r" <.*?\[default: ([^\]]+)\]", help_text,
                          re.S | re.M)
        assert shown, flag
        text = shown.group(1)
        assert (text == value) if isinstance(value, str) else (float(text) == value), (flag, text)


def test_sampling_releases_the_gil(model, egg):
    counts, stop = [0], threading.Event()

    def count():
        while not stop.is_set():
            counts[0] += 1

    thread = threading.Thread(target=count)
    thread.start()
    try:
        start = counts[0]
        time.sleep(0.2)
        per_second = (counts[0] - start) / 0.2
        before = counts[0]
        model.sample(egg, n=8, seed=0)
        during = counts[0] - before
    finally:
        stop.set()
        thread.join()
    # holding the GIL, the call would let the counter run only at its ends (a switch interval,
    # 5 ms, each); released, the counter runs through the whole sampling (over a second)
    assert during > 0.1 * per_second, (during, per_second)
