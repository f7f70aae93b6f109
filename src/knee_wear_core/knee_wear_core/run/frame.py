"""One frame of an experiment: its contact at one instant of a bag (`knee-sim contact --experiment`).

The streams are interpolated at the instant as the contact node's framer does (translations and
channels linearly, rotations by slerp, held at the ends), each pair posed by its own stream, the
primary pair solved for the load in load mode; every surface gets the report of the two-mesh
`knee-sim contact` (resultants, compartments, saturated elements, the solved pose).
"""
import numpy as np

from ..bagio.framing import ACTUATORS, JOINT_DEFAULTS, _joint_rows, _Stream, interpolate_channel, interpolate_poses
from ..contact.static_solve import _pose_report
from ..errors import require
from ..geometry.joint_coordinates import pose_from_joint_coordinates
from ..wear.cycle import Cycle
from .pipeline import ACTUATOR_TOPIC, PipelineConfig, analysis_to_cycle, build_joint, pose_streams


def frame_cycle(bag, config: PipelineConfig, time_s: float) -> Cycle:
    """A Cycle whose first frame is bag time time_s (seconds from the bag's first message); its
    second, 1 ns later, only makes it a cycle and is never solved."""
    from ..bagio.framing import AnalysisCycle
    from ..bagio.samples import actuator_channels, pose_mm, stamp_ns
    streams = pose_streams(config)
    samples = {name: _Stream() for name in (*streams.values(), ACTUATORS)}
    first = None
    for raw, msg in bag.decoded_messages([ACTUATOR_TOPIC, *streams]):
        t = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
        first = t if first is None else min(first, t)
        if raw.channel.topic == ACTUATOR_TOPIC:
            samples[ACTUATORS].add(t, actuator_channels(msg.name, msg.position, msg.effort))
        else:
            tr, q = msg.transform.translation, msg.transform.rotation
            samples[streams[raw.channel.topic]].add(t, pose_mm((tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w)))
    require(first is not None, f'{bag.path}: holds no message of {", ".join([ACTUATOR_TOPIC, *streams])}')
    at = first + int(round(time_s * 1e9)) + np.array([0, 1], np.int64)  # a Cycle has 2 frames at least
    last = max(s.times_ns[-1] for s in samples.values() if s.times_ns)
    require(0 <= time_s and at[0] <= last, f'--time {time_s} s lies outside the bag (0 to {(last - first) / 1e9:g} s)')
    for name, stream in samples.items():
        require(stream.times_ns or name == ACTUATORS and not config.load_mode and config.pose_source != 'actuators',
                f'{bag.path}: no samples for stream {name!r}')
    if config.pose_source == 'actuators':
        row = _joint_rows(samples[ACTUATORS], at[:1], dict(JOINT_DEFAULTS, **config.preset.joint_defaults))[0]
        poses = np.repeat(pose_from_joint_coordinates(*row)[None], 2, axis=0)
    else:
        poses = interpolate_poses(samples['pose'], at)
    pairs = {name: interpolate_poses(samples[name], at) for name in streams.values() if name != 'pose'} or None
    force = None
    if config.load_mode:
        channel = config.load_channel or config.spec.contact.load_channel
        force = interpolate_channel(samples[ACTUATORS], channel, at)
    analysis = AnalysisCycle(0, at, poses, force, 1.0, pairs)
    return analysis_to_cycle(config, analysis)


def frame_reports(bag, config: PipelineConfig, time_s: float) -> tuple[dict, dict]:
    """(per surface its report, per surface its FrameResult) at bag time time_s."""
    joint = build_joint(config)
    cycle = frame_cycle(bag, config, time_s)
    if hasattr(joint, 'frame_results'):   # joint.paired: the pairs merged, no velocity (one instant)
        results = joint.frame_results(cycle)
    else:
        results = {name: rs[0] for name, rs in joint.run_frames(cycle, range(1)).items()}
    reports = {}
    for name, result in results.items():
        report = result.as_dict()
        report['saturated_elements'] = result.saturated_elements
        report['solved_pose_mm_deg'] = _pose_report(result.pose)
        reports[name] = report
    return reports, results

