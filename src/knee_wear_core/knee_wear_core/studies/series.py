"""Per-frame contact as compare scores it, read from any of the three places it is kept:
a `knee-sim simulate` folder (contact_frames.json), a `knee-sim run` folder (outputs.mcap, its
/knee_sim/contact/<surface>/summary and solved_pose) or a measured bag (docs/streams.md).

Series: {surface: {'time_s' (F,), 'groups': {group: {'force_n', 'area_mm2', 'cop_mm' (F, 3)}},
'pose' (F, 4, 4) mm or None}}, times from the series' first frame."""
import json
from pathlib import Path

import numpy as np

from ..bagio import clouds, open_bag
from ..errors import require
from ..experiments.measured import COMPARTMENTS, MEASURED_POSE, PRESSURE_FIELDS
from ..run.frames import FILE as FRAMES_FILE

RUN_SUMMARY = '/knee_sim/contact/{}/summary'
RUN_POSE = '/knee_sim/contact/solved_pose'


def read_run(folder) -> dict:
    folder = Path(folder)
    if (folder / FRAMES_FILE).is_file():
        return _from_frames_file(folder / FRAMES_FILE)
    require((folder / 'outputs.mcap').is_file(),
            f'{folder}: holds neither {FRAMES_FILE} (knee-sim simulate) nor outputs.mcap (knee-sim run)')
    return read_bag(folder / 'outputs.mcap', '/knee_sim/contact/', RUN_POSE, last_cycle=True)


def read_measured(path) -> dict:
    series = read_bag(path, '/knee_sim/measured/', MEASURED_POSE)
    for surface, maps in read_pressure_maps(path).items():
        series.setdefault(surface, _assemble(maps, _poses(path, MEASURED_POSE)))
    require(series, f'{path}: no /knee_sim/measured/<surface>/summary topic (docs/streams.md, Measured contact)')
    return series


def _from_frames_file(path: Path) -> dict:
    data = json.loads(path.read_text())
    out = {}
    for surface, entry in data.items():
        groups = {g: {'force_n': np.asarray(v['force_n'], float), 'area_mm2': np.asarray(v['area_mm2'], float),
                      'cop_mm': np.array([[np.nan if c is None else c for c in row] for row in v['cop_mm']], float)}
                  for g, v in entry['groups'].items()}
        time_s = np.asarray(entry['time_s'], float)
        out[surface] = {'time_s': time_s - time_s[0], 'groups': groups,
                        'pose': np.asarray(entry['pose'], float) if entry.get('pose') else None}
    return out


def read_bag(path, prefix: str, pose_topic: str, last_cycle: bool = False) -> dict:
    """Summaries on <prefix><surface>/summary and poses on pose_topic, per surface."""
    bag = open_bag(path)
    topics = [c.topic for c in bag.channels if c.topic.startswith(prefix) and c.topic.endswith('/summary')]
    rows = {t: [] for t in topics}
    poses = []
    for raw, msg in bag.decoded_messages(topics + [pose_topic]):
        if raw.channel.topic == pose_topic:
            poses.append((_stamp_ns(msg), _pose_mm(msg)))
        else:
            rows[raw.channel.topic].append((_stamp_ns(msg), _statuses(msg)))
    out = {}
    for topic, frames in rows.items():
        if not frames:
            continue
        if last_cycle:
            frames = _last_cycle(frames)
        surface = topic[len(prefix):-len('/summary')]
        out[surface] = _assemble(frames, poses)
    return out


def read_pressure_maps(path) -> dict:
    """Per surface, [(stamp ns, statuses)] of each /knee_sim/measured/<surface>/pressure map,
    summed per compartment as the run's summaries are (force, area in contact, COP)."""
    bag = open_bag(path)
    topics = [c.topic for c in bag.channels if c.topic.startswith('/knee_sim/measured/')
              and c.topic.endswith('/pressure')]
    out = {}
    for raw, msg in bag.decoded_messages(topics):
        surface = raw.channel.topic[len('/knee_sim/measured/'):-len('/pressure')]
        out.setdefault(surface, []).append((_stamp_ns(msg), _map_statuses(raw.channel.topic, msg)))
    return out


def _map_statuses(topic: str, msg) -> dict:
    cells = cloud_columns(topic, msg)
    load = cells['pressure'] * cells['area']
    groups = {'total': np.ones(len(load), bool)}
    groups.update({name: cells['compartment'] == i for i, name in enumerate(COMPARTMENTS)})
    out = {}
    for name, rows in groups.items():
        force = float(load[rows].sum())
        values = {'total_force_n': force, 'contact_area_m2': float(cells['area'][rows & (cells['pressure'] > 0)].sum())}
        if force > 0:
            values.update({f'cop_{a}_m': float(load[rows] @ cells[a][rows]) / force for a in 'xyz'})
        out[name] = values
    return out


def cloud_columns(topic: str, msg) -> dict:
    """The PRESSURE_FIELDS of a PointCloud2 as float64 columns, whatever numeric datatype each has."""
    cells = clouds.cloud_columns(msg, topic)
    missing = [n for n in PRESSURE_FIELDS if n not in cells]
    require(not missing, f'{topic}: pressure map lacks fields {missing} (docs/streams.md)')
    return {name: cells[name].astype(float) for name in PRESSURE_FIELDS}


def _poses(path, topic: str) -> list:
    return [(_stamp_ns(msg), _pose_mm(msg)) for _, msg in open_bag(path).decoded_messages([topic])]


def _stamp_ns(msg) -> int:
    """The stamp in integer ns: as seconds since 1970 a float keeps only 0.2 us."""
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _pose_mm(msg) -> np.ndarray:
    from ..bagio.samples import pose_mm
    tr, q = msg.transform.translation, msg.transform.rotation
    return pose_mm((tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w))


def _statuses(msg) -> dict:
    """{group: {key: float}} of one DiagnosticArray ('<surface>/<group>' names)."""
    return {s.name.rsplit('/', 1)[-1]: {kv.key: float(kv.value) for kv in s.values} for s in msg.status}


def _last_cycle(frames: list) -> list:
    """The frames from the last restart of the 'frame' counter (knee-sim run's summaries number
    the frames of each analysed cycle from 0)."""
    counters = [f[1].get('total', {}).get('frame', 0.0) for f in frames]
    starts = [i for i, c in enumerate(counters) if c == 0.0]
    return frames[starts[-1]:] if starts else frames


def _assemble(frames: list, poses: list) -> dict:
    times = np.array([t for t, _ in frames])
    groups = {}
    for name in frames[0][1]:
        values = [statuses.get(name, {}) for _, statuses in frames]
        cop = np.array([[v.get(f'cop_{a}_m', np.nan) * 1e3 for a in 'xyz'] for v in values])
        groups[name] = {'force_n': np.array([v.get('total_force_n', np.nan) for v in values]),
                        'area_mm2': np.array([v.get('contact_area_m2', np.nan) * 1e6 for v in values]),
                        'cop_mm': cop}
    pose = None
    if poses:
        stamps = np.array([t for t, _ in poses])
        pose = np.array([poses[int(np.argmin(np.abs(stamps - t)))][1] for t in times])
    return {'time_s': (times - times[0]) * 1e-9, 'groups': groups, 'pose': pose}
