"""replay_node's contract, launch-free: real rclpy, real DDS on loopback, a bag made in the test."""
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rcl_interfaces.msg import Parameter as ParameterMsg, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rosgraph import parameters, ros_context, spin_until
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger

from knee_sim_ros.nodes.replay_node import ReplayNode
from knee_wear_core.bagio import BagWriter, open_bag

FIXTURES = Path(__file__).parent / 'fixtures' / 'rosbag2'
T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """/fast at 1 kHz (1000 messages) and /slow at 100 Hz over one second."""
    path = tmp_path_factory.mktemp('bags') / 'test_bag'
    with BagWriter(path, {'activity': 'test'}) as out:
        out.add_channel('/fast', 'std_msgs/msg/String', definition='string data\n')
        out.add_channel('/slow', 'std_msgs/msg/String', definition='string data\n')
        for i in range(1000):
            out.write('/fast', T0 + i * 1_000_000, {'data': f'fast {i}'})
            if i % 10 == 0:
                out.write('/slow', T0 + i * 1_000_000 + 500, {'data': f'slow {i // 10}'})
    return path


class Recorder:
    """Raw subscriptions that keep (receive wall ns, bytes) per topic."""

    def __init__(self, context, executor, nodes, topics, qos=1000):
        self.node = Node('recorder', context=context)
        nodes.append(self.node)
        executor.add_node(self.node)
        self.got = {t: [] for t in topics}
        for topic in topics:
            self.node.create_subscription(String, topic, self._keep(topic), qos, raw=True)

    def _keep(self, topic):
        return lambda data: self.got[topic].append((time.time_ns(), bytes(data)))

    def count(self):
        return sum(len(v) for v in self.got.values())


SETTLE_NS = 2_000_000_000
"""From now to a replay's start: its nodes are made and discovery settles first. 0.8 s was too
little on a slow 2-core VM, where making the node took longer and the first messages left 0.73 s
late."""


def start_replay(context, executor, nodes, bag, **values):
    values.setdefault('start_time_ns', time.time_ns() + SETTLE_NS)
    node = ReplayNode(context=context, parameter_overrides=parameters(bag=str(bag), **values))
    nodes.append(node)
    executor.add_node(node)
    return node, values['start_time_ns']


def recorded(bag_path, topic):
    return [(m.log_time_ns, m.data) for m in open_bag(bag_path).messages([topic])]


def lateness_ms(received, recorded_msgs, start_ns, rate=1.0):
    scheduled = np.array([start_ns + (t - T0) / rate for t, _ in recorded_msgs])
    return (np.array([r for r, _ in received]) - scheduled) / 1e6


