"""VTK XML PolyData (.vtp) triangle meshes with per-triangle (cell) data: OpenSim-JAM's output format.

Read: binary (base64) or ascii DataArrays, inline or appended (base64 or raw), uncompressed or
zlib-compressed, UInt32 or UInt64 headers, either byte order: what VTK, ParaView and OpenSim-JAM
write. Polygons must be triangles. Write: what OpenSim-JAM writes (binary base64 inline,
uncompressed, UInt32 headers, little-endian), points as Float64 and cell data as given, so that
ParaView opens a run's maps beside JAM's and this reader reads both.

Why our own: meshio (5.3) has no .vtp, and the vtk wheel is 140 MB for two small XML routines.
"""
import base64
import re
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, require

TYPES = {'Int8': 'i1', 'UInt8': 'u1', 'Int16': 'i2', 'UInt16': 'u2', 'Int32': 'i4', 'UInt32': 'u4',
         'Int64': 'i8', 'UInt64': 'u8', 'Float32': 'f4', 'Float64': 'f8'}
NAMES = {np.dtype(code).newbyteorder('<'): name for name, code in TYPES.items()}


@dataclass
class PolyData:
    """A triangle mesh: points (V, 3), triangles (F, 3) and named per-triangle and per-point arrays."""
    points: np.ndarray
    triangles: np.ndarray
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)
    point_data: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass(frozen=True)
class _Encoding:
    path: Path
    header: np.dtype
    order: str
    compressed: bool
    appended: bytes | str | None  # raw bytes or base64 text after the '_' marker


