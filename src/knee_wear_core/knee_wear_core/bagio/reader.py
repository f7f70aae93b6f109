"""open_bag: read a rosbag2 MCAP bag (directory or .mcap file) as raw CDR messages in log-time order.

Opening reads every file once with CRC checks, so a truncated, corrupted, empty or non-MCAP file is
refused at open with an InputError naming the file, the topic and the message index where it
breaks, instead of failing half-way through a replay. Decoding is separate and per channel: a
channel whose schema cannot be decoded (e.g. service events, whose schema is the .srv text) is
skipped with a warning while its raw bytes remain available.
"""
import heapq
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import NonSeekingReader, SeekingReader
from mcap.data_stream import ReadDataStream
from mcap.records import Chunk, Message
from mcap.stream_reader import CRCValidationError, StreamReader, breakup_chunk

from ..errors import InputError, require
from . import cdr
from .msgdef import MessageTypes, parse_schema
from .rosbag2_yaml import decode_custom_data, parse_yaml

MAGIC = b'\x89MCAP0\r\n'


@dataclass(frozen=True)
class Channel:
    """One topic as recorded: what `ros2 bag play` needs to re-advertise it."""

    id: int
    topic: str
    type: str
    """Schema name as recorded, normally 'pkg/msg/Type'."""
    qos_yaml: str
    """Channel metadata 'offered_qos_profiles' ('' if the recorder gave none)."""
    schema_text: str
    message_encoding: str = 'cdr'
    schema_encoding: str = 'ros2msg'
    message_count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None


@dataclass(frozen=True)
class RawMessage:
    """One recorded message, undecoded: `data` is what a publisher would send (CDR)."""

    channel: Channel
    log_time_ns: int
    publish_time_ns: int
    data: bytes
    index: int
    """0-based position of the message within its topic, in log-time order."""


@dataclass
class _FileScan:
    """What one full pass over an MCAP file found (see _scan)."""

    path: Path
    size: int
    channels: dict[int, Channel] = field(default_factory=dict)
    rosbag2_records: list[dict] = field(default_factory=list)
    message_count: int = 0


def open_bag(path) -> 'Bag':
    """A bag directory (metadata.yaml + .mcap files) or a single .mcap file."""
    path = Path(path)
    require(path.exists(), f'{path}: no such bag directory or file')
    yaml_info = None
    if path.is_dir():
        files, yaml_info = _bag_files(path)
    else:
        files = [path]
    return Bag(path, [_scan(f) for f in files], yaml_info)


def _bag_files(directory: Path) -> tuple[list[Path], dict | None]:
    """Files a rosbag2 directory lists (or every .mcap in it when metadata.yaml is absent)."""
    meta_path = directory / 'metadata.yaml'
    if not meta_path.is_file():
        files = sorted(directory.glob('*.mcap'))
        require(bool(files), f'{directory}: no metadata.yaml and no .mcap file, not a rosbag2 bag')
        return files, None
    info = parse_yaml(meta_path.read_text(), str(meta_path)).get('rosbag2_bagfile_information') or {}
    storage = info.get('storage_identifier', 'mcap')
    require(storage == 'mcap', f'{meta_path}: storage {storage!r} is not supported; '
            f'convert with `ros2 bag convert` to mcap')
    names = info.get('relative_file_paths') or [f['path'] for f in info.get('files') or []]
    files = [directory / Path(n).name for n in names] or sorted(directory.glob('*.mcap'))
    missing = [str(f) for f in files if not f.is_file()]
    require(not missing, f'{meta_path}: lists files that are missing: {", ".join(missing)}')
    return files, info


def _scan(path: Path) -> _FileScan:
    """Check magic, structure and CRCs of one file; collect channels, counts and metadata."""
    scan = _FileScan(path, path.stat().st_size)
    require(scan.size > 0, f'{path}: empty file (0 bytes), not an MCAP recording')
    with open(path, 'rb') as stream:
        head = stream.read(len(MAGIC))
        require(head == MAGIC, _not_mcap_message(path, head))
        stream.seek(0)
        _read_records(scan, stream)
    return scan


