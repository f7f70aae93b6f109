"""Stream samples from decoded messages, one definition for the ROS nodes and `knee-sim simulate`.

Both paths turn a TransformStamped or a JointState into the framer's inputs with these
functions, so the numbers the engines see are bit-identical whichever path delivered them.
"""
import numpy as np

from .transforms import quaternion_to_matrix


def stamp_ns(sec: int, nanosec: int) -> int:
    return int(sec) * 1_000_000_000 + int(nanosec)


def pose_mm(translation_m, quaternion_xyzw) -> np.ndarray:
    """TransformStamped (m, unit quaternion) to a 4x4 pose in mm."""
    pose = np.eye(4)
    pose[:3, :3] = quaternion_to_matrix(*quaternion_xyzw)
    pose[:3, 3] = np.asarray(translation_m, float) * 1000.0
    return pose


def actuator_channels(names, positions, efforts) -> dict[str, float]:
    """One value per channel: `position` for displacements, else `effort` (docs/streams.md)."""
    count = len(names)
    position, effort = np.full(count, np.nan), np.full(count, np.nan)
    given_p, given_e = min(len(positions), count), min(len(efforts), count)
    position[:given_p], effort[:given_e] = np.asarray(positions, float)[:given_p], np.asarray(efforts, float)[:given_e]
    return dict(zip(map(str, names), np.where(np.isfinite(position), position, effort).tolist()))
