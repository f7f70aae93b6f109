"""The raw CDR of the per-step Mesh and Marker reads back through rclpy exactly as built."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from shape_msgs.msg import Mesh
from visualization_msgs.msg import Marker

from knee_sim_ros.messages.fast_cdr import marker_cdr, mesh_cdr


def test_mesh_round_trips_through_rclpy():
    rng = np.random.default_rng(1)
    vertices, faces = rng.random((50, 3)), rng.integers(0, 50, (30, 3))
    back = deserialize_message(mesh_cdr(vertices, faces), Mesh)
    np.testing.assert_array_equal([list(t.vertex_indices) for t in back.triangles], faces)
    np.testing.assert_array_equal([[p.x, p.y, p.z] for p in back.vertices], vertices)


@pytest.mark.parametrize('count', [0, 1, 7, 30])
@pytest.mark.parametrize('frame', ['tibial_insert', 'patella', 'a_longer_frame_name'])
def test_marker_round_trips_with_every_other_field_kept(count, frame):
    rng = np.random.default_rng(count)
    points, colours = rng.random((count, 3)), rng.random((count, 4)).astype(np.float32)
    marker = Marker(ns=f'{frame}/damage', id=3, type=Marker.TRIANGLE_LIST, text='label', mesh_resource='x.stl')
    marker.header.frame_id, marker.header.stamp.sec = frame, 17
    marker.scale.x, marker.pose.orientation.w, marker.color.a, marker.frame_locked = 1.0, 1.0, 0.5, True
    back = deserialize_message(marker_cdr(marker, points, colours), Marker)
    assert (back.ns, back.id, back.type, back.text, back.mesh_resource) == \
        (f'{frame}/damage', 3, Marker.TRIANGLE_LIST, 'label', 'x.stl')
    assert (back.header.frame_id, back.header.stamp.sec, back.scale.x, back.pose.orientation.w, back.color.a,
            back.frame_locked) == (frame, 17, 1.0, 1.0, 0.5, True)
    np.testing.assert_array_equal(np.reshape([[p.x, p.y, p.z] for p in back.points], (-1, 3)), points)
    np.testing.assert_array_equal(np.reshape([[c.r, c.g, c.b, c.a] for c in back.colors], (-1, 4)).astype(np.float32),
                                  colours)


def _layouts():
    """The element and damage clouds' layouts, one all float64 and one of every PointField datatype."""
    from knee_sim_ros.nodes.contact_node import ELEMENT_POINT
    from knee_sim_ros.nodes.wear_node import DAMAGE_POINT
    from knee_wear_core.bagio import clouds
    every = clouds.packed([(f'f{d}', d) for d in (clouds.FLOAT64, clouds.INT8, clouds.UINT8, clouds.INT16,
                                                  clouds.UINT16, clouds.INT32, clouds.UINT32, clouds.FLOAT32)])
    return [ELEMENT_POINT, DAMAGE_POINT, clouds.packed([(n, clouds.FLOAT64) for n in ('x', 'pressure')]), every]


def _columns(point, count, rng):
    """Random values each exactly representable in its field's type."""
    out = {}
    for name in point.names:
        dtype = point.fields[name][0]
        if dtype.kind == 'f':
            out[name] = rng.normal(size=count).astype(dtype)
        else:
            info = np.iinfo(dtype)
            out[name] = rng.integers(info.min, info.max, count, endpoint=True, dtype=dtype.newbyteorder('='))
    return out


@pytest.mark.parametrize('layout', range(4), ids=['elements', 'damage', 'float64', 'every_datatype'])
def test_cloud_round_trips_through_rclpy_as_conversions_cloud_builds_it(layout):
    from sensor_msgs.msg import PointCloud2

    from knee_sim_ros.messages.conversions import cloud, cloud_fields
    from knee_sim_ros.messages.fast_cdr import RawCloud, cloud_cdr
    from knee_wear_core.bagio import clouds
    point = _layouts()[layout]
    rng = np.random.default_rng(3)
    for frame, count in [('tibial_insert', 0), ('patella', 1), ('ab', 57)]:
        fields = _columns(point, count, rng)
        built = cloud_cdr(frame, 1_234_567_891_234, clouds.records(fields, point))
        back = deserialize_message(built, PointCloud2)
        assert back == cloud(frame, 1_234_567_891_234, fields, point)
        assert back.point_step == point.itemsize == sum(point.fields[n][0].itemsize for n in point.names)
        for got in (cloud_fields(back), cloud_fields(RawCloud(built))):
            assert list(got) == list(point.names)
            for name, values in fields.items():
                assert got[name].dtype == values.dtype, name
                np.testing.assert_array_equal(got[name], values)


