"""contact_node: recorded streams in, per-element contact pressures out, one analysed cycle at a time.

Subscribes to the pose stream (fluoroscopy) and/or the actuator channels, pairs them by
header.stamp in knee_wear_core.bagio.framing, and for each cycle of frames_per_cycle frames runs the
contact engine on every wearing surface (knee_wear_core.run.pipeline). Publishes per frame and
surface: the elements as PointCloud2 (x, y, z in m; pressure in Pa; sliding velocity in m/s, its
components; area in m^2), a DiagnosticArray summary and a WrenchStamped of the contact force, and
the solved pose (load mode). In progressive mode cycle c waits for the wear node's damage after
step c, so the worn geometry feeds back into contact exactly as in `knee-sim simulate`.
"""
import queue
import threading

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import TransformStamped, WrenchStamped
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, PointCloud2

from knee_wear_core.run import checkpoint, pipeline
from knee_wear_core.errors import InputError
from knee_wear_core.bagio import clouds
from knee_wear_core.bagio.samples import actuator_channels, actuator_values, pose_mm
from knee_wear_core.joint.simulation import loaded_entries

from ..messages.conversions import checked_fields, pose_mm_to_transform_cdr
from ..messages.fast_cdr import (JointStateReader, RawCloud, cloud_cdr, diagnostic_array_cdr, read_transform,
                                 wrench_cdr)
from .experiment import LATCHED, ExperimentListener
from ..parameters.pipeline import declare_pipeline, surface_topic

STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
OUTPUT_QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
MM, MPA = 1e-3, 1e6
OK = DiagnosticStatus.OK[0]   # byte constant
ACTUATOR_BATCH = 100      # actuator samples read together at most (1 kHz streams: one by one costs 4 times as much)
ACTUATOR_WAIT_S = 0.005   # and read at the latest this long after they came
ELEMENT_POINT = clouds.packed([(name, clouds.FLOAT32) for name in ('x', 'y', 'z', 'area')] +
                              [(name, clouds.FLOAT64) for name in ('pressure', 'sliding_velocity_x',
                                                                   'sliding_velocity_y', 'sliding_velocity_z')] +
                              [('sliding_velocity', clouds.FLOAT32), ('index', clouds.UINT32),
                               ('cycle', clouds.UINT32)])
"""One point of an element cloud (docs/nodes.md; SI), 60 bytes: what wear computes from in float64,
placed 8-byte aligned after four float32; what only a viewer places or colours by in float32."""
ELEMENT_FIELDS = list(ELEMENT_POINT.names)


