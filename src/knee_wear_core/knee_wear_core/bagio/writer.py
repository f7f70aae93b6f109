"""BagWriter: rosbag2-compatible MCAP plus metadata.yaml, byte-identical for identical input.

Determinism: no wall clock anywhere, fixed chunk size, no compression (so the bytes do not
depend on a zstd build), a constant library string, and messages written in the order given.
"""
from collections.abc import Mapping
from pathlib import Path

from mcap.writer import CompressionType, Writer

from ..errors import InputError, require
from . import cdr
from .msgdef import parse_schema
from .rosbag2_yaml import bag_info_yaml, encode_custom_data, metadata_yaml, qos_yaml
from .schemas import full_type_name, schema_text

CHUNK_SIZE = 1 << 20
LIBRARY = 'knee_wear_core.bagio'


class BagWriter:
    """Write one bag directory `path/` holding `<name>_0.mcap` and `metadata.yaml`.

    with BagWriter('bags/run', {'subject': 'DM'}) as bag:
        bag.add_channel('/knee_sim/actuators', 'sensor_msgs/msg/JointState')
        bag.write('/knee_sim/actuators', t_ns, {'header': ..., 'name': [...], ...})
    """

    def __init__(self, path, metadata: Mapping[str, object] | None = None, chunk_size: int = CHUNK_SIZE,
                 crcs: bool = True):
        """crcs: give each chunk (and the summary) its CRC-32, which readers then check; without,
        the fields hold 0, which the MCAP spec reads as not computed (rosbag2's fast-write preset
        writes so). Without, writing 206 MB of 206 kB messages took 0.70-0.84 of the CPU time
        (bench/recorder.py)."""
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.path / f'{self.path.name}_0.mcap'
        self.metadata = dict(metadata or {})
        self._stream = open(self.mcap_path, 'wb')
        self._writer = Writer(self._stream, chunk_size=chunk_size, compression=CompressionType.NONE,
                              enable_crcs=crcs)
        self._writer.start(profile='ros2', library=LIBRARY)
        self._channels: dict[str, dict] = {}
        self._closed = False

    def add_channel(self, topic: str, type_name: str, qos: Mapping | str | None = None,
                    definition: str | None = None) -> None:
        """Declare a topic; `definition` (full ros2msg text) is needed only for types not built in."""
        require(topic not in self._channels, f'{self.mcap_path}: topic {topic} added twice')
        type_name = full_type_name(type_name)
        text = definition if definition is not None else schema_text(type_name)
        schema_id = self._writer.register_schema(type_name, 'ros2msg', text.encode())
        qos_text = qos_yaml(qos)
        channel_id = self._writer.register_channel(topic, 'cdr', schema_id, {'offered_qos_profiles': qos_text})
        self._channels[topic] = {'id': channel_id, 'name': topic, 'type': type_name, 'qos_yaml': qos_text,
                                 'definition': text, 'types': None, 'message_count': 0}

    def write(self, topic: str, time_ns: int, message, publish_time_ns: int | None = None) -> None:
        """Append one message; `message` is raw CDR bytes or a dict / object encoded by the schema.

        log_time = time_ns (the sample time); publish_time defaults to it, as for a recording
        of a driver that stamps and publishes at once.
        """
        channel = self._channels.get(topic)
        require(channel is not None, f'{self.mcap_path}: write to undeclared topic {topic}')
        data = bytes(message) if isinstance(message, (bytes, bytearray)) else cdr.encode(self._types(channel), message)
        stamp = require_int_time(time_ns, f'{self.mcap_path} topic {topic}')
        published = stamp if publish_time_ns is None else require_int_time(publish_time_ns, f'{self.mcap_path} topic {topic}')
        self._writer.add_message(channel['id'], log_time=stamp, data=data, publish_time=published,
                                 sequence=channel['message_count'])
        channel['message_count'] += 1
        channel.setdefault('start_ns', stamp)
        channel['start_ns'] = min(channel['start_ns'], stamp)
        channel['end_ns'] = max(channel.get('end_ns', stamp), stamp)

    def _types(self, channel: dict):
        """Parsed lazily: a channel written only as raw bytes may carry a schema we cannot parse."""
        if channel['types'] is None:
            channel['types'] = parse_schema(channel['type'], channel['definition'])
        return channel['types']

    def close(self) -> None:
        """Write the 'rosbag2' metadata record, the summary, and metadata.yaml."""
        if self._closed:
            return
        self._closed = True
        body = bag_info_yaml(self._topics(), [self._file_entry()], encode_custom_data(self.metadata))
        self._writer.add_metadata('rosbag2', {'serialized_metadata': body})
        self._writer.finish()
        self._stream.close()
        (self.path / 'metadata.yaml').write_text(metadata_yaml(body))

    def _topics(self) -> list[dict]:
        return [{k: c[k] for k in ('name', 'type', 'qos_yaml', 'message_count')} for c in self._channels.values()]

    def _file_entry(self) -> dict:
        counted = [c for c in self._channels.values() if c['message_count']]
        return {'path': self.mcap_path.name, 'message_count': sum(c['message_count'] for c in counted),
                'start_ns': min((c['start_ns'] for c in counted), default=0),
                'end_ns': max((c['end_ns'] for c in counted), default=0)}

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


def require_int_time(value, what: str) -> int:
    """Nanosecond times must be non-negative integers (MCAP stores uint64)."""
    if isinstance(value, bool) or int(value) != value or value < 0:
        raise InputError(f'{what}: time {value!r} ns is not a non-negative integer')
    return int(value)
