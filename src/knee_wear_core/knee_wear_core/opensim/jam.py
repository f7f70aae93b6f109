"""OpenSim-JAM's posed meshes: its .vtp output (a cartilage mesh posed in ground) back in the body's frame.

JAM's JointMechanicsTool writes each contact mesh, per frame, with vertices in ground. Through
the model's joints at that frame's coordinates, they map back into the frame of the body the
mesh is fixed to: the mesh JAM actually used, triangle for triangle, so results compare per
triangle.
"""
import numpy as np

from ..errors import require
from ..geometry.transforms import homogeneous
from .kinematics import coordinate_values, relative_pose
from .model import GROUND, Model
from .storage import Motion


def ground_poses(model: Model, motion: Motion, body: str, times_s) -> np.ndarray:
    """(K, 4, 4) poses of a body in ground at the motion rows of the given times (to 1 ms)."""
    rows = [int(np.argmin(np.abs(motion.times_s - t))) for t in np.atleast_1d(times_s)]
    off = [abs(motion.times_s[r] - t) for r, t in zip(rows, np.atleast_1d(times_s))]
    require(max(off) < 1e-3, f'{motion.path}: no row within 1 ms of {np.atleast_1d(times_s)[int(np.argmax(off))]} s')
    values = coordinate_values(model, motion, GROUND, body)
    return relative_pose(model, GROUND, body, values, len(motion.times_s))[rows]


def into_body(points_ground: np.ndarray, body_in_ground: np.ndarray) -> np.ndarray:
    """Ground points in the body's frame."""
    return (homogeneous(points_ground) @ np.linalg.inv(body_in_ground).T)[:, :3]


def onto_ground(points_body: np.ndarray, body_in_ground: np.ndarray) -> np.ndarray:
    return (homogeneous(points_body) @ body_in_ground.T)[:, :3]
