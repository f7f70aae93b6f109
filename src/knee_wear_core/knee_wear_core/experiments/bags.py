"""The three shipped experiments, made from the real data in data/ by `knee-sim bag make`.

- dm_fluoro_gait: DM's measured fluoroscopy cycle (its 100 frames per cycle, repeated) with the
  seed-004 axial load from DM's own ground reaction force, sampled at the same frames.
- dm_simulator_gait: the same motion as a displacement-controlled knee simulator run at 1 kHz
  (flexion, AP, IE in position; axial force in effort) with cycle-to-cycle variation < 1 %.
- force5_patellofemoral: an AMTI Force 5 patellofemoral wear test like seed 000's, flexion and
  axial load shaped after the JAM walking model, for the parametric patellofemoral geometry. As on
  the machine (femur on the flexion actuator, patella on the axial actuator), the femur rotates
  against the patella by the flexion channel itself; the patella floats along its loaded direction.
"""
from pathlib import Path

import numpy as np

from ..bagio.contract import ACTUATORS, FLUOROSCOPY, JOINT_STATE, PATELLA, TRANSFORM_STAMPED
from ..bagio.recording import RESOLUTION, quantise
from ..errors import require
from .sources import (ARTEFACT_FORCE_N, BODY_WEIGHT_KG, CYCLES, FORCE5_RATE_HZ, PATELLA_RATE_HZ,
                      SEED, SIMULATOR_RATE_HZ, START_NS, axial_force_n, dm_fluoroscopy,
                      dm_gait_load, dm_pose_mm, dm_recorded_pose, joint_state, machine_feedback,
                      patella_transform_m, periodic_profile, read_csv, sample_times_ns, transform, write_bag)
from .designs import data_file
from ..geometry.joint_coordinates import joint_coordinates_from_pose
from .lenhart2015 import lenhart2015_natural_gait

CYCLES_REPRESENTED_TKA = 1_000_000
"""About one year of walking (seed 004)."""
CYCLES_REPRESENTED_PF = 375_000
"""Seed 000's wear test."""
DM_SOURCES = [
    'data/dm_tka/fluoroscopic_gait_6dof.csv: DM single-plane fluoroscopy, one gait cycle (Grand Challenge, '
    'Fregly et al. 2012; opensim-jam-org/jam-resources 73306a0, Apache-2.0)',
    'data/dm_tka/DM_ngait_og1_grf.sto + DM_ngait_og1_external_loads.xml: DM overground ground reaction '
    'forces, FP1 = right foot (calcn_r)',
]
DM_UNITS = {'flexion': 'rad', 'ap_translation': 'm', 'ie_rotation': 'rad', 'axial_force': 'N',
            'translation': 'm', 'rotation': 'quaternion'}
FRAMES_PER_CYCLE = 100
"""The DM table's 0..99 % rows; its 100 % row (the next heel strike) closes the last cycle."""


def _dm_common(load) -> dict:
    return {'subject': 'DM', 'specimen': 'in vivo right total knee arthroplasty (Sixth Grand Challenge)',
            'geometry_preset': 'dm', 'body_weight_kg': BODY_WEIGHT_KG, 'activity': 'gait',
            'cycles_recorded': CYCLES, 'cycles_represented': CYCLES_REPRESENTED_TKA,
            'cycle_period_s': load.period_s, 'stance_fraction': load.stance_fraction,
            'axial_force': 'vertical GRF of one right stance, time-normalised to stance, scaled to '
                           '0.25..3.0 body weight; 0.25 body weight in swing (seed 004)'}


def _recorded(signals: dict, units: dict) -> tuple[dict, dict]:
    """Each channel as its logger writes it (recording.quantise), and the resolution for the metadata."""
    return ({name: quantise(values, units[name]) for name, values in signals.items()},
            {name: RESOLUTION[units[name]] for name in signals})


def _fluoro_rows() -> np.ndarray:
    """DM table row of each fluoroscopy frame: 0..99 % each cycle, the 100 % row closing the last."""
    rows = np.arange(CYCLES * FRAMES_PER_CYCLE + 1) % FRAMES_PER_CYCLE
    rows[-1] = FRAMES_PER_CYCLE
    return rows


def dm_fluoro_signals() -> dict:
    """The actuator channel of dm_fluoro_gait before the logger rounds it: the axial force at each frame."""
    return {'axial_force': axial_force_n(dm_gait_load(), _fluoro_rows() / FRAMES_PER_CYCLE)}


