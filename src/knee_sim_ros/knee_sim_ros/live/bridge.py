"""live_bridge: a running graph's topics served to Foxglove, for nodes started with `ros2 run`.

Topics are discovered every DISCOVER_S; each one whose type is installed is advertised with its
ros2msg definition. A topic is subscribed to (raw: the bytes as they crossed DDS) only while some
client subscribes to it, so a bridge nobody watches adds no reader to the graph. The reader's QoS
follows the topic's publishers as rosbag2's recorder does (all reliable -> reliable, all
transient_local -> transient_local). Without a /tf of the graph's own, the solved pose is served
as /tf and the surfaces in the opposing frame as /tf_static, as in `knee-sim run --live`.
"""
import re
import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from knee_wear_core.errors import InputError

from ..messages.msg_definitions import definition
from ..parameters.declared import declare
from ..parameters.pipeline import surface_topic
from ..messages.ros_types import message_class
from .server import DEFAULT_HOST, DEFAULT_PORT, LiveServer
from .tf import POSE_TOPIC, TF_STATIC_TOPIC, TF_TOPIC, TF_TYPE, forward, pose_frames, static_tf, tf_definition

DISCOVER_S = 1.0
_ELEMENTS = re.compile(re.escape(surface_topic('SURFACE', 'elements')).replace('SURFACE', '([^/]+)'))


class LiveBridge(Node):
    def __init__(self, **kwargs):
        super().__init__('live_bridge', **kwargs)
        host = declare(self, 'host', DEFAULT_HOST, 'address the WebSocket server listens on', read_only=True)
        port = declare(self, 'port', DEFAULT_PORT, 'its port (0: the system picks one)', 0, 65535, True)
        self.server = LiveServer(host, port, name='knee-sim live', on_wanted=self._on_wanted)
        self._wanted, self._readers, self._types, self._skipped = set(), {}, {}, set()
        self._tf = False            # /tf and /tf_static served from the solved pose
        self._sync = self.create_guard_condition(self._resubscribe)
        self.create_timer(DISCOVER_S, self._discover)
        self._discover()
        self.get_logger().info(f'live view: {self.server.url}')

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._types or topic in self._skipped:
                continue
            type_name = types[0]
            try:
                if message_class(type_name) is None:
                    raise InputError(f'type {type_name} is not installed')
                self.server.advertise(topic, type_name, definition(type_name), self._qos(topic).durability ==
                                      DurabilityPolicy.TRANSIENT_LOCAL)
            except InputError as error:
                self._skipped.add(topic)
                self.get_logger().warning(f'not serving {topic}: {error}')
                continue
            self._types[topic] = type_name
            if topic == POSE_TOPIC and TF_TOPIC not in self._types and not self._tf:
                self.server.advertise(TF_TOPIC, TF_TYPE, tf_definition())
                self.server.advertise(TF_STATIC_TOPIC, TF_TYPE, tf_definition(), latched=True)
                self._tf = True

    def _qos(self, topic: str) -> QoSProfile:
        offered = [info.qos_profile for info in self.get_publishers_info_by_topic(topic)]
        reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
        latched = bool(offered) and all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                          reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)

    def _on_wanted(self, topics: set) -> None:
        """On the server's thread: note the wish, and wake the executor to act on it."""
        self._wanted = set(topics)
        self._sync.trigger()

    def _resubscribe(self) -> None:
        wanted = {t for t in self._wanted if t in self._types}
        if self._tf and self._wanted & {TF_TOPIC, TF_STATIC_TOPIC}:
            wanted.add(POSE_TOPIC)
        for topic in set(self._readers) - wanted:
            self.destroy_subscription(self._readers.pop(topic))
        for topic in wanted - set(self._readers):
            self._readers[topic] = self.create_subscription(
                message_class(self._types[topic]), topic, lambda data, t=topic: self._take(t, data),
                self._qos(topic), raw=True)

    def _take(self, topic: str, data: bytes) -> None:
        now = time.time_ns()
        if not self._tf:
            self.server.publish(topic, data, now)
            return
        forward(self.server, topic, data, now)
        if topic == POSE_TOPIC and self.server.wanted(TF_STATIC_TOPIC) and not self.server.latest(TF_STATIC_TOPIC):
            surfaces = [m.group(1) for m in map(_ELEMENTS.fullmatch, self._types) if m]
            self.server.publish(TF_STATIC_TOPIC, static_tf(*pose_frames(data), surfaces), now)

    def stop(self) -> None:
        self.server.close()


def main(args=None) -> int:
    from ..nodes.entry import run_node
    return run_node(LiveBridge, args)


if __name__ == '__main__':
    raise SystemExit(main())
