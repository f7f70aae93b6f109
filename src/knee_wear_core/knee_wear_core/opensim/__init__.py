"""OpenSim models and motions without OpenSim: the kinematics of a .osim file's joints, posed by a .mot/.sto.

Enough of OpenSim's model file to place bodies: bodies, joints (CustomJoint's SpatialTransform,
WeldJoint, PinJoint), their parent and child offset frames, and the functions that map
coordinates onto transform axes. It sits above geometry and below bagio, which imports OpenSim
recordings through it.
"""
from .model import Model, load_model
from .kinematics import body_poses, relative_pose
from .storage import Motion, read_motion

__all__ = ['Model', 'load_model', 'body_poses', 'relative_pose', 'Motion', 'read_motion']
