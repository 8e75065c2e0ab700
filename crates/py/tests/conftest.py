"""Fixtures of the gagrasp tests: a generated egg-shaped mesh (no data files needed), the shipped
model, the `gagrasp` binary (``$GAGRASP_BIN``, set by .ci/run) and ``../shared/data``
(``$GAGRASP_SHARED/data``, else a ``shared/data`` beside this checkout or above it)."""

import os
import pathlib

import numpy as np
import pytest

import gagrasp

# semi-axes of the built-in demo object (metres): an egg about the size of MultiDex's apple
EGG_RADII = (0.035, 0.030, 0.045)


def icosphere(subdivisions):
    """A unit icosphere: vertices (V, 3) and triangles (F, 3)."""
    t = (1 + 5 ** 0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.asarray(v, float) / np.linalg.norm(v) for v in verts]
    for _ in range(subdivisions):
        midpoints = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in midpoints:
                p = verts[a] + verts[b]
                verts.append(p / np.linalg.norm(p))
                midpoints[key] = len(verts) - 1
            return midpoints[key]

        faces = [f for a, b, c in faces
                 for f in ((a, mid(a, b), mid(c, a)), (b, mid(b, c), mid(a, b)),
                           (c, mid(c, a), mid(b, c)), (mid(a, b), mid(b, c), mid(c, a)))]
    return np.array(verts), np.array(faces)


def write_obj(path, verts, faces):
    with open(path, "w") as f:
        f.writelines(f"v {x:.9f} {y:.9f} {z:.9f}\n" for x, y, z in verts)
        f.writelines(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces)


@pytest.fixture(scope="session")
def egg(tmp_path_factory):
    """The egg as an OBJ file (metres, centred on the origin)."""
    verts, faces = icosphere(3)
    path = tmp_path_factory.mktemp("objects") / "egg.obj"
    write_obj(path, verts * np.asarray(EGG_RADII), faces)
    return path


@pytest.fixture(scope="session")
def egg_cloud(egg):
    """3000 points on the egg's surface (a point cloud input)."""
    rng = np.random.default_rng(0)
    d = rng.normal(size=(3000, 3))
    return d / np.linalg.norm(d, axis=1, keepdims=True) * np.asarray(EGG_RADII)


@pytest.fixture(scope="session")
def model():
    return gagrasp.Model.load()


@pytest.fixture(scope="session")
def grasps(model, egg):
    """Six grasps sampled for the egg."""
    return model.sample(egg, n=6, seed=1)


@pytest.fixture(scope="session")
def binary():
    """The `gagrasp` binary of this build, or a skip that says how to give it."""
    path = os.environ.get("GAGRASP_BIN")
    if not path or not pathlib.Path(path).is_file():
        pytest.skip("skipped: set GAGRASP_BIN to the gagrasp binary (target/debug/gagrasp "
                    "after cargo test) to compare with it; .ci/run sets it")
    return path


@pytest.fixture(scope="session")
def shared_data():
    """``shared/data``, or a skip."""
    candidates = []
    if os.environ.get("GAGRASP_SHARED"):
        candidates.append(pathlib.Path(os.environ["GAGRASP_SHARED"]) / "data")
    here = pathlib.Path(__file__).resolve()
    candidates += [a / "shared" / "data" for a in [pathlib.Path.cwd(), *pathlib.Path.cwd().parents]]
    candidates += [a / "shared" / "data" for a in here.parents]
    for c in candidates:
        if c.is_dir():
            return c
    pytest.skip("skipped: no shared/data (set GAGRASP_SHARED)")
