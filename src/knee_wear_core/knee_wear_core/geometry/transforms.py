"""Rigid transforms as 4x4 matrices; rotation order is intrinsic x-y-z (R = Rx @ Ry @ Rz).

The DM fluoroscopy convention (NOTICE of data/dm_tka) is intrinsic x-y-z, so it is the default
everywhere a pose is given as three angles.
"""
import math
from functools import lru_cache

import numpy as np

from ..errors import InputError, require


def rotation_x(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rotation_z(angle_rad: float) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_xyz_matrix(rx_rad: float, ry_rad: float, rz_rad: float) -> np.ndarray:
    """Intrinsic x-y-z rotation."""
    return rotation_x(rx_rad) @ rotation_y(ry_rad) @ rotation_z(rz_rad)


def matrix_to_euler_xyz(rotation: np.ndarray) -> np.ndarray:
    """Inverse of euler_xyz_matrix (away from ry = +-90 deg)."""
    ry = np.arcsin(np.clip(rotation[0, 2], -1.0, 1.0))
    rx = np.arctan2(-rotation[1, 2], rotation[2, 2])
    rz = np.arctan2(-rotation[0, 1], rotation[0, 0])
    return np.array([rx, ry, rz])


def pose_matrix(translation_mm, rotation_xyz_rad) -> np.ndarray:
    """4x4 pose from a translation (mm) and intrinsic x-y-z angles (rad)."""
    values = np.concatenate([np.asarray(translation_mm, float), np.asarray(rotation_xyz_rad, float)])
    require(values.shape == (6,), f'pose needs 3 translations and 3 rotations, got {values.size} values')
    require(bool(np.all(np.isfinite(values))), f'pose is not finite: {values.tolist()}')
    pose = np.eye(4)
    pose[:3, :3] = euler_xyz_matrix(*values[3:])
    pose[:3, 3] = values[:3]
    return pose


def invert(pose: np.ndarray) -> np.ndarray:
    inverse = np.eye(4)
    inverse[:3, :3] = pose[:3, :3].T
    inverse[:3, 3] = -pose[:3, :3].T @ pose[:3, 3]
    return inverse


def axis_angle_matrix(axis, angle_rad: float) -> np.ndarray:
    """Rodrigues rotation about a unit axis."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1 - np.cos(angle_rad)) * (k @ k)


def quaternion_to_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """Unit quaternion (ROS order x, y, z, w) to a rotation matrix.

    The entries are worked in Python floats, not numpy scalars: the same IEEE operations in the
    same order, so the same bits, at 22 us a call against 37 (knee-sim run converts every pose
    sample of its streams). The norm stays numpy's, whose summation order Python's would not keep."""
    norm = float(np.linalg.norm(np.array([x, y, z, w], float)))
    if not (norm > 0 and math.isfinite(norm)):   # the message only when refused
        raise InputError(f'quaternion {[float(x), float(y), float(z), float(w)]} is not a rotation')
    x, y, z, w = float(x) / norm, float(y) / norm, float(z) / norm, float(w) / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quaternion(rotation: np.ndarray) -> np.ndarray:
    """Rotation matrix to a unit quaternion (x, y, z, w) with w >= 0."""
    m = rotation
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * np.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    return q if q[3] >= 0 else -q


# Row-wise helpers for (n, 3) arrays in the contact hot path. Broadcasting a 3-vector over
# (n, 3), or einsum over rows, runs numpy's inner loop three elements at a time; these keep it
# over n, which is two to four times faster for a few thousand elements.

def homogeneous(points: np.ndarray) -> np.ndarray:
    """(n, 4): the points with a column of ones, for into_frame_matrix."""
    return np.hstack([points, np.ones((len(points), 1))])


def into_frame_matrix(pose: np.ndarray) -> np.ndarray:
    """(4, 3) M such that homogeneous(p) @ M = (p - t) @ R: points given where `pose` (R, t)
    places a frame, expressed in that frame."""
    rotation, translation = pose[:3, :3], pose[:3, 3]
    return np.vstack([rotation, -translation @ rotation])


def dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,): the dot product of each row of two (n, 3) arrays."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def put_rows(out: np.ndarray, rows: np.ndarray, values: np.ndarray) -> None:
    """out[rows] = values for a C-contiguous (n, k) out, each row written as one opaque item of
    its k values: numpy's fancy assignment of rows goes value by value, 2.2 times as long for
    5,000 rows of a (30,000, 3) array, a natural femur's size (one-off timeit). Rows are read
    back by np.take(out, rows, axis=0), 3-6.5 times faster than out[rows] there, and by
    np.compress(mask, out, axis=0), 2.5-4.3 times faster than out[mask] (5,000 rows of (30,000, 3),
    (30,000, 10) and (90,000, 3) arrays)."""
    item = _row_item(out.shape[1] * out.itemsize)
    out.view(item).reshape(-1)[rows] = np.ascontiguousarray(values, out.dtype).view(item).reshape(-1)


@lru_cache(maxsize=16)
def _row_item(size: int) -> np.dtype:
    return np.dtype((np.void, size))   # made once: a new dtype a call was a fifth of put_rows' samples


def dot_columns(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n,): the dot product of each column of two (3, n) arrays (each row contiguous: fast)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
