"""Articular surfaces: loading a mesh as a Surface, and building one from a parameter grid.

A Surface is an open triangle mesh in millimetres whose face normals point towards the opposing
surface (out of the material). Frames follow the DM components (data/dm_tka/NOTICE.md): x
anterior, y superior, z lateral for a right knee, so the medial compartment lies towards -z.
"""
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from ..errors import InputError, require

MESH_UNITS_TO_MM = {'m': 1000.0, 'mm': 1.0}


@dataclass
class Surface:
    """A contact surface and what its compartments and thickness are measured against."""

    name: str
    mesh: trimesh.Trimesh
    medial_direction: np.ndarray | None = None
    """Unit vector towards the medial side; None for a surface with one compartment."""
    compartment_origin_mm: np.ndarray = field(default_factory=lambda: np.zeros(3))
    """Point on the plane that divides medial from lateral."""
    bone: trimesh.Trimesh | None = None
    """Subchondral bone or metal backing under the layer, for thickness; None if not modelled."""

    def compartment_of(self, points_mm: np.ndarray) -> np.ndarray:
        """0 where one compartment only, 1 medial, 2 lateral."""
        if self.medial_direction is None:
            return np.zeros(len(points_mm), np.int8)
        side = (points_mm - self.compartment_origin_mm) @ self.medial_direction
        return np.where(side > 0, 1, 2).astype(np.int8)


COMPARTMENT_NAMES = {1: 'medial', 2: 'lateral'}


def load_mesh(path, units: str = 'm', what: str = 'mesh') -> trimesh.Trimesh:
    """Read STL/PLY/OBJ into millimetres; every failure names the file."""
    path = Path(path)
    require(units in MESH_UNITS_TO_MM, f'mesh units must be one of {sorted(MESH_UNITS_TO_MM)}, got {units!r}')
    require(path.is_file(), f'{what} {path}: no such file')
    try:
        mesh = trimesh.load(path, force='mesh', process=False)
    except Exception as error:  # trimesh raises many types for unreadable files
        raise InputError(f'{what} {path}: cannot be read as a mesh ({error})') from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise InputError(f'{what} {path}: contains no triangles')
    mesh = trimesh.Trimesh(mesh.vertices * MESH_UNITS_TO_MM[units], mesh.faces, process=False)
    check_mesh(mesh, f'{what} {path}')
    return mesh


def check_mesh(mesh: trimesh.Trimesh, label: str) -> None:
    require(len(mesh.faces) > 0, f'{label}: contains no triangles')
    require(bool(np.all(np.isfinite(mesh.vertices))), f'{label}: has non-finite vertex coordinates')
    areas = mesh.area_faces
    require(float(areas.sum()) > 0.0, f'{label}: is degenerate (all triangles have zero area)')


def load_surface(path, units: str = 'm', name: str | None = None, medial_direction=None) -> Surface:
    mesh = load_mesh(path, units, 'mesh')
    direction = None if medial_direction is None else np.asarray(medial_direction, float)
    return Surface(name or Path(path).stem, mesh, direction)


# ---------------------------------------------------------------- mesh construction


def grid_mesh(u: np.ndarray, v: np.ndarray, points_fn, keep=None) -> trimesh.Trimesh:
    """Triangulate a (u, v) parameter grid; cells where any corner fails `keep` are dropped."""
    uu, vv = np.meshgrid(u, v, indexing='ij')
    vertices = points_fn(uu, vv).reshape(-1, 3)
    nu, nv = uu.shape
    index = np.arange(nu * nv).reshape(nu, nv)
    a, b = index[:-1, :-1].ravel(), index[1:, :-1].ravel()
    c, d = index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    if keep is not None:
        ok = keep(uu, vv).ravel()
        faces = faces[ok[faces].all(axis=1)]
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.remove_unreferenced_vertices()
    return mesh


def orient_towards(mesh: trimesh.Trimesh, direction) -> trimesh.Trimesh:
    """Flip the winding so that the mean face normal points along `direction`."""
    if float(mesh.face_normals.mean(axis=0) @ np.asarray(direction, float)) < 0:
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces[:, ::-1], process=False)
    return mesh
