"""CDR bytes of the big per-step messages (worn Mesh, damage Marker) straight from numpy arrays.

rclpy wants one Python object per vertex, which costs a quarter of a second per step for the DM
insert; these write the same bytes (tests compare them with rclpy's serialize_message) and are
published raw. Little-endian plain CDR: a 4-byte encapsulation header, then each primitive
aligned to its size relative to the end of the header.
"""
import functools
import struct

import numpy as np
from rclpy.serialization import serialize_message
from visualization_msgs.msg import Marker

from knee_wear_core.bagio.clouds import point_fields

HEADER = b'\x00\x01\x00\x00'
_U32 = struct.Struct('<I').pack
_TO_4 = (b'', b'\x00\x00\x00', b'\x00\x00', b'\x00')   # padding to 4 after length % 4


def _pad(length: int, alignment: int) -> bytes:
    return b'\x00' * (-length % alignment)


def mesh_cdr(vertices_m: np.ndarray, faces: np.ndarray) -> bytes:
    """shape_msgs/Mesh: MeshTriangle[] triangles (uint32[3] each), geometry_msgs/Point[] vertices."""
    body = bytearray(np.uint32(len(faces)).tobytes())
    body += np.ascontiguousarray(faces, '<u4').tobytes()
    body += np.uint32(len(vertices_m)).tobytes()
    body += _pad(len(body), 8)
    body += np.ascontiguousarray(vertices_m, '<f8').tobytes()
    return HEADER + bytes(body)


def marker_cdr(marker: Marker, points_m: np.ndarray, colours_rgba: np.ndarray) -> bytes:
    """visualization_msgs/Marker with points and colors from arrays; every other field from `marker`.

    The message is serialised by rclpy without points and colours, and the two sequences are
    written in between. What follows them holds nothing wider than 4 bytes and the inserted
    bytes are a multiple of 4 long, so the rest of the message stays valid where it lands.
    """
    marker.points, marker.colors = [], []
    empty = serialize_message(marker)
    start = _sequences_offset(marker)
    body_start = start - len(HEADER)
    points = bytearray(np.uint32(len(points_m)).tobytes())
    points += _pad(body_start + len(points), 8) if len(points_m) else b''
    points += np.ascontiguousarray(points_m, '<f8').tobytes()
    colours = np.uint32(len(colours_rgba)).tobytes() + np.ascontiguousarray(colours_rgba, '<f4').tobytes()
    return empty[:start] + bytes(points) + colours + empty[start + 8:]


def _sequences_offset(marker: Marker) -> int:
    """Byte offset (from the start, header included) of the points sequence length of a Marker.

    Walks the fields before `points` with CDR alignment: header (stamp, frame_id), ns, id, type,
    action, pose (7 float64), scale (3 float64), color (4 float32), lifetime, frame_locked.
    """
    offset = 0

    def take(size: int, count: int = 1) -> None:
        nonlocal offset
        for _ in range(count):
            offset += -offset % size + size

    def string(text: str) -> None:
        nonlocal offset
        take(4)
        offset += len(text.encode()) + 1

    take(4, 2)
    string(marker.header.frame_id)
    string(marker.ns)
    take(4, 3)
    take(8, 7 + 3)
    take(4, 4 + 2)
    offset += 1
    offset += -offset % 4
    return offset + len(HEADER)


class _Writer:
    """Little-endian CDR body: each primitive aligned to its size from the start of the body."""

    def __init__(self):
        self.body = bytearray()

    def align(self, size: int) -> None:
        self.body += _pad(len(self.body), size)

    def u32(self, value: int) -> None:
        body = self.body
        body += _TO_4[len(body) & 3]
        body += _U32(value)

    def u8(self, value: int) -> None:
        self.body.append(int(value))

    def string(self, text: str) -> None:
        """A summary is some fifty strings a frame at 100 frames a cycle: kept to few steps."""
        data, body = text.encode(), self.body
        body += _TO_4[len(body) & 3]
        body += _U32(len(data) + 1)
        body += data
        body.append(0)

    def known(self, text: str) -> None:
        """string() of a text that recurs (a summary's names and keys): encoded once, _encoded."""
        body = self.body
        body += _TO_4[len(body) & 3]
        body += _encoded(text)

    def header(self, frame_id: str, t_ns: int) -> None:
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        self.body += int(sec).to_bytes(4, 'little', signed=True) + int(nanosec).to_bytes(4, 'little')
        self.string(frame_id)

    def bytes(self) -> bytes:
        return HEADER + self.body   # bytes: one copy of the body