def _not_mcap_message(path: Path, head: bytes) -> str:
    if head.startswith(b'SQLite f'):
        return f'{path}: is a SQLite3 (.db3) bag, not MCAP; convert it with `ros2 bag convert`'
    return f'{path}: not an MCAP file (starts with {head!r}, expected {MAGIC!r})'


def _read_records(scan: _FileScan, stream) -> None:
    schemas, counts, last_topic = {}, {}, None
    records = StreamReader(stream, skip_magic=False, validate_crcs=True).records
    while True:
        try:
            record = next(records)
        except StopIteration:
            break
        except Exception as error:  # the mcap library raises many types for damaged files
            raise InputError(_damage_message(scan, stream, error, last_topic, counts)) from None
        kind = type(record).__name__
        if kind == 'Schema':
            schemas[record.id] = record
        elif kind == 'Channel':
            scan.channels[record.id] = _channel(record, schemas.get(record.schema_id))
        elif kind == 'Message':
            last_topic = _count(scan, record, counts)
        elif kind == 'Metadata' and record.name == 'rosbag2':
            scan.rosbag2_records.append(dict(record.metadata))
    scan.channels = {cid: _with_counts(ch, counts.get(cid)) for cid, ch in scan.channels.items()}


def _channel(record, schema) -> Channel:
    return Channel(record.id, record.topic, schema.name if schema else '',
                   record.metadata.get('offered_qos_profiles', ''),
                   schema.data.decode('utf-8', 'replace') if schema else '',
                   record.message_encoding, schema.encoding if schema else '')


def _count(scan: _FileScan, message: Message, counts: dict) -> str:
    channel = scan.channels.get(message.channel_id)
    require(channel is not None, f'{scan.path}: message {scan.message_count} refers to unknown channel '
            f'{message.channel_id}')
    count, start, end = counts.get(message.channel_id, (0, message.log_time, message.log_time))
    counts[message.channel_id] = (count + 1, min(start, message.log_time), max(end, message.log_time))
    scan.message_count += 1
    return channel.topic


def _with_counts(channel: Channel, counted) -> Channel:
    count, start, end = counted or (0, None, None)
    return Channel(**{**channel.__dict__, 'message_count': count, 'start_ns': start, 'end_ns': end})


def _damage_message(scan, stream, error, last_topic, counts) -> str:
    """What broke, where, and what was readable before it, for an InputError."""
    position = _tell(stream)
    if isinstance(error, CRCValidationError):
        what = (f'fails its CRC check in a {type(error.record).__name__} record before byte {position} '
                f'(corrupted data){_chunk_contents(scan, error.record, counts)}')
    elif not _ends_with_magic(scan.path):
        what = f'is truncated (ends at byte {scan.size} inside a record; the recording was cut short)'
    else:
        what = f'is damaged near byte {position} ({str(error) or type(error).__name__})'
    if last_topic is None:
        where = 'before its first message'
    else:
        index = next(c for cid, (c, _, _) in counts.items() if scan.channels[cid].topic == last_topic) - 1
        where = f'after {scan.message_count} readable messages; last good: topic {last_topic}, message index {index}'
    return f'{scan.path}: {what}, {where}. Repair: `mcap recover` salvages the readable messages.'


def _chunk_contents(scan, record, counts) -> str:
    """'; it holds topic T messages from index i' for a chunk whose CRC failed, if still parseable."""
    if type(record).__name__ != 'Chunk':
        return ''
    try:
        records = breakup_chunk(record, validate_crc=False)
    except Exception:  # the corruption may also have broken the chunk's records
        return ''
    topics = {cid: c.topic for cid, c in scan.channels.items()}
    topics.update({r.id: r.topic for r in records if type(r).__name__ == 'Channel'})
    channel_ids = [r.channel_id for r in records if isinstance(r, Message)]
    if not channel_ids or channel_ids[0] not in topics:
        return ''
    first = channel_ids[0]
    return (f'; it holds {len(channel_ids)} messages, the first of topic {topics[first]}, '
            f'message index {counts.get(first, (0,))[0]}')


def _ends_with_magic(path: Path) -> bool:
    with open(path, 'rb') as stream:
        stream.seek(max(0, path.stat().st_size - len(MAGIC)))
        return stream.read() == MAGIC


def _tell(stream) -> int | None:
    try:
        return stream.tell()
    except (OSError, ValueError):
        return None