def dm_fluoro_gait(path) -> Path:
    table, load = dm_fluoroscopy(), dm_gait_load()
    require(np.array_equal(table['percent_gait'], np.arange(101.0)), 'fluoroscopic_gait_6dof.csv: expected 0..100 %')
    frame_ns = int(round(load.period_s * 1e9 / FRAMES_PER_CYCLE))
    recorded, resolution = _recorded(dm_fluoro_signals(), DM_UNITS)
    stream = []
    for k, row in enumerate(_fluoro_rows()):
        time_ns = START_NS + k * frame_ns
        stream.append((time_ns, ACTUATORS, joint_state(time_ns, ['axial_force'], [], [recorded['axial_force'][k]])))
        stream.append((time_ns, FLUOROSCOPY, transform(time_ns, FLUOROSCOPY, *dm_recorded_pose(table, row))))
    metadata = {**_dm_common(load), 'fluoroscopy_frames_per_cycle': FRAMES_PER_CYCLE,
                'fluoroscopy_rate_hz': round(1e9 / frame_ns, 3), 'control': 'measured in vivo kinematics',
                'units': {'axial_force': 'N', 'translation': 'm', 'rotation': 'quaternion'},
                'resolution': {**resolution, 'translation': RESOLUTION['m']}, 'sources': DM_SOURCES}
    return write_bag(path, metadata, {FLUOROSCOPY: TRANSFORM_STAMPED, ACTUATORS: JOINT_STATE}, stream)


def dm_simulator_channels(table) -> dict:
    """The simulator's prescribed channels (SI): joint coordinates of each DM pose.

    Grood & Suntay coordinates as joint_coordinates.py defines them (R = Ry(ie) Rx(aa) Rz(-flexion)),
    so that the pipeline rebuilds the measured pose from them; they differ from DM's intrinsic
    x-y-z angles (flexion = -zrot, ie = yrot) by at most 0.004 rad.
    """
    rows = [joint_coordinates_from_pose(dm_pose_mm(table, i)) for i in range(len(table['percent_gait']))]
    return {name: np.array([row[name] for row in rows]) for name in ('flexion', 'ap_translation', 'ie_rotation')}


def dm_simulator_signals() -> dict:
    """dm_simulator_gait's channels (SI) before the logger rounds them: nominal profiles plus machine variation."""
    table, load = dm_fluoroscopy(), dm_gait_load()
    cycle_phase = (sample_times_ns(SIMULATOR_RATE_HZ, load.period_s) - START_NS) / (load.period_s * 1e9)
    table_phase = table['percent_gait'] / 100.0
    nominal = {name: periodic_profile(table_phase, values)(cycle_phase)
               for name, values in dm_simulator_channels(table).items()}
    nominal['axial_force'] = axial_force_n(load, cycle_phase)
    rng = np.random.default_rng(SEED)
    return {name: machine_feedback(values, cycle_phase, rng) for name, values in nominal.items()}


def dm_simulator_gait(path) -> Path:
    load = dm_gait_load()
    times = sample_times_ns(SIMULATOR_RATE_HZ, load.period_s)
    recorded, resolution = _recorded(dm_simulator_signals(), DM_UNITS)
    names = list(recorded)
    nan = float('nan')
    stream = [(int(t), ACTUATORS, joint_state(int(t), names, [recorded[n][i] for n in names[:3]] + [nan],
                                              [nan, nan, nan, recorded['axial_force'][i]]))
              for i, t in enumerate(times)]
    metadata = {**_dm_common(load), 'machine': 'knee simulator, displacement control of flexion, AP and IE; '
                'axial force control', 'sample_rate_hz': SIMULATOR_RATE_HZ, 'variation_seed': SEED,
                'control': {'flexion': 'displacement', 'ap_translation': 'displacement',
                            'ie_rotation': 'displacement', 'axial_force': 'force'},
                'joint_coordinates': 'Grood-Suntay of the DM femoral component in the insert frame: '
                                     'R = Ry(ie_rotation) Rx(aa_rotation) Rz(-flexion), ap_translation '
                                     'along x (anterior); aa, si, ml free (docs/streams.md)',
                'units': DM_UNITS, 'resolution': resolution, 'sources': DM_SOURCES}
    return write_bag(path, metadata, {ACTUATORS: JOINT_STATE}, stream)


PF_DRIVES = {'knee_flexion': 'flexion_rad', 'patellar_flexion': 'patellar_flexion_rad'}
"""Angle that rotates the patella against the femur (geometry.patella_pose): 'knee_flexion' is the
Force 5's flexion channel (the machine's kinematics, seed 000: the model's degrees of freedom are
the machine's), 'patellar_flexion' the JAM model's in-vivo pf_flex_r (a sensitivity only)."""
PF_DRIVE = 'knee_flexion'


def jam_patellofemoral() -> dict:
    """JAM walking model's knee flexion, patellar flexion and PF contact force, artefact frames dropped."""
    jam = read_csv(data_file('profiles', 'jam_walking_model_tf_pf_contact.csv'))
    force = np.sqrt(sum(jam[f'pf_patella_force_{a}'] ** 2 for a in 'xyz'))
    keep = force < ARTEFACT_FORCE_N
    period = round(float(jam['time_s'][-1] - jam['time_s'][0]), 3)
    return {'phase': (jam['time_s'][keep] - jam['time_s'][0]) / period, 'period_s': period,
            'flexion_rad': np.radians(jam['knee_flex_r'][keep]), 'force_n': force[keep],
            'patellar_flexion_rad': np.radians(jam['pf_flex_r'][keep]),
            'dropped_times_s': [float(t) for t in jam['time_s'][~keep]]}