def test_element_and_damage_points_carry_each_field_at_its_precision():
    """88 bytes a loaded element before (eleven float64), 60 now; the float64 fields 8-byte aligned."""
    from knee_sim_ros.nodes.contact_node import ELEMENT_POINT
    from knee_sim_ros.nodes.wear_node import DAMAGE_POINT
    from knee_wear_core.bagio.clouds import FLOAT32, FLOAT64, UINT32, point_fields
    assert ELEMENT_POINT.itemsize == 60 and DAMAGE_POINT.itemsize == 40
    types = {name: datatype for name, _, datatype in point_fields(ELEMENT_POINT) + point_fields(DAMAGE_POINT)}
    for name in ('pressure', 'sliding_velocity_x', 'sliding_velocity_y', 'sliding_velocity_z', 'wear_depth',
                 'creep', 'damage'):
        assert types[name] == FLOAT64, name
    assert [types[n] for n in ('index', 'cycle', 'step')] == [UINT32] * 3
    assert [types[n] for n in ('x', 'y', 'z', 'area', 'sliding_velocity')] == [FLOAT32] * 5
    for point in (ELEMENT_POINT, DAMAGE_POINT):
        assert all(offset % 8 == 0 for _, offset, datatype in point_fields(point) if datatype == FLOAT64)


def test_element_columns_write_each_point_as_its_fields_one_by_one_would():
    """The three opaque blocks per point hold every field where ELEMENT_POINT puts it: the clouds
    equal records built field by field from the loaded entries, frame by frame, in index order."""
    from types import SimpleNamespace

    from knee_sim_ros.nodes.contact_node import ELEMENT_POINT, element_columns
    from knee_wear_core.bagio import clouds
    rng = np.random.default_rng(4)
    frames, n = 5, 37
    elements = SimpleNamespace(centres_mm=rng.normal(0, 20, (n, 3)), areas_mm2=rng.uniform(0.1, 2, n))
    pressure = np.where(rng.random((frames, n)) < 0.4, rng.uniform(0.01, 9, (frames, n)), 0.0)
    pressure[2] = 0.0   # a frame with nothing loaded
    velocity = rng.normal(0, 30, (frames, n, 3))
    edges, data = element_columns(elements, pressure, velocity, 7)
    assert data.dtype == ELEMENT_POINT and len(edges) == frames + 1
    for i in range(frames):
        rows = np.flatnonzero(pressure[i] > 0)
        v = velocity[i, rows] * 1e-3
        want = clouds.records({'x': elements.centres_mm[rows, 0] * 1e-3, 'y': elements.centres_mm[rows, 1] * 1e-3,
                               'z': elements.centres_mm[rows, 2] * 1e-3, 'area': elements.areas_mm2[rows] * 1e-6,
                               'pressure': pressure[i, rows] * 1e6, 'sliding_velocity_x': v[:, 0],
                               'sliding_velocity_y': v[:, 1], 'sliding_velocity_z': v[:, 2],
                               'sliding_velocity': np.sqrt((v * v).sum(axis=1)), 'index': rows,
                               'cycle': np.full(len(rows), 7)}, ELEMENT_POINT)
        got = data[edges[i]:edges[i + 1]]
        for name in ELEMENT_POINT.names:
            np.testing.assert_allclose(got[name], want[name], rtol=1e-6 if want[name].dtype == np.float32 else 1e-15,
                                       err_msg=f'frame {i} {name}')
        assert len(got) == len(rows)


def _independent_columns(msg) -> dict:
    """A decoded PointCloud2's fields read with a strided view per field, by PointField's table."""
    codes = {1: 'i1', 2: 'u1', 3: 'i2', 4: 'u2', 5: 'i4', 6: 'u4', 7: 'f4', 8: 'f8'}
    data, count = np.frombuffer(bytes(msg.data), np.uint8), msg.width * msg.height
    order = '>' if msg.is_bigendian else '<'
    return {f.name: np.ndarray((count,), order + codes[f.datatype], data, f.offset, (msg.point_step,))
            for f in msg.fields}