def cloud_cdr(frame_id: str, t_ns: int, points: np.ndarray) -> bytes:
    """sensor_msgs/PointCloud2 of a structured array, one record a point, its dtype the layout
    (knee_wear_core.bagio.clouds.packed): the bytes rclpy makes of conversions.cloud(), without
    a Python object per field."""
    points = np.ascontiguousarray(points)
    count, step = len(points), points.dtype.itemsize
    out = _Writer()
    out.header(frame_id, t_ns)
    out.u32(1)
    out.u32(count)
    out.body += _cloud_fields(len(out.body), points.dtype)
    out.u32(step)
    out.u32(step * count)
    out.u32(step * count)     # data: uint8[]
    out.body += memoryview(points.view(np.uint8))   # no copy of its own first
    out.u8(1)                 # is_dense
    return out.bytes()


_FIELDS = {}   # (offset, point dtype) -> the bytes of the fields and is_bigendian


def _cloud_fields(offset: int, point: np.dtype) -> bytes:
    """A cloud's field list, from offset in the body: the same bytes for every cloud of a topic,
    so written once (alignment makes them depend on where they start)."""
    key = (offset, point)
    if key not in _FIELDS:
        out = _Writer()
        out.body += bytes(offset)
        fields = point_fields(point)
        out.u32(len(fields))
        for name, field_offset, datatype in fields:
            out.string(name)
            out.u32(field_offset)
            out.u8(datatype)
            out.u32(1)
        out.u8(0)                 # is_bigendian
        _FIELDS[key] = bytes(out.body[offset:])
    return _FIELDS[key]


def diagnostic_array_cdr(frame_id: str, t_ns: int, statuses) -> bytes:
    """diagnostic_msgs/DiagnosticArray from (level, name, message, hardware_id, [(key, value)]).
    The names, messages and keys recur in every summary, so each is encoded once (_Writer.known)."""
    out = _Writer()
    out.header(frame_id, t_ns)
    out.u32(len(statuses))
    for level, name, message, hardware_id, values in statuses:
        out.u8(level)
        out.known(name)
        out.known(message)
        out.known(hardware_id)
        out.u32(len(values))
        for key, value in values:
            out.known(key)
            out.string(value)
    return out.bytes()


@functools.lru_cache(maxsize=1024)
def _encoded(text: str) -> bytes:
    """A CDR string after its alignment: length (with the NUL), UTF-8 bytes, NUL."""
    data = text.encode()
    return _U32(len(data) + 1) + data + b'\x00'


def wrench_cdr(frame_id: str, t_ns: int, force, torque) -> bytes:
    """geometry_msgs/WrenchStamped: the bytes rclpy makes, without its message objects."""
    out = _Writer()
    out.header(frame_id, t_ns)
    out.align(8)
    out.body += np.array([*force, *torque], '<f8').tobytes()
    return out.bytes()


def transform_cdr(frame_id: str, t_ns: int, child_frame_id: str, translation, rotation_xyzw) -> bytes:
    """geometry_msgs/TransformStamped: the bytes rclpy makes, without its message objects."""
    out = _Writer()
    out.header(frame_id, t_ns)
    out.string(child_frame_id)
    out.align(8)
    out.body += np.array([*translation, *rotation_xyzw], '<f8').tobytes()
    return out.bytes()


