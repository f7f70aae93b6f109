"""Stream samples from decoded messages, one definition for the ROS nodes and `knee-sim simulate`.

Both paths turn a TransformStamped or a JointState into the framer's inputs with these
functions, so the numbers the engines see are bit-identical whichever path delivered them.
"""
import numpy as np

from ..geometry.transforms import quaternion_to_matrix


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
    out = {}
    for i, name in enumerate(names):
        position = positions[i] if i < len(positions) else np.nan
        effort = efforts[i] if i < len(efforts) else np.nan
        out[str(name)] = float(position) if np.isfinite(position) else float(effort)
    return out


def actuator_values(count: int, positions: np.ndarray, efforts: np.ndarray) -> np.ndarray:
    """actuator_channels' rule for k samples of `count` channels at once, (k, count): from
    positions (k, p) and efforts (k, e), either of which may be shorter than the names. (One
    sample at a time, the loop above is twice as fast as this; tests hold the two equal.)"""
    k = len(positions)
    position, effort = np.full((k, count), np.nan), np.full((k, count), np.nan)
    given_p, given_e = min(positions.shape[1], count), min(efforts.shape[1], count)
    position[:, :given_p], effort[:, :given_e] = positions[:, :given_p], efforts[:, :given_e]
    return np.where(np.isfinite(position), position, effort)