def test_cloud_bytes_read_back_the_same_through_rosbags_and_mcap_ros2():
    """The writer's bytes of the element layout, decoded by two CDR readers that are not ours."""
    from mcap.records import Schema
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.typesys import Stores, get_typestore

    from knee_sim_ros.messages.fast_cdr import cloud_cdr
    from knee_sim_ros.messages.msg_definitions import definition
    from knee_sim_ros.nodes.contact_node import ELEMENT_POINT
    from knee_wear_core.bagio import clouds
    fields = _columns(ELEMENT_POINT, 41, np.random.default_rng(8))
    built = cloud_cdr('femur', 3_000_000_005, clouds.records(fields, ELEMENT_POINT))
    schema = Schema(id=1, name='sensor_msgs/msg/PointCloud2', encoding='ros2msg',
                    data=definition('sensor_msgs/msg/PointCloud2').encode())
    decoded = [get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(built, 'sensor_msgs/msg/PointCloud2'),
               DecoderFactory().decoder_for('cdr', schema)(built)]
    for msg in decoded:
        assert [(f.name, f.offset, f.datatype, f.count) for f in msg.fields] == \
            [(name, offset, datatype, 1) for name, offset, datatype in clouds.point_fields(ELEMENT_POINT)]
        assert (msg.point_step, msg.width, msg.header.frame_id) == (60, 41, 'femur')
        for name, values in _independent_columns(msg).items():
            np.testing.assert_array_equal(values, fields[name], err_msg=name)


def test_a_big_endian_cloud_of_mixed_datatypes_is_read_by_name_and_offset():
    """Fields out of offset order, a gap between them, big-endian: read as a sensor would send it."""
    from sensor_msgs.msg import PointCloud2, PointField

    from knee_sim_ros.messages.conversions import checked_fields
    point = np.dtype({'names': ['index', 'pressure', 'x'], 'formats': ['>u4', '>f8', '>f4'],
                      'offsets': [12, 0, 20], 'itemsize': 28})
    data = np.zeros(3, point)
    data['index'], data['pressure'], data['x'] = [1, 4, 6], [1.5e6, 2.25e6, 3.0e6], [0.25, -0.5, 0.125]
    msg = PointCloud2(height=1, width=3, is_bigendian=True, point_step=28, row_step=84, data=data.tobytes(),
                      fields=[PointField(name='x', offset=20, datatype=PointField.FLOAT32, count=1),
                              PointField(name='pressure', offset=0, datatype=PointField.FLOAT64, count=1),
                              PointField(name='index', offset=12, datatype=PointField.UINT32, count=1)])
    got = checked_fields(msg, ('pressure', 'x'), 8, indexed=True)
    np.testing.assert_array_equal(got['index'], [1, 4, 6])
    np.testing.assert_array_equal(got['pressure'], [1.5e6, 2.25e6, 3.0e6])
    np.testing.assert_array_equal(got['x'], [0.25, -0.5, 0.125])
    assert got['index'].dtype == np.uint32 and got['pressure'].dtype == np.float64


@pytest.mark.parametrize('change, message', [
    ({'datatype': 9}, "field 'pressure' has datatype 9"),
    ({'offset': 6}, r"field 'pressure' \(8 bytes at offset 6\) overruns the point_step of 12"),
    ({'count': 3}, "field 'pressure' has count 3"),
    ({'name': 'index'}, "field 'index' is given twice")])
def test_a_malformed_cloud_is_refused_naming_the_topic_and_the_field(change, message):
    from sensor_msgs.msg import PointCloud2, PointField

    from knee_sim_ros.messages.conversions import checked_fields
    from knee_sim_ros.messages.fast_cdr import RawCloud
    from knee_wear_core.errors import InputError
    from rclpy.serialization import serialize_message
    pressure = dict(name='pressure', offset=0, datatype=PointField.FLOAT64, count=1) | change
    msg = PointCloud2(height=1, width=2, point_step=12, row_step=24, data=bytes(24),
                      fields=[PointField(**pressure), PointField(name='index', offset=8, datatype=6, count=1)])
    for read in (msg, RawCloud(serialize_message(msg))):
        with pytest.raises(InputError, match='/knee_sim/contact/tibia/elements: ' + message):
            checked_fields(read, ('pressure',), 4, indexed=True, where='/knee_sim/contact/tibia/elements')


