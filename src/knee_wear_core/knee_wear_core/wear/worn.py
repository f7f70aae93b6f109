"""Worn geometry and the damage summary of each surface and compartment.

The worn mesh moves every vertex of the surface into the material (against its normal) by the
damage interpolated from the elements (inverse-distance weights of the nearest few element
centres), as seed 004 displaced its element centres by the damage depth along the normal. It is
written in millimetres (STL or PLY by the file suffix).

The summary is computed on the elements themselves (no interpolation): maximum wear depth,
creep and total damage (mm), damaged area = area of elements whose total damage exceeds a
stated threshold (mm^2), wear volume = sum of wear depth x element area (mm^3), damage volume
likewise, and where the maximum damage lies (element centre, surface frame).
"""
import weakref
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import trimesh

from ..contact.elements import ContactElements
from ..errors import require
from ..geometry.surfaces import COMPARTMENT_NAMES, Surface
from ..geometry.interpolate import Interpolation, inverse_distance

DEFAULT_THRESHOLD_MM = 0.01
"""Damaged-area threshold: 10 um, well below the 0.25 mm scanner deviation seed 004 used for
retrievals and above the numerical noise of the damage maps."""


def vertex_damage_mm(surface: Surface, elements: ContactElements, damage_mm) -> np.ndarray:
    """Damage at each mesh vertex by inverse-distance weighting of the nearest element centres."""
    damage = np.asarray(damage_mm, float)
    require(damage.shape == (len(elements),), f'surface {surface.name}: need one damage value per element')
    return vertex_interpolation(surface, elements)(damage)


_VERTEX_WEIGHTS = weakref.WeakKeyDictionary()   # mesh -> (element centres, Interpolation)


def vertex_interpolation(surface: Surface, elements: ContactElements) -> Interpolation:
    """The vertices' weights on the element centres, found once per geometry: a progressive run
    publishes a worn mesh every step, and the nearest-neighbour search is most of its cost."""
    cached = _VERTEX_WEIGHTS.get(surface.mesh)
    if cached is None or not np.array_equal(cached[0], elements.centres_mm):
        cached = (elements.centres_mm.copy(), inverse_distance(surface.mesh.vertices, elements.centres_mm))
        _VERTEX_WEIGHTS[surface.mesh] = cached
    return cached[1]


def worn_mesh(surface: Surface, elements: ContactElements, damage_mm) -> trimesh.Trimesh:
    """The surface with each vertex moved along its inward normal by the interpolated damage."""
    depth = vertex_damage_mm(surface, elements, damage_mm)
    mesh = surface.mesh
    vertices = mesh.vertices - depth[:, None] * mesh.vertex_normals
    return trimesh.Trimesh(vertices, mesh.faces.copy(), process=False)


def export_worn(mesh: trimesh.Trimesh, path) -> Path:
    """Write the worn mesh in millimetres; the suffix (.stl or .ply) picks the format."""
    path = Path(path)
    require(path.suffix.lower() in ('.stl', '.ply'), f'worn mesh {path}: the suffix must be .stl or .ply')
    mesh.export(path)
    return path


@dataclass
class DamageSummary:
    max_wear_depth_mm: float
    max_creep_mm: float
    max_damage_mm: float
    damaged_area_mm2: float
    wear_volume_mm3: float
    damage_volume_mm3: float
    max_damage_location_mm: list
    threshold_mm: float

    def as_dict(self) -> dict:
        return asdict(self)


def summarise_damage(elements: ContactElements, wear_depth_mm, creep_mm, threshold_mm: float = DEFAULT_THRESHOLD_MM,
                     mask=None) -> DamageSummary:
    """Summary over the elements selected by mask (all by default)."""
    require(np.isfinite(threshold_mm) and threshold_mm >= 0, f'damage threshold must be >= 0 mm, got {threshold_mm}')
    select = np.ones(len(elements), bool) if mask is None else np.asarray(mask, bool)
    wear, creep = np.asarray(wear_depth_mm, float)[select], np.asarray(creep_mm, float)[select]
    area, centres = elements.areas_mm2[select], elements.centres_mm[select]
    damage = wear + creep
    if len(damage) == 0:
        return DamageSummary(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, [float('nan')] * 3, threshold_mm)
    top = int(np.argmax(damage))
    return DamageSummary(float(wear.max()), float(creep.max()), float(damage[top]),
                         float(area[damage > threshold_mm].sum()), float(wear @ area), float(damage @ area),
                         [float(c) for c in centres[top]], threshold_mm)


def surface_report(elements: ContactElements, wear_depth_mm, creep_mm,
                   threshold_mm: float = DEFAULT_THRESHOLD_MM) -> dict:
    """{'total': summary, 'medial': ..., 'lateral': ...} for one surface."""
    report = {'total': summarise_damage(elements, wear_depth_mm, creep_mm, threshold_mm)}
    for code, name in COMPARTMENT_NAMES.items():
        mask = elements.compartment == code
        if np.any(mask):
            report[name] = summarise_damage(elements, wear_depth_mm, creep_mm, threshold_mm, mask)
    return report
