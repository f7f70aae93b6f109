"""Messages and bags of imported streams: nominal start time, rounding, TransformStamped, JointState."""
import hashlib
from pathlib import Path

import numpy as np

from ...errors import require
from ...geometry.transforms import matrix_to_quaternion
from ..writer import BagWriter

NOMINAL_START_NS = 1_704_067_200 * 1_000_000_000
"""2024-01-01T00:00:00Z, as the shipped bags: the bag's t = 0 is the recording's first row."""
RESOLUTION = 1e-7
"""Recorded values (m, rad, N, N m) are rounded to this."""
QUATERNION_RESOLUTION = 1e-8
"""Quaternion components are rounded to this (an angle resolution of 2e-8 rad)."""


def rounded(values, resolution: float = RESOLUTION) -> np.ndarray:
    """Values on the resolution's grid; + 0.0 turns -0.0 into 0.0 so signs of zero never differ."""
    return np.round(np.asarray(values, float) / resolution) * resolution + 0.0


def stamps_ns(times_s: np.ndarray, start_ns: int = NOMINAL_START_NS) -> np.ndarray:
    """Integer ns stamps, the first row at start_ns."""
    return start_ns + np.round((times_s - times_s[0]) * 1e9).astype(np.int64)


def header(time_ns: int, frame_id: str = '') -> dict:
    return {'stamp': {'sec': int(time_ns // 1_000_000_000), 'nanosec': int(time_ns % 1_000_000_000)},
            'frame_id': frame_id}


def transform_message(time_ns: int, parent: str, child: str, pose_m: np.ndarray) -> dict:
    """TransformStamped of a 4x4 pose (metres), translation and quaternion rounded."""
    x, y, z, w = (float(v) for v in rounded(matrix_to_quaternion(pose_m[:3, :3]), QUATERNION_RESOLUTION))
    tx, ty, tz = (float(v) for v in rounded(pose_m[:3, 3]))
    return {'header': header(time_ns, parent), 'child_frame_id': child,
            'transform': {'translation': {'x': tx, 'y': ty, 'z': tz}, 'rotation': {'x': x, 'y': y, 'z': z, 'w': w}}}


def joint_state_message(time_ns: int, names, positions, efforts) -> dict:
    """One actuator sample; position/effort are empty when no channel uses them."""
    return {'header': header(time_ns), 'name': list(names), 'position': [float(v) for v in positions],
            'velocity': [], 'effort': [float(v) for v in efforts]}


def source_entry(path) -> str:
    """`name (sha256 ...)`: which file a bag came from, without this machine's path."""
    path = Path(path)
    return f'{path.name} (sha256 {hashlib.sha256(path.read_bytes()).hexdigest()})'


def sources(metadata: dict | None, *paths) -> list[str]:
    """The metadata's own `sources` (what the numbers are), then each input file by name and sha256."""
    return list((metadata or {}).get('sources', [])) + [source_entry(path) for path in paths]


def write_streams(path, metadata: dict, topics: dict[str, str], stream) -> Path:
    """Write (time_ns, topic, message) items sorted by time, then by topic order."""
    require(bool(stream), f'{path}: nothing to write')
    order = {topic: i for i, topic in enumerate(topics)}
    with BagWriter(path, metadata) as bag:
        for topic, type_name in topics.items():
            bag.add_channel(topic, type_name)
        for time_ns, topic, message in sorted(stream, key=lambda item: (item[0], order[item[1]])):
            bag.write(topic, time_ns, message)
    return Path(path)
