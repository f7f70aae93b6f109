"""Our results as OpenSim-JAM writes its own: one .vtp per surface and contact frame or wear step.

Per-triangle cell data in SI (geometry.vtp.MAPS: tri.pressure Pa, tri.proximity m, tri.thickness,
tri.wear, tri.creep, tri.damage m) on the surface's mesh in its own body frame (m), so ParaView
opens them beside JAM's fluoro_contact_*Mesh_*.vtp. Elements that are the triangles map one to
one; grid elements are carried to the triangles as the joint carries a layer's thickness
(joint.model.faces_from_elements).
"""
from pathlib import Path

import numpy as np

from ..geometry.vtp import map_path, write_maps
from ..joint.model import faces_from_elements

MM = 1e-3


def _to_faces(surface):
    """Element values -> per-triangle values of the surface's mesh."""
    mesh, e = surface.pair.casting.mesh, surface.elements
    if len(e) == len(mesh.faces) and np.allclose(e.centres_mm, mesh.triangles_center):
        return lambda values: np.asarray(values, float)
    return faces_from_elements(surface.pair.casting, e)


def _write(path: Path, surface, element_maps: dict) -> Path:
    mesh, at_faces = surface.pair.casting.mesh, _to_faces(surface)
    maps = {name: at_faces(values) for name, values in element_maps.items()}
    return write_maps(path, np.asarray(mesh.vertices) * MM, np.asarray(mesh.faces), maps)


def _damage_maps(surface, wear_mm, creep_mm) -> dict:
    e = surface.elements
    return {'thickness': e.thickness_mm * MM, 'wear': np.asarray(wear_mm) * MM, 'creep': np.asarray(creep_mm) * MM,
            'damage': (np.asarray(wear_mm) + np.asarray(creep_mm)) * MM}


def write_frame(directory, joint, results: dict, index: int = 0) -> list[Path]:
    """One contact frame (FrameResult per surface): pressure, proximity (the interpenetration where
    positive), thickness and the damage the elements carry."""
    out = []
    for surface in joint.surfaces:
        r = results[surface.name]
        d = np.where(np.isfinite(r.interpenetration_mm), np.maximum(r.interpenetration_mm, 0.0), 0.0)
        e = surface.elements
        maps = {'pressure': r.pressure_mpa * 1e6, 'proximity': d * MM,
                **_damage_maps(surface, e.wear_depth_mm, e.creep_mm)}
        out.append(_write(map_path(directory, surface.name, 'frame', index), surface, maps))
    return out


def write_step(directory, joint, state, cycle_summary: dict | None) -> list[Path]:
    """The state after a wear step: wear, creep, damage, thickness, and the pressure as the peak
    over the step's cycle of each element (what the pictures show)."""
    out = []
    for surface in joint.surfaces:
        s = state.surfaces[surface.name]
        maps = _damage_maps(surface, s.wear_depth_mm, s.creep_mm)
        if cycle_summary and surface.name in cycle_summary:
            maps['pressure'] = np.asarray(cycle_summary[surface.name]['peak_pressure_map_mpa']) * 1e6
        out.append(_write(map_path(directory, surface.name, 'step', state.step), surface, maps))
    return out
