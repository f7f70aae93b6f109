"""An OpenSim motion (.mot/.sto of coordinates) with its model (.osim) as pose streams.

Each BodyPair names a topic and two bodies of the model: the child body's pose in the parent
body's frame at every row, through the joints between them (their offset frames, transform axes
and functions, knee_wear_core.opensim). Frame ids are the body names unless given.
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import require
from ...opensim import load_model, read_motion
from ...opensim.kinematics import coordinate_values, relative_pose
from ..contract import TRANSFORM_STAMPED
from .streams import sources, stamps_ns, transform_message, write_streams


@dataclass(frozen=True)
class BodyPair:
    topic: str
    parent_body: str
    child_body: str
    parent_frame: str | None = None
    child_frame: str | None = None


def model_beside(motion_path) -> Path:
    """The one .osim file in the motion's folder."""
    found = sorted(Path(motion_path).parent.glob('*.osim'))
    require(len(found) == 1, f'{motion_path}: {len(found)} .osim files beside it; name the model')
    return found[0]


def motion_poses(motion_path, model_path, pair: BodyPair, start_s=None, stop_s=None):
    """(times_s, poses (N, 4, 4) in m) of one body pair over the motion's rows in [start_s, stop_s]."""
    model, motion = load_model(model_path), read_motion(motion_path)
    keep = np.ones(len(motion.times_s), bool)
    keep &= motion.times_s >= (start_s if start_s is not None else -np.inf) - 1e-9
    keep &= motion.times_s <= (stop_s if stop_s is not None else np.inf) + 1e-9
    require(bool(keep.any()), f'{motion_path}: no rows between {start_s} and {stop_s} s')
    values = coordinate_values(model, motion, pair.parent_body, pair.child_body)
    poses = relative_pose(model, pair.parent_body, pair.child_body, values, len(motion.times_s))
    return motion.times_s[keep], poses[keep]


def import_opensim_motion(motion_path, out, pairs: list[BodyPair], model_path=None, start_s=None, stop_s=None,
                          metadata: dict | None = None) -> Path:
    """Write one TransformStamped topic per body pair in a new bag at `out`."""
    require(bool(pairs), f'{motion_path}: name at least one pair of bodies')
    model_path = Path(model_path) if model_path else model_beside(motion_path)
    stream, topics, first = [], {}, None
    for pair in pairs:
        require(pair.topic not in topics, f'topic {pair.topic} given twice')
        times, poses = motion_poses(motion_path, model_path, pair, start_s, stop_s)
        first = times[0]
        parent, child = pair.parent_frame or pair.parent_body, pair.child_frame or pair.child_body
        stream += [(int(t), pair.topic, transform_message(int(t), parent, child, pose))
                   for t, pose in zip(stamps_ns(times), poses)]
        topics[pair.topic] = TRANSFORM_STAMPED
    info = {'units': {'translation': 'm', 'rotation': 'quaternion'}, 'time_offset_s': float(first),
            'poses': {p.topic: f'{p.child_body} in {p.parent_body} ({Path(model_path).name})' for p in pairs},
            **(metadata or {}), 'sources': sources(metadata, motion_path, model_path)}
    return write_streams(out, info, topics, stream)
