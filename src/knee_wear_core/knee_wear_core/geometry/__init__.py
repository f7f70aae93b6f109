"""Geometry: articular surfaces as meshes, rigid transforms and Grood & Suntay joint coordinates."""
from .interpolate import Interpolation, inverse_distance
from .joint_coordinates import joint_coordinates_from_pose, pose_from_joint_coordinates
from .surfaces import COMPARTMENT_NAMES, MESH_UNITS_TO_MM, Surface, grid_mesh, load_mesh, load_surface, orient_towards
from .transforms import invert, matrix_to_quaternion, pose_matrix, quaternion_to_matrix

__all__ = ['COMPARTMENT_NAMES', 'Interpolation', 'MESH_UNITS_TO_MM', 'Surface', 'grid_mesh', 'inverse_distance',
           'invert', 'joint_coordinates_from_pose', 'load_mesh', 'load_surface', 'matrix_to_quaternion',
           'orient_towards', 'pose_from_joint_coordinates', 'pose_matrix', 'quaternion_to_matrix']