def test_plays_every_message_in_order_with_its_bytes_on_time(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/fast', '/slow'])
        replay, start = start_replay(context, executor, nodes, bag)
        assert spin_until(executor, lambda: replay.finished.is_set() and recorder.count() == 1100, 15)
        for topic in ('/fast', '/slow'):
            assert [data for _, data in recorder.got[topic]] == [data for _, data in recorded(bag, topic)]
        late = lateness_ms(recorder.got['/fast'], recorded(bag, '/fast'), start)
        publish = np.array(replay.stats) / 1e6
        print(f'1 kHz replay: publish error median {np.median(publish):.4f} ms, p99 {np.percentile(publish, 99):.4f} ms; '
              f'receive lateness median {np.median(late):.3f} ms, p99 {np.percentile(late, 99):.3f} ms')
        assert np.all(publish >= 0) and np.all(late >= 0)
        # medians only: the tail is this VM's (a bare sleep loop stalls up to 150 ms); bench/replay.py reports
        # it. Arrival is the replay's lateness plus the time this test's own Python reader takes, which on a
        # slow VM falls behind a 1 kHz stream (a median of 28 ms seen). The publishing itself: medians of
        # 0.02-0.04 ms on a fast day, 0.79-1.06 ms on a slow one (its Python three times slower)
        assert np.median(publish) < 5.0 and np.median(late) < 100.0


def test_rate_scales_the_schedule(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/fast'])
        replay, start = start_replay(context, executor, nodes, bag, rate=4.0, topics=['/fast'])
        assert spin_until(executor, lambda: replay.finished.is_set() and recorder.count() == 1000, 15)
        # the node's schedule runs at a quarter of bag time, and it never publishes early; the
        # messages' arrival spans about 0.25 s, and under 1 s, which at rate 1 it cannot (a loaded
        # machine's stalls and a lagging reader allowed: 0.65 s seen with the other core busy)
        first_ns = recorded(bag, '/fast')[0][0]
        assert replay.clock.wall_at(first_ns + 1_000_000_000) - replay.clock.wall_at(first_ns) == 250_000_000
        first, last = recorder.got['/fast'][0][0], recorder.got['/fast'][-1][0]
        assert 0.2 < (last - first) / 1e9 < 1.0
        assert min(replay.stats) >= 0  # never before its scaled schedule (how late is the VM's: see above)


def test_topic_filter_and_remap(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/fast', '/renamed'])
        replay, _ = start_replay(context, executor, nodes, bag, topics=['/slow'], remap=['/slow:=/renamed'], rate=5.0)
        assert spin_until(executor, lambda: replay.finished.is_set() and recorder.count() == 100, 15)
        spin_until(executor, lambda: False, 0.2)
        assert recorder.got['/fast'] == []
        assert [d for _, d in recorder.got['/renamed']] == [d for _, d in recorded(bag, '/slow')]


def test_unknown_topic_in_filter_is_refused(bag):
    from knee_wear_core.errors import InputError
    with ros_context() as (context, executor, nodes):
        with pytest.raises(InputError, match='/nope'):
            start_replay(context, executor, nodes, bag, topics=['/nope'])


def test_start_offset_and_playback_duration(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/fast'])
        replay, _ = start_replay(context, executor, nodes, bag, topics=['/fast'], start_offset=0.5,
                                 playback_duration=0.2, rate=2.0)
        assert spin_until(executor, lambda: replay.finished.is_set(), 15)
        spin_until(executor, lambda: recorder.count() == 201, 2)
        expected = [d for t, d in recorded(bag, '/fast') if T0 + 500_000_000 <= t <= T0 + 700_000_000]
        assert [d for _, d in recorder.got['/fast']] == expected


def test_loops_play_the_bag_again_after_the_first_pass(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/slow'])
        replay, start = start_replay(context, executor, nodes, bag, topics=['/slow'], loop=True, loops=3, rate=4.0)
        assert spin_until(executor, lambda: replay.finished.is_set() and recorder.count() == 300, 15)
        assert [d for _, d in recorder.got['/slow']] == [d for _, d in recorded(bag, '/slow')] * 3
        times = np.array([r for r, _ in recorder.got['/slow']])
        # the second pass follows at once: a pause of a whole pass (0.25 s at this rate) or of the start
        # offset would show here; the received spacing around it (2.5 ms) jitters by tens of ms on a loaded VM
        assert times[100] - times[99] < 0.1e9


def call(executor, node, srv_type, name, request):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(request)
    assert spin_until(executor, future.done, 5)
    return future.result()


def parameter(name, value):
    if isinstance(value, float):
        return ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
    return ParameterMsg(name=name, value=ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value))


def test_start_paused_play_next_resume_pause_toggle(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/slow'])
        replay, _ = start_replay(context, executor, nodes, bag, topics=['/slow'], start_paused=True)
        spin_until(executor, lambda: False, 1.2)
        assert recorder.count() == 0
        for _ in range(3):
            assert call(executor, recorder.node, Trigger, '/replay_node/play_next', Trigger.Request()).success
        assert spin_until(executor, lambda: recorder.count() == 3, 5)
        assert [d for _, d in recorder.got['/slow']] == [d for _, d in recorded(bag, '/slow')[:3]]
        assert call(executor, recorder.node, Trigger, '/replay_node/toggle_paused', Trigger.Request()).success
        spin_until(executor, lambda: recorder.count() >= 20, 5)
        assert call(executor, recorder.node, Trigger, '/replay_node/pause', Trigger.Request()).success
        spin_until(executor, lambda: False, 0.1)
        held = recorder.count()
        spin_until(executor, lambda: False, 0.4)
        assert recorder.count() == held and 3 < held < 100
        assert call(executor, recorder.node, Trigger, '/replay_node/resume', Trigger.Request()).success
        assert spin_until(executor, lambda: replay.finished.is_set() and recorder.count() == 100, 10)
        assert [d for _, d in recorder.got['/slow']] == [d for _, d in recorded(bag, '/slow')]


def test_set_rate_and_seek_services(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/slow'])
        replay, _ = start_replay(context, executor, nodes, bag, topics=['/slow'], start_paused=True)
        request = SetParameters.Request(parameters=[parameter('rate', 10.0)])
        assert call(executor, recorder.node, SetParameters, '/replay_node/set_rate', request).results[0].successful
        assert replay.clock.rate == 10.0 and replay.get_parameter('rate').value == 10.0
        bad = SetParameters.Request(parameters=[parameter('rate', -1.0)])
        assert not call(executor, recorder.node, SetParameters, '/replay_node/set_rate', bad).results[0].successful
        seek = SetParameters.Request(parameters=[parameter('offset_s', 0.9)])
        assert call(executor, recorder.node, SetParameters, '/replay_node/seek', seek).results[0].successful
        call(executor, recorder.node, Trigger, '/replay_node/resume', Trigger.Request())
        assert spin_until(executor, lambda: replay.finished.is_set(), 5)
        spin_until(executor, lambda: recorder.count() == 10, 2)
        assert [d for _, d in recorder.got['/slow']] == [d for _, d in recorded(bag, '/slow')[90:]]


def test_clock_is_published_in_bag_time(bag):
    with ros_context() as (context, executor, nodes):
        listener = Node('clock_listener', context=context)
        nodes.append(listener)
        executor.add_node(listener)
        ticks = []
        listener.create_subscription(Clock, '/clock', lambda m: ticks.append(m.clock.sec * 10 ** 9 + m.clock.nanosec), 100)
        replay, _ = start_replay(context, executor, nodes, bag, topics=['/slow'], clock_frequency=50.0)
        assert spin_until(executor, replay.finished.is_set, 10)
        in_play = [t for t in ticks if t > T0]
        assert 30 < len(in_play) < 70  # 50 Hz over about 1 s
        assert np.all(np.diff(in_play) >= 0) and T0 <= in_play[0] and in_play[-1] <= T0 + 1_100_000_000


def test_qos_override_file(bag, tmp_path):
    overrides = tmp_path / 'qos.yaml'
    overrides.write_text('/slow:\n  reliability: best_effort\n  durability: volatile\n  depth: 5\n')
    with ros_context() as (context, executor, nodes):
        replay, _ = start_replay(context, executor, nodes, bag, topics=['/slow'], qos_profile_overrides_path=str(overrides))
        info = replay.get_publishers_info_by_topic('/slow')
        assert info and info[0].qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT


def test_two_instances_with_one_start_time_stay_in_step(bag):
    with ros_context() as (context, executor, nodes):
        recorder = Recorder(context, executor, nodes, ['/fast', '/slow'])
        start = time.time_ns() + SETTLE_NS
        first = ReplayNode(context=context, parameter_overrides=parameters(
            bag=str(bag), topics=['/fast'], start_time_ns=start, publish_experiment=False))
        second = ReplayNode(context=context, parameter_overrides=parameters(
            bag=str(bag), topics=['/slow'], start_time_ns=start, publish_experiment=False))
        for node in (first, second):
            nodes.append(node)
            executor.add_node(node)
        assert spin_until(executor, lambda: first.finished.is_set() and second.finished.is_set(), 15)
        spin_until(executor, lambda: recorder.count() == 1100, 3)
        fast = {d: r for r, d in recorder.got['/fast']}
        slow_late = lateness_ms(recorder.got['/slow'], recorded(bag, '/slow'), start)
        fast_late = lateness_ms(recorder.got['/fast'], recorded(bag, '/fast'), start)
        assert len(fast) == 1000
        # in step: one schedule, and each keeps to it (the arrivals add this test's Python reader, which on
        # a slow VM falls behind the 1 kHz stream and not the 100 Hz one: 67 ms apart seen)
        t = recorded(bag, '/slow')[-1][0]
        assert abs(first.clock.wall_at(t) - second.clock.wall_at(t)) < 1_000_000   # each anchors its own first message
        for node in (first, second):   # two replays share this process's interpreter: 2 ms medians seen
            assert np.all(np.array(node.stats) >= 0) and np.median(node.stats) / 1e6 < 5.0
        assert np.all(slow_late >= 0) and np.all(fast_late >= 0)


@pytest.mark.parametrize('name', ['talker', 'cdr_test', 'bag_with_topics_and_service_events'])
def test_real_rosbag2_fixtures_replay_byte_for_byte(name):
    path = FIXTURES / name
    bag = open_bag(path)
    with ros_context() as (context, executor, nodes):
        replay = ReplayNode(context=context, parameter_overrides=parameters(
            bag=str(path), rate=20.0, start_time_ns=time.time_ns() + SETTLE_NS))
        played = set(replay.publishers_by_topic)
        listener = Node('fixture_listener', context=context)
        nodes.extend([replay, listener])
        got = {t: [] for t in played}
        from knee_sim_ros.messages.ros_types import message_class
        for topic in played:
            cls = message_class(bag.channel(topic).type)
            listener.create_subscription(cls, topic, lambda d, t=topic: got[t].append(bytes(d)),
                                         QoSProfile(depth=1000), raw=True)
        executor.add_node(listener)
        executor.add_node(replay)
        expected = {t: [m.data for m in bag.messages([t])] for t in played}
        total = sum(len(v) for v in expected.values())
        assert spin_until(executor, lambda: replay.finished.is_set() and sum(map(len, got.values())) >= total, 20)
        assert got == expected
        assert total > 0
