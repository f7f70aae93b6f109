"""Contact elements: the springs of the elastic foundation, one per triangle or per grid cell.

Each element carries its own layer thickness and accumulated damage (seed 000: every element
stores its own h and delta), so wear on either surface changes its own pressures.
"""
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np
import trimesh

from ..errors import InputError, require
from ..geometry.surfaces import Surface


@dataclass(eq=False)
class ContactElements:
    """Per-element arrays of one deformable (or rigid) surface, in the surface's own frame.

    Compared by identity (the arrays make == meaningless); with_damage makes a new one."""

    centres_mm: np.ndarray        # (n, 3)
    normals: np.ndarray           # (n, 3) unit, towards the opposing surface
    areas_mm2: np.ndarray         # (n,)
    thickness_mm: np.ndarray      # (n,) layer thickness under the element
    compartment: np.ndarray       # (n,) int8: 0 single, 1 medial, 2 lateral
    face_index: np.ndarray        # (n,) the surface triangle each element lies on
    wear_depth_mm: np.ndarray | None = None
    creep_mm: np.ndarray | None = None

    def __post_init__(self):
        n = len(self.centres_mm)
        if self.wear_depth_mm is None:
            self.wear_depth_mm = np.zeros(n)
        if self.creep_mm is None:
            self.creep_mm = np.zeros(n)

    def __len__(self) -> int:
        return len(self.centres_mm)

    @cached_property
    def damage_mm(self) -> np.ndarray:
        """Total surface damage removed from the layer: wear plus creep (the arrays are never
        changed in place: with_damage makes new elements)."""
        return self.wear_depth_mm + self.creep_mm

    @cached_property
    def moment_arms(self) -> np.ndarray:
        """centre x normal (mm): a pressure p on the element has moment p * area * this."""
        return np.cross(self.centres_mm, self.normals)

    @cached_property
    def resultant_weights(self) -> np.ndarray:
        """(n, 10) per element: area x normal, area x moment arm, area x centre, area. A frame's
        pressures p over some elements give force, moment, the centre of pressure's numerator and
        the total load in one product p @ these rows (contact.pair.summaries)."""
        a = self.areas_mm2[:, None]
        return np.hstack([a * self.normals, a * self.moment_arms, a * self.centres_mm, a])

    @cached_property
    def compartment_masks(self) -> dict:
        return {int(code): self.compartment == code for code in np.unique(self.compartment)}

    def with_damage(self, wear_depth_mm: np.ndarray, creep_mm: np.ndarray) -> 'ContactElements':
        """New elements of the same geometry, which keep its cached arrays (GEOMETRY_CACHES): a
        paired joint sets every cycle's damage anew in each worker, and the (n, 10) weights
        were made again each time."""
        damaged = replace(self, wear_depth_mm=np.asarray(wear_depth_mm, float).copy(),
                          creep_mm=np.asarray(creep_mm, float).copy())
        for name in GEOMETRY_CACHES:
            if name in self.__dict__:
                damaged.__dict__[name] = self.__dict__[name]
        return damaged


GEOMETRY_CACHES = ('moment_arms', 'resultant_weights', 'compartment_masks')
"""The cached properties of ContactElements made from the geometry alone (centres, normals,
areas, compartments), which with_damage leaves as they are."""


def _usable_faces(mesh: trimesh.Trimesh) -> np.ndarray:
    return mesh.area_faces > 1e-12 * max(float(mesh.area_faces.max()), 1e-300)


def triangle_elements(surface: Surface, thickness_mm) -> ContactElements:
    """One element per usable triangle (zero-area triangles are skipped: they carry no load)."""
    mesh = surface.mesh
    keep = np.flatnonzero(_usable_faces(mesh))
    require(len(keep) > 0, f'surface {surface.name}: no triangle with non-zero area')
    centres = mesh.triangles_center[keep]
    thickness = _per_face(thickness_mm, len(mesh.faces), surface.name)[keep]
    return ContactElements(centres, mesh.face_normals[keep].copy(), mesh.area_faces[keep].copy(),
                           thickness, surface.compartment_of(centres), keep)


def grid_elements(surface: Surface, thickness_mm, per_compartment: int = 50) -> ContactElements:
    """A uniform grid of per_compartment x per_compartment cells projected onto the surface.

    The grid lies in the plane normal to the surface's mean normal, over each compartment's
    footprint (seeds 000 and 004 use 50 x 50 per compartment). Each cell's element sits where
    the projection ray meets the surface; its area is the cell area over |cos| of the tilt.
    """
    require(per_compartment >= 1, f'grid size per compartment must be >= 1, got {per_compartment}')
    mesh = surface.mesh
    axis = mesh.face_normals.T @ mesh.area_faces
    axis /= np.linalg.norm(axis)
    u, v = _plane_basis(axis)
    compartments = surface.compartment_of(mesh.triangles_center)
    thickness_faces = _per_face(thickness_mm, len(mesh.faces), surface.name)
    parts = [_grid_on(mesh, mesh.faces[compartments == c], axis, u, v, per_compartment)
             for c in np.unique(compartments)]
    origins = np.concatenate([p[0] for p in parts])
    cell_area = np.concatenate([p[1] for p in parts])
    hits = _project(mesh, origins, axis)
    require(len(hits[0]) > 0, f'surface {surface.name}: the element grid does not meet the surface')
    ray, face, point = hits
    normals = mesh.face_normals[face]
    area = cell_area[ray] / np.abs(normals @ axis)
    return ContactElements(point, normals.copy(), area, thickness_faces[face].copy(),
                           surface.compartment_of(point), face)