def read_transform(data: bytes) -> tuple[int, tuple, tuple]:
    """geometry_msgs/TransformStamped from its CDR bytes: (stamp_ns, translation, rotation x y z w),
    the floats rclpy's message holds. Through rclpy's message objects the contact node took
    0.28 ms a pose sample."""
    from knee_wear_core.errors import InputError
    view = memoryview(data)
    if len(view) < 16 or bytes(view[:2]) != HEADER[:2]:
        raise InputError('not a little-endian CDR TransformStamped')
    sec, nanosec, frame_length = struct.unpack_from('<iII', view, 4)
    position = 16 + frame_length                      # past header.frame_id
    position += -(position - 4) % 4
    if position + 4 > len(view):
        raise InputError(f'TransformStamped of {len(view)} bytes ends early')
    position += 4 + int.from_bytes(view[position:position + 4], 'little')   # past child_frame_id
    position += -(position - 4) % 8
    if position + 56 != len(view):
        raise InputError(f'TransformStamped of {len(view)} bytes: its seven float64 end at {position + 56}')
    values = struct.unpack_from('<7d', view, position)
    return sec * 1_000_000_000 + nanosec, values[:3], values[3:]


class RawCloud:
    """A PointCloud2 read from its CDR bytes, with the attributes conversions.checked_fields uses."""

    class _Field:
        __slots__ = ('name', 'offset', 'datatype', 'count')

    def __init__(self, data: bytes):
        from knee_wear_core.errors import InputError
        view = memoryview(data)
        if len(view) < 8 or bytes(view[:2]) != HEADER[:2]:
            raise InputError('not a little-endian CDR PointCloud2')
        self._view, self._pos = view, 4
        try:
            self.stamp_ns = self._i32() * 1_000_000_000 + self._u32()
            self.frame_id = self._string()
            self.height, self.width = self._u32(), self._u32()
            self._read_fields()
            self.point_step, self.row_step = self._u32(), self._u32()
            size = self._u32()
            self.data = view[self._pos:self._pos + size]
            if len(self.data) != size:
                raise InputError(f'cloud data holds {len(self.data)} of {size} bytes')
        except (IndexError, ValueError, UnicodeDecodeError):
            raise InputError('PointCloud2 bytes end early or are not UTF-8') from None

    _last_fields = (None, b'', None, False)   # (start, bytes, fields, is_bigendian) of the last cloud read

    def _read_fields(self) -> None:
        """The field list and is_bigendian: parsed once per layout (a topic's clouds all share
        one) and recognised after that by comparing its bytes."""
        start, known, fields, big = RawCloud._last_fields
        end = self._pos + len(known)
        if start == self._pos and known and self._view[self._pos:end] == known:
            self.fields, self.is_bigendian, self._pos = fields, big, end
            return
        start = self._pos
        self.fields = []
        for _ in range(self._u32()):
            field = RawCloud._Field()
            field.name, field.offset = self._string(), self._u32()
            field.datatype, field.count = self._u8(), self._u32()
            self.fields.append(field)
        self.is_bigendian = bool(self._u8())
        RawCloud._last_fields = (start, bytes(self._view[start:self._pos]), self.fields, self.is_bigendian)

    def _align(self, size: int) -> None:
        self._pos += -(self._pos - 4) % size

    def _u32(self) -> int:
        self._align(4)
        value = int.from_bytes(self._view[self._pos:self._pos + 4], 'little')
        if self._pos + 4 > len(self._view):
            raise IndexError
        self._pos += 4
        return value

    def _i32(self) -> int:
        value = self._u32()
        return value - (1 << 32) if value >= 1 << 31 else value

    def _u8(self) -> int:
        value = self._view[self._pos]
        self._pos += 1
        return value

    def _string(self) -> str:
        size = self._u32()
        if size == 0 or self._pos + size > len(self._view):
            raise IndexError
        text = bytes(self._view[self._pos:self._pos + size - 1]).decode()
        self._pos += size
        return text


