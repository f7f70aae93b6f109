"""Data and profiles behind the shipped experiments (experiments.py): readers, loads, messages.

Everything is deterministic (fixed nominal start time, seeded variation, no wall clock), and what
is written does not depend on the machine's numerics (recording.py), so the bags regenerate byte
for byte anywhere. Numbers derived from the data (gait period, stance fraction) are
recorded in each bag's metadata; docs/streams.md explains the choices.
"""
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from ..bagio import BagWriter
from ..bagio.contract import FRAMES
from ..bagio.recording import quantise, quaternion_xyz, rotate
from ..errors import require
from .designs import PatellofemoralDesign, data_file
from ..geometry.transforms import pose_matrix

START_NS = 1_704_067_200 * 1_000_000_000
"""2024-01-01T00:00:00Z: a fixed nominal recording time (not the date of any experiment)."""
BODY_WEIGHT_KG = 69.98
"""Subject DM's mass in the accompanying model (data/dm_tka/NOTICE.md)."""
GRAVITY = 9.80665
CYCLES = 5
SEED = 4
STANCE_THRESHOLD_N = 20.0
"""Vertical force above which a foot is on the plate."""
MIN_STANCE_S = 0.1
"""Shorter runs above threshold are plate noise (FP1 flickers for 4 ms after toe-off)."""
AXIAL_RANGE_BW = (0.25, 3.0)
"""Seed 004: vertical GRF scaled to lie between 0.25 and 3.0 body weight."""
VARIATION_GAIN = 0.005
"""Cycle-to-cycle amplitude variation, +- fraction (drawn per cycle boundary, linear between)."""
VARIATION_NOISE = (0.001, 0.003)
"""Feedback noise: standard deviation and clip, as fractions of each channel's range."""
SIMULATOR_RATE_HZ = 1000
FORCE5_RATE_HZ = 500
PATELLA_RATE_HZ = 100
PHASE_TOLERANCE = 1e-6
ARTEFACT_FORCE_N = 5000.0
"""Patellofemoral force above which a JAM frame is an unconverged artefact (one frame: 29 kN)."""


# ---------------------------------------------------------------- the data


def read_sto(path) -> dict[str, np.ndarray]:
    """OpenSim storage file: columns by name."""
    lines = Path(path).read_text().splitlines()
    header_end = next(i for i, line in enumerate(lines) if line.strip() == 'endheader')
    names = lines[header_end + 1].split('\t')
    table = np.loadtxt(lines[header_end + 2:], ndmin=2)
    require(table.shape[1] == len(names), f'{path}: {table.shape[1]} columns but {len(names)} names')
    return {name: table[:, i] for i, name in enumerate(names)}


def read_csv(path) -> dict[str, np.ndarray]:
    table = np.genfromtxt(path, delimiter=',', names=True)
    return {name: np.asarray(table[name], float) for name in table.dtype.names}


def dm_fluoroscopy() -> dict[str, np.ndarray]:
    """DM's measured gait cycle, 0..100 % in 1 % steps (101 rows; mm and rad)."""
    return read_csv(data_file('dm_tka', 'fluoroscopic_gait_6dof.csv'))


def plate_columns(foot_body: str) -> list[str]:
    """Vertical-force columns of the plates that load `foot_body` (DM_ngait_og1_external_loads.xml)."""
    root = ElementTree.parse(data_file('dm_tka', 'DM_ngait_og1_external_loads.xml')).getroot()
    return [force.findtext('force_identifier').strip() + 'y' for force in root.iter('ExternalForce')
            if force.findtext('applied_to_body').strip() == foot_body]


def stance_runs(times_s: np.ndarray, force_n: np.ndarray) -> list[tuple[int, int]]:
    """(first, last) sample indices of each contact lasting at least MIN_STANCE_S."""
    on = np.concatenate([[False], force_n > STANCE_THRESHOLD_N, [False]]).astype(int)
    starts, ends = np.flatnonzero(np.diff(on) == 1), np.flatnonzero(np.diff(on) == -1) - 1
    return [(s, e) for s, e in zip(starts, ends) if times_s[e] - times_s[s] >= MIN_STANCE_S]


@dataclass(frozen=True)
class GaitLoad:
    """One right-foot stance of DM's overground trial and the gait timing it implies."""

    stance_times_s: np.ndarray
    stance_force_n: np.ndarray
    period_s: float
    """Left heel strike to left heel strike (the two left plates), rounded to 1 ms."""
    stance_fraction: float
    """Right stance duration over the period, rounded to 0.001."""


def dm_gait_load() -> GaitLoad:
    grf = read_sto(data_file('dm_tka', 'DM_ngait_og1_grf.sto'))
    times = grf['time']
    (right,) = plate_columns('calcn_r')
    first, last = max(stance_runs(times, grf[right]), key=lambda run: run[1] - run[0])
    left_strikes = sorted(times[s] for column in plate_columns('calcn_l') for s, _ in stance_runs(times, grf[column]))
    require(len(left_strikes) >= 2, 'DM_ngait_og1_grf.sto: fewer than two left heel strikes')
    period = round(left_strikes[1] - left_strikes[0], 3)
    fraction = round((times[last] - times[first]) / period, 3)
    return GaitLoad(times[first:last + 1], grf[right][first:last + 1], period, fraction)


