"""What the replay pipeline reads from the experiment file: which streams pose which pair, how.

PipelineConfig names the file (parameter `experiment`) or a shipped one by its shorthand
(`geometry: dm | patellofemoral | lenhart2015`); this module turns the file's pairs into the Preset the
pipeline has always used for its one pair (pose topic, whether the stream is inverted, the frame
ids of the solved pose, cycles, actuator defaults), plus the further pairs' streams.
"""
from dataclasses import dataclass
from pathlib import Path

from ..experiments.generate import shipped_experiment
from ..experiments.schema import Experiment, read_experiment

SHORTHANDS = ('dm', 'patellofemoral', 'lenhart2015')
"""`geometry` values: each names a shipped experiment file (experiments.generate.shipped_experiment)."""

_READ = {}   # (path, mtime_ns, size) -> Experiment: read once per process


@dataclass(frozen=True)
class Preset:
    pose_topic: str | None
    invert_pose: bool           # the stream gives the casting in the target frame
    frames: tuple               # (parent, child) frame ids of the casting and target surfaces
    cycles: float | None
    joint_defaults: dict


@dataclass(frozen=True)
class PairStream:
    """A pair other than the primary, posed by its own TransformStamped stream."""

    pair: str
    topic: str
    invert_pose: bool


def experiment_file(experiment: str, geometry: str) -> Path:
    return Path(experiment) if experiment else shipped_experiment(geometry)


def load(experiment: str, geometry: str) -> Experiment:
    path = experiment_file(experiment, geometry).resolve()
    stat = path.stat() if path.is_file() else None
    key = (str(path), stat.st_mtime_ns, stat.st_size) if stat else None
    if key is None or key not in _READ:
        spec = read_experiment(path)   # refuses a missing file with its name
        _READ[key] = spec
    return _READ[key]


def preset_of(spec: Experiment) -> Preset:
    pair = spec.primary
    pose = pair.pose
    frames = (spec.surfaces[pair.casting].body, spec.surfaces[pair.target].body)
    return Preset(pose.topic, pose.gives == 'casting_in_target', frames, spec.cycles_represented,
                  dict(pose.actuators or ()))


def pair_streams(spec: Experiment) -> list[PairStream]:
    """Every pair but the primary; each needs a pose topic (actuators pose the primary pair only)."""
    from ..errors import InputError
    out = []
    for pair in spec.pairs:
        if pair.name == spec.contact.pair:
            continue
        if pair.pose.topic is None:
            raise InputError(f'experiment {spec.path}: pairs.{pair.name}.pose: needs a topic (the actuator '
                             'channels pose the primary pair only)')
        out.append(PairStream(pair.name, pair.pose.topic, pair.pose.gives == 'casting_in_target'))
    return out