class ContactNode(Node):
    def __init__(self, pool=None, **kwargs):
        """pool: in-process use, a ContactPool of contact_workers workers the caller owns."""
        super().__init__('contact_node', **kwargs)
        self.config = declare_pipeline(self, own=[
            ('first_cycle', 0, 'cycles before this one are framed and not solved (a resumed run: the wear '
             'state holds their steps)', 0, 100000),
            ('state_dir', '', 'directory to keep each cycle\'s solved free DOFs in, where the next cycle '
             'begins its segments (empty: do not keep them)')])
        self.first_cycle = self.get_parameter('first_cycle').value
        self._state_dir = self.get_parameter('state_dir').value
        self._own_pool = pool is None
        # contact in worker processes, not under our GIL; they start up while this joint is built
        self._pool = pipeline.contact_pool(self.config) if pool is None else pool
        self.joint = pipeline.build_joint(self.config)
        if self._pool is not None:
            self._pool.reserve(self.joint, self.config.frames_per_cycle)   # the first cycle's file, made meanwhile
        if self.first_cycle and self._state_dir:  # resumed: the cycle before began the segments
            self.joint.last_free_dofs = checkpoint.load_free_dofs(self._state_dir, self.first_cycle - 1)
        self._sizes = {s.name: len(s.elements) for s in self.joint.surfaces}
        self._places = {s.name: _place_and_area(s.elements) for s in self.joint.surfaces}   # elements never move
        self.frames_out = 0
        self.received = {}                 # topic -> stream samples received
        self.cycles_out = 0
        self.cycles_framed = 0             # cycles put to analysis (knee-sim run paces its replay by them)
        self.idle = threading.Event()
        self.idle.set()
        self._pending = []                 # samples that came before the experiment metadata
        self._framer = None
        self._cycles = queue.Queue()
        self._damage = {}                  # surface -> (step, wear_mm, creep_mm)
        self._damage_changed = threading.Condition()
        self._published = {}               # step -> cycle results, to republish for a restarted wear node
        self._deferred = None              # (analysis, contact) whose resultants are not out yet
        self._ahead = None                 # (analysis, cycle) the workers are locating ahead
        self._between_cycles = False       # a cycle is solved and the next not yet begun (between_cycles)
        self._holding_next = False         # the contact thread has the next cycle and waits for its damage
        self._stop = False
        self.failure = None                # why the contact thread stopped (knee-sim run stops on it)
        self._make_publishers()
        self.experiment = ExperimentListener(self, self._start_framing)
        for topic, stream in pipeline.pose_streams(self.config).items():  # every pair's pose stream
            self.create_subscription(TransformStamped, topic,
                                     lambda data, topic=topic, stream=stream: self._on_pose(data, topic, stream),
                                     STREAM_QOS, raw=True)
        self._joint_state = JointStateReader()
        self._actuator_samples = []        # raw, not yet read (_read_actuators)
        self.create_subscription(JointState, pipeline.ACTUATOR_TOPIC, self._on_actuators, STREAM_QOS, raw=True)
        self.create_timer(ACTUATOR_WAIT_S, self._read_actuators)
        for surface in self.joint.surfaces:
            self.create_subscription(PointCloud2, surface_topic(surface.name, 'damage', 'wear'),
                                     lambda data, name=surface.name: self._on_damage(name, data), LATCHED, raw=True)
        self._worker = threading.Thread(target=self._work, name='contact', daemon=True)
        self._worker.start()

    def _make_publishers(self):
        self.pub = {}
        for surface in self.joint.surfaces:
            name = surface.name
            self.pub[name] = {
                'elements': self.create_publisher(PointCloud2, surface_topic(name, 'elements'), OUTPUT_QOS),
                'summary': self.create_publisher(DiagnosticArray, surface_topic(name, 'summary'), OUTPUT_QOS),
                'wrench': self.create_publisher(WrenchStamped, surface_topic(name, 'wrench'), OUTPUT_QOS)}
        self.pose_pub = self.create_publisher(TransformStamped, '/knee_sim/contact/solved_pose', OUTPUT_QOS)

    # ------------------------------------------------------------ streams in (executor thread)

    def _start_framing(self, metadata: dict) -> None:
        try:
            self._framer = pipeline.make_framer(self.config, metadata)
        except InputError as error:
            self.get_logger().error(str(error))
            return
        for kind, t, value in self._pending:
            self._feed(kind, t, value)
        self._pending.clear()

    def _count(self, topic: str) -> None:
        self.received[topic] = self.received.get(topic, 0) + 1

    def _on_pose(self, data: bytes, topic: str, stream: str) -> None:
        """Taken raw (fast_cdr.read_transform): the floats of rclpy's message, without its objects."""
        self._count(topic)
        try:
            t_ns, translation, rotation = read_transform(data)
            pose = pose_mm(translation, rotation)
        except InputError as error:
            self.get_logger().error(f'{topic}: pose sample refused: {error}')
            return
        self._feed(stream, t_ns, pose)

    def _on_actuators(self, data: bytes) -> None:
        """Taken raw and read in batches (ACTUATOR_BATCH, or after ACTUATOR_WAIT_S): at 1 kHz,
        rclpy's message objects cost twice what the channels need, and reading samples one by
        one four times what reading a batch of them does."""
        self._count(pipeline.ACTUATOR_TOPIC)
        self._actuator_samples.append(data)
        if len(self._actuator_samples) >= ACTUATOR_BATCH:
            self._read_actuators()

    def _read_actuators(self) -> None:
        samples, self._actuator_samples = self._actuator_samples, []
        if not samples:
            return
        try:
            runs = self._joint_state.many(samples)
        except InputError:
            runs = None   # one sample is bad: read them one by one, and refuse only that one
        if runs is None:
            for data in samples:
                try:
                    t_ns, names, positions, efforts = self._joint_state(data)
                except InputError as error:
                    self.get_logger().error(f'actuator sample refused: {error}')
                    continue
                self._feed('actuators', t_ns, actuator_channels(names, positions, efforts))
            return
        for stamps, names, positions, efforts in runs:
            names = tuple(map(str, names))
            for t_ns, row in zip(stamps.tolist(), actuator_values(len(names), positions, efforts).tolist()):
                self._feed('actuators', t_ns, dict(zip(names, row)))

    def _feed(self, kind: str, t_ns: int, value) -> None:
        if self._framer is None:
            self._pending.append((kind, t_ns, value))
            return
        try:
            cycles = self._framer.add_actuators(t_ns, value) if kind == 'actuators' else \
                self._framer.add_pose(t_ns, value, kind)
        except InputError as error:
            self.get_logger().error(f'stream sample at {t_ns} ns refused: {error}')
            return
        for cycle in cycles:
            if self.first_cycle <= cycle.index < self.config.step_count:
                self.idle.clear()
                self.cycles_framed += 1
                self._cycles.put(cycle)

    def _on_damage(self, name: str, data: bytes) -> None:
        try:
            fields = checked_fields(RawCloud(data), ('step', 'wear_depth', 'creep'), self._sizes[name],
                                    where=surface_topic(name, 'damage', 'wear'))
        except InputError as error:
            self.get_logger().error(f'{name}: damage cloud refused: {error}')
            return
        step = int(fields['step'][0]) if len(fields['step']) else 0
        with self._damage_changed:
            self._damage[name] = (step, fields['wear_depth'] / MM, fields['creep'] / MM)
            self._damage_changed.notify_all()
        if step in self._published and all(self._damage.get(s.name, (-1,))[0] == step for s in self.joint.surfaces):
            self.get_logger().info(f'wear node restarted at step {step}: publishing cycle {step} again')
            self._publish_cycle(*self._published[step])

    # ------------------------------------------------------------ contact (worker thread)

    def _work(self) -> None:
        while not self._stop:
            try:
                analysis = self._cycles.get(timeout=0.1)
            except queue.Empty:
                if self._cycles.empty():
                    self.idle.set()
                continue
            if analysis is None:  # stop()
                return
            self._holding_next = True
            try:
                if not self._wait_for_damage(analysis.index):
                    return
            finally:
                self._holding_next = False
            try:
                self._analyse(analysis)
            except InputError as error:
                self.get_logger().error(f'cycle {analysis.index}: {error}')
            except Exception as error:  # SIGINT shuts the context down before stop() can end this thread
                if self._stop or not self.context.ok():
                    return
                self.failure = f'cycle {analysis.index} not solved: {error}'  # the cycles after it wait on it
                self.get_logger().error(self.failure)
                return

    def _wait_for_damage(self, step: int) -> bool:
        """Progressive: cycle c runs on the geometry worn by c steps (none for c = 0)."""
        with self._damage_changed:
            while not self._stop:
                if step == 0 or all(self._damage.get(s.name, (-1,))[0] >= step for s in self.joint.surfaces):
                    break
                self._damage_changed.wait(0.1)
            if self._stop:
                return False
            if step > 0:
                self.joint.set_damage({name: (wear, creep) for name, (_, wear, creep) in self._damage.items()})
        return True

    def _analyse(self, analysis) -> None:
        """The element clouds first, as the wear node's next step waits for them; the summaries,
        wrenches and poses of a cycle go out while the workers solve the next one."""
        ahead, self._ahead = self._ahead, None
        cycle = ahead[1] if ahead is not None and ahead[0] is analysis else pipeline.analysis_to_cycle(self.config, analysis)
        self._streamed = 0
        finish = pipeline.start_contact_cycle(self.joint, cycle, self._pool,
                                              lambda frames, arrays: self._stream_clouds(analysis, frames, arrays))
        self._between_cycles = False
        if analysis.index == 0:  # while the workers solve: a process's first log line costs 70 ms
            self.get_logger().info(f'first cycle framed: solving {len(cycle)} frames of '
                                   f'{", ".join(s.name for s in self.joint.surfaces)}')
        self._publish_deferred()
        contact = finish()
        self._locate_next()
        if self._state_dir:
            checkpoint.save_free_dofs(self._state_dir, analysis.index, self.joint.last_free_dofs)
        self._between_cycles = True
        self._published[analysis.index] = (analysis, contact)
        self._published.pop(analysis.index - 2, None)
        self._publish_clouds(analysis, contact, first=self._streamed)   # the frames not streamed yet
        self._deferred = (analysis, contact)
        if self._cycles.empty():
            self._publish_deferred()
        self.cycles_out += 1

    def _locate_next(self) -> None:
        """The next cycle, if it is framed already, to the workers to locate while this cycle's
        wear is summed (knee_wear_core.run.ahead): it waits for that wear only for its pressures."""
        if self._pool is None:
            return
        with self._cycles.mutex:
            following = self._cycles.queue[0] if self._cycles.queue else None
        if following is not None:
            cycle = pipeline.analysis_to_cycle(self.config, following)
            if self._pool.locate(self.joint, cycle):
                self._ahead = (following, cycle)

    def between_cycles(self) -> bool:
        """A cycle's results are going out and the next cycle, framed already, waits for the damage
        they bring back: the sequence no worker can help with (in-process replays hold meanwhile).
        The next cycle waits in the queue, or in the contact thread's hands once it has taken it:
        a replay let go then put a whole cycle of samples to frame ahead of the damage, on the one
        executor that delivers it (0.28-0.44 s of a natural-knee step, at two steps in ten)."""
        return self._between_cycles and (self._holding_next or not self._cycles.empty())

    def _publish_deferred(self) -> None:
        if self._deferred is not None:
            self._publish_resultants(*self._deferred)
            self._deferred = None

    def _publish_cycle(self, analysis, contact) -> None:
        self._publish_clouds(analysis, contact)
        self._publish_resultants(analysis, contact)

    def _publish_clouds(self, analysis, contact, first: int = 0) -> None:
        """The cycle's element clouds from frame `first` on."""
        self._send_clouds(analysis, range(first, len(analysis.times_ns)),
                          {name: (c.frames.pressure_mpa[first:], c.sliding_velocity_mm_s[first:])
                           for name, c in contact.items()})

    def _stream_clouds(self, analysis, frames: range, arrays: dict) -> None:
        """The clouds of the first frames solved, while the workers solve the rest (run.streamed):
        the wear node takes them in meanwhile, and its step waits only for the last frames'."""
        self._send_clouds(analysis, frames, arrays)
        self._streamed = frames.stop

    def _send_clouds(self, analysis, frames: range, arrays: dict) -> None:
        """arrays: surface -> (pressure_mpa, sliding_velocity_mm_s) of these frames."""
        columns = {s.name: element_columns(s.elements, *arrays[s.name], analysis.index, self._places[s.name])
                   for s in self.joint.surfaces}
        for k, i in enumerate(frames):
            t_ns = int(analysis.times_ns[i])
            for surface in self.joint.surfaces:
                edges, data = columns[surface.name]
                self.pub[surface.name]['elements'].publish(cloud_cdr(surface.name, t_ns, data[edges[k]:edges[k + 1]]))

    def _publish_resultants(self, analysis, contact) -> None:
        parent, child = self.config.preset.frames
        for i, t_ns in enumerate(analysis.times_ns):
            for surface in self.joint.surfaces:
                self._publish_summary(surface, contact[surface.name], i, int(t_ns))
            result = contact[self.joint.primary.name].results[i]
            self.pose_pub.publish(pose_mm_to_transform_cdr(result.pose, parent, child, int(t_ns)))
            self.frames_out += 1

    def _publish_summary(self, surface, contact, i: int, t_ns: int) -> None:
        publishers = self.pub[surface.name]
        result = contact.results[i]
        publishers['summary'].publish(diagnostic_array_cdr(surface.name, t_ns, summary_statuses(surface.name, result, i)))
        publishers['wrench'].publish(wrench_cdr(surface.name, t_ns, result.summary.force_n,
                                                result.summary.moment_nmm * MM))

    def stop(self):
        self._stop = True
        self._cycles.put(None)  # wakes the worker thread now rather than at its next poll
        with self._damage_changed:
            self._damage_changed.notify_all()
        self._worker.join(timeout=5)
        if self._pool is not None and self._own_pool:
            self._pool.close()
        self._pool = None


