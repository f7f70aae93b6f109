"""`knee-sim bag import`: a lab's recordings as a bag that obeys docs/streams.md.

- poses.py: a CSV of 6-DOF poses (columns, units, rotation order as options or from the header)
- channels.py: a simulator's channel log (CSV of named channels with units) as JointState
- opensim_motion.py: an OpenSim .mot/.sto of coordinates with its .osim model: relative body poses

Every recorded value is rounded to a stated resolution (RESOLUTION) so the bag's bytes do not
depend on the floating-point kernels of the machine that made it.
"""
from .channels import import_channel_log
from .opensim_motion import BodyPair, import_opensim_motion
from .poses import PoseColumns, import_pose_csv
from .streams import RESOLUTION, QUATERNION_RESOLUTION

__all__ = ['import_channel_log', 'import_opensim_motion', 'BodyPair', 'import_pose_csv', 'PoseColumns',
           'RESOLUTION', 'QUATERNION_RESOLUTION']
