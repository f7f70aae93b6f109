"""One loading cycle: recorded timestamps with a pose (and, in load mode, an axial force) each.

The wear engine integrates over these frames as they were recorded, so the timestamps must be
strictly increasing: a reordered or repeated timestamp would give a zero or negative time step
and a meaningless sliding velocity, and is rejected rather than silently sorted or merged.
"""
from dataclasses import dataclass

import numpy as np

from ..errors import InputError, require


@dataclass(frozen=True)
class Frame:
    """One recorded instant, as a ROS node receives it."""

    time_s: float
    pose: np.ndarray                  # 4x4, target frame in the casting frame, mm
    axial_force_n: float | None = None


@dataclass
class Cycle:
    """A sequence of frames that is repeated (extrapolated) N times by the wear simulation.

    poses are the primary pair's target frame in its casting frame (e.g. femur in insert).
    With axial_force_n the free DOFs are solved from the load (load mode), otherwise every
    pose is prescribed (kinematic mode). period_s, if given, makes the time derivatives and
    frame durations periodic: the frame after the last is the first, at t0 + period_s.
    """

    times_s: np.ndarray
    poses: np.ndarray
    axial_force_n: np.ndarray | None = None
    name: str = 'cycle'
    period_s: float | None = None
    pair_poses: dict | None = None
    """A joint of several contact pairs (joint.paired): pair name -> (F, 4, 4) poses of each pair but
    the primary (whose poses are `poses`), target frame in casting frame, mm."""

    def __post_init__(self):
        self.times_s = check_times(self.times_s, self.name)
        self.poses = _check_poses(self.poses, len(self.times_s), self.name)
        if self.pair_poses:
            self.pair_poses = {name: _check_poses(p, len(self.times_s), f'{self.name} pair {name}')
                               for name, p in self.pair_poses.items()}
        if self.axial_force_n is not None:
            self.axial_force_n = _check_forces(self.axial_force_n, len(self.times_s), self.name)
        if self.period_s is not None:
            span = float(self.times_s[-1] - self.times_s[0])
            require(np.isfinite(self.period_s) and self.period_s > span,
                    f'cycle {self.name}: period {self.period_s} s must exceed the span of its timestamps '
                    f'({span} s); the first frame is repeated one period after itself')

    def __len__(self) -> int:
        return len(self.times_s)

    @property
    def load_mode(self) -> bool:
        return self.axial_force_n is not None

    @property
    def duration_s(self) -> float:
        """Time covered by one cycle: the period, or the span of the timestamps."""
        return float(self.period_s) if self.period_s is not None else float(self.times_s[-1] - self.times_s[0])

    @classmethod
    def from_frames(cls, frames, name: str = 'cycle', period_s: float | None = None) -> 'Cycle':
        """Build a cycle from Frame records (all with a force, or none)."""
        frames = list(frames)
        require(len(frames) >= 2, f'cycle {name}: needs at least 2 frames, got {len(frames)}')
        forces = [f.axial_force_n for f in frames]
        has_force = [f is not None for f in forces]
        require(all(has_force) or not any(has_force),
                f'cycle {name}: either every frame carries an axial force or none does')
        return cls(np.array([f.time_s for f in frames], float), np.array([f.pose for f in frames], float),
                   np.array(forces, float) if all(has_force) else None, name, period_s)


def check_times(times_s, name: str = 'cycle') -> np.ndarray:
    """Timestamps as a float array; at least 2, finite and strictly increasing."""
    times = np.asarray(times_s, float)
    require(times.ndim == 1, f'cycle {name}: timestamps must be a 1-D sequence, got shape {times.shape}')
    require(len(times) >= 2, f'cycle {name}: needs at least 2 frames to define a motion, got {len(times)}')
    bad = np.flatnonzero(~np.isfinite(times))
    require(len(bad) == 0, f'cycle {name}: timestamp of frame {bad[0] if len(bad) else 0} is not finite')
    step = np.diff(times)
    same = np.flatnonzero(step == 0)
    if len(same):
        i = int(same[0])
        raise InputError(f'cycle {name}: duplicated timestamp {float(times[i])!r} s at frames {i} and {i + 1} '
                         f'({len(same)} duplicates); remove repeated frames')
    back = np.flatnonzero(step < 0)
    if len(back):
        i = int(back[0])
        raise InputError(f'cycle {name}: timestamps are not sorted: frame {i + 1} at {float(times[i + 1])!r} s '
                         f'comes after frame {i} at {float(times[i])!r} s')
    return times


def _check_poses(poses, count: int, name: str) -> np.ndarray:
    poses = np.asarray(poses, float)
    require(poses.shape == (count, 4, 4),
            f'cycle {name}: needs one 4x4 pose per timestamp ({count}), got shape {poses.shape}')
    bad = np.flatnonzero(~np.all(np.isfinite(poses), axis=(1, 2)))
    require(len(bad) == 0, f'cycle {name}: pose of frame {bad[0] if len(bad) else 0} is not finite')
    return poses


def _check_forces(forces, count: int, name: str) -> np.ndarray:
    forces = np.asarray(forces, float)
    require(forces.shape == (count,),
            f'cycle {name}: needs one axial force per timestamp ({count}), got shape {forces.shape}')
    bad = np.flatnonzero(~np.isfinite(forces) | (forces < 0))
    require(len(bad) == 0, f'cycle {name}: axial force of frame {bad[0] if len(bad) else 0} '
            f'must be finite and >= 0 N, got {float(forces[bad[0]]) if len(bad) else None}')
    return forces
