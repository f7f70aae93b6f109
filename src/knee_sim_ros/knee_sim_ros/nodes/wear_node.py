"""wear_node: contact pressures in, accumulated damage and progressively worn geometry out.

Collects one cycle of frames_per_cycle element clouds per wearing surface, computes the cycle's
Archard wear and creep loading (knee_wear_core.run.pipeline.cycle_damage) and extrapolates it over
N/S cycles (progressive) or N (non-progressive). After each step it saves its state
(state_dir/wear_state.npz, written atomically) and publishes, latched (transient_local) so a
late subscriber gets the latest: the worn surface as shape_msgs/Mesh, a visualization_msgs/Marker
TRIANGLE_LIST coloured by damage depth, and the per-element damage as PointCloud2 (x, y, z,
wear_depth, creep, damage in m, and the step). On start it resumes from a saved state.
"""
import queue
import threading
import time
from pathlib import Path

import numpy as np
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import Mesh
from visualization_msgs.msg import Marker

from knee_wear_core.bagio import clouds
from knee_wear_core.run import checkpoint, pipeline
from knee_wear_core.errors import InputError
from knee_wear_core.joint.simulation import WearState, step_refused

from .contact_node import OUTPUT_QOS
from ..messages.conversions import checked_fields
from ..messages.fast_cdr import RawCloud, cloud_cdr
from .experiment import ExperimentListener
from ..parameters.declared import value
from ..parameters.pipeline import declare_pipeline, surface_topic
from .worn_geometry import worn_geometry_cdr, worn_geometry_cdr_of

