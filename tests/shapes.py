"""Closed-form test shapes: a flat layer, a finely faceted sphere cap, a flat punch."""
import numpy as np
import trimesh

from knee_wear_core.geometry.surfaces import Surface, grid_mesh, orient_towards


def flat_layer(half_mm: float, spacing_mm: float, name='layer') -> Surface:
    """Plane z = 0, normals +z, a square of side 2 half_mm."""
    xs = np.linspace(-half_mm, half_mm, int(round(2 * half_mm / spacing_mm)) + 1)
    mesh = grid_mesh(xs, xs, lambda x, y: np.stack([x, y, np.zeros_like(x)], -1))
    return Surface(name, orient_towards(mesh, [0, 0, 1]))


def sphere_cap(radius_mm: float, half_mm: float, spacing_mm: float) -> Surface:
    """Lower cap of a sphere whose lowest point is the origin, normals -z (towards the layer)."""
    xs = np.linspace(-half_mm, half_mm, int(round(2 * half_mm / spacing_mm)) + 1)
    mesh = grid_mesh(xs, xs, lambda x, y: np.stack(
        [x, y, radius_mm - np.sqrt(radius_mm ** 2 - x * x - y * y)], -1))
    return Surface('sphere', orient_towards(mesh, [0, 0, -1]))


def pose_z(offset_mm: float) -> np.ndarray:
    pose = np.eye(4)
    pose[2, 3] = offset_mm
    return pose


def write_mesh(surface: Surface, path, scale=1e-3) -> str:
    mesh = trimesh.Trimesh(surface.mesh.vertices * scale, surface.mesh.faces, process=False)
    mesh.export(path)
    return str(path)
