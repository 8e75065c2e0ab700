"""Type stubs of gagrasp's native module (re-exported by ``gagrasp``)."""

import os
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

PathLike = Union[str, "os.PathLike[str]"]
ArrayLike = npt.ArrayLike

__version__: str

class Model:
    """A trained GAGrasp network (the EMA weights of a checkpoint) for the built-in ShadowHand."""

    @staticmethod
    def load(path: Optional[PathLike] = None) -> "Model":
        """Loads a checkpoint directory or training output directory; the shipped model when
        ``path`` is None (found from any folder: the source tree's ``checkpoints/gagrasp``, else
        the copy built into the package, unpacked once into ``$GAGRASP_CACHE``,
        ``$XDG_CACHE_HOME/gagrasp`` or ``~/.cache/gagrasp``).

        Raises FileNotFoundError for a missing path, InvalidInputError for a corrupt checkpoint."""

    def sample(
        self,
        mesh: Union[PathLike, ArrayLike, None] = None,
        n: Optional[int] = None,
        seed: Optional[int] = None,
        *,
        cloud: Union[PathLike, ArrayLike, None] = None,
        scale: Optional[float] = None,
        guidance: Optional[float] = None,
        guidance_last: Optional[int] = None,
        guidance_clip: Optional[float] = None,
        guidance_penetration: Optional[float] = None,
        ddim: Optional[int] = None,
        eta: Optional[float] = None,
        guide_at: Optional[str] = None,
        batch: Optional[int] = None,
        polish_steps: Optional[int] = None,
        polish_oversample: Optional[int] = None,
    ) -> npt.NDArray[np.float64]:
        """Samples ``n`` grasps for an object: an ``(n, 33)`` float64 array in the object's frame.

        ``mesh`` is a mesh file (STL/OBJ/PLY, metres: the model sees 2048 samples of its surface
        and physics guidance uses it) or an ``(N, 3)`` point cloud; ``cloud`` (a file or an
        array) is shown to the model instead of the mesh's samples; ``scale`` multiplies the
        object's coordinates (0.001 for millimetres; default 1). Every other option is
        ``gagrasp sample``'s flag of the same name, with the same default (``sampler_defaults()``;
        None keeps it): ``n`` 64, ``seed`` 0, DDIM on ``ddim`` 4 steps with ``eta`` 1 (``ddim``
        0: the ancestral sampler on all 100 steps), ``guidance`` 0 (the physics guidance weight
        lambda) on the steps ``t < guidance_last`` (20), each step clipped to ``guidance_clip``
        (0.016), ``guidance_penetration`` 0, ``guide_at`` "mean" or "x0", ``batch`` 64,
        ``polish_steps`` 800 (the grasps then descend the synthesis energy on the mesh's surface
        for that many steps; 0: no polish; skipped, with a warning, for a point cloud alone),
        ``polish_oversample`` 2 (grasps drawn and polished per grasp returned, the lowest-energy
        ones returned; 1: all).
        The same seed gives the same grasps as ``gagrasp sample --seed``.

        Warns (UserWarning) when the object is outside the training objects' sizes."""

    @property
    def joint_names(self) -> List[str]:
        """The 24 joint names, in the order of a grasp's joint values."""

    @property
    def checkpoint(self) -> str:
        """The checkpoint directory."""

    @property
    def cloud_points(self) -> int:
        """Points of the object cloud the network sees."""

def sampler_defaults() -> Dict[str, Any]:
    """``Model.sample``'s options with their defaults (those of ``gagrasp sample``)."""

def engines() -> List[str]:
    """The physics engines ``evaluate`` can use in this build: "rapier", and "mujoco" when the
    module was built with the ``mujoco`` feature."""

def evaluate(
    grasps: Union[ArrayLike, PathLike],
    mesh: Optional[PathLike] = None,
    protocol: str = "strict",
    *,
    objects: Optional[PathLike] = None,
    steps: Optional[int] = None,
    max_penetration_mm: Optional[float] = None,
    hand: Optional[PathLike] = None,
    cache_dir: Optional[PathLike] = None,
    engine: Optional[str] = None,
) -> Dict[str, Any]:
    """Scores grasps (an ``(n, 33)`` array or a grasp file .json/.npz/.npy/.pt) on the object
    ``mesh`` under ``protocol`` ("isaac" or "strict"): six pushes each. Returns the report
    ``gagrasp eval --json`` writes, as a dict: ``success_rate``, ``clean_success_rate`` (success
    with the hand at most ``max_penetration_mm`` inside), ``diversity_rad``, ``penetration_mm``,
    ``contacts``, ``errors``, ``per_object`` and ``per_grasp``. ``objects`` is a MultiDex objects
    folder for files that name their objects; ``engine`` is "rapier" (the default) or "mujoco"
    (a module built with the ``mujoco`` feature; otherwise InvalidInputError); the other options
    are ``gagrasp eval``'s.

    Warns (UserWarning) when some grasps could not be evaluated."""

def refine(
    grasps: Union[ArrayLike, PathLike],
    mesh: PathLike,
    iters: Optional[int] = None,
    *,
    step: Optional[float] = None,
    sdf_resolution: Optional[int] = None,
    sdf_cache: Optional[PathLike] = None,
) -> npt.NDArray[np.float64]:
    """Refines grasps on ``mesh`` by ``iters`` (default 100) steps of gradient descent on L_phys
    plus a penetration penalty (``gagrasp refine``); returns the refined ``(n, 33)`` array."""

def hand_points(grasps: Union[ArrayLike, PathLike]) -> npt.NDArray[np.float64]:
    """The ShadowHand's surface points after forward kinematics for each grasp, in the object
    frame: an ``(n, P, 3)`` float64 array, for plotting."""

def load_grasps(path: PathLike) -> npt.NDArray[np.float64]:
    """Reads a grasp file (.json, .npz or MultiDex .pt) as an ``(n, 33)`` float64 array, joints
    in ``Model.joint_names`` order."""

def save_grasps(
    path: PathLike,
    grasps: ArrayLike,
    objects: Union[str, Sequence[str], None] = None,
) -> None:
    """Writes grasps to ``path`` by its extension (.json, .npz, or .pt, which stores float32),
    atomically; ``objects`` names each grasp's object (one name, ``n`` names, or None)."""
