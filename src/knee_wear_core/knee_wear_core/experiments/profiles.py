"""Wear cycles built from the shipped data, on the same numbers as the shipped bags.

The loads and timing come from experiment_data (which also writes the MCAP bags), so a wear run
from a bag and a wear run from these cycles see the same profile:
- dm_gait_cycle(): subject DM's measured fluoroscopy (femoral component frame in the insert
  frame, intrinsic x-y-z angles) over the gait period of DM's overground trial (left heel
  strike to left heel strike), with seed 004's axial force: the right-foot vertical GRF over
  stance scaled to 0.25..3.0 body weight (69.98 kg), 0.25 body weight in swing.
- pf_gait_cycle(): the AMTI Force 5 test of force5_patellofemoral: the OpenSim-JAM walking
  model's knee flexion (the machine's flexion channel, which turns the femur against the patella)
  and patellofemoral contact force magnitude, its 29 kN artefact frame (t = 1.2706 s) dropped,
  which leaves the timestamps unevenly spaced there; the patella rides the parametric trochlea by
  patella_pose. drive='patellar_flexion' rotates it by the model's in-vivo patellar flexion
  pf_flex_r instead (a sensitivity, not the machine).
Both are periodic by default: the table's 100 % row is the next cycle's 0 % and is left out,
and the time derivatives and frame durations wrap round the period. periodic=False keeps the
closing row instead (101 DM frames) with one-sided differences at the ends.
"""
import numpy as np

from ..wear.cycle import Cycle
from .sources import axial_force_n, dm_fluoroscopy, dm_gait_load
from ..errors import require
from .bags import PF_DRIVE, PF_DRIVES, jam_patellofemoral
from .designs import PatellofemoralDesign, patella_pose
from ..geometry.transforms import invert, pose_matrix

PHASE_TOLERANCE = 1e-9
POSE_COLUMNS = ('xtrans_mm', 'ytrans_mm', 'ztrans_mm', 'xrot_rad', 'yrot_rad', 'zrot_rad')


def _rows(phase: np.ndarray, periodic: bool) -> np.ndarray:
    return phase < 1.0 - PHASE_TOLERANCE if periodic else np.ones(len(phase), bool)


def dm_gait_cycle(load: bool = True, periodic: bool = True) -> Cycle:
    """DM gait: poses (femur in insert, mm) and, if load, the axial force (N) per frame."""
    table, gait = dm_fluoroscopy(), dm_gait_load()
    phase = table['percent_gait'] / 100.0
    keep = _rows(phase, periodic)
    rows = np.stack([table[name][keep] for name in POSE_COLUMNS], axis=1)
    poses = np.array([pose_matrix(row[:3], row[3:]) for row in rows])
    force = axial_force_n(gait, phase[keep]) if load else None
    return Cycle(phase[keep] * gait.period_s, poses, force, 'dm_gait', gait.period_s if periodic else None)


def pf_gait_cycle(design: PatellofemoralDesign = PatellofemoralDesign(), load: bool = True,
                  periodic: bool = True, drive: str = PF_DRIVE) -> Cycle:
    """Patellofemoral gait: trochlea frame in patella frame (mm) and the patellar force (N).

    drive: 'knee_flexion' (the Force 5's flexion channel, default) or 'patellar_flexion' (in vivo).
    """
    require(drive in PF_DRIVES, f'unknown patellofemoral drive {drive!r}; choose one of {", ".join(PF_DRIVES)}')
    jam = jam_patellofemoral()
    keep = _rows(jam['phase'], periodic)
    poses = np.array([invert(patella_pose(design, float(angle))) for angle in jam[PF_DRIVES[drive]][keep]])
    force = jam['force_n'][keep] if load else None
    name = 'pf_gait' if drive == PF_DRIVE else f'pf_gait_{drive}'
    return Cycle(jam['phase'][keep] * jam['period_s'], poses, force, name, jam['period_s'] if periodic else None)
