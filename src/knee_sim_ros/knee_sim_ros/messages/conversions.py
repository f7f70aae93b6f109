"""Messages to arrays and back. SI on the wire (m, Pa, m/s, m^2); the core works in mm and MPa."""
import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TransformStamped
from sensor_msgs.msg import PointCloud2, PointField
from std_msgs.msg import Header

from knee_wear_core.errors import InputError
from knee_wear_core.bagio import clouds, samples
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


def cloud(frame_id: str, t_ns: int, fields: dict[str, np.ndarray], point: np.dtype | None = None) -> PointCloud2:
    """A PointCloud2 of the fields laid out as `point` (clouds.packed; default every field float64)."""
    point = point if point is not None else clouds.packed([(n, clouds.FLOAT64) for n in fields])
    data = clouds.records(fields, point)
    return PointCloud2(
        header=header(frame_id, t_ns), height=1, width=len(data), is_bigendian=False, is_dense=True,
        point_step=point.itemsize, row_step=point.itemsize * len(data),
        fields=[PointField(name=n, offset=offset, datatype=datatype, count=1)
                for n, offset, datatype in clouds.point_fields(point)],
        data=data.tobytes())


def cloud_fields(msg: PointCloud2, where: str = 'cloud') -> dict[str, np.ndarray]:
    """Inverse of cloud(): each field a column of its own datatype (clouds.cloud_columns)."""
    return clouds.cloud_columns(msg, where)


def checked_fields(msg: PointCloud2, required, count: int, indexed: bool = False,
                   where: str = 'cloud') -> dict[str, np.ndarray]:
    """cloud_fields() of a cloud that must hold `required` for `count` elements, else InputError why
    not (naming `where`, e.g. the topic, and the field).

    indexed: the cloud holds some of the elements, named by an `index` field (e.g. those in contact).
    """
    n = msg.width * msg.height
    fields = cloud_fields(msg, where)
    missing = sorted(set(required) - set(fields) - ({'index'} if not indexed else set()))
    if indexed and 'index' not in fields:
        missing.append('index')
    if missing:
        raise InputError(f'{where}: fields {missing} missing')
    if indexed:
        index = fields['index']
        ascending = len(index) < 2 or bool(np.all(index[1:] > index[:-1]))  # as contact_node sends them
        if len(index) and (index.min() < 0 or index.max() >= count or
                           (not ascending and len(np.unique(index)) != len(index))):
            raise InputError(f'{where}: element indices outside 0..{count - 1} or repeated: geometry and '
                             'grid_per_compartment must be the same for contact_node and wear_node')
        if index.dtype.kind == 'f' and not np.array_equal(index, np.round(index)):
            raise InputError(f'{where}: field \'index\' holds values that are not whole numbers')
    elif n != count:
        raise InputError(f'{where}: {n} elements where the geometry has {count}: geometry and '
                         'grid_per_compartment must be the same for contact_node and wear_node')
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
