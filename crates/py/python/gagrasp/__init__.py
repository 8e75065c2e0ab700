"""GAGrasp: SE(3)-equivariant geometric-algebra diffusion for ShadowHand grasps.

Grasps are float64 arrays of shape (n, 33): ``[t (3), r6 (6: the first two columns of the root
rotation), q (24 joint angles)]`` in the object's frame, metres and radians, joints in
``Model.joint_names`` order (MultiDex's layout).

>>> import gagrasp
>>> model = gagrasp.Model.load()                  # the shipped model
>>> grasps = model.sample("apple.stl", n=16, seed=0)
>>> report = gagrasp.evaluate(grasps, "apple.stl", protocol="strict")
>>> report["clean_success_rate"], gagrasp.hand_points(grasps).shape
"""

from gagrasp._errors import GagraspError, InvalidInputError
from gagrasp._gagrasp import (
    Model,
    __version__,
    engines,
    evaluate,
    hand_points,
    load_grasps,
    refine,
    sampler_defaults,
    save_grasps,
)

__all__ = [
    "GagraspError",
    "InvalidInputError",
    "Model",
    "__version__",
    "engines",
    "evaluate",
    "hand_points",
    "load_grasps",
    "refine",
    "sampler_defaults",
    "save_grasps",
]