PF_UNITS = {'flexion': 'rad', 'axial_force': 'N', 'translation': 'm', 'rotation': 'quaternion'}


def force5_signals() -> dict:
    """force5_patellofemoral's channels (SI) before the logger rounds them."""
    jam = jam_patellofemoral()
    cycle_phase = (sample_times_ns(FORCE5_RATE_HZ, jam['period_s']) - START_NS) / (jam['period_s'] * 1e9)
    rng = np.random.default_rng(SEED)
    return {name: machine_feedback(periodic_profile(jam['phase'], jam[column])(cycle_phase), cycle_phase, rng)
            for name, column in (('flexion', 'flexion_rad'), ('axial_force', 'force_n'))}


def force5_patellofemoral(path) -> Path:
    jam = jam_patellofemoral()
    times = sample_times_ns(FORCE5_RATE_HZ, jam['period_s'])
    recorded, resolution = _recorded(force5_signals(), PF_UNITS)
    flexion, force = recorded['flexion'], recorded['axial_force']
    stream = [(int(t), ACTUATORS, joint_state(int(t), ['flexion', 'axial_force'], [flexion[i], float('nan')],
                                              [float('nan'), force[i]])) for i, t in enumerate(times)]
    stream += _patella_stream(jam['period_s'], times, flexion)
    metadata = {'subject': 'parametric patellofemoral joint (stand-in for seed 000 cadaver specimen)',
                'specimen': 'patellofemoral joint, patella mounted facing up on the axial actuator',
                'geometry_preset': 'patellofemoral', 'machine': 'AMTI Force 5, flexion displacement control, '
                'axial (quadriceps-side) force control pressing the patella onto the trochlea',
                'body_weight_kg': BODY_WEIGHT_KG, 'activity': 'gait', 'cycles_recorded': CYCLES,
                'cycles_represented': CYCLES_REPRESENTED_PF, 'cycle_period_s': jam['period_s'],
                'sample_rate_hz': FORCE5_RATE_HZ, 'variation_seed': SEED,
                'dropped_artefact_frames_s': jam['dropped_times_s'],
                'patella_pose': 'derived, not measured: the preset patella on its trochlear arc '
                                '(geometry.patella_pose) rotated by the recorded flexion channel at the '
                                'same stamps (femur on the flexion actuator against the patella on the '
                                'axial actuator), zero gap; the axial force sets the contact',
                'units': PF_UNITS, 'resolution': resolution,
                'sources': ['data/profiles/jam_walking_model_tf_pf_contact.csv: OpenSim-JAM walking model '
                            'output, knee_flex_r and patellar contact force magnitude '
                            '(opensim-jam-org/jam-resources 73306a0, Apache-2.0)']}
    return write_bag(path, metadata, {ACTUATORS: JOINT_STATE, PATELLA: TRANSFORM_STAMPED}, stream)


def _patella_stream(period_s, flexion_times_ns, flexion_rad) -> list:
    """Patella in the femur frame at PATELLA_RATE_HZ, rotated by the recorded flexion at the same stamps.

    geometry.patella_pose (Rz(-flexion), apex on the trochlear arc) by fixed arithmetic
    (recording.py): the recorded flexion gives the same pose bits on any machine.
    """
    times = sample_times_ns(PATELLA_RATE_HZ, period_s)
    every = FORCE5_RATE_HZ // PATELLA_RATE_HZ
    require(np.array_equal(times, flexion_times_ns[::every]), 'patella stamps must be flexion stamps')
    return [(int(t), PATELLA, transform(int(t), PATELLA, *patella_transform_m(angle)))
            for t, angle in zip(times, flexion_rad[::every])]



def _measured_makers() -> dict:
    from .measured import pf_static_measured, pf_static_test
    return {'pf_static_test': pf_static_test, 'pf_static_measured': pf_static_measured}


MAKERS = {'dm_fluoro_gait': dm_fluoro_gait, 'dm_simulator_gait': dm_simulator_gait,
          'force5_patellofemoral': force5_patellofemoral, 'lenhart2015_natural_gait': lenhart2015_natural_gait,
          **_measured_makers()}


def make_bags(out_dir, names=None) -> list[Path]:
    """Regenerate the named shipped bags (all by default) as out_dir/<name>/."""
    out_dir = Path(out_dir)
    chosen = list(MAKERS) if not names else list(names)
    unknown = [n for n in chosen if n not in MAKERS]
    require(not unknown, f'unknown bag {", ".join(unknown)}; choose from {", ".join(MAKERS)}')
    return [MAKERS[name](out_dir / name) for name in chosen]
