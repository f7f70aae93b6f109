"""lenhart2015_natural_gait: the natural knee's measured gait, imported from its OpenSim files.

Made the way a lab's own OpenSim recording is imported (`knee-sim bag import opensim`): the
knee_r and pf_r coordinates of fluoro_kinematics.mot through lenhart2015.osim's joints give the
femur in the tibia frame and the patella in the femur frame at each of its 125 rows (one gait
cycle, 1.10-2.34 s, 10 ms apart). Bag time 0 is the motion's 1.10 s (JAM's frame 0).
"""
from pathlib import Path

from ..bagio.contract import FLUOROSCOPY, PATELLA
from ..bagio.importers import BodyPair, import_opensim_motion
from .designs import data_file

FEMUR, TIBIA, PATELLA_BODY = 'femur_distal_r', 'tibia_proximal_r', 'patella_r'
PAIRS = [BodyPair(FLUOROSCOPY, TIBIA, FEMUR), BodyPair(PATELLA, FEMUR, PATELLA_BODY)]
SHIPPED = 'lenhart2015'
"""The natural knee's experiment (data/lenhart2015/lenhart2015_natural_knee.yaml): the bag names it."""
CYCLES_REPRESENTED = 10_000
"""About a week of walking. The measured patellofemoral overlap reaches 9 mm at heel strike, more than
both layers' thickness at the patella's edge (peak 39-42 MPa, as in JAM's own results); there the
linear law's (d - delta) / (h - delta) rises as wear removes the layer, so wear runs away: with seed
000's k, 50,000 cycles wear the patellar cartilage through at step 9 of 10, seed 000's 375,000 at step 7."""


def named_experiment() -> dict:
    """The bag's `experiment` metadata: the shipped experiment by name (wherever the bag is made or
    the package installed) and the sha256 of each mesh it reads, relative to the file."""
    from .generate import shipped_experiment
    from .schema import read_experiment
    return {'shipped': SHIPPED, 'mesh_sha256': read_experiment(shipped_experiment(SHIPPED)).mesh_sha256}


def lenhart2015_natural_gait(path) -> Path:
    motion, model = data_file('lenhart2015', 'fluoro_kinematics.mot'), data_file('lenhart2015', 'lenhart2015.osim')
    metadata = {'subject': 'lenhart2015', 'specimen': 'in vivo natural right knee (Lenhart et al. 2015 model, '
                'Smith et al. 2018 contact)', 'activity': 'gait', 'cycles_recorded': 1,
                'cycles_represented': CYCLES_REPRESENTED, 'cycle_period_s': 1.24,
                'cycle': 'one gait cycle: the motion\'s 125 rows, 1.10-2.34 s (period = its span)',
                'frames': {FLUOROSCOPY: f'femur ({FEMUR}) in the tibia ({TIBIA})',
                           PATELLA: f'patella ({PATELLA_BODY}) in the femur ({FEMUR})'},
                'resolution': 'translations 1e-7 m, quaternion components 1e-8',
                'sources': ['data/lenhart2015/fluoro_kinematics.mot: measured gait kinematics of every model '
                               'coordinate (clnsmith/opensim-jam a88276f, Apache-2.0)',
                               'data/lenhart2015/lenhart2015.osim: knee_r and pf_r CustomJoints'],
                'experiment': named_experiment()}
    return import_opensim_motion(motion, path, PAIRS, model_path=model, metadata=metadata)
