"""Our reader against two independent ones (rosbags, mcap_ros2) and our codec against rclpy's.

Same topics, same log times, same raw bytes and the same decoded values, on every shipped bag
and every real rosbag2 fixture. Where an independent reader cannot decode a channel (service
events) rclpy's own types are the reference.
"""
from pathlib import Path

import numpy as np
import pytest
from bag_reference import FIXTURES, all_bag_dirs, ours, plain, with_mcap_ros2, with_rosbags

from knee_wear_core.bagio import BagWriter, open_bag
from knee_wear_core.bagio import cdr
from knee_wear_core.bagio.msgdef import parse_schema
from knee_wear_core.bagio.schemas import schema_text

BAG_IDS = [p.name for p in all_bag_dirs()]


def _raw(messages: dict) -> dict:
    return {topic: [(t, data) for t, data, _ in items] for topic, items in messages.items()}


def _agree(mine: dict, theirs: dict) -> int:
    """Number of decoded messages compared; asserts every one the other reader decoded matches."""
    compared = 0
    for topic, items in theirs.items():
        for (_, _, expected), (_, _, got) in zip(items, mine[topic]):
            if expected is not None:
                assert got == expected, topic
                compared += 1
    return compared


@pytest.fixture(scope='module', params=all_bag_dirs(), ids=BAG_IDS)
def readings(request):
    return request.param, ours(request.param)


def test_rosbags_reads_the_same_messages(readings):
    path, mine = readings
    theirs = with_rosbags(path)
    mine = ours(path, byte_as_int8=True)
    mine_non_empty = {t: v for t, v in _raw(mine).items() if v}
    assert _raw(theirs) == mine_non_empty
    assert _agree(mine, theirs) >= sum(len(v) for v in theirs.values()) - 8  # 8 service events in one fixture


def test_mcap_ros2_reads_the_same_messages(readings):
    path, mine = readings
    theirs = with_mcap_ros2(path)
    assert _raw(theirs) == {t: v for t, v in _raw(mine).items() if v}
    assert _agree(mine, theirs) >= sum(len(v) for v in theirs.values()) - 8


def test_we_decode_every_channel_of_every_fixture_including_service_events():
    for path in all_bag_dirs():
        for topic, items in ours(path).items():
            assert all(decoded is not None for _, _, decoded in items), (path.name, topic)


def test_service_events_decode_as_rclpy_does():
    from rclpy.serialization import deserialize_message
    from test_msgs.srv import BasicTypes
    bag = open_bag(FIXTURES / 'bag_with_topics_and_service_events')
    events = list(bag.messages(['/test_service1/_service_event', '/test_service2/_service_event']))
    assert len(events) == 8
    for raw in events:
        reference = deserialize_message(raw.data, BasicTypes.Event)
        decoded = bag.decode(raw)
        assert decoded.info.event_type == reference.info.event_type
        assert decoded.info.sequence_number == reference.info.sequence_number
        assert list(decoded.info.client_gid) == list(reference.info.client_gid)
        assert (len(decoded.request), len(decoded.response)) == (len(reference.request), len(reference.response))


def _contract_samples():
    from geometry_msgs.msg import TransformStamped
    from sensor_msgs.msg import JointState
    joint = JointState(name=['flexion', 'axial_force'], position=[0.3, float('nan')], effort=[float('nan'), 1234.5])
    joint.header.stamp.sec, joint.header.stamp.nanosec = 1_704_067_200, 999_000_000
    pose = TransformStamped(child_frame_id='femoral_component')
    pose.header.frame_id = 'tibial_insert'
    pose.transform.translation.x, pose.transform.rotation.z, pose.transform.rotation.w = -0.0074, 0.6, 0.8
    return [('sensor_msgs/msg/JointState', joint), ('geometry_msgs/msg/TransformStamped', pose)]


@pytest.mark.parametrize('type_name, message', _contract_samples(), ids=['JointState', 'TransformStamped'])
def test_our_cdr_round_trips_through_rclpy(type_name, message):
    from rclpy.serialization import deserialize_message, serialize_message
    types = parse_schema(type_name, schema_text(type_name))
    ours_decoded = cdr.decode(types, serialize_message(message))
    back = deserialize_message(cdr.encode(types, ours_decoded), type(message))
    assert plain(_ros_fields(back)) == plain(_ros_fields(message)) == plain(ours_decoded)


def _ros_fields(message):
    """rclpy message to nested dicts (its fields come from get_fields_and_field_types)."""
    if hasattr(message, 'get_fields_and_field_types'):
        return {name: _ros_fields(getattr(message, name)) for name in message.get_fields_and_field_types()}
    if hasattr(message, 'tolist'):
        return message.tolist()
    return list(message) if isinstance(message, (list, tuple)) else message


