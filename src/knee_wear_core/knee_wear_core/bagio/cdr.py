"""Plain CDR (XCDR1, the encoding of ROS 2 messages in rosbag2) from parsed ros2msg fields.

Our own codec rather than rclpy's (the core never imports ROS) or mcap_ros2's (which raises on
some real schemas); the tests check it byte for byte against rclpy and value for value against
rosbags and mcap_ros2. Alignment is relative to the end of the 4-byte encapsulation header;
primitive arrays decode to numpy arrays (read-only views are avoided: they are copies).
"""
import ast
import struct
from collections.abc import Mapping
from types import SimpleNamespace

import numpy as np

from ..errors import InputError
from .msgdef import PRIMITIVE_SIZES, Field, MessageTypes

HEADER_LE = b'\x00\x01\x00\x00'
TRAILING_SLACK = 8
"""Bytes after the last field that are tolerated: rclpy's serializer emits up to 8 of padding."""
_FORMATS = {
    'bool': '?', 'byte': 'B', 'char': 'B', 'int8': 'b', 'uint8': 'B', 'int16': 'h', 'uint16': 'H',
    'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q', 'float32': 'f', 'float64': 'd',
}
_DTYPES = {'bool': np.bool_, 'byte': np.uint8, 'char': np.uint8, 'int8': np.int8, 'uint8': np.uint8,
           'int16': np.int16, 'uint16': np.uint16, 'int32': np.int32, 'uint32': np.uint32,
           'int64': np.int64, 'uint64': np.uint64, 'float32': np.float32, 'float64': np.float64}


class _Cursor:
    """Read position over one message's bytes with its endianness."""

    def __init__(self, data: bytes):
        if len(data) < 4 or data[0] != 0 or data[1] not in (0, 1):
            raise InputError(f'not plain CDR (encapsulation header {bytes(data[:4])!r})')
        self.data, self.pos, self.end = data, 4, '<' if data[1] == 1 else '>'

    def align(self, size: int) -> None:
        self.pos += -(self.pos - 4) % size

    def unpack(self, code: str, size: int):
        self.align(size)
        value = struct.unpack_from(self.end + code, self.data, self.pos)[0]
        self.pos += size
        return value

    def take(self, count: int) -> bytes:
        if self.pos + count > len(self.data):
            raise InputError(f'message ends after {len(self.data)} bytes, {self.pos + count} needed')
        chunk = self.data[self.pos:self.pos + count]
        self.pos += count
        return chunk


def header_stamp_ns(data: bytes) -> int:
    """header.stamp of a message whose first field is a std_msgs/Header, without decoding it."""
    cursor = _Cursor(data)
    try:
        return int(cursor.unpack('i', 4)) * 1_000_000_000 + int(cursor.unpack('I', 4))
    except struct.error:
        raise InputError(f'message of {len(data)} bytes is too short for a header stamp') from None


def decode(types: MessageTypes, data: bytes):
    """CDR bytes to nested SimpleNamespace objects; InputError when the bytes do not fit."""
    cursor = _Cursor(data)
    try:
        message = _read_struct(types, types.top, cursor)
    except struct.error as error:
        raise InputError(f'{types.top}: message too short ({error})') from None
    if len(data) - cursor.pos > TRAILING_SLACK:
        raise InputError(f'{types.top}: {len(data) - cursor.pos} bytes left over, schema does not match data')
    return message


def _read_struct(types, type_name, cursor):
    fields = types.of(type_name)
    if not fields:  # empty messages carry one placeholder byte
        cursor.take(1)
        return SimpleNamespace()
    return SimpleNamespace(**{f.name: _read_field(types, f, cursor) for f in fields})


def _read_field(types, field: Field, cursor):
    if not field.array:
        return _read_one(types, field.base, cursor)
    count = field.fixed_size if field.fixed_size is not None else cursor.unpack('I', 4)
    if field.is_primitive:
        if count == 0:
            return np.zeros(0, _DTYPES[field.base])
        size = PRIMITIVE_SIZES[field.base]
        cursor.align(size)
        dtype = np.dtype(_DTYPES[field.base]).newbyteorder(cursor.end)
        raw = cursor.take(count * size)
        return np.frombuffer(raw, dtype).astype(_DTYPES[field.base])
    return [_read_one(types, field.base, cursor) for _ in range(count)]