def test_a_cloud_whose_data_is_not_its_points_or_whose_index_is_fractional_is_refused():
    from sensor_msgs.msg import PointCloud2, PointField

    from knee_sim_ros.messages.conversions import checked_fields, cloud
    from knee_wear_core.errors import InputError
    short = PointCloud2(height=1, width=3, point_step=8, row_step=24, data=bytes(20),
                        fields=[PointField(name='pressure', offset=0, datatype=PointField.FLOAT64, count=1)])
    with pytest.raises(InputError, match='topic: 20 bytes of data for 3 points of 8 bytes'):
        checked_fields(short, ('pressure',), 3, where='topic')
    fractional = cloud('s', 1, {'pressure': np.ones(2), 'index': np.array([1.0, 2.5])})
    with pytest.raises(InputError, match="field 'index' holds values that are not whole numbers"):
        checked_fields(fractional, ('pressure',), 4, indexed=True)


def test_raw_cloud_reads_what_rclpy_writes():
    from rclpy.serialization import serialize_message

    from knee_sim_ros.messages.conversions import checked_fields, cloud
    from knee_sim_ros.messages.fast_cdr import RawCloud
    fields = {'pressure': np.arange(4.0), 'index': np.array([3.0, 1.0, 0.0, 7.0]), 'cycle': np.zeros(4)}
    raw = RawCloud(serialize_message(cloud('tibial_insert', 5_000_000_007, fields)))
    assert (raw.stamp_ns, raw.frame_id, raw.width, raw.height) == (5_000_000_007, 'tibial_insert', 4, 1)
    read = checked_fields(raw, ('pressure', 'cycle'), 8, indexed=True)
    np.testing.assert_array_equal(read['index'], fields['index'])


@pytest.mark.parametrize('cut', [3, 20, 60])
def test_a_truncated_cloud_is_refused_with_a_reason(cut):
    from rclpy.serialization import serialize_message

    from knee_sim_ros.messages.conversions import cloud
    from knee_sim_ros.messages.fast_cdr import RawCloud
    from knee_wear_core.errors import InputError
    data = serialize_message(cloud('tibial_insert', 1, {'pressure': np.ones(5)}))
    with pytest.raises(InputError):
        RawCloud(data[:cut])


def test_diagnostic_array_round_trips_through_rclpy():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from knee_sim_ros.messages.fast_cdr import diagnostic_array_cdr
    statuses = [(0, 'tibial_insert/total', 'contact', 'tibial_insert', [('frame', '3'), ('total_force_n', '1999.5')]),
                (0, 'tibial_insert/medial', 'no contact', 'tibial_insert', []),
                (2, 'x/y', 'é', 'h', [('k', '')])]
    back = deserialize_message(diagnostic_array_cdr('tibial_insert', 5_000_000_123, statuses), DiagnosticArray)
    expected = DiagnosticArray()
    expected.header.frame_id, expected.header.stamp.sec, expected.header.stamp.nanosec = 'tibial_insert', 5, 123
    expected.status = [DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=hardware,
                                        values=[KeyValue(key=k, value=v) for k, v in values])
                       for level, name, message, hardware, values in statuses]
    assert back == expected


def test_joint_state_reader_gives_rclpy_s_channels_for_every_shipped_sample():
    from sensor_msgs.msg import JointState

    from knee_sim_ros.messages.fast_cdr import JointStateReader
    from knee_wear_core.bagio import open_bag
    from knee_wear_core.bagio.samples import actuator_channels, stamp_ns
    read = JointStateReader()
    for raw in open_bag('bags/dm_simulator_gait').messages(['/knee_sim/actuators']):
        msg = deserialize_message(raw.data, JointState)
        t_ns, names, positions, efforts = read(raw.data)
        assert t_ns == stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        assert actuator_channels(names, positions, efforts) == actuator_channels(msg.name, msg.position, msg.effort)


