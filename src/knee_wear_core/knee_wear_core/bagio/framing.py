"""From recorded streams to analysis cycles: pairing by timestamp, interpolation, segmentation.

The contact node and `knee-sim simulate` both feed samples to a CycleFramer in arrival order
and get the same cycles back, which is why their results agree to rounding. Each cycle is
analysed at frames_per_cycle evenly spaced instants t_k = origin + (c + k / F) T (periodic: the
frame after the last is the next cycle's first). Every stream is interpolated at those instants
(translations and channels linearly, rotations by slerp); the slower stream is interpolated just
like the faster one. A timestamp earlier than its stream's last one starts a new pass (a looped
replay). Samples of the new pass wait until every required stream has started it, so the cycles
do not depend on how the streams interleave on arrival, only on each stream's own order; then
the unfinished cycle of the old pass is dropped and the origin restarts at the new samples.
"""
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError, require
from ..geometry.joint_coordinates import pose_from_joint_coordinates
from ..geometry.transforms import matrix_to_quaternion, quaternion_to_matrix

POSE, ACTUATORS = 'pose', 'actuators'


@dataclass
class AnalysisCycle:
    index: int                      # cycles analysed so far, across passes
    times_ns: np.ndarray            # (F,) int64
    poses: np.ndarray               # (F, 4, 4) mm
    axial_force_n: np.ndarray | None
    period_s: float
    pair_poses: dict | None = None  # pair stream name -> (F, 4, 4) mm (CycleFramer pair_streams)

    @property
    def times_s(self) -> np.ndarray:
        return (self.times_ns - self.times_ns[0]) / 1e9


@dataclass
class _Stream:
    times_ns: list = field(default_factory=list)
    values: list = field(default_factory=list)

    def add(self, t_ns: int, value) -> bool:
        """False if t_ns goes back in time (a new pass)."""
        if self.times_ns and t_ns <= self.times_ns[-1]:
            return False
        self.times_ns.append(int(t_ns))
        self.values.append(value)
        return True

    def drop_before(self, t_ns: int) -> None:
        """Forget samples no longer needed to interpolate at t_ns or later."""
        keep = max(int(np.searchsorted(self.times_ns, t_ns, side='right')) - 1, 0)
        if keep > 0:
            del self.times_ns[:keep], self.values[:keep]


class CycleFramer:
    """Assembles analysis cycles from a pose stream (or joint coordinates) and actuator channels.

    pose_source: 'fluoroscopy' (4x4 poses in mm) or 'actuators' (Grood & Suntay channels).
    load_channel: actuator channel whose value is the applied axial force (load mode), or None.
    pair_streams: names of further pose streams, each required (a joint of several contact pairs,
    each posed by its own stream: add_pose(t, pose, name)); cycles carry them as pair_poses.
    """

    def __init__(self, period_s: float, frames_per_cycle: int = 101, pose_source: str = 'fluoroscopy',
                 load_channel: str | None = 'axial_force', compressive_sign: float = 1.0,
                 joint_defaults: dict | None = None, pair_streams=()):
        require(np.isfinite(period_s) and period_s > 0, f'cycle period must be > 0 s, got {period_s}')
        require(frames_per_cycle >= 2, f'frames per cycle must be >= 2, got {frames_per_cycle}')
        require(pose_source in ('fluoroscopy', 'actuators'),
                f'pose source must be fluoroscopy or actuators, got {pose_source!r}')
        self.period_ns = int(round(period_s * 1e9))
        self.frames = frames_per_cycle
        self.pose_source, self.load_channel, self.sign = pose_source, load_channel, compressive_sign
        self.joint_defaults = dict(JOINT_DEFAULTS, **(joint_defaults or {}))
        self.pair_streams = tuple(pair_streams)
        require(not set(self.pair_streams) & {POSE, ACTUATORS}, f'pair stream names {self.pair_streams} '
                f'must differ from {POSE!r} and {ACTUATORS!r}')
        self.required = {POSE} if pose_source == 'fluoroscopy' else {ACTUATORS}
        self.required.update(self.pair_streams)
        if load_channel is not None:
            self.required.add(ACTUATORS)
        self.cycles_done = 0
        self.passes = 0
        self.count_only = False  # cycles then carry their frame times only (counting a bag's cycles)
        self._reset()

    def _reset(self) -> None:
        names = (POSE, ACTUATORS, *self.pair_streams)
        self.streams = {name: _Stream() for name in names}
        self.later = {name: [] for name in names}   # per stream, samples of passes not begun yet
        self.origin_ns = None
        self.next_in_pass = 0

    def add_pose(self, t_ns: int, pose_mm: np.ndarray, stream: str = POSE) -> list[AnalysisCycle]:
        return self._add(stream, t_ns, np.asarray(pose_mm, float))

    def add_actuators(self, t_ns: int, channels: dict) -> list[AnalysisCycle]:
        return self._add(ACTUATORS, t_ns, dict(channels))

    def add_stamp(self, stream: str, t_ns: int) -> list[AnalysisCycle]:
        """A sample of `stream` (POSE or ACTUATORS) known by its time alone: count_only framers."""
        require(self.count_only, 'add_stamp needs a count_only framer')
        return self._add(stream, t_ns, None)

    def _add(self, stream: str, t_ns: int, value) -> list[AnalysisCycle]:
        if stream not in self.required:
            return []
        later = self.later[stream]
        if later:
            if not later[-1].add(t_ns, value):
                later.append(_Stream([int(t_ns)], [value]))
        elif not self.streams[stream].add(t_ns, value):
            later.append(_Stream([int(t_ns)], [value]))
        out = []
        while all(self.later[s] for s in self.required):
            out += self._complete_cycles()
            self._next_pass()
        return out + self._complete_cycles()

    def _next_pass(self) -> None:
        self.passes += 1
        self.origin_ns, self.next_in_pass = None, 0
        for s in self.required:
            self.streams[s] = self.later[s].pop(0)

    def _start(self) -> None:
        if self.origin_ns is None and all(self.streams[s].times_ns for s in self.required):
            self.origin_ns = max(self.streams[s].times_ns[0] for s in self.required)

    def _frame_times(self, k: int) -> np.ndarray:
        start = self.origin_ns + k * self.period_ns
        return start + (np.arange(self.frames) * self.period_ns) // self.frames

    def _last_frame_ns(self, k: int) -> int:
        """_frame_times(k)[-1], in integers: checked at every sample, so kept cheap."""
        return self.origin_ns + k * self.period_ns + ((self.frames - 1) * self.period_ns) // self.frames

    def _complete_cycles(self) -> list[AnalysisCycle]:
        self._start()
        out = []
        while self.origin_ns is not None:
            last = self._last_frame_ns(self.next_in_pass)
            if any(self.streams[s].times_ns[-1] < last for s in self.required):
                break
            times = self._frame_times(self.next_in_pass)
            out.append(self._cycle(times))
            self.next_in_pass += 1
            self.cycles_done += 1
            for s in self.required:
                self.streams[s].drop_before(int(times[-1]))
        return out

    def _cycle(self, times: np.ndarray) -> AnalysisCycle:
        if self.count_only:
            return AnalysisCycle(self.cycles_done, times, None, None, self.period_ns / 1e9)
        if self.pose_source == 'fluoroscopy':
            poses = interpolate_poses(self.streams[POSE], times)
        else:
            rows = _joint_rows(self.streams[ACTUATORS], times, self.joint_defaults)
            poses = np.array([pose_from_joint_coordinates(*row) for row in rows])
        force = None
        if self.load_channel is not None:
            force = self.sign * interpolate_channel(self.streams[ACTUATORS], self.load_channel, times)
        pairs = {name: interpolate_poses(self.streams[name], times) for name in self.pair_streams} or None
        return AnalysisCycle(self.cycles_done, times, poses, force, self.period_ns / 1e9, pairs)