MM = 1e-3
LATCHED = QoSProfile(depth=1, history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
STATE_FILE = checkpoint.STATE_FILE
ELEMENT_FIELDS = ('pressure', 'sliding_velocity_x', 'sliding_velocity_y', 'sliding_velocity_z', 'cycle')
WARM_UP = 'warm up'
"""The geometry thread's first job: the worn geometry of the start state, built and not published.
Its first build finds the vertices' nearest elements and loads the message types (some 70 ms),
which would otherwise fall in the first step, on which the next cycle waits (on painters, it
builds their joint)."""
RESUME_WAIT_S = 2.0   # a resumed node announces its step again after this long without a cloud
DAMAGE_POINT = clouds.packed([(name, clouds.FLOAT32) for name in 'xyz'] + [('step', clouds.UINT32)] +
                             [(name, clouds.FLOAT64) for name in ('wear_depth', 'creep', 'damage')])
"""One point of a damage cloud (docs/nodes.md; SI), 40 bytes: the depths contact reads back in
float64, 8-byte aligned after the float32 position and the step."""
DAMAGE_FIELDS = list(DAMAGE_POINT.names)


def _vectors(fields: dict, name: str, scale: float) -> np.ndarray:
    """(n, 3) of the fields name_x, name_y, name_z divided by scale, each column written in place:
    stacking the three columns and dividing the stack took twice as long (a natural femur's cloud),
    for the same numbers."""
    columns = [fields[f'{name}_{a}'] for a in 'xyz']
    out = np.empty((len(columns[0]), 3))
    for k, column in enumerate(columns):
        np.divide(column, scale, out=out[:, k])
    return out


class WearNode(Node):
    def __init__(self, pool=None, **kwargs):
        """pool: a ContactPool whose painter processes build the worn geometry (knee-sim run);
        without one, the node's own geometry thread builds it."""
        super().__init__('wear_node', **kwargs)
        self._pool = pool
        self.config = declare_pipeline(self, own=[
            ('state_dir', '', 'directory for the saved state (empty: do not save)'),
            ('resume', True, 'resume from state_dir/wear_state.npz if it exists')])
        self.joint = pipeline.build_joint(self.config)
        self._sizes = {s.name: len(s.elements) for s in self.joint.surfaces}
        self.state = pipeline.initial_state(self.joint)
        self.finished = threading.Event()
        self.failure = None                # why a step could not be taken (knee-sim run stops on it)
        self._frames = {s.name: [] for s in self.joint.surfaces}
        self.last_published = {}           # topic -> bytes of its latest (latched) message
        self._make_publishers()
        self._geometry = queue.Queue()
        self._geometry.put(WARM_UP)
        self._geometry_thread = threading.Thread(target=self._publish_geometry, name='worn geometry', daemon=True)
        self._geometry_thread.start()
        resumed = self._resume()
        self.experiment = ExperimentListener(self, lambda metadata: self._step_when_ready())
        self._clouds_in = [self.create_subscription(
            PointCloud2, surface_topic(surface.name, 'elements'),
            lambda data, name=surface.name: self._on_frame(name, data), OUTPUT_QOS, raw=True)
            for surface in self.joint.surfaces]
        if resumed and self.state.step >= self.config.step_count:
            self._publish_step(0)
            self.flush()
            self.finished.set()
        elif resumed:
            self._resumed_at, self._announced = self.state.step, False
            self._announce_by = time.monotonic() + RESUME_WAIT_S
            self._announcer = self.create_timer(0.02, self._announce_resumed_step)

    def _make_publishers(self):
        self.pub = {s.name: {'mesh': self.create_publisher(Mesh, surface_topic(s.name, 'mesh', 'wear'), LATCHED),
                             'marker': self.create_publisher(Marker, surface_topic(s.name, 'marker', 'wear'), LATCHED),
                             'damage': self.create_publisher(PointCloud2, surface_topic(s.name, 'damage', 'wear'),
                                                             LATCHED)}
                    for s in self.joint.surfaces}

    @property
    def state_path(self) -> Path | None:
        directory = value(self, 'state_dir')
        return Path(directory) / STATE_FILE if directory else None

    def _resume(self) -> None:
        path = self.state_path
        if path is None or not value(self, 'resume') or not path.is_file():
            return False
        state = WearState.load(path)
        if set(state.surfaces) != {s.name for s in self.joint.surfaces}:
            raise InputError(f'wear state {path}: surfaces {sorted(state.surfaces)} do not match the geometry '
                             f'{self.config.geometry!r}')
        self.state = state
        self.get_logger().info(f'resumed from {path} at step {state.step} ({state.cycles:g} cycles)')
        return True

    def _announce_resumed_step(self) -> None:
        """Publish the resumed damage once the element clouds can reach us: the contact node
        answers it by republishing the cycle this step needs. A volatile cloud sent before both
        ends have matched is lost, so until a cloud comes the damage is announced again every
        RESUME_WAIT_S (the first time after at most that long, contact node or not)."""
        now = time.monotonic()
        if self.state.step >= self.config.step_count or any(self._frames.values()) or self._resumed_step_done():
            self._announcer.cancel()
            return
        if self._announced and now < self._announce_by:
            return
        if not self._announced and any(sub.get_publisher_count() == 0 for sub in self._clouds_in) and \
                now < self._announce_by:
            return
        self._announced, self._announce_by = True, now + RESUME_WAIT_S
        self._publish_step(0)

    def _resumed_step_done(self) -> bool:
        return self.state.step > self._resumed_at

    # ------------------------------------------------------------ frames in

    def _on_frame(self, name: str, data: bytes) -> None:
        """Keeps the frame's elements in contact as they came; the step fills the full arrays."""
        if self.finished.is_set():
            return
        try:
            msg = RawCloud(data)
            fields = checked_fields(msg, ELEMENT_FIELDS, self._sizes[name], indexed=True,
                                    where=surface_topic(name, 'elements'))
        except InputError as error:
            self.get_logger().error(f'{name}: element cloud refused: {error}')
            return
        if len(fields['cycle']) and int(fields['cycle'][0]) != self.state.step:
            return  # a cycle already applied (republished for a restart) or not ours
        velocity = _vectors(fields, 'sliding_velocity', MM)
        frames = self._frames[name]
        if frames and msg.stamp_ns <= frames[-1][0]:
            self.get_logger().warning(f'{name}: frame at {msg.stamp_ns} ns is not after the last; '
                                      'starting the cycle again')
            frames.clear()
        frames.append((msg.stamp_ns, fields['index'].astype(np.int64), fields['pressure'] / 1e6, velocity))
        self._step_when_ready()

    def _step_when_ready(self) -> None:
        """Step once every surface has its cycle and the cycle period and count are known: the
        clouds may come before the latched experiment metadata (e.g. a restarted node)."""
        if not all(len(f) >= self.config.frames_per_cycle for f in self._frames.values()):
            return
        if self.experiment.metadata is None and not self.config.cycle_period_s:
            return  # the metadata's arrival calls this again
        try:
            self._step()
        except InputError as error:
            self.failure = step_refused(self.state.step + 1, error)
            self.get_logger().error(self.failure)

    def _step(self) -> None:
        metadata = self.experiment.metadata or {}
        count = self.config.frames_per_cycle
        arrays, last_ns = {}, 0
        for name, frames in self._frames.items():
            cycle, self._frames[name] = frames[:count], frames[count:]
            times_ns = np.array([frame[0] for frame in cycle], np.int64)
            last_ns = int(times_ns[-1])
            arrays[name] = ((times_ns - times_ns[0]) / 1e9,
                            np.repeat(np.arange(count), [len(rows) for _, rows, _, _ in cycle]),
                            *(np.concatenate([frame[k] for frame in cycle]) for k in (1, 2, 3)))
        period = pipeline.make_framer(self.config, metadata).period_ns / 1e9
        damage = pipeline.cycle_damage_of_entries(self.joint, arrays, period)
        self.state = pipeline.apply_step(self.state, damage, pipeline.cycles_per_step(self.config, metadata, self.state.step))
        self._publish_step(last_ns)  # the contact node's next cycle waits for it; a restart before the
        self._save()                 # save redoes this step from the last one, as the contact node replays
        self.get_logger().info(f'step {self.state.step}/{self.config.step_count}: {self.state.cycles:g} cycles')
        if self.state.step >= self.config.step_count:
            self.flush()  # finished means every output of the last step is out
            self.finished.set()

    def _save(self) -> None:
        if self.state_path is not None:
            checkpoint.save(self.state, self.state_path)

    # ------------------------------------------------------------ geometry out

    def _publish_step(self, t_ns: int) -> None:
        """The damage first (the contact node waits for it), then the worn geometry off the executor."""
        for surface in self.joint.surfaces:
            s = self.state.surfaces[surface.name]
            e = surface.elements
            centres = e.centres_mm * MM
            points = clouds.records({'x': centres[:, 0], 'y': centres[:, 1], 'z': centres[:, 2],
                                     'step': np.full(len(e), self.state.step), 'wear_depth': s.wear_depth_mm * MM,
                                     'creep': s.creep_mm * MM, 'damage': s.damage_mm * MM}, DAMAGE_POINT)
            self._latch(surface.name, 'damage', cloud_cdr(surface.name, t_ns, points))
        self._geometry.put((self.state, t_ns))

    def _publish_geometry(self) -> None:
        """Worker: worn Mesh and damage Marker of each step, in step order (latched: the last stays)."""
        while True:
            job = self._geometry.get()
            if job is None:
                return
            state, t_ns = (self.state, 0) if job is WARM_UP else job
            try:
                for surface, messages in zip(self.joint.surfaces, self._worn_geometry(state, t_ns)):
                    if job is not WARM_UP:
                        for kind, data in messages.items():
                            self._latch(surface.name, kind, data)
            except Exception:  # the context went down (SIGINT) while publishing
                if not self.context.ok():
                    return
                raise
            finally:
                self._geometry.task_done()

    def _worn_geometry(self, state, t_ns: int) -> list[dict]:
        """Each surface's worn_geometry_cdr, on the painters if there are some."""
        damage = [state.surfaces[s.name].damage_mm for s in self.joint.surfaces]
        if self._pool is None or self.joint.recipe is None:
            return [worn_geometry_cdr(s, d, t_ns) for s, d in zip(self.joint.surfaces, damage)]
        jobs = [self._pool.submit_call(worn_geometry_cdr_of, self.joint.recipe, s.name, d, t_ns)
                for s, d in zip(self.joint.surfaces, damage)]
        return [job.result() for job in jobs]

    def _latch(self, surface: str, kind: str, data: bytes) -> None:
        self.pub[surface][kind].publish(data)
        self.last_published[self.pub[surface][kind].topic_name] = data

    def flush(self) -> None:
        """Block until the worn geometry of every step so far is published, or until the geometry
        thread has ended (the context went down under it: a stop signal), which publishes no more.
        (Queue.join waited for ever then: a SIGTERM as the last step came hung knee-sim run.)"""
        thread, queued = getattr(self, '_geometry_thread', None), self._geometry
        with queued.all_tasks_done:
            while queued.unfinished_tasks and thread is not None and thread.is_alive():
                queued.all_tasks_done.wait(0.05)

    def stop(self, drop_pending: bool = False) -> None:
        """End the geometry thread: after the steps queued, or (drop_pending) after the one it is on."""
        thread = getattr(self, '_geometry_thread', None)  # none yet if the parameters were refused
        while drop_pending:
            try:
                self._geometry.get_nowait()
                self._geometry.task_done()
            except queue.Empty:
                break
        if thread is not None and thread.is_alive():
            self._geometry.put(None)
            thread.join(timeout=5)

    def destroy_node(self) -> None:
        """The geometry worker ends before its publishers go."""
        self.stop()
        super().destroy_node()


def main(args=None):
    from .entry import run_node
    return run_node(WearNode, args)