def axial_force_n(load: GaitLoad, phase: np.ndarray) -> np.ndarray:
    """Seed 004's axial load at gait phase 0..1: stance GRF scaled to 0.25..3.0 BW, swing 0.25 BW."""
    phase = np.asarray(phase, float) % 1.0
    low, high = (bw * BODY_WEIGHT_KG * GRAVITY for bw in AXIAL_RANGE_BW)
    grf = load.stance_force_n
    scaled = low + (grf - grf.min()) / (grf.max() - grf.min()) * (high - low)
    stance_s = load.stance_times_s
    in_stance = phase < load.stance_fraction
    times = stance_s[0] + phase / load.stance_fraction * (stance_s[-1] - stance_s[0])
    return np.where(in_stance, np.interp(times, stance_s, scaled), low)


def periodic_profile(phase_table: np.ndarray, values: np.ndarray):
    """Periodic cubic spline of one cycle sampled at phases in [0, 1); closes on the first sample."""
    keep = phase_table < 1.0 - PHASE_TOLERANCE  # the 100 % row is the next cycle's 0 %
    spline = CubicSpline(np.append(phase_table[keep], 1.0), np.append(values[keep], values[keep][0]),
                         bc_type='periodic')
    return lambda phase: spline(np.asarray(phase, float) % 1.0)


def machine_feedback(nominal: np.ndarray, phase_total: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Nominal profile with a real controller's cycle-to-cycle variation, within 1 % of its range.

    Amplitude about the mean varies by +-0.5 % (per cycle, linear in between) plus clipped
    feedback noise (0.1 % sd, at most 0.3 %); together at most 0.8 % of the range.
    """
    cycles = int(np.ceil(phase_total.max() + 1e-12)) + 1
    gains = rng.uniform(-VARIATION_GAIN, VARIATION_GAIN, cycles)
    gain = np.interp(phase_total, np.arange(cycles), gains)
    span = float(np.ptp(nominal))
    sd, clip = VARIATION_NOISE
    noise = np.clip(rng.standard_normal(len(nominal)) * sd, -clip, clip) * span
    mean = float(nominal.mean())
    return mean + (nominal - mean) * (1.0 + gain) + noise


# ---------------------------------------------------------------- messages


def stamp(time_ns: int) -> dict:
    return {'sec': int(time_ns // 1_000_000_000), 'nanosec': int(time_ns % 1_000_000_000)}


def joint_state(time_ns: int, names, positions, efforts) -> dict:
    """One actuator sample; position/effort lists are empty when no channel uses them."""
    return {'header': {'stamp': stamp(time_ns), 'frame_id': ''}, 'name': list(names),
            'position': [float(v) for v in positions], 'velocity': [], 'effort': [float(v) for v in efforts]}


def transform(time_ns: int, topic: str, translation_m, quaternion_xyzw) -> dict:
    """TransformStamped of a translation (metres) and a unit quaternion, frames as the contract names them."""
    tx, ty, tz = map(float, translation_m)
    x, y, z, w = map(float, quaternion_xyzw)
    parent, child = FRAMES[topic]
    return {'header': {'stamp': stamp(time_ns), 'frame_id': parent}, 'child_frame_id': child,
            'transform': {'translation': {'x': tx, 'y': ty, 'z': tz},
                          'rotation': {'x': x, 'y': y, 'z': z, 'w': w}}}


def dm_recorded_pose(table: dict, index: int) -> tuple:
    """(translation m, quaternion) of one DM row as recorded: 0.1 um, and the quaternion of the table's
    own angles by fixed arithmetic (recording.py), so no SIMD or BLAS kernel enters the bytes."""
    translation = quantise([table[f'{a}trans_mm'][index] / 1000.0 for a in 'xyz'], 'm')
    return translation, quaternion_xyz(*(table[f'{a}rot_rad'][index] for a in 'xyz'))


def dm_pose_mm(table: dict, index: int) -> np.ndarray:
    """Femoral component in the tibial insert frame, mm (R = Rx Ry Rz, data/dm_tka/NOTICE.md)."""
    return pose_matrix([table[f'{a}trans_mm'][index] for a in 'xyz'], [table[f'{a}rot_rad'][index] for a in 'xyz'])


def dm_pose_m(table: dict, index: int) -> np.ndarray:
    pose = dm_pose_mm(table, index)
    pose[:3, 3] /= 1000.0
    return pose


def sample_times_ns(rate_hz: int, period_s: float, cycles: int = CYCLES) -> np.ndarray:
    """Sample instants from START_NS, rate_hz, over `cycles` periods (integer ns)."""
    count = int(round(cycles * period_s * rate_hz))
    return START_NS + np.arange(count, dtype=np.int64) * (1_000_000_000 // rate_hz)


def write_bag(path, metadata: dict, topics: dict[str, str], stream) -> Path:
    """Write (time_ns, topic, message) items sorted by time, then by topic order."""
    order = {topic: i for i, topic in enumerate(topics)}
    items = sorted(stream, key=lambda item: (item[0], order[item[1]]))
    with BagWriter(path, metadata) as bag:
        for topic, type_name in topics.items():
            bag.add_channel(topic, type_name)
        for time_ns, topic, message in items:
            bag.write(topic, time_ns, message)
    return Path(path)


def patella_transform_m(flexion_rad: float) -> tuple:
    """(translation m, quaternion) of the preset patella turned by a recorded flexion, by fixed
    arithmetic (recording.py): geometry.patella_pose's Rz(-flexion) with the apex on the trochlear arc."""
    apex_m = (PatellofemoralDesign().trochlea_radius_mm / 1000.0, 0.0, 0.0)
    rotation = quaternion_xyz(0.0, 0.0, -float(flexion_rad))
    return rotate(rotation, apex_m), rotation
