"""sensor_msgs/PointCloud2 point layouts as numpy structured dtypes, both ways, without ROS.

A cloud's fields each have their own PointField datatype and offset, so a reader must go by
name, offset, datatype and the cloud's is_bigendian, not assume one type for all: the element
clouds carry what wear computes from as float64, indices as uint32 and what only a viewer draws
as float32, and a lab's own pressure maps may be float32 throughout. Works on rclpy messages,
on this package's decoded bag messages and on anything with the same attributes.
"""
from functools import lru_cache

import numpy as np

from ..errors import InputError

INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64 = range(1, 9)   # sensor_msgs/PointField
_CODES = {INT8: 'i1', UINT8: 'u1', INT16: 'i2', UINT16: 'u2', INT32: 'i4', UINT32: 'u4', FLOAT32: 'f4',
          FLOAT64: 'f8'}
_DATATYPES = {code: datatype for datatype, code in _CODES.items()}


def packed(layout) -> np.dtype:
    """The little-endian point of [(name, datatype)], each field right after the one before (no
    padding: order the 8-byte fields first, or after an even number of 4-byte ones, to keep
    them aligned within the point)."""
    names = [name for name, _ in layout]
    formats = ['<' + _CODES[datatype] for _, datatype in layout]
    return np.dtype({'names': names, 'formats': formats})


def point_fields(point: np.dtype) -> list[tuple[str, int, int]]:
    """(name, offset, PointField datatype) of each field of a point dtype, for a cloud's field list."""
    out = []
    for name in point.names:
        dtype, offset = point.fields[name][:2]
        out.append((name, int(offset), _DATATYPES[dtype.kind + str(dtype.itemsize)]))
    return out


def records(columns: dict, point: np.dtype) -> np.ndarray:
    """The points of `point` with each field from columns (cast to the field's type)."""
    count = len(next(iter(columns.values()))) if columns else 0
    out = np.empty(count, point)
    for name in point.names:
        out[name] = columns[name]
    return out


def point_dtype(msg, where: str = 'cloud') -> np.dtype:
    """The numpy dtype of one point of a PointCloud2, from its fields and is_bigendian; InputError
    naming `where` and the field for a datatype PointField does not define, a count other than 1,
    a name given twice or a field that ends past point_step."""
    fields = tuple((f.name, int(f.offset), int(f.datatype), int(f.count)) for f in msg.fields)
    return _point_dtype(fields, int(msg.point_step), bool(msg.is_bigendian), where)


@lru_cache(maxsize=64)
def _point_dtype(fields: tuple, point_step: int, big_endian: bool, where: str) -> np.dtype:
    order = '>' if big_endian else '<'
    names, formats, offsets = [], [], []
    for name, offset, datatype, count in fields:
        if datatype not in _CODES:
            raise InputError(f'{where}: field {name!r} has datatype {datatype}, not a PointField datatype (1..8)')
        if count != 1:
            raise InputError(f'{where}: field {name!r} has count {count}; only count 1 is read')
        if name in names:
            raise InputError(f'{where}: field {name!r} is given twice')
        size = int(_CODES[datatype][1])
        if offset + size > point_step:
            raise InputError(f'{where}: field {name!r} ({size} bytes at offset {offset}) overruns the '
                             f'point_step of {point_step} bytes')
        names.append(name)
        formats.append(order + _CODES[datatype])
        offsets.append(offset)
    return np.dtype({'names': names, 'formats': formats, 'offsets': offsets, 'itemsize': point_step})


def cloud_columns(msg, where: str = 'cloud') -> dict[str, np.ndarray]:
    """Every field of a PointCloud2 as a column of its own datatype (native byte order), one row
    per point; InputError naming `where` if the data is not width x height points."""
    point = point_dtype(msg, where)
    count = int(msg.width) * int(msg.height)
    data = msg.data
    try:
        buffer = memoryview(data)
    except TypeError:
        buffer = memoryview(np.asarray(data, np.uint8))
    if buffer.nbytes != count * point.itemsize:
        raise InputError(f'{where}: {buffer.nbytes} bytes of data for {count} points of {point.itemsize} bytes')
    points = np.frombuffer(buffer, point, count) if count else np.empty(0, point)
    if msg.is_bigendian:
        return {name: points[name].astype(points[name].dtype.newbyteorder('=')) for name in point.names}
    return {name: points[name] for name in point.names}
