"""replay_node: plays an MCAP bag like `ros2 bag play`, publishing the recorded CDR bytes as they are.

Timing follows log_time; rate, loops, start offset, delay, playback duration, topic filter and
remap, start paused, /clock, QoS adapted from offered_qos_profiles with overrides, and the
services pause / resume / toggle_paused / play_next (std_srvs/Trigger), set_rate and seek
(rcl_interfaces/SetParameters with a 'rate' double, or 'time_ns' integer / 'offset_s' double).
The experiment metadata is latched on /knee_sim/experiment as JSON (std_msgs/String).
"""
import bisect
import json
import threading
import time

from rcl_interfaces.msg import SetParametersResult
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from rosgraph_msgs.msg import Clock
from std_msgs.msg import String
from std_srvs.srv import Trigger

from knee_wear_core.bagio import open_bag
from knee_wear_core.errors import InputError

from ..parameters.declared import declare, refuse_undeclared, value
from .playback import PlaybackClock, check_rate, parse_remaps
from ..messages.qos import adapted_qos, load_overrides
from ..messages.ros_types import message_class

EXPERIMENT_TOPIC = '/knee_sim/experiment'
SPIN_NS = 300_000  # the last 0.3 ms before a message is waited for outside the lock, for sub-ms timing
SLEEP_OVERSHOOT_NS = 80_000  # time.sleep wakes up to about this late on Linux
COARSE_NS = 1_000_000
"""Without precise timing, messages due within this much go out together: at rate 32 a 1 kHz
stream is a message every 31 us, and a sleep per message was a context switch per message."""
HOLD_POLL_S = 0.005  # how often a held replay asks its consumer again (a cycle takes ~0.25 s)