def test_written_schema_is_rosbag2s_concatenated_definition(tmp_path):
    with BagWriter(tmp_path / 'b', {}) as writer:
        writer.add_channel('/p', 'geometry_msgs/msg/TransformStamped')
    (channel,) = open_bag(tmp_path / 'b').channels
    blocks = channel.schema_text.split('=' * 80 + '\n')
    assert [b.splitlines()[0] for b in blocks[1:]] == ['MSG: std_msgs/Header', 'MSG: builtin_interfaces/Time',
                                                       'MSG: geometry_msgs/Transform', 'MSG: geometry_msgs/Vector3',
                                                       'MSG: geometry_msgs/Quaternion']
    assert channel.schema_encoding == 'ros2msg' and channel.message_encoding == 'cdr'
    assert 'offered_qos_profiles' not in channel.qos_yaml and channel.qos_yaml.startswith('- history: 1')


def test_numeric_arrays_decode_to_numpy():
    _, message = next(open_bag(FIXTURES / 'cdr_test').decoded('/array_topic'))
    assert isinstance(message.float64_values, np.ndarray) and message.float64_values.dtype == np.float64


@pytest.mark.parametrize('stamps_ms', [
    [0, 2, 1, 3, 5, 4, 6, 8, 7, 9] * 1 + list(range(10, 60)),       # disorder inside chunks, chunks in time order
    list(range(30, 60)) + list(range(0, 30)) + [15, 15, 45],          # chunks overlapping in time, ties
], ids=['chunks-in-order', 'chunks-overlapping'])
def test_messages_come_in_mcap_s_log_time_order_with_ties_in_file_order(tmp_path, stamps_ms):
    """Chunk by chunk where the chunks follow one another in time, mcap's own heap otherwise:
    either way the order mcap's reader gives with log_time_order=True."""
    from mcap.reader import make_reader
    with BagWriter(tmp_path / 'b', {}, chunk_size=256) as bag:
        bag.add_channel('/a', 'builtin_interfaces/msg/Time')
        bag.add_channel('/b', 'builtin_interfaces/msg/Time')
        for i, t in enumerate(stamps_ms):
            bag.write('/a' if i % 3 else '/b', t * 1_000_000, {'sec': i, 'nanosec': t})
    mine = [(m.channel.topic, m.log_time_ns, m.data) for m in open_bag(tmp_path / 'b').messages()]
    with open(next((tmp_path / 'b').glob('*.mcap')), 'rb') as stream:
        reader = make_reader(stream)
        chunks = reader.get_summary().chunk_indexes
        theirs = [(c.topic, m.log_time, bytes(m.data)) for _, c, m in reader.iter_messages(log_time_order=True)]
    assert len(chunks) > 3 and mine == theirs
    assert [t for _, t, _ in mine] == sorted(t * 1_000_000 for t in stamps_ms)


@pytest.mark.parametrize('name', ['dm_simulator_gait', 'force5_patellofemoral'])
def test_a_held_bag_serves_the_messages_the_file_gives(name):
    """Bag.held(): read once into memory, the same messages in the same order, by topic too."""
    bag = open_bag(Path('bags') / name)
    held = bag.held()
    fields = lambda m: (m.channel.topic, m.log_time_ns, m.publish_time_ns, m.data, m.index)  # noqa: E731
    assert [fields(m) for m in held.messages()] == [fields(m) for m in bag.messages()]
    topic = bag.channels[0].topic
    assert [fields(m) for m in held.messages([topic])] == [fields(m) for m in bag.messages([topic])]
    assert held.metadata == bag.metadata and held.message_count == bag.message_count


@pytest.mark.parametrize('crcs', [True, False])
def test_a_bag_written_without_checksums_reads_the_same_in_every_reader(tmp_path, crcs):
    """The recorder writes outputs.mcap without chunk checksums (BagWriter crcs=False): the chunks
    say 0 (not computed), and rosbags, mcap_ros2 and ours read it as the checksummed file."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader
    path = tmp_path / ('crc' if crcs else 'plain')
    with BagWriter(path, {'subject': 'x'}, chunk_size=4096, crcs=crcs) as bag:
        bag.add_channel('/knee_sim/contact/tibia/summary', 'diagnostic_msgs/msg/KeyValue')
        for i in range(50):
            bag.write('/knee_sim/contact/tibia/summary', 1_000_000 * (i + 1), {'key': f'frame {i}', 'value': 'x' * 200})
    with open(bag.mcap_path, 'rb') as stream:
        chunk_crcs = [r.uncompressed_crc for r in StreamReader(stream, emit_chunks=True).records if isinstance(r, Chunk)]
    assert len(chunk_crcs) > 1
    assert (0 not in chunk_crcs) if crcs else set(chunk_crcs) == {0}
    mine = ours(path)
    assert _raw(with_rosbags(path)) == _raw(mine) == _raw(with_mcap_ros2(path))
    assert len(mine['/knee_sim/contact/tibia/summary']) == 50