def interpolate_channel(stream: _Stream, name: str, times_ns: np.ndarray) -> np.ndarray:
    try:
        values = np.array([v[name] for v in stream.values], float)
    except KeyError:
        raise InputError(f'actuator channel {name!r} is missing (channels: {sorted(stream.values[-1])})') from None
    if not np.all(np.isfinite(values)):
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise InputError(f'actuator channel {name!r}: non-finite sample at t = {stream.times_ns[bad]} ns')
    t = np.asarray(stream.times_ns, np.int64)
    return np.interp(times_ns - t[0], t - t[0], values)


JOINT_DEFAULTS = {'aa_rotation': 0.0, 'ml_translation': 0.0}
"""Joint coordinates a machine may leave uncontrolled and unrecorded (SI: rad, m); a preset adds
its nominal superior-inferior offset, from which load mode solves the contact."""


def _joint_rows(stream: _Stream, times_ns: np.ndarray, defaults: dict) -> np.ndarray:
    from ..geometry.joint_coordinates import CHANNELS
    names = stream.values[-1]
    columns = []
    for name in CHANNELS:
        if name in names:
            columns.append(interpolate_channel(stream, name, times_ns))
        elif name in defaults:
            columns.append(np.full(len(times_ns), defaults[name]))
        else:
            raise InputError(f'actuator stream has no {name!r} channel: the pose cannot be built from '
                             'joint coordinates (record it, or use the fluoroscopy stream)')
    return np.stack(columns, axis=1)


def interpolate_poses(stream: _Stream, times_ns: np.ndarray) -> np.ndarray:
    """Linear translation and slerp rotation between the bracketing samples (held at the ends)."""
    t = np.asarray(stream.times_ns, np.int64)
    poses = np.asarray(stream.values)
    right = np.clip(np.searchsorted(t, times_ns, side='right'), 1, len(t) - 1) if len(t) > 1 else np.zeros_like(times_ns)
    left = np.maximum(right - 1, 0)
    span = (t[right] - t[left]).astype(float)
    w = np.clip(np.where(span > 0, (times_ns - t[left]) / np.where(span > 0, span, 1.0), 0.0), 0.0, 1.0)
    out = np.repeat(np.eye(4)[None], len(times_ns), axis=0)
    out[:, :3, 3] = (1 - w)[:, None] * poses[left, :3, 3] + w[:, None] * poses[right, :3, 3]
    for i in range(len(times_ns)):
        out[i, :3, :3] = _slerp(poses[left[i], :3, :3], poses[right[i], :3, :3], w[i])
    return out


def _slerp(a: np.ndarray, b: np.ndarray, w: float) -> np.ndarray:
    if w == 0.0:
        return a
    if w == 1.0:
        return b
    qa, qb = matrix_to_quaternion(a), matrix_to_quaternion(b)
    dot = float(qa @ qb)
    if dot < 0:
        qb, dot = -qb, -dot
    angle = np.arccos(min(dot, 1.0))
    if angle < 1e-12:
        q = qa
    else:
        q = (np.sin((1 - w) * angle) * qa + np.sin(w * angle) * qb) / np.sin(angle)
    return quaternion_to_matrix(*q)
