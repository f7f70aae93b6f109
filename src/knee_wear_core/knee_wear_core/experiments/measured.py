"""Measured contact as a bag (docs/streams.md, "Measured contact"), and seed 000's static test.

A pressure-sensor or model-calibration test gives per frame, per compartment, the total force,
the contact area and the centre of pressure. Here they travel as the same DiagnosticArray that
`knee-sim run` publishes on /knee_sim/contact/<surface>/summary, on /knee_sim/measured/<surface>/
summary: one status per group '<surface>/<total|medial|lateral>' with keys total_force_n,
contact_area_m2 and, where measured, cop_x_m, cop_y_m, cop_z_m (SI, the surface's frame).

pf_static_test: the input experiment of seed 000's static contact test on the parametric joint
(the patella held at 30 deg flexion under 423 N, two 1 s cycles). pf_static_measured: its
Table 1 measurement (medial 182 N 155 mm^2, lateral 241 N 280 mm^2; no centre of pressure)."""
import math
from pathlib import Path

import numpy as np

from ..bagio.contract import ACTUATORS, JOINT_STATE, PATELLA, TRANSFORM_STAMPED
from ..bagio.recording import quantise
from ..geometry.transforms import matrix_to_quaternion
from .sources import START_NS, joint_state, patella_transform_m, stamp, transform, write_bag
from .studies import PF_STATIC_FLEXION_DEG, PF_STATIC_FORCE_N

DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'
POINT_CLOUD2 = 'sensor_msgs/msg/PointCloud2'
PRESSURE_FIELDS = ('x', 'y', 'z', 'pressure', 'area', 'compartment')
"""A pressure map's per-cell fields, float64: centre (m, the surface's frame), pressure (Pa),
cell area (m^2), compartment (0 medial, 1 lateral)."""
COMPARTMENTS = ('medial', 'lateral')
MEASURED_POSE = '/knee_sim/measured/pose'
SEED_000 = ('seed 000 (computational wear simulation of patellofemoral articular cartilage during in vitro '
            'testing), Table 1: static contact test, Tekscan-measured force and area per facet')
STATIC_TABLE_1 = {'medial': (182.0, 155.0), 'lateral': (241.0, 280.0)}   # force N, area mm^2
STATIC_PERIOD_S = 1.0
STATIC_RATE_HZ = 100
MEASURED_RATE_HZ = 10


def measured_topic(surface: str, leaf: str = 'summary') -> str:
    return f'/knee_sim/measured/{surface}/{leaf}'


def pressure_message(time_ns: int, surface: str, cells: np.ndarray) -> dict:
    """PointCloud2 of cells (n, 6) in PRESSURE_FIELDS order, float64, little-endian."""
    cells = np.ascontiguousarray(cells, '<f8')
    fields = [{'name': name, 'offset': 8 * i, 'datatype': 8, 'count': 1} for i, name in enumerate(PRESSURE_FIELDS)]
    return {'header': {'stamp': stamp(time_ns), 'frame_id': surface}, 'height': 1, 'width': len(cells),
            'fields': fields, 'is_bigendian': False, 'point_step': 8 * len(PRESSURE_FIELDS),
            'row_step': 8 * len(PRESSURE_FIELDS) * len(cells), 'data': np.frombuffer(cells.tobytes(), np.uint8),
            'is_dense': True}


def summary_message(time_ns: int, surface: str, groups: dict) -> dict:
    """DiagnosticArray of {group: {'force_n', 'area_mm2', 'cop_mm' (optional)}} in SI."""
    statuses = []
    for group, values in groups.items():
        pairs = [('total_force_n', values['force_n']), ('contact_area_m2', values['area_mm2'] * 1e-6)]
        if values.get('cop_mm') is not None:
            pairs += [(f'cop_{a}_m', c * 1e-3) for a, c in zip('xyz', values['cop_mm'])]
        statuses.append({'level': 0, 'name': f'{surface}/{group}', 'message': 'measured',
                         'hardware_id': surface, 'values': [{'key': k, 'value': repr(float(v))} for k, v in pairs]})
    return {'header': {'stamp': stamp(time_ns), 'frame_id': surface}, 'status': statuses}


