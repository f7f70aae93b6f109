"""Knee-simulator joint coordinates (Grood & Suntay 1983) to and from the femur-in-tibia pose.

Frames are the DM components' (x anterior, y superior, z lateral of a right knee). The joint
coordinate system has the flexion axis fixed in the femur (z), the internal-external axis fixed
in the tibia (y) and the floating adduction-abduction axis perpendicular to both, so the
rotation of the femur in the tibia is R = Ry(ie_rotation) Rx(aa_rotation) Rz(-flexion):
flexion is positive (the DM fluoroscopy's zrot is negative in flexion). Translations are the
femoral origin in the tibial frame: ap along x, si along y, ml along z. On the wire the channels
are SI (rad, m); here the pose is in mm.
"""
import numpy as np

from .transforms import rotation_x, rotation_y, rotation_z

CHANNELS = ('flexion', 'ie_rotation', 'aa_rotation', 'ap_translation', 'si_translation', 'ml_translation')


def pose_from_joint_coordinates(flexion_rad, ie_rotation_rad, aa_rotation_rad, ap_m, si_m, ml_m) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation_y(ie_rotation_rad) @ rotation_x(aa_rotation_rad) @ rotation_z(-flexion_rad)
    pose[:3, 3] = np.array([ap_m, si_m, ml_m]) * 1000.0
    return pose


def joint_coordinates_from_pose(pose: np.ndarray) -> dict[str, float]:
    """Inverse of pose_from_joint_coordinates (away from aa = +-90 deg)."""
    r = pose[:3, :3]
    aa = np.arcsin(np.clip(-r[1, 2], -1.0, 1.0))
    ie = np.arctan2(r[0, 2], r[2, 2])
    flexion = -np.arctan2(r[1, 0], r[1, 1])
    ap, si, ml = pose[:3, 3] / 1000.0
    return {'flexion': float(flexion), 'ie_rotation': float(ie), 'aa_rotation': float(aa),
            'ap_translation': float(ap), 'si_translation': float(si), 'ml_translation': float(ml)}
