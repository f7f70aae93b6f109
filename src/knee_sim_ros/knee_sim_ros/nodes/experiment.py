"""The experiment metadata that replay_node latches on /knee_sim/experiment, received once."""
import json
import threading

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

EXPERIMENT_TOPIC = '/knee_sim/experiment'
LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)


class ExperimentListener:
    """Holds the metadata dict once it arrives; `ready` is set then."""

    def __init__(self, node, on_ready=None):
        self.metadata = None
        self.ready = threading.Event()
        self._on_ready = on_ready
        node.create_subscription(String, EXPERIMENT_TOPIC, self._receive, LATCHED)

    def _receive(self, msg: String) -> None:
        if self.metadata is not None:
            return
        self.metadata = json.loads(msg.data)
        self.ready.set()
        if self._on_ready:
            self._on_ready(self.metadata)