def measured_bag(path, metadata: dict, surface: str, frames: list, poses_m: list | None = None,
                 maps: list | None = None) -> Path:
    """frames: [(time_ns, groups)]; poses_m: [(time_ns, 4x4 opposing surface in the surface's frame, m)];
    maps: [(time_ns, cells (n, 6) as PRESSURE_FIELDS)], a pressure sensor's per-cell map."""
    topics, stream = {}, []
    if frames:
        topics[measured_topic(surface)] = DIAGNOSTIC_ARRAY
        stream += [(t, measured_topic(surface), summary_message(t, surface, groups)) for t, groups in frames]
    if maps:
        topics[measured_topic(surface, 'pressure')] = POINT_CLOUD2
        stream += [(t, measured_topic(surface, 'pressure'), pressure_message(t, surface, cells)) for t, cells in maps]
    if poses_m:
        topics[MEASURED_POSE] = TRANSFORM_STAMPED
        stream += [(t, MEASURED_POSE, _pose_message(t, surface, pose)) for t, pose in poses_m]
    return write_bag(path, metadata, topics, stream)


def _pose_message(time_ns: int, surface: str, pose_m) -> dict:
    pose_m = np.asarray(pose_m, float)
    message = transform(time_ns, PATELLA, pose_m[:3, 3], matrix_to_quaternion(pose_m[:3, :3]))
    message['header']['frame_id'], message['child_frame_id'] = surface, 'opposing'
    return message


def pf_static_test(path) -> Path:
    flexion = float(quantise(math.radians(PF_STATIC_FLEXION_DEG), 'rad'))
    pose = patella_transform_m(flexion)   # fixed arithmetic, as the Force 5 bag's: the same bits anywhere
    stream = []
    for k in range(2 * STATIC_RATE_HZ + 1):
        t = START_NS + k * 1_000_000_000 // STATIC_RATE_HZ
        stream.append((t, ACTUATORS, joint_state(t, ['flexion', 'axial_force'], [flexion, float('nan')],
                                                 [float('nan'), PF_STATIC_FORCE_N])))
        stream.append((t, PATELLA, transform(t, PATELLA, *pose)))
    metadata = {'subject': 'parametric patellofemoral joint (stand-in for seed 000 cadaver specimen)',
                'geometry_preset': 'patellofemoral', 'activity': 'static contact test',
                'cycles_recorded': 2, 'cycles_represented': 1, 'cycle_period_s': STATIC_PERIOD_S,
                'static_flexion_deg': PF_STATIC_FLEXION_DEG, 'static_force_n': PF_STATIC_FORCE_N,
                'units': {'flexion': 'rad', 'axial_force': 'N', 'translation': 'm', 'rotation': 'quaternion'},
                'sources': [SEED_000 + ': the total force, 182 + 241 N, at 30 deg flexion']}
    return write_bag(path, metadata, {ACTUATORS: JOINT_STATE, PATELLA: TRANSFORM_STAMPED}, stream)


def pf_static_measured(path) -> Path:
    groups = {side: {'force_n': f, 'area_mm2': a} for side, (f, a) in STATIC_TABLE_1.items()}
    groups['total'] = {'force_n': sum(f for f, _ in STATIC_TABLE_1.values()),
                       'area_mm2': sum(a for _, a in STATIC_TABLE_1.values())}
    frames = [(START_NS + k * 1_000_000_000 // MEASURED_RATE_HZ, groups) for k in range(MEASURED_RATE_HZ + 1)]
    metadata = {'subject': 'seed 000 patellofemoral specimen, static contact test', 'measures': 'patella',
                'run_to_compare': 'pf_static_test', 'sources': [SEED_000]}
    return measured_bag(path, metadata, 'patella', frames)