def _read_one(types, base: str, cursor):
    if base in _FORMATS:
        return cursor.unpack(_FORMATS[base], PRIMITIVE_SIZES[base])
    if base == 'string':
        length = cursor.unpack('I', 4)
        return cursor.take(length)[:-1].decode('utf-8') if length else ''
    if base == 'wstring':
        length = cursor.unpack('I', 4)
        units = struct.unpack_from(f'{cursor.end}{length}I', cursor.take(4 * length))
        return bytes(b for u in units for b in u.to_bytes(2, 'little')).decode('utf-16-le')
    return _read_struct(types, base, cursor)


# ---------------------------------------------------------------- encoding


class _Buffer:
    def __init__(self):
        self.parts, self.size = [HEADER_LE], 0

    def align(self, size: int) -> None:
        pad = -self.size % size
        if pad:
            self.put(b'\x00' * pad)

    def put(self, chunk: bytes) -> None:
        self.parts.append(chunk)
        self.size += len(chunk)

    def pack(self, code: str, size: int, value) -> None:
        self.align(size)
        self.put(struct.pack('<' + code, value))


def encode(types: MessageTypes, message) -> bytes:
    """A dict, SimpleNamespace or ROS-like object to little-endian CDR; missing fields take defaults."""
    buffer = _Buffer()
    _write_struct(types, types.top, message, buffer)
    return b''.join(buffer.parts)


def _get(message, name: str):
    if message is None:
        return None
    if isinstance(message, Mapping):
        return message.get(name)
    return getattr(message, name, None)


def _write_struct(types, type_name, message, buffer):
    fields = types.of(type_name)
    if not fields:
        buffer.put(b'\x00')
    for field in fields:
        value = _get(message, field.name)
        _write_field(types, field, default_value(field) if value is None else value, buffer)


def _write_field(types, field: Field, value, buffer):
    if not field.array:
        _write_one(types, field.base, value, buffer)
        return
    items = list(value) if not isinstance(value, np.ndarray) else value
    if field.fixed_size is None:
        buffer.pack('I', 4, len(items))
    elif len(items) != field.fixed_size:
        raise InputError(f'field {field.name}: needs {field.fixed_size} elements, got {len(items)}')
    if field.is_primitive and len(items):
        buffer.align(PRIMITIVE_SIZES[field.base])
        buffer.put(np.asarray(items, _DTYPES[field.base]).astype(np.dtype(_DTYPES[field.base]).newbyteorder('<')).tobytes())
        return
    for item in items:
        _write_one(types, field.base, item, buffer)


def _write_one(types, base: str, value, buffer):
    if base in _FORMATS:
        buffer.pack(_FORMATS[base], PRIMITIVE_SIZES[base], _scalar(base, value))
    elif base == 'string':
        raw = str(value).encode('utf-8') + b'\x00'
        buffer.pack('I', 4, len(raw))
        buffer.put(raw)
    elif base == 'wstring':
        units = str(value).encode('utf-16-le')
        buffer.pack('I', 4, len(units) // 2)
        buffer.put(b''.join(units[i:i + 2] + b'\x00\x00' for i in range(0, len(units), 2)))
    else:
        _write_struct(types, base, value, buffer)


def _scalar(base: str, value):
    if base == 'bool':
        return bool(value)
    if base.startswith('float'):
        return float(value)
    return int(value)


def default_value(field: Field):
    """The schema's default if it has one, else zero, '' or empty, as rosidl does."""
    if field.default is not None:
        text = field.default
        if field.base not in ('string', 'wstring'):
            text = text.replace('true', 'True').replace('false', 'False')
        try:
            return ast.literal_eval(text)
        except (ValueError, SyntaxError):
            return field.default
    if field.array:
        return [_zero(field.base)] * (field.fixed_size or 0)
    return _zero(field.base)


def _zero(base: str):
    if base in ('string', 'wstring'):
        return ''
    if base in _FORMATS:
        return False if base == 'bool' else 0
    return None  # nested message: all of its fields take their defaults
