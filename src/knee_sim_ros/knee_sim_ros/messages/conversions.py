"""Messages to arrays and back. SI on the wire (m, Pa, m/s, m^2); the core works in mm and MPa."""
import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from knee_wear_core.errors import InputError
from knee_wear_core.bagio import samples
from knee_wear_core.bagio.samples import pose_mm
from knee_wear_core.geometry.transforms import matrix_to_quaternion

MM = 1e-3
MPA = 1e6


def stamp(t_ns: int) -> Time:
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nsec)


def stamp_ns(time: Time) -> int:
    return samples.stamp_ns(time.sec, time.nanosec)


def header(frame_id: str, t_ns: int) -> Header:
    return Header(frame_id=frame_id, stamp=stamp(t_ns))


def transform_to_pose_mm(msg: TransformStamped) -> np.ndarray:
    t, q = msg.transform.translation, msg.transform.rotation
    return pose_mm((t.x, t.y, t.z), (q.x, q.y, q.z, q.w))


def pose_mm_to_transform(pose: np.ndarray, parent: str, child: str, t_ns: int) -> TransformStamped:
    msg = TransformStamped(header=header(parent, t_ns), child_frame_id=child)
    msg.transform.translation.x, msg.transform.translation.y, msg.transform.translation.z = \
        (float(v) * MM for v in pose[:3, 3])
    q = matrix_to_quaternion(pose[:3, :3])
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = (float(v) for v in q)
    return msg


def pose_mm_to_transform_cdr(pose: np.ndarray, parent: str, child: str, t_ns: int) -> bytes:
    """pose_mm_to_transform's message as CDR bytes (fast_cdr), for poses published every frame."""
    from .fast_cdr import transform_cdr
    return transform_cdr(parent, t_ns, child, [float(v) * MM for v in pose[:3, 3]],
                         [float(v) for v in matrix_to_quaternion(pose[:3, :3])])


def cloud(frame_id: str, t_ns: int, fields: dict[str, np.ndarray]) -> PointCloud2:
    """A PointCloud2 of float64 fields (full precision, so the wear node sees what contact computed)."""
    names = list(fields)
    data = np.stack([np.asarray(fields[n], np.float64) for n in names], axis=1)
    count = len(data)
    return PointCloud2(
        header=header(frame_id, t_ns), height=1, width=count, is_bigendian=False, is_dense=True,
        point_step=8 * len(names), row_step=8 * len(names) * count,
        fields=[PointField(name=n, offset=8 * i, datatype=PointField.FLOAT64, count=1) for i, n in enumerate(names)],
        data=data.tobytes())


def cloud_fields(msg: PointCloud2) -> dict[str, np.ndarray]:
    """Inverse of cloud() for float64 fields."""
    width = len(msg.fields)
    array = np.frombuffer(bytes(msg.data), np.float64).reshape(msg.width * msg.height, width)
    return {f.name: array[:, f.offset // 8] for f in msg.fields}


def checked_fields(msg: PointCloud2, required, count: int, indexed: bool = False) -> dict[str, np.ndarray]:
    """cloud_fields() of a cloud that must hold `required` for `count` elements, else InputError why not.

    indexed: the cloud holds some of the elements, named by an `index` field (e.g. those in contact).
    """
    n = msg.width * msg.height
    if any(f.datatype != PointField.FLOAT64 or f.count != 1 for f in msg.fields) or \
            msg.point_step != 8 * len(msg.fields) or len(msg.data) != n * msg.point_step:
        raise InputError('not a cloud of float64 fields')
    fields = cloud_fields(msg)
    missing = sorted(set(required) - set(fields) - ({'index'} if not indexed else set()))
    if indexed and 'index' not in fields:
        missing.append('index')
    if missing:
        raise InputError(f'fields {missing} missing')
    if indexed:
        index = fields['index']
        ascending = len(index) < 2 or bool(np.all(index[1:] > index[:-1]))  # as contact_node sends them
        if len(index) and (index.min() < 0 or index.max() >= count or
                           (not ascending and len(np.unique(index)) != len(index))):
            raise InputError(f'element indices outside 0..{count - 1} or repeated: geometry and '
                             'grid_per_compartment must be the same for contact_node and wear_node')
    elif n != count:
        raise InputError(f'{n} elements where the geometry has {count}: geometry and grid_per_compartment '
                         'must be the same for contact_node and wear_node')
    return fields


def scatter(fields: dict[str, np.ndarray], name: str, count: int) -> np.ndarray:
    """The full per-element array of an indexed cloud's field, zero for the elements not in it."""
    out = np.zeros(count)
    out[fields['index'].astype(np.int64)] = fields[name]
    return out


def colour_ramp(values: np.ndarray, top: float | None = None) -> np.ndarray:
    """(n, 4) float32 RGBA, blue (none) to red (top): a ramp people read as a damage or pressure map."""
    values = np.asarray(values, float)
    top = float(values.max(initial=0.0)) if top is None else top
    s = np.clip(values / top, 0, 1) if top > 0 else np.zeros_like(values)
    rgba = np.stack([1.5 - np.abs(4 * s - 3), 1.5 - np.abs(4 * s - 2), 1.5 - np.abs(4 * s - 1), np.ones_like(s)], 1)
    return np.clip(rgba, 0, 1).astype(np.float32)