def test_joint_state_reader_follows_changed_names_and_refuses_short_bytes():
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from knee_sim_ros.messages.fast_cdr import JointStateReader
    from knee_wear_core.errors import InputError
    read = JointStateReader()
    first = JointState(name=['flexion', 'axial_force'], position=[0.5, float('nan')], effort=[float('nan'), 900.0])
    second = JointState(name=['ap_translation'], position=[0.002], velocity=[0.1], effort=[float('nan')])
    assert read(serialize_message(first))[1] == ('flexion', 'axial_force')
    _, names, positions, _ = read(serialize_message(second))
    assert names == ('ap_translation',) and list(positions) == [0.002]
    with pytest.raises(InputError):
        read(serialize_message(first)[:30])
    # a refused sample leaves the names of the last good one: the next good sample reads right
    assert read(serialize_message(first))[1] == ('flexion', 'axial_force')
    with pytest.raises(InputError):
        read(serialize_message(second)[:24])
    _, names, positions, _ = read(serialize_message(first))
    assert names == ('flexion', 'axial_force') and positions[0] == 0.5


def test_joint_states_read_in_batches_give_what_one_by_one_gives():
    """Every shipped sample, in batches of 100 as the contact node reads them, and a batch that
    changes names and array lengths midway (a new run starts there)."""
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    from knee_sim_ros.messages.fast_cdr import JointStateReader
    from knee_wear_core.bagio import open_bag
    from knee_wear_core.bagio.samples import actuator_channels, actuator_values
    samples = [bytes(raw.data) for raw in open_bag('bags/dm_simulator_gait').messages(['/knee_sim/actuators'])]
    nan = float('nan')
    samples[7:7] = [serialize_message(JointState(name=['flexion', 'axial_force'], position=[0.1 * i, nan],
                                                 effort=[nan, 800.0 + i])) for i in range(3)]
    samples[9:9] = [serialize_message(JointState(name=['flexion'], position=[0.25], velocity=[1.0, 2.0]))]
    one_by_one = [(t, actuator_channels(names, p, e)) for t, names, p, e in map(JointStateReader(), samples)]
    read, batched = JointStateReader(), []
    for start in range(0, len(samples), 100):
        for stamps, names, positions, efforts in read.many(samples[start:start + 100]):
            values = actuator_values(len(names), positions, efforts)
            batched += [(t, dict(zip(names, row))) for t, row in zip(stamps.tolist(), values.tolist())]
    assert [t for t, _ in batched] == [t for t, _ in one_by_one]
    for (_, mine), (_, theirs) in zip(batched, one_by_one):
        assert mine.keys() == theirs.keys()
        assert np.array_equal(list(mine.values()), list(theirs.values()), equal_nan=True)


def test_wrench_and_transform_bytes_read_back_as_rclpy_s_messages():
    """Same length as rclpy's bytes and the same message read back (rclpy leaves its alignment
    padding unwritten, so the padding bytes themselves may differ)."""
    from geometry_msgs.msg import TransformStamped, WrenchStamped
    from rclpy.serialization import serialize_message

    from knee_sim_ros.messages.conversions import pose_mm_to_transform, pose_mm_to_transform_cdr
    from knee_sim_ros.messages.fast_cdr import wrench_cdr
    from knee_wear_core.geometry.transforms import axis_angle_matrix
    rng = np.random.default_rng(3)
    for frame, t_ns in [('tibial_insert', 1_700_000_000_123_456_789), ('ab', 5), ('femoral_component', 0)]:
        force, torque = rng.normal(size=3) * 1e3, rng.normal(size=3)
        expected = WrenchStamped()
        expected.header.frame_id, expected.header.stamp.sec, expected.header.stamp.nanosec = frame, *divmod(t_ns, 10**9)
        e = expected.wrench
        e.force.x, e.force.y, e.force.z = (float(v) for v in force)
        e.torque.x, e.torque.y, e.torque.z = (float(v) for v in torque)
        mine = wrench_cdr(frame, t_ns, force, torque)
        assert len(mine) == len(serialize_message(expected)) and deserialize_message(mine, WrenchStamped) == expected
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = axis_angle_matrix(rng.normal(size=3), 0.4), rng.normal(size=3) * 40
        for child in ('femoral_component', 'x'):
            expected = pose_mm_to_transform(pose, frame, child, t_ns)
            mine = pose_mm_to_transform_cdr(pose, frame, child, t_ns)
            assert len(mine) == len(serialize_message(expected))
            assert deserialize_message(mine, TransformStamped) == expected