def _decode_blocks(encoded: str, enc: _Encoding) -> bytes:
    """Header + payload of a binary DataArray (base64 of each, or of both together)."""
    size = enc.header.itemsize
    head_chars = 4 * ((size + 2) // 3)
    first = base64.b64decode(encoded[:head_chars])
    if enc.compressed:
        count = int(np.frombuffer(first[:size], enc.header)[0])
        head_chars = 4 * (((3 + count) * size + 2) // 3)
        head = np.frombuffer(base64.b64decode(encoded[:head_chars]), enc.header)
        return _inflate(head, base64.b64decode(encoded[head_chars:]))
    if encoded[head_chars - 1] == '=' or len(encoded) == head_chars:
        return base64.b64decode(encoded[head_chars:])[:int(np.frombuffer(first, enc.header)[0])]
    whole = base64.b64decode(encoded)
    return whole[size:size + int(np.frombuffer(whole[:size], enc.header)[0])]


def _inflate(head: np.ndarray, body: bytes) -> bytes:
    count, sizes = int(head[0]), head[3:3 + int(head[0])].astype(np.int64)
    starts = np.concatenate([[0], np.cumsum(sizes)])
    return b''.join(zlib.decompress(body[starts[i]:starts[i + 1]]) for i in range(count))


def _raw_block(data: bytes, offset: int, enc: _Encoding) -> bytes:
    size = enc.header.itemsize
    if enc.compressed:
        count = int(np.frombuffer(data[offset:offset + size], enc.header)[0])
        head = np.frombuffer(data[offset:offset + (3 + count) * size], enc.header)
        start = offset + (3 + count) * size
        return _inflate(head, data[start:start + int(head[3:].sum())])
    length = int(np.frombuffer(data[offset:offset + size], enc.header)[0])
    return data[offset + size:offset + size + length]


def _array(element: ET.Element, enc: _Encoding, where: str) -> np.ndarray:
    kind, form = element.get('type'), element.get('format', 'ascii')
    require(kind in TYPES, f'{enc.path}: {where}: unknown DataArray type {kind!r}')
    dtype = np.dtype(TYPES[kind]).newbyteorder(enc.order)
    text = (element.text or '').strip()
    if form == 'ascii':
        values = np.array(text.split(), dtype=float).astype(dtype)
    elif form == 'binary':
        values = np.frombuffer(_decode_blocks(''.join(text.split()), enc), dtype)
    else:
        require(form == 'appended' and enc.appended is not None, f'{enc.path}: {where}: format {form!r} without '
                'AppendedData')
        offset = int(element.get('offset', '0'))
        values = np.frombuffer(_raw_block(enc.appended, offset, enc) if isinstance(enc.appended, bytes)
                               else _decode_blocks(enc.appended[offset:], enc), dtype)
    components = int(element.get('NumberOfComponents', '1'))
    require(values.size % components == 0, f'{enc.path}: {where}: {values.size} values for {components} components')
    values = values.astype(dtype.newbyteorder('='))
    return values.reshape(-1, components) if components > 1 else values


def _split_appended(raw: bytes, path: Path) -> tuple[str, bytes | str | None]:
    """XML text without the appended block, and that block (bytes if raw, text if base64)."""
    match = re.search(rb'<AppendedData[^>]*encoding="(\w+)"[^>]*>\s*_', raw)
    if match is None:
        return raw.decode('utf-8'), None
    end = raw.rfind(b'</AppendedData>')
    require(end > match.end(), f'{path}: AppendedData not closed')
    block = raw[match.end():end]
    xml = raw[:match.start()] + b'<AppendedData/>' + raw[end + len(b'</AppendedData>'):]
    return xml.decode('utf-8'), block if match.group(1) == b'raw' else block.decode('ascii').strip()


def _named(section: ET.Element | None, enc: _Encoding, where: str, count: int) -> dict[str, np.ndarray]:
    arrays = {}
    for element in [] if section is None else section.findall('DataArray'):
        name = element.get('Name', '')
        arrays[name] = _array(element, enc, f'{where} {name}')
        require(len(arrays[name]) == count, f'{enc.path}: {where} {name}: {len(arrays[name])} values for {count}')
    return arrays


def read_vtp(path) -> PolyData:
    """A .vtp file's triangles with its cell and point data; anything else is refused, naming the file."""
    path = Path(path)
    require(path.is_file(), f'{path}: no such file')
    text, appended = _split_appended(path.read_bytes(), path)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise InputError(f'{path}: not an XML file ({error})') from None
    require(root.tag == 'VTKFile' and root.get('type') == 'PolyData', f'{path}: not VTK XML PolyData')
    require(root.get('compressor') in (None, '', 'vtkZLibDataCompressor'), f'{path}: compressor '
            f'{root.get("compressor")} not supported (only vtkZLibDataCompressor)')
    enc = _Encoding(path, np.dtype(TYPES[root.get('header_type', 'UInt32')]).newbyteorder(
        '>' if root.get('byte_order') == 'BigEndian' else '<'), '>' if root.get('byte_order') == 'BigEndian' else '<',
        bool(root.get('compressor')), appended)
    pieces = root.findall('PolyData/Piece')
    require(len(pieces) == 1, f'{path}: {len(pieces)} pieces; one expected')
    piece = pieces[0]
    points = _array(piece.find('Points/DataArray'), enc, 'Points').astype(float)
    polys = {e.get('Name'): _array(e, enc, f'Polys {e.get("Name")}') for e in piece.findall('Polys/DataArray')}
    require({'connectivity', 'offsets'} <= set(polys), f'{path}: Polys needs connectivity and offsets')
    require(bool(np.all(np.diff(np.concatenate([[0], polys['offsets']])) == 3)), f'{path}: polygons other than '
            'triangles')
    triangles = polys['connectivity'].astype(np.int64).reshape(-1, 3)
    require(triangles.size == 0 or int(triangles.max()) < len(points), f'{path}: triangle corners beyond the points')
    return PolyData(points.reshape(-1, 3), triangles, _named(piece.find('CellData'), enc, 'CellData', len(triangles)),
                    _named(piece.find('PointData'), enc, 'PointData', len(points)))


def _encoded(values: np.ndarray) -> tuple[str, str]:
    values = np.ascontiguousarray(values)
    dtype = values.dtype.newbyteorder('<')
    require(dtype in NAMES, f'cannot write {values.dtype} to .vtp')
    data = values.astype(dtype).tobytes()
    return NAMES[dtype], (base64.b64encode(np.uint32(len(data)).tobytes()) + base64.b64encode(data)).decode()


def _data_array(name: str, values: np.ndarray, indent: str) -> str:
    kind, text = _encoded(values)
    components = f' NumberOfComponents="{values.shape[1]}"' if values.ndim == 2 else ''
    label = f' Name="{name}"' if name else ''
    return f'{indent}<DataArray type="{kind}"{label}{components} format="binary">{text}</DataArray>\n'


def write_vtp(path, mesh: PolyData) -> Path:
    """Write one mesh as JAM does (binary base64 inline, UInt32 headers); returns the path."""
    path = Path(path)
    points, triangles = np.asarray(mesh.points, float), np.asarray(mesh.triangles, np.int64)
    require(points.ndim == 2 and points.shape[1] == 3 and triangles.ndim == 2 and triangles.shape[1] == 3,
            f'{path}: points (V, 3) and triangles (F, 3) needed')
    for name, values in mesh.cell_data.items():
        require(len(values) == len(triangles), f'{path}: cell data {name}: {len(values)} values for '
                f'{len(triangles)} triangles')
    indent = ' ' * 16
    cells = ''.join(_data_array(n, np.asarray(v), indent + '    ') for n, v in mesh.cell_data.items())
    lines = ['<?xml version="1.0" encoding="UTF-8" ?>\n',
             '<VTKFile type="PolyData" version="1.0" header_type="UInt32" byte_order="LittleEndian">\n',
             '    <PolyData>\n',
             f'        <Piece NumberOfPoints="{len(points)}" NumberOfVerts="0" NumberOfLines="0" '
             f'NumberOfStrips="0" NumberOfPolys="{len(triangles)}">\n',
             f'            <CellData Scalars="{" ".join(mesh.cell_data)}">\n', cells, '            </CellData>\n',
             '            <Points>\n', _data_array('Points', points, indent), '            </Points>\n',
             '            <Polys>\n', _data_array('connectivity', triangles.ravel(), indent),
             _data_array('offsets', np.arange(3, 3 * len(triangles) + 1, 3, dtype=np.int64), indent),
             '            </Polys>\n', '        </Piece>\n', '    </PolyData>\n', '</VTKFile>\n']
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(''.join(lines))
    return path


MAPS = {'pressure': 'tri.pressure', 'proximity': 'tri.proximity', 'thickness': 'tri.thickness',
        'wear': 'tri.wear', 'creep': 'tri.creep', 'damage': 'tri.damage'}
"""Per-triangle maps by field name -> cell array name, SI (Pa, m), named as OpenSim-JAM names its
own (tri.pressure, tri.proximity, tri.thickness) so ParaView state files apply to both."""


def map_path(directory, surface: str, kind: str, index: int) -> Path:
    """`DIR/<surface>_<frame|step>_<index>.vtp`: one file per contact frame or per wear step."""
    require(kind in ('frame', 'step'), f'vtp map kind {kind!r}: frame or step')
    return Path(directory) / f'{surface}_{kind}_{index:04d}.vtp'


def write_maps(path, points, triangles, maps: dict[str, np.ndarray]) -> Path:
    """One surface's per-triangle maps (keys of MAPS) as a .vtp; an unknown map name is refused."""
    unknown = [name for name in maps if name not in MAPS]
    require(not unknown, f'{path}: unknown map {", ".join(unknown)} (known: {", ".join(MAPS)})')
    cells = {MAPS[name]: np.asarray(values, float) for name, values in maps.items()}
    return write_vtp(path, PolyData(np.asarray(points, float), np.asarray(triangles), cells))
