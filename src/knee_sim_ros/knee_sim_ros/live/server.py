"""The WebSocket server Foxglove connects to: foxglove-sdk's, which runs on threads of its own.

Messages are CDR bytes with the full ros2msg schema of their type, as rosbag2 records them, so
Foxglove decodes them as it decodes a ROS 2 bag. `publish` is called from the executor's and the
replay's threads: it costs a dictionary look-up and one call into the server while no client
subscribes to the topic, and never waits on a client. Each client has a queue of CLIENT_BACKLOG
messages; a client that stops reading loses the oldest of its own messages, nobody else's.
A latched topic's latest message is kept and sent again when a client subscribes, as a
transient_local reader gets it late.
"""
import threading
from collections import Counter

from knee_wear_core.errors import InputError

DEFAULT_HOST, DEFAULT_PORT = '127.0.0.1', 8765
CLIENT_BACKLOG = 1024
"""Messages queued per client before its oldest are dropped (a cycle's clouds and summaries fit)."""
STOP_WAIT_S = 2.0
"""The longest wait for the server to stop: it waits for each client's closing handshake, which a
client that stopped reading never completes (the stop goes on in a daemon thread)."""


def parse_address(text: str, name: str = '--live') -> tuple[str, int]:
    """'[HOST:]PORT' -> (host, port); the host defaults to loopback. Port 0: the system picks one."""
    host, _, port = str(text).rpartition(':')
    host = host.strip('[]') or DEFAULT_HOST
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise InputError(f'{name} {text!r}: expected [HOST:]PORT with a port from 0 to 65535')
    return host, int(port)


class LiveServer:
    """Channels (topic, type, schema) advertised to every client; `publish` hands bytes to the server.

    on_wanted: optional callable given the set of topics some client subscribes to, on the
    server's thread, whenever that set changes (the bridge subscribes to DDS only then).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, name: str = 'knee-sim', on_wanted=None):
        import foxglove
        self._context = foxglove.Context()
        self._channels, self._by_id, self._latched = {}, {}, {}
        self._clients = Counter()      # topic -> clients subscribed
        self._lock = threading.Lock()
        self.on_wanted = on_wanted
        try:
            self._server = foxglove.start_server(name=name, host=host, port=port, context=self._context,
                                                 server_listener=self, message_backlog_size=CLIENT_BACKLOG)
        except Exception as error:  # the SDK raises its own error types (address in use, bad host)
            raise InputError(f'live view: cannot serve on {host}:{port}: {error}') from None
        self.host = host

    @property
    def port(self) -> int:
        return self._server.port

    @property
    def url(self) -> str:
        return f'ws://{self.host}:{self.port}'

    def advertise(self, topic: str, type_name: str, definition: str, latched: bool = False) -> None:
        """A channel of `type_name` ('pkg/msg/Type') with its ros2msg definition text."""
        from foxglove import Channel, Schema
        if topic in self._channels:
            return
        schema = Schema(name=type_name, encoding='ros2msg', data=definition.encode())
        channel = Channel(topic, schema=schema, message_encoding='cdr', context=self._context)
        self._channels[topic] = channel
        self._by_id[channel.id()] = topic
        if latched:
            self._latched[topic] = None

    def wanted(self, topic: str) -> bool:
        """Some client subscribes to the topic (bytes for it are worth building)."""
        channel = self._channels.get(topic)
        return channel is not None and channel.has_sinks()

    def publish(self, topic: str, data, log_time_ns: int) -> None:
        if topic in self._latched:
            self._latched[topic] = (bytes(data), log_time_ns)
        channel = self._channels.get(topic)
        if channel is not None and channel.has_sinks():
            channel.log(bytes(data), log_time=log_time_ns)

    def latest(self, topic: str):
        """(bytes, log time) of a latched topic's latest message, or None."""
        return self._latched.get(topic)

    # ---------------------------------------------------------------- the server's callbacks

    def on_subscribe(self, client, channel) -> None:
        topic = self._by_id.get(channel.id)
        if topic is None:
            return
        latest = self._latched.get(topic)
        if latest is not None:  # every subscriber of the topic gets it again: the same message
            self._channels[topic].log(latest[0], log_time=latest[1])
        self._count(topic, 1)

    def on_unsubscribe(self, client, channel) -> None:
        topic = self._by_id.get(channel.id)
        if topic is not None:
            self._count(topic, -1)

    def _count(self, topic: str, change: int) -> None:
        with self._lock:
            before = self._clients[topic] > 0
            self._clients[topic] = max(0, self._clients[topic] + change)
            changed = before != (self._clients[topic] > 0)
            wanted = {t for t, n in self._clients.items() if n > 0}
        if changed and self.on_wanted is not None:
            self.on_wanted(wanted)

    def close(self) -> None:
        stopping = threading.Thread(target=self._server.stop, name='live-stop', daemon=True)
        stopping.start()
        stopping.join(STOP_WAIT_S)
