"""`knee-sim run --live`: the run's outputs, replayed streams and TF tree served while it goes.

No subscription is added to the graph: the recorder already takes every output topic raw (the
bytes as they crossed DDS) and the replay publishes the bag's bytes unchanged, so both hand their
bytes to the server (their `tap`), which drops them while no client subscribes. The server's own
threads do the sending, so the executor never waits on a client.
"""
import sys
import time

from knee_wear_core.bagio.schemas import full_type_name

from ..messages.msg_definitions import definition
from .server import LiveServer, parse_address
from .tf import TF_STATIC_TOPIC, TF_TOPIC, TF_TYPE, forward, static_tf, tf_definition


class LiveGraph:
    """The server for one run of the graph (commands.run.Graph, its replay added)."""

    def __init__(self, address: str, graph):
        self.server = LiveServer(*parse_address(address), name='knee-sim run')
        for topic, (_, type_name, latched) in graph.topics.items():
            self.server.advertise(topic, type_name, definition(type_name), latched)
        for channel in graph.job.bag.channels:
            if channel.topic in graph.replay.publishers_by_topic:
                type_name = full_type_name(channel.type)
                self.server.advertise(channel.topic, type_name, definition(type_name))
        self.server.advertise(TF_TOPIC, TF_TYPE, tf_definition())
        self.server.advertise(TF_STATIC_TOPIC, TF_TYPE, tf_definition(), latched=True)
        parent, child = graph.job.config.preset.frames
        surfaces = [s.name for s in graph.wear.joint.surfaces]
        self.server.publish(TF_STATIC_TOPIC, static_tf(parent, child, surfaces), time.time_ns())
        self.graph = graph
        graph.recorder.tap = self._output
        graph.replay.tap = self.server.publish
        print(f'live view: {self.server.url}', file=sys.stderr, flush=True)

    def _output(self, topic: str, data: bytes, t_ns: int) -> None:
        forward(self.server, topic, data, t_ns)

    def close(self) -> None:
        self.graph.recorder.tap = self.graph.replay.tap = None
        self.server.close()


def start(address, graph):
    """The run's live server, or None without --live."""
    return LiveGraph(address, graph) if address else None