def element_columns(elements, pressure_mpa, sliding_velocity_mm_s, cycle: int,
                    place_and_area: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The element clouds of F frames at once (pressure_mpa (F, n), sliding_velocity_mm_s (F, n, 3)):
    (edges (F + 1,), data (entries,) of ELEMENT_POINT);
    frame i's cloud is data[edges[i]:edges[i + 1]], the elements in contact there in index order,
    in SI. All that wear needs, and what RViz should colour. The points are written as three
    blocks of bytes (the float32 place and area, the float64 pressure and velocity, the float32
    speed and uint32 index and cycle), not field by field: eleven strided passes over a natural
    knee's 840,000 entries a cycle were 0.13 s in the sequence the next cycle waits on. Each block
    is one opaque field (ELEMENT_BLOCKS), copied whole per point, where a column of bytes was
    copied byte by byte. place_and_area: _place_and_area(elements), if made before."""
    pressure = pressure_mpa
    frame, rows, flat = loaded_entries(pressure)
    physics = np.empty((len(rows), 4))
    np.multiply(pressure.reshape(-1)[flat], MPA, out=physics[:, 0])
    np.multiply(np.take(sliding_velocity_mm_s.reshape(-1, 3), flat, axis=0), MM, out=physics[:, 1:4])
    tail = np.empty((len(rows), 3), np.uint32)
    tail[:, 0] = np.sqrt(np.einsum('ij,ij->i', physics[:, 1:4], physics[:, 1:4])).astype(np.float32).view(np.uint32)
    tail[:, 1], tail[:, 2] = rows, cycle
    place = _place_and_area(elements) if place_and_area is None else place_and_area
    data = np.empty(len(rows), ELEMENT_BLOCKS)
    data['place'] = place.view(ELEMENT_BLOCKS['place']).reshape(-1)[rows]
    data['physics'] = physics.view(ELEMENT_BLOCKS['physics']).reshape(-1)
    data['tail'] = tail.view(ELEMENT_BLOCKS['tail']).reshape(-1)
    edges = np.concatenate([[0], np.cumsum(np.bincount(frame, minlength=len(pressure)))])
    return edges, data.view(ELEMENT_POINT)


ELEMENT_BLOCKS = np.dtype({'names': ['place', 'physics', 'tail'], 'formats': ['V16', 'V32', 'V12'],
                           'offsets': [0, 16, 48], 'itemsize': ELEMENT_POINT.itemsize})
"""ELEMENT_POINT as element_columns writes it: its three blocks of bytes."""


def _place_and_area(elements) -> np.ndarray:
    """(n, 4) float32 x y z (m) and area (m^2) of each element: the first 16 bytes of its points."""
    return np.column_stack([elements.centres_mm * MM, elements.areas_mm2 * MM * MM]).astype(np.float32)


def summary_statuses(name: str, result, frame: int) -> list:
    """The summary's DiagnosticStatus entries (fast_cdr.diagnostic_array_cdr), one per surface and
    compartment: force (N), moment (N m), area (m^2), peak and mean (Pa), COP (m)."""
    statuses = []
    for group, s in {'total': result.summary, **result.compartments}.items():
        values = [frame, s.total_force_n, s.contact_area_mm2 * 1e-6, s.peak_pressure_mpa * MPA,
                  s.mean_pressure_mpa * MPA, s.elements_in_contact, *np.asarray(s.force_n, float).tolist(),
                  *(np.asarray(s.moment_nmm, float) * MM).tolist(), *(np.asarray(s.cop_mm, float) * MM).tolist()]
        statuses.append((OK, f'{name}/{group}', 'contact' if s.total_force_n > 0 else 'no contact', name,
                         list(zip(SUMMARY_KEYS, map(repr, map(float, values))))))
    return statuses


SUMMARY_KEYS = ('frame', 'total_force_n', 'contact_area_m2', 'peak_pressure_pa', 'mean_pressure_pa',
                'elements_in_contact', *(f'{quantity}_{a}_{unit}' for quantity, unit in
                                         (('force', 'n'), ('moment', 'nm'), ('cop', 'm')) for a in 'xyz'))
"""The keys of each summary status, in order: a natural-knee cycle writes 7,575 (101 frames, five
statuses a frame: the tibia's total and two compartments, the femur's and the patella's totals)."""


def main(args=None):
    from .entry import run_node
    return run_node(ContactNode, args)
