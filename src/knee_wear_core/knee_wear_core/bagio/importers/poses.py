"""A CSV of 6-DOF poses (a fluoroscopy or motion-capture table) as a TransformStamped stream.

Columns, units and rotation order come from options (PoseColumns) or from the file itself: a
header `time [s], tx [mm], ty [mm], tz [mm], rx [deg], ry [deg], rz [deg]` (or `qx, qy, qz, qw`
for a quaternion) and a directive line `# rotation_order: xyz` before it. Rotation order names
the body-fixed (intrinsic) sequence: `xyz` is R = Rx(rx) Ry(ry) Rz(rz), the DM fluoroscopy
convention; `zxy` is R = Rz Rx Ry, and so on.
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import require
from ...geometry.transforms import quaternion_to_matrix
from ..contract import FLUOROSCOPY, FRAMES, TOPIC_TYPES, TRANSFORM_STAMPED
from ..schemas import full_type_name
from .streams import sources, stamps_ns, transform_message, write_streams
from .table import Table, read_table

ANGLES = ('rx', 'ry', 'rz')
QUATERNION = ('qx', 'qy', 'qz', 'qw')


@dataclass(frozen=True)
class PoseColumns:
    """Which columns hold what; None = from the header (units) or the directives (order, frames)."""
    time: str = 'time'
    translation: tuple[str, str, str] = ('tx', 'ty', 'tz')
    rotation: tuple[str, ...] | None = None  # 3 angle columns or 4 quaternion columns (x, y, z, w)
    time_unit: str | None = None
    translation_unit: str | None = None
    rotation_unit: str | None = None  # rad or deg; ignored for a quaternion
    rotation_order: str | None = None  # e.g. 'xyz' (intrinsic)
    topic: str = FLUOROSCOPY
    parent_frame: str | None = None
    child_frame: str | None = None


def axis_rotation(axis: str, angles: np.ndarray) -> np.ndarray:
    """(N, 3, 3) rotations about x, y or z."""
    c, s = np.cos(angles), np.sin(angles)
    i, j = {'x': (1, 2), 'y': (2, 0), 'z': (0, 1)}[axis]
    k = 3 - i - j
    matrices = np.zeros((len(angles), 3, 3))
    matrices[:, k, k] = 1.0
    matrices[:, i, i], matrices[:, i, j], matrices[:, j, i], matrices[:, j, j] = c, -s, s, c
    return matrices


def _rotations(table: Table, columns: PoseColumns) -> np.ndarray:
    names = columns.rotation or (QUATERNION if all(q in table.names for q in QUATERNION) else ANGLES)
    if len(names) == 4:
        q = np.stack([table.values(n) for n in names], axis=1)
        norms = np.linalg.norm(q, axis=1)
        bad = np.flatnonzero(np.abs(norms - 1.0) > 1e-3)
        require(bad.size == 0, f'{table.path}: row {int(table.line_numbers[bad[0]]) if bad.size else 0}, columns '
                f'{", ".join(names)}: quaternion norm {norms[bad[0]] if bad.size else 1:.4f}, not 1')
        return np.array([quaternion_to_matrix(*row / np.linalg.norm(row)) for row in q])
    require(len(names) == 3, f'{table.path}: rotation needs 3 angle columns or 4 quaternion columns')
    order = (columns.rotation_order or table.directives.get('rotation_order') or '').lower()
    require(len(order) == 3 and set(order) <= set('xyz') and len(set(order)) == 3,
            f'{table.path}: rotation order {order or "not given"}: give three distinct axes such as xyz '
            '(option, or a `# rotation_order: xyz` line before the header)')
    angles = {n: table.column(n, columns.rotation_unit, 'angle') for n in names}
    result = np.tile(np.eye(3), (len(table.rows), 1, 1))
    for axis in order:
        result = result @ axis_rotation(axis, angles[names['xyz'.index(axis)]])
    return result


def read_poses(path, columns: PoseColumns = PoseColumns()) -> tuple[np.ndarray, np.ndarray, Table]:
    """(times_s, poses (N, 4, 4) in m, table) of a pose CSV."""
    table = read_table(path)
    times = table.column(columns.time, columns.time_unit, 'time')
    table.increasing(times, columns.time)
    poses = np.tile(np.eye(4), (len(times), 1, 1))
    poses[:, :3, :3] = _rotations(table, columns)
    poses[:, :3, 3] = np.stack([table.column(n, columns.translation_unit, 'length') for n in columns.translation], 1)
    return times, poses, table


def import_pose_csv(path, out, columns: PoseColumns = PoseColumns(), metadata: dict | None = None) -> Path:
    """Write the poses of a CSV as one TransformStamped topic of a new bag at `out`."""
    times, poses, table = read_poses(path, columns)
    require(full_type_name(TOPIC_TYPES.get(columns.topic, TRANSFORM_STAMPED)) == full_type_name(TRANSFORM_STAMPED),
            f'{columns.topic}: not a pose topic')
    default_parent, default_child = FRAMES.get(columns.topic, ('', ''))
    parent = columns.parent_frame or table.directives.get('parent_frame') or default_parent
    child = columns.child_frame or table.directives.get('child_frame') or default_child
    require(bool(parent and child), f'{path}: topic {columns.topic}: give the parent and child frame ids')
    stamps = stamps_ns(times)
    stream = [(int(t), columns.topic, transform_message(int(t), parent, child, pose)) for t, pose in zip(stamps, poses)]
    info = {'units': {'translation': 'm', 'rotation': 'quaternion'}, 'time_offset_s': float(times[0]),
            **(metadata or {}), 'sources': sources(metadata, path)}
    return write_streams(out, info, {columns.topic: TRANSFORM_STAMPED}, stream)