class Bag:
    """An opened bag: channels, experiment metadata, raw messages, per-channel decoding."""

    def __init__(self, path: Path, scans: list[_FileScan], yaml_info: dict | None):
        self.path = path
        self.files = [s.path for s in scans]
        self._scans = scans
        self._channel_maps, self.channels = _merge_channels(scans)
        self.rosbag2 = _last_rosbag2_record(scans, yaml_info)
        """The last 'rosbag2' metadata record (or metadata.yaml when the MCAP has none), parsed."""
        self.metadata = decode_custom_data((self.rosbag2 or {}).get('custom_data'))
        """Experiment metadata: rosbag2 custom_data, JSON values parsed."""
        self.warnings: list[str] = []
        self._types: dict[str, MessageTypes | InputError] = {}
        self._held: list[RawMessage] | None = None

    def held(self) -> 'Bag':
        """This bag with all its messages read once and held in memory, where messages() then
        serves them from: for a command that reads a bag more than once and holds its messages
        anyway (knee-sim run counts the cycles, then the replay keeps every message)."""
        import copy
        other = copy.copy(self)
        other._held = list(self.messages())
        return other

    @property
    def size_bytes(self) -> int:
        return sum(s.size for s in self._scans)

    @property
    def message_count(self) -> int:
        return sum(s.message_count for s in self._scans)

    def channel(self, topic: str) -> Channel:
        """The channel of `topic`; InputError (naming the bag and its topics) if absent."""
        for channel in self.channels:
            if channel.topic == topic:
                return channel
        topics = ', '.join(c.topic for c in self.channels) or 'none'
        raise InputError(f'{self.path}: required topic {topic} is missing (topics: {topics})')

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[RawMessage]:
        """Raw messages of `topics` (all if None) in log-time order, ties in file order."""
        wanted = None if topics is None else set(topics)
        if self._held is not None:
            return iter(self._held if wanted is None else [m for m in self._held if m.channel.topic in wanted])
        return self._read(wanted)

    def _read(self, wanted) -> Iterator[RawMessage]:
        streams = [self._file_messages(i, wanted) for i in range(len(self._scans))]
        indices: dict[str, int] = {}
        for log_time, _, _, message, channel in heapq.merge(*streams, key=lambda item: item[:3]):
            index = indices.get(channel.topic, 0)
            indices[channel.topic] = index + 1
            yield RawMessage(channel, log_time, message.publish_time, bytes(message.data), index)

    def _file_messages(self, file_index: int, wanted):
        scan, mapping = self._scans[file_index], self._channel_maps[file_index]
        topics = None if wanted is None else [t for t in wanted if any(c.topic == t for c in scan.channels.values())]
        if topics == []:
            return
        with open(scan.path, 'rb') as stream:
            try:
                for order, (_, record_channel, message) in enumerate(_ordered(stream, topics)):
                    yield message.log_time, file_index, order, message, mapping[record_channel.id]
            except InputError:
                raise
            except Exception as error:  # the file changed after open_bag checked it, or its index lies
                raise InputError(f'{scan.path}: cannot read its messages ({error}); it passed the check at '
                                 f'open, so its summary section is inconsistent or the file changed') from None

    def decode(self, message: RawMessage):
        """Decode one message; InputError names the file, topic and message index."""
        types = self._types_of(message.channel)
        if isinstance(types, InputError):
            raise InputError(f'{self.path}: topic {message.channel.topic} cannot be decoded: {types}')
        try:
            return cdr.decode(types, message.data)
        except InputError as error:
            raise InputError(f'{self.path}: topic {message.channel.topic}, message index {message.index}: '
                             f'{error}') from None

    def decoded(self, topic: str) -> Iterator[tuple[int, object]]:
        """(log_time_ns, message) of one topic; InputError if the topic is missing or undecodable."""
        channel = self.channel(topic)
        for message in self.messages([channel.topic]):
            yield message.log_time_ns, self.decode(message)

    def decoded_messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[RawMessage, object]]:
        """(raw, decoded) for every decodable channel; the others are skipped with a warning."""
        wanted = None if topics is None else set(topics)
        selected = [c for c in self.channels if wanted is None or c.topic in wanted]
        usable = {c.topic for c in selected if self.decodable(c)}
        for message in self.messages(usable):
            yield message, self.decode(message)

    def decodable(self, channel: Channel) -> bool:
        """True if the channel's schema decodes; else records and emits a warning once."""
        types = self._types_of(channel)
        if isinstance(types, InputError):
            text = f'{self.path}: skipping topic {channel.topic} ({channel.type}): {types}'
            if text not in self.warnings:
                self.warnings.append(text)
                warnings.warn(text, stacklevel=2)
            return False
        return True

    def _types_of(self, channel: Channel):
        if channel.topic not in self._types:
            self._types[channel.topic] = _parse_channel_schema(channel)
        return self._types[channel.topic]

    def info(self) -> dict:
        """What `ros2 bag info` shows, plus per-topic rate and the experiment metadata."""
        from .info import bag_info
        return bag_info(self)