def _plane_basis(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    helper = np.eye(3)[np.argmin(np.abs(axis))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def _grid_on(mesh, faces, axis, u, v, count):
    points = mesh.vertices[np.unique(faces)]
    pu, pv = points @ u, points @ v
    eu = np.linspace(pu.min(), pu.max(), count + 1)
    ev = np.linspace(pv.min(), pv.max(), count + 1)
    cu, cv = np.meshgrid((eu[:-1] + eu[1:]) / 2, (ev[:-1] + ev[1:]) / 2, indexing='ij')
    height = float((points @ axis).max()) + 1.0
    origins = cu.ravel()[:, None] * u + cv.ravel()[:, None] * v + height * axis
    cell = np.full(len(origins), (eu[1] - eu[0]) * (ev[1] - ev[0]))
    return origins, cell


def _project(mesh, origins, axis):
    """First hit of rays cast along -axis; returns (ray index, face index, point)."""
    from .raycast import first_hits
    face, t = first_hits(mesh, origins, np.broadcast_to(-axis, origins.shape))
    ok = face >= 0
    rays = np.flatnonzero(ok)
    return rays, face[ok], origins[ok] - t[ok, None] * axis


def _per_face(thickness, face_count: int, name: str) -> np.ndarray:
    values = np.asarray(thickness, float)
    if values.ndim == 0:
        values = np.full(face_count, float(values))
    require(values.shape == (face_count,),
            f'surface {name}: thickness needs one value per triangle ({face_count}), got shape {values.shape}')
    check_thickness(values, f'surface {name}')
    return values


def check_thickness(values: np.ndarray, label: str) -> None:
    bad = np.flatnonzero(~np.isfinite(values) | (values <= 0))
    if len(bad):
        raise InputError(f'{label}: thickness must be finite and > 0; element {bad[0]} has '
                         f'{values[bad[0]]!r} ({len(bad)} bad values)')


def load_thickness_file(path, face_count: int, units_to_mm: float, label: str) -> np.ndarray:
    """Per-triangle thickness from .npy (or a text file of one value per line), in mesh units."""
    path = Path(path)
    require(path.is_file(), f'{label} thickness file {path}: no such file')
    try:
        values = np.load(path, allow_pickle=False) if path.suffix == '.npy' else np.loadtxt(path, ndmin=1)
    except (OSError, ValueError) as error:
        raise InputError(f'{label} thickness file {path}: cannot be read ({error})') from None
    values = np.asarray(values, float).ravel() * units_to_mm
    require(values.shape == (face_count,),
            f'{label} thickness file {path}: holds {values.size} values, the mesh has {face_count} triangles')
    check_thickness(values, f'{label} thickness file {path}')
    return values


def thickness_closest(points_mm: np.ndarray, bone: trimesh.Trimesh) -> np.ndarray:
    """Distance to the closest point of the bone/backing surface (seed 000's definition)."""
    _, distance, _ = trimesh.proximity.closest_point(bone, points_mm)
    return distance


def thickness_along_normal(points_mm: np.ndarray, normals: np.ndarray, bone: trimesh.Trimesh) -> np.ndarray:
    """Distance along the inward normal to the bone/backing; NaN where the ray misses it."""
    from .raycast import first_hits
    face, t = first_hits(bone, points_mm, -normals)
    return np.where(face >= 0, t, np.nan)


def surface_thickness(surface: Surface, method: str, bone: trimesh.Trimesh | None = None) -> np.ndarray:
    """Per-triangle thickness of `surface` from its bone mesh by `closest` or `normal`."""
    bone = bone if bone is not None else surface.bone
    require(bone is not None, f'surface {surface.name}: no bone/backing mesh to measure thickness from')
    mesh = surface.mesh
    if method == 'closest':
        values = thickness_closest(mesh.triangles_center, bone)
    elif method == 'normal':
        values = thickness_along_normal(mesh.triangles_center, mesh.face_normals, bone)
        missing = ~np.isfinite(values)
        if missing.any():  # rim triangles whose inward ray misses the bone: fall back to closest
            values[missing] = thickness_closest(mesh.triangles_center[missing], bone)
    else:
        raise InputError(f'thickness method must be closest or normal, got {method!r}')
    bad = np.flatnonzero(values <= 0)
    if len(bad):
        raise InputError(f'surface {surface.name}: bone mesh touches or crosses the surface at triangle '
                         f'{bad[0]} (thickness {values[bad[0]]:.3g} mm)')
    return values