def test_raw_clouds_of_alternating_layouts_read_right_and_cloud_cdr_twice_gives_the_same_bytes():
    """The field lists are cached by their bytes: element and damage clouds of frames of other
    name lengths, read in turn, must each give rclpy's fields, and a second build the same bytes."""
    from sensor_msgs.msg import PointCloud2

    from knee_sim_ros.messages.conversions import cloud, cloud_fields
    from knee_sim_ros.messages.fast_cdr import RawCloud, cloud_cdr
    from knee_wear_core.bagio import clouds
    rng = np.random.default_rng(5)
    element, damage, _, every = _layouts()
    layouts = [('tibial_insert', element), ('patella', damage), ('ab', element), ('tibial_insert', every),
               ('patella', clouds.packed([(n, clouds.FLOAT64) for n in ('creep', 'wear_depth', 'step')]))]
    for _ in range(2):
        for frame, point in layouts:
            values = _columns(point, 9, rng)
            built = cloud_cdr(frame, 7_000_000_001, clouds.records(values, point))
            assert deserialize_message(built, PointCloud2) == cloud(frame, 7_000_000_001, values, point)
            assert built == cloud_cdr(frame, 7_000_000_001, clouds.records(values, point))
            read = RawCloud(built)
            assert [f.name for f in read.fields] == list(point.names) and read.frame_id == frame
            for name, got in cloud_fields(read).items():
                np.testing.assert_array_equal(got, values[name])


def test_an_index_out_of_order_or_repeated_is_refused_and_one_out_of_order_is_taken():
    from knee_sim_ros.messages.conversions import checked_fields, cloud
    from knee_wear_core.errors import InputError
    shuffled = {'pressure': np.ones(3), 'index': np.array([4.0, 1.0, 2.0])}
    assert list(checked_fields(cloud('s', 1, shuffled), ('pressure',), 8, indexed=True)['index']) == [4.0, 1.0, 2.0]
    repeated = {'pressure': np.ones(3), 'index': np.array([4.0, 1.0, 4.0])}
    with pytest.raises(InputError, match='repeated'):
        checked_fields(cloud('s', 1, repeated), ('pressure',), 8, indexed=True)


def test_transform_reader_gives_rclpy_s_stamp_and_floats_for_every_shipped_pose_and_refuses_short_bytes():
    """The contact node reads its pose streams raw: each shipped fluoroscopy sample, and ones with
    frame names of every length (every alignment of the floats), give what rclpy's message holds."""
    from geometry_msgs.msg import TransformStamped
    from rclpy.serialization import serialize_message

    from knee_sim_ros.messages.fast_cdr import read_transform
    from knee_wear_core.bagio import open_bag
    from knee_wear_core.errors import InputError
    samples = [raw.data for bag in ('dm_fluoro_gait', 'lenhart2015_natural_gait') for raw in open_bag(f'bags/{bag}').messages()
               if raw.channel.topic.startswith('/knee_sim/fluoroscopy')]
    rng = np.random.default_rng(5)
    for length in range(9):
        msg = TransformStamped()
        msg.header.frame_id, msg.child_frame_id = 'f' * length, 'c' * (8 - length)
        msg.header.stamp.sec, msg.header.stamp.nanosec = 1_700_000_000 + length, 999_999_999 - length
        t, r = msg.transform.translation, msg.transform.rotation
        t.x, t.y, t.z, r.x, r.y, r.z, r.w = (float(v) for v in rng.normal(size=7))
        samples.append(serialize_message(msg))
    assert len(samples) > 500
    for data in samples:
        msg = deserialize_message(data, TransformStamped)
        t, r = msg.transform.translation, msg.transform.rotation
        assert read_transform(data) == (msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                                        (t.x, t.y, t.z), (r.x, r.y, r.z, r.w))
    for cut in (3, 20, len(samples[0]) - 1):
        with pytest.raises(InputError, match='TransformStamped'):
            read_transform(samples[0][:cut])
