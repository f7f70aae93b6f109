"""check_experiment: verify a bag against the stream contract and return its streams as arrays.

The replay and contact pipeline call this before anything else, so that a bad recording fails
at once with the file, topic and message index at fault, instead of producing a wrong pressure
map. Repairs are not attempted except one: messages are read in log-time order, so a file
written out of order (as rosbag2 may) reads correctly.
"""
from dataclasses import dataclass, field

import numpy as np

from ..errors import require
from .samples import stamp_ns
from .contract import ACTUATORS, CHANNELS, POSE_UNIT_KEYS, SI_UNITS, TOPIC_TYPES

QUATERNION_NORM_TOLERANCE = 1e-3


@dataclass
class ActuatorSeries:
    """Actuator feedback, SI as on the wire: values[name] from the channel's position or effort slot."""

    times_ns: np.ndarray
    names: list[str]
    values: dict[str, np.ndarray]


@dataclass
class PoseSeries:
    """A pose stream: child frame in parent frame, metres and unit quaternions (x, y, z, w)."""

    times_ns: np.ndarray
    parent_frame: str
    child_frame: str
    translation_m: np.ndarray
    quaternion_xyzw: np.ndarray

    def matrices_mm(self) -> np.ndarray:
        """(N, 4, 4) poses in millimetres, the core's unit."""
        from ..geometry.transforms import quaternion_to_matrix
        poses = np.tile(np.eye(4), (len(self.times_ns), 1, 1))
        poses[:, :3, :3] = [quaternion_to_matrix(*q) for q in self.quaternion_xyzw]
        poses[:, :3, 3] = self.translation_m * 1000.0
        return poses


@dataclass
class Experiment:
    path: str
    metadata: dict
    actuators: ActuatorSeries | None = None
    poses: dict[str, PoseSeries] = field(default_factory=dict)


def check_experiment(bag, required_topics=None) -> Experiment:
    """All contract topics of `bag` checked and loaded; `required_topics` must be present.

    With required_topics None, at least one contract topic must be present.
    """
    present = [c.topic for c in bag.channels if c.topic in TOPIC_TYPES]
    for topic in required_topics or []:
        bag.channel(topic)  # raises naming the missing topic
    require(bool(present), f'{bag.path}: none of the experiment topics {", ".join(TOPIC_TYPES)} is present '
            f'(topics: {", ".join(c.topic for c in bag.channels) or "none"})')
    units = _check_units(bag)
    experiment = Experiment(str(bag.path), dict(bag.metadata))
    for topic in present:
        channel = bag.channel(topic)
        require(channel.type == TOPIC_TYPES[topic], f'{bag.path}: topic {topic} has type {channel.type}, '
                f'the contract needs {TOPIC_TYPES[topic]}')
        if topic == ACTUATORS:
            experiment.actuators = _actuators(bag, units)
        else:
            experiment.poses[topic] = _poses(bag, topic)
    return experiment


def _check_units(bag) -> dict:
    units = bag.metadata.get('units', {})
    require(isinstance(units, dict), f'{bag.path}: metadata units must map channel names to units, got {units!r}')
    for name, unit in units.items():
        expected = CHANNELS[name].unit if name in CHANNELS else POSE_UNIT_KEYS.get(name)
        if expected is not None:
            require(unit == expected, f'{bag.path}: metadata units: {name} is in {unit!r}, the wire carries '
                    f'{expected!r} (SI); convert when recording')
        else:
            require(unit in SI_UNITS, f'{bag.path}: metadata units: unknown unit {unit!r} for channel {name}; '
                    f'known: {", ".join(sorted(SI_UNITS))}')
    return units


def _where(bag, topic: str, index: int) -> str:
    return f'{bag.path}: topic {topic}, message index {index}'


def _stamp_ns(message) -> int:
    return stamp_ns(message.header.stamp.sec, message.header.stamp.nanosec)


def _check_time(bag, topic: str, index: int, stamp: int, previous: int | None) -> None:
    if previous is None:
        return
    require(stamp != previous, f'{_where(bag, topic, index)}: duplicate timestamp {stamp} ns '
            f'(same header.stamp as message {index - 1})')
    require(stamp > previous, f'{_where(bag, topic, index)}: non-monotonic timestamp {stamp} ns, '
            f'{previous - stamp} ns before message {index - 1}')


def _actuators(bag, units: dict) -> ActuatorSeries:
    times, names, rows = [], None, []
    for log_time, message in bag.decoded(ACTUATORS):
        index = len(times)
        where = _where(bag, ACTUATORS, index)
        current = list(message.name)
        if names is None:
            names = current
            slots = [_slot(bag, name, units) for name in names]
            require(len(set(names)) == len(names), f'{where}: repeated channel names {names}')
        require(current == names, f'{where}: channel names changed from {names} to {current}')
        rows.append(_row(where, message, names, slots))
        stamp = _stamp_ns(message)
        _check_time(bag, ACTUATORS, index, stamp, times[-1] if times else None)
        times.append(stamp)
    require(bool(times), f'{bag.path}: topic {ACTUATORS} has no messages')
    table = np.array(rows).reshape(len(times), len(names))
    return ActuatorSeries(np.array(times, np.int64), names, {n: table[:, i] for i, n in enumerate(names)})


def _slot(bag, name: str, units: dict) -> str:
    if name in CHANNELS:
        return CHANNELS[name].slot
    require(name in units, f'{bag.path}: topic {ACTUATORS}: channel {name} is not a known machine channel; '
            f'give its unit in the metadata units (one of {", ".join(sorted(SI_UNITS))})')
    return SI_UNITS[units[name]]


def _row(where: str, message, names: list[str], slots: list[str]) -> list[float]:
    row = []
    for i, (name, slot) in enumerate(zip(names, slots)):
        values = getattr(message, slot)
        require(len(values) == len(names), f'{where}: {slot} has {len(values)} values for {len(names)} names')
        value = float(values[i])
        require(np.isfinite(value), f'{where}: channel {name} ({slot}) is {value}, not a finite sample')
        row.append(value)
    return row


def _poses(bag, topic: str) -> PoseSeries:
    times, translations, rotations, frames = [], [], [], None
    for log_time, message in bag.decoded(topic):
        index = len(times)
        where = _where(bag, topic, index)
        pair = (message.header.frame_id, message.child_frame_id)
        frames = frames or pair
        require(pair == frames, f'{where}: frames changed from {frames} to {pair}')
        t, q = message.transform.translation, message.transform.rotation
        translation, rotation = [t.x, t.y, t.z], [q.x, q.y, q.z, q.w]
        require(bool(np.all(np.isfinite(translation + rotation))), f'{where}: pose is not finite: '
                f'translation {translation}, rotation {rotation}')
        norm = float(np.linalg.norm(rotation))
        require(abs(norm - 1.0) < QUATERNION_NORM_TOLERANCE, f'{where}: rotation quaternion has norm {norm}, not 1')
        stamp = _stamp_ns(message)
        _check_time(bag, topic, index, stamp, times[-1] if times else None)
        times.append(stamp)
        translations.append(translation)
        rotations.append(rotation)
    require(bool(times), f'{bag.path}: topic {topic} has no messages')
    return PoseSeries(np.array(times, np.int64), frames[0], frames[1], np.array(translations), np.array(rotations))