def _ordered(stream, topics):
    """Messages of one file in log-time order; works with or without a summary section."""
    reader = SeekingReader(stream, validate_crcs=True)
    summary = reader.get_summary()
    if summary is None or not summary.chunk_indexes:
        stream.seek(0)
        return NonSeekingReader(stream, validate_crcs=True).iter_messages(topics, log_time_order=True)
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    if all(a.message_end_time <= b.message_start_time for a, b in zip(chunks, chunks[1:])):
        return _chunk_by_chunk(stream, summary, chunks, topics)
    return reader.iter_messages(topics, log_time_order=True)


def _chunk_by_chunk(stream, summary, chunks, topics):
    """The order of mcap's log_time_order=True for chunks that follow one another in time (as
    recorders write them): each chunk's messages sorted by log time, ties in file order. mcap
    orders every message of the file through one heap in Python, a third of a read's time."""
    wanted = None if topics is None else set(topics)
    for index in chunks:
        if wanted is not None and not any(summary.channels[c].topic in wanted for c in index.message_index_offsets):
            continue
        stream.seek(index.chunk_start_offset + 1 + 8)
        chunk = Chunk.read(ReadDataStream(stream))
        found = []
        for record in breakup_chunk(chunk, validate_crc=True):
            if isinstance(record, Message):
                channel = summary.channels[record.channel_id]
                if wanted is None or channel.topic in wanted:
                    schema = summary.schemas.get(channel.schema_id) if channel.schema_id else None
                    found.append((schema, channel, record))
        found.sort(key=lambda item: item[2].log_time)   # stable: ties stay in file order
        yield from found


def _parse_channel_schema(channel: Channel):
    if channel.message_encoding != 'cdr':
        return InputError(f'message encoding {channel.message_encoding!r} is not cdr')
    if channel.schema_encoding != 'ros2msg':
        return InputError(f'schema encoding {channel.schema_encoding!r} is not ros2msg')
    try:
        return parse_schema(channel.type, channel.schema_text)
    except InputError as error:
        return error


def _merge_channels(scans: list[_FileScan]) -> tuple[list[dict[int, Channel]], list[Channel]]:
    """One Channel per (topic, type) across split files, counts and times summed."""
    merged: dict[tuple[str, str], Channel] = {}
    for scan in scans:
        for channel in scan.channels.values():
            key = (channel.topic, channel.type)
            merged[key] = channel if key not in merged else _combine(merged[key], channel)
    maps = [{cid: merged[(c.topic, c.type)] for cid, c in scan.channels.items()} for scan in scans]
    return maps, list(merged.values())


def _combine(first: Channel, other: Channel) -> Channel:
    starts = [t for t in (first.start_ns, other.start_ns) if t is not None]
    ends = [t for t in (first.end_ns, other.end_ns) if t is not None]
    return Channel(**{**first.__dict__, 'message_count': first.message_count + other.message_count,
                      'start_ns': min(starts, default=None), 'end_ns': max(ends, default=None)})


def _last_rosbag2_record(scans: list[_FileScan], yaml_info: dict | None) -> dict | None:
    records = [r for s in scans for r in s.rosbag2_records if 'serialized_metadata' in r]
    if not records:
        return yaml_info
    return parse_yaml(records[-1]['serialized_metadata'], f'{scans[-1].path} rosbag2 metadata record')
