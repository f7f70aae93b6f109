"""The shipped experiments: their surfaces, source data, bag builders, cycles and the seeds' studies."""
from .bags import MAKERS, make_bags
from .designs import PatellofemoralDesign, TkrDesign, data_file, dm_femur, dm_insert, patella_pose, preset
from .profiles import dm_gait_cycle, pf_gait_cycle
from .studies import dm_joint, pf_joint, pf_static_split

__all__ = ['MAKERS', 'PatellofemoralDesign', 'TkrDesign', 'data_file', 'dm_femur', 'dm_gait_cycle', 'dm_insert',
           'dm_joint', 'make_bags', 'patella_pose', 'pf_gait_cycle', 'pf_joint', 'pf_static_split', 'preset']