class ReplayNode(Node):
    def __init__(self, bag=None, **kwargs):
        """bag: in-process use, the parameter's bag already opened (knee_wear_core.bagio.open_bag)."""
        super().__init__('replay_node', **kwargs)
        try:
            self._declare()
            refuse_undeclared(self)
            self.bag = bag if bag is not None else open_bag(_required(value(self, 'bag'), 'bag'))
        except InputError:
            self.destroy_node()  # refused: nothing left behind in the context
            raise
        self.stats = []  # (publish wall ns - scheduled wall ns) per message
        self.published = {}  # topic -> messages published so far
        self.backpressure = None  # in-process use: a callable, False while the consumer is too far behind
        self.tap = None  # in-process use: also given each published message, tap(topic, bytes, wall time ns)
        self.finished = threading.Event()
        self._lock = threading.Condition()
        self._stop = False
        self._precise = value(self, 'precise_timing')
        self._build_publishers()
        self._build_schedule()
        self._build_services()
        self.add_on_set_parameters_callback(self._on_parameters)
        self._publish_experiment()
        self._thread = threading.Thread(target=self._play, name='replay', daemon=True)
        self._thread.start()

    # ---------------------------------------------------------------- set-up

    def _declare(self):
        declare(self, 'bag', '', 'bag directory or .mcap file to play', read_only=True)
        declare(self, 'rate', 1.0, 'playback rate (bag seconds per wall second)', 1e-3, 1e3)
        declare(self, 'loop', False, 'repeat the playback', read_only=True)
        declare(self, 'loops', 0, 'number of plays when loop is true (0 = without end)', 0, 1_000_000, True)
        declare(self, 'start_offset', 0.0, 'start this many seconds into the bag', 0.0, 1e9, True)
        declare(self, 'delay', 0.0, 'wait this many seconds before playing', 0.0, 1e6, True)
        declare(self, 'playback_duration', 0.0, 'bag seconds to play (0 = to the end)', 0.0, 1e9, True)
        declare(self, 'topics', [''], 'topics to play (empty = all)', read_only=True)
        declare(self, 'remap', [''], 'topic remaps, /from:=/to', read_only=True)
        declare(self, 'start_paused', False, 'start paused (resume or play_next to go on)', read_only=True)
        declare(self, 'clock_frequency', 0.0, 'publish /clock at this frequency in Hz (0 = off)', 0.0, 1e4, True)
        declare(self, 'qos_profile_overrides_path', '', 'rosbag2-style QoS override YAML', read_only=True)
        declare(self, 'precise_timing', True, 'yield-wait the last 80 us before each message (sub-ms timing, '
                'more CPU); false: sleep only, messages due within 1 ms go out together', read_only=True)
        declare(self, 'history_depth', 1000, 'publisher history depth: messages kept for a slow reliable reader',
                1, 10_000_000, True)
        declare(self, 'start_time_ns', 0, 'wall time (ns since epoch) of the first message; 0 = now + delay',
                0, 2 ** 63 - 1, True)
        declare(self, 'publish_experiment', True, 'latch the experiment metadata on /knee_sim/experiment',
                read_only=True)

    def _build_publishers(self):
        wanted = {t for t in value(self, 'topics') if t}
        remaps = parse_remaps(r for r in value(self, 'remap') if r)
        overrides = load_overrides(value(self, 'qos_profile_overrides_path'))
        known = {c.topic for c in self.bag.channels}
        missing = sorted(wanted - known)
        if missing:
            raise InputError(f'{self.bag.path}: topics {missing} are not in the bag (it has {sorted(known)})')
        self.publishers_by_topic = {}
        for channel in self.bag.channels:
            if wanted and channel.topic not in wanted:
                continue
            cls = message_class(channel.type)
            if cls is None:
                self.get_logger().warning(f'skipping {channel.topic}: type {channel.type} is not installed')
                continue
            qos = overrides.get(channel.topic, adapted_qos(channel.qos_yaml, value(self, 'history_depth')))
            self.publishers_by_topic[channel.topic] = self.create_publisher(
                cls, remaps.get(channel.topic, channel.topic), qos)

    def _build_schedule(self):
        self.messages = list(self.bag.messages(list(self.publishers_by_topic)))
        self.times = [m.log_time_ns for m in self.messages]
        if not self.messages:
            raise InputError(f'{self.bag.path}: nothing to play on the selected topics')
        first = self.times[0] + int(value(self, 'start_offset') * 1e9)
        duration = value(self, 'playback_duration')
        self.begin = bisect.bisect_left(self.times, first)
        self.end = len(self.times) if duration == 0 else bisect.bisect_right(self.times, first + int(duration * 1e9))
        self.play_from_ns = first
        self.loops_left = (value(self, 'loops') or -1) if value(self, 'loop') else 1
        start = value(self, 'start_time_ns') or time.time_ns() + int(value(self, 'delay') * 1e9)
        self.clock = PlaybackClock(first, start, value(self, 'rate'), value(self, 'start_paused'))
        self.index = self.begin
        frequency = value(self, 'clock_frequency')
        if frequency > 0:
            self.clock_publisher = self.create_publisher(Clock, '/clock', 10)
            self.create_timer(1.0 / frequency, self._publish_clock)

    def _build_services(self):
        for name, handler in (('pause', self._pause), ('resume', self._resume),
                              ('toggle_paused', self._toggle), ('play_next', self._play_next)):
            self.create_service(Trigger, f'~/{name}', handler)
        self.create_service(SetParameters, '~/set_rate', self._set_rate)
        self.create_service(SetParameters, '~/seek', self._seek)

    def _publish_experiment(self):
        if not value(self, 'publish_experiment'):
            return
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._experiment = self.create_publisher(String, EXPERIMENT_TOPIC, latched)
        self._experiment.publish(String(data=json.dumps(self.bag.metadata, sort_keys=True, default=str)))

    # ---------------------------------------------------------------- playback

    def _play(self):
        while True:
            with self._lock:
                batch = self._next_due()
                if not batch:
                    break
                targets = [self.clock.wall_at(m.log_time_ns) for m in batch]  # not paused: just checked
            _wait_until(targets[0], self._precise)
            if self.backpressure is not None and not self.backpressure():
                held = self._hold(batch[0])
                targets = [held + t - targets[0] for t in targets]  # the batch keeps its spacing
            if not all(self._publish(message, target) for message, target in zip(batch, targets)):
                break
        self.finished.set()

    def _publish(self, message, target_ns: int) -> bool:
        """False once the context is gone (SIGINT shuts it down before stop() can end this thread)."""
        try:
            self.publishers_by_topic[message.channel.topic].publish(message.data)
        except Exception:
            if self._stop or not self.context.ok():
                return False
            raise
        now = time.time_ns()
        self.stats.append(now - target_ns)
        if self.tap is not None:
            self.tap(message.channel.topic, message.data, now)
        self.published[message.channel.topic] = self.published.get(message.channel.topic, 0) + 1
        return True

    def _hold(self, message) -> int:
        """Wait until the in-process consumer catches up, then go on from this message at its spacing."""
        while not self.backpressure() and not self._stop:
            time.sleep(HOLD_POLL_S)
        with self._lock:
            now = time.time_ns()
            self.clock.jump(message.log_time_ns, now)
        return now

    def _next_due(self) -> list:
        """Under the lock: the next message once it is due within SPIN_NS; without precise timing,
        once it is due within COARSE_NS, with every other message due by then (they go out
        together, a wake-up per millisecond of schedule rather than per message). [] at the end."""
        lead = SPIN_NS if self._precise else COARSE_NS
        while not self._stop:
            if self.index >= self.end and not self._restart():
                return []
            now = time.time_ns()
            target = self.clock.wall_at(self.times[self.index])
            wait_ns = None if target is None else target - now
            if wait_ns is not None and wait_ns <= lead:
                stop = self.index + 1
                if not self._precise:
                    stop = max(stop, bisect.bisect_right(self.times, self.clock.bag_now(now + lead), stop, self.end))
                batch, self.index = self.messages[self.index:stop], stop
                return batch
            self._lock.wait(None if wait_ns is None else (wait_ns - lead) / 1e9)
        return []

    def _restart(self) -> bool:
        """Loop: play again from the start offset, right after the previous pass's schedule."""
        if self.loops_left == 1:
            return False
        self.loops_left -= 1
        last = self.times[self.end - 1]
        gap = max((last - self.play_from_ns) // max(self.end - self.begin - 1, 1), 1)
        wall = self.clock.wall_at(last + gap)
        self.clock.jump(self.play_from_ns, wall if wall is not None else time.time_ns())
        self.index = self.begin
        return True

    def _publish_clock(self):
        sec, nsec = divmod(self.clock.bag_now(time.time_ns()), 1_000_000_000)
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = int(sec), int(nsec)
        self.clock_publisher.publish(msg)

    # ---------------------------------------------------------------- control

    def _control(self, change, response, text):
        with self._lock:
            change(time.time_ns())
            self._lock.notify_all()
        response.success, response.message = True, text
        return response

    def _pause(self, request, response):
        return self._control(self.clock.pause, response, 'paused')

    def _resume(self, request, response):
        return self._control(self.clock.resume, response, 'playing')

    def resume(self) -> None:
        """Start or go on playing, as the ~/resume service does (for in-process use)."""
        with self._lock:
            self.clock.resume(time.time_ns())
            self._lock.notify_all()

    def _toggle(self, request, response):
        if self.clock.paused:
            return self._resume(request, response)
        return self._pause(request, response)

    def _play_next(self, request, response):
        with self._lock:
            if not self.clock.paused or (self.index >= self.end and not self._restart()):
                response.success, response.message = False, 'not paused' if not self.clock.paused else 'at the end'
                return response
            message = self.messages[self.index]
            self.index += 1
            self.clock.jump(self.times[self.index] if self.index < self.end else message.log_time_ns,
                            time.time_ns())
        self.publishers_by_topic[message.channel.topic].publish(message.data)
        response.success, response.message = True, f'{message.channel.topic} at {message.log_time_ns}'
        return response

    def _set_rate(self, request, response):
        for parameter in request.parameters:
            if parameter.name == 'rate':
                response.results = self.set_parameters([Parameter('rate', value=parameter.value.double_value)])
                return response
        response.results = [SetParametersResult(successful=False, reason="set_rate needs a parameter 'rate'")]
        return response

    def _apply_rate(self, rate: float) -> SetParametersResult:
        try:
            check_rate(rate)
        except InputError as error:
            return SetParametersResult(successful=False, reason=str(error))
        with self._lock:
            self.clock.set_rate(rate, time.time_ns())
            self._lock.notify_all()
        return SetParametersResult(successful=True)

    def _seek(self, request, response):
        target = None
        for parameter in request.parameters:
            if parameter.name == 'time_ns':
                target = parameter.value.integer_value
            elif parameter.name == 'offset_s':
                target = self.times[0] + int(parameter.value.double_value * 1e9)
        if target is None:
            response.results = [SetParametersResult(successful=False, reason="seek needs 'time_ns' or 'offset_s'")]
            return response
        with self._lock:
            self.index = max(bisect.bisect_left(self.times, target), self.begin)
            self.clock.jump(target, time.time_ns())
            self._lock.notify_all()
        response.results = [SetParametersResult(successful=True)]
        return response

    def _on_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == 'rate':
                result = self._apply_rate(parameter.value)
                if not result.successful:
                    return result
        return SetParametersResult(successful=True)

    def stop(self):
        with self._lock:
            self._stop = True
            self._lock.notify_all()
        self._thread.join(timeout=5)


def _wait_until(target_ns: int, precise: bool = True) -> None:
    """Sleep to just before the target, then yield until it: sub-ms timing that never holds the GIL."""
    remaining = target_ns - time.time_ns()
    if not precise:
        if remaining > COARSE_NS:
            time.sleep(remaining / 1e9)
        return
    if remaining > SLEEP_OVERSHOOT_NS:
        time.sleep((remaining - SLEEP_OVERSHOOT_NS) / 1e9)
    while time.time_ns() < target_ns:
        time.sleep(0)


def _required(text: str, name: str) -> str:
    if not text:
        raise InputError(f'parameter {name} is required')
    return text


def main(args=None):
    from .entry import run_node
    return run_node(ReplayNode, args, until_finished=True)