class JointStateReader:
    """sensor_msgs/JointState from CDR bytes: (stamp_ns, names, positions, efforts).

    A simulator streams the same channel names at 1 kHz, so the names are decoded once and
    reused while the bytes that hold them do not change; the arrays are read in place. many()
    reads a run of such samples at once: each sample of the run is checked to have the first
    one's bytes everywhere but in its stamp and its arrays, so it reads as the first would."""

    def __init__(self):
        self._names_bytes, self._names = None, ()
        self._layout = None   # of the last sample read: (length, constant byte ranges, positions, efforts)

    def __call__(self, data: bytes):
        from knee_wear_core.errors import InputError
        view = memoryview(data)
        if len(view) < 16 or bytes(view[:2]) != HEADER[:2]:
            raise InputError('not a little-endian CDR JointState')
        sec, nanosec, frame_length = np.frombuffer(view, '<i4', 3, 4)
        position = 16 + int(frame_length)           # past the frame_id
        position += -(position - 4) % 4
        names_start = position
        known, names = self._names_bytes, self._names
        if known is not None and view[names_start:names_start + len(known)] == known:
            position = names_start + len(known)   # the same names as the last sample: skip them
        else:
            count, position = self._u32(view, position), position + 4
            for _ in range(count):
                position += -(position - 4) % 4
                position += 4 + self._u32(view, position)
                if position > len(view):
                    raise InputError(f'JointState of {len(view)} bytes ends early')
            try:
                names = _strings(view, names_start, count)
            except UnicodeDecodeError:
                raise InputError('JointState names are not UTF-8') from None
            known = bytes(view[names_start:position])
        positions, at_p, position = _doubles(view, position)
        velocities, at_v, position = _doubles(view, position)
        efforts, at_e, position = _doubles(view, position)
        if position > len(view):
            raise InputError(f'JointState of {len(view)} bytes ends early')
        self._names_bytes, self._names = known, names   # a sample refused leaves the last good names
        ends = [(at, at + 8 * len(values)) for at, values in ((at_p, positions), (at_v, velocities), (at_e, efforts))]
        constant = [(0, 4), (12, ends[0][0]), (ends[0][1], ends[1][0]), (ends[1][1], ends[2][0]),
                    (ends[2][1], len(view))]
        self._layout = (len(view), constant, (at_p, len(positions)), (at_e, len(efforts)))
        return int(sec) * 1_000_000_000 + int(np.uint32(nanosec)), names, positions, efforts

    def many(self, samples: list) -> list[tuple]:
        """Runs of samples in order: [(stamps_ns (k,) int64, names, positions (k, p), efforts (k, e))].

        The first sample of a run is read by __call__ (which checks it); the run goes on while
        the samples have its length and its bytes outside the stamp and the arrays."""
        runs, i = [], 0
        while i < len(samples):
            t_ns, names, positions, efforts = self(samples[i])
            length, constant, (at_p, count_p), (at_e, count_e) = self._layout
            j = i + 1
            while j < len(samples) and len(samples[j]) == length:
                j += 1
            block = np.frombuffer(b''.join(samples[i:j]), np.uint8).reshape(j - i, length)
            same = np.ones(j - i, bool)
            for a, b in constant:
                same &= (block[:, a:b] == block[0, a:b]).all(axis=1)
            k = j - i if same.all() else int(np.argmin(same))
            block = block[:k]
            stamps = block[:, 4:8].copy().view('<i4')[:, 0].astype(np.int64) * 1_000_000_000 + \
                block[:, 8:12].copy().view('<u4')[:, 0]
            runs.append((stamps, names, block[:, at_p:at_p + 8 * count_p].copy().view('<f8'),
                         block[:, at_e:at_e + 8 * count_e].copy().view('<f8')))
            i += k
        return runs

    @staticmethod
    def _u32(view, position: int) -> int:
        return int.from_bytes(view[position:position + 4], 'little')


def _strings(view, position: int, count: int) -> tuple:
    names = []
    position += 4
    for _ in range(count):
        position += -(position - 4) % 4
        size = int.from_bytes(view[position:position + 4], 'little')
        names.append(bytes(view[position + 4:position + 3 + size]).decode())
        position += 4 + size
    return tuple(names)


def _doubles(view, position: int):
    """A float64[] sequence at position: (the values, where they start, the position after them)."""
    position += -(position - 4) % 4
    count = int.from_bytes(view[position:position + 4], 'little')
    position += 4
    if count:
        position += -(position - 4) % 8
    end = position + 8 * count
    if end > len(view):
        from knee_wear_core.errors import InputError
        raise InputError(f'JointState of {len(view)} bytes ends early')
    return np.frombuffer(view, '<f8', count, position), position, end
