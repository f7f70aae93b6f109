"""A static contact solve of two mesh files: the engine behind `knee-sim contact`.

Everything is checked before anything is written; the element file is written to a temporary
name and renamed, so a failure never leaves half a file behind.
"""
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .pair import ContactPair, FrameResult, TargetLayer
from .elements import grid_elements, load_thickness_file, surface_thickness, triangle_elements
from ..errors import require
from ..geometry.surfaces import MESH_UNITS_TO_MM, Surface, load_mesh
from .pressure import Material
from ..geometry.transforms import pose_matrix


@dataclass(frozen=True)
class StaticCase:
    casting: str
    target: str
    modulus_mpa: float
    poisson: float
    thickness: tuple
    target_thickness: tuple | None = None
    law: str = 'linear'
    pose: tuple = (0, 0, 0, 0, 0, 0)
    axial_force_n: float | None = None
    free: tuple = ('si',)
    medial_fraction: float | None = None
    medial_axis: tuple | None = (0, 0, -1)
    grid: int | None = None
    mesh_units: str = 'm'
    engine: str = 'embree'


@dataclass
class StaticOutcome:
    result: FrameResult
    report: dict

    def text(self) -> str:
        r = self.report
        lines = [f"contact force      {r['total_force_n']:.6g} N (axial {r['axial_force_n']:.6g} N)",
                 f"contact area       {r['contact_area_mm2']:.6g} mm^2 over {r['elements_in_contact']} elements",
                 f"peak / mean        {r['peak_pressure_mpa']:.6g} / {r['mean_pressure_mpa']:.6g} MPa",
                 'centre of pressure ' + ' '.join(f'{c:.4g}' for c in r['cop_mm']) + ' mm']
        for name, c in r.get('compartments', {}).items():
            lines.append(f"{name:<8} force {c['total_force_n']:.5g} N, area {c['contact_area_mm2']:.5g} mm^2, "
                         f"peak {c['peak_pressure_mpa']:.5g} MPa")
        if r.get('saturated_elements'):
            lines.append(f"warning: {r['saturated_elements']} elements reached the nonlinear law's limit")
        return '\n'.join(lines)


def _surface(path: str, units: str, name: str, medial_axis) -> Surface:
    mesh = load_mesh(path, units, name)
    direction = None if medial_axis is None else np.asarray(medial_axis, float)
    origin = mesh.bounds.mean(axis=0)
    return Surface(Path(path).stem, mesh, direction, origin)


def _thickness(source, surface: Surface, units: str, label: str) -> np.ndarray:
    kind = source[0]
    if kind == 'uniform':
        require(np.isfinite(source[1]) and source[1] > 0, f'{label} thickness must be > 0 mm, got {source[1]}')
        return np.full(len(surface.mesh.faces), float(source[1]))
    if kind == 'file':
        return load_thickness_file(source[1], len(surface.mesh.faces), MESH_UNITS_TO_MM[units], label)
    bone = load_mesh(source[1], units, f'{label} bone mesh')
    return surface_thickness(surface, source[2], bone)


def build_pair(case: StaticCase) -> ContactPair:
    material = Material(case.modulus_mpa, case.poisson)
    casting = _surface(case.casting, case.mesh_units, 'casting mesh', case.medial_axis)
    target = _surface(case.target, case.mesh_units, 'target mesh', case.medial_axis)
    thickness = _thickness(case.thickness, casting, case.mesh_units, 'casting')
    elements = (grid_elements(casting, thickness, case.grid) if case.grid else triangle_elements(casting, thickness))
    layer = None
    if case.target_thickness is not None:
        h2 = _thickness(case.target_thickness, target, case.mesh_units, 'target')
        layer = TargetLayer(h2, np.zeros_like(h2))
    return ContactPair(casting, elements, target, material, case.law, layer, case.engine)


def solve_static(case: StaticCase, elements_path: str | None = None) -> StaticOutcome:
    pair = build_pair(case)
    values = np.asarray(case.pose, float)
    require(values.shape == (6,) and np.all(np.isfinite(values)), f'pose must be 6 finite numbers, got {case.pose}')
    pose = pose_matrix(values[:3], np.radians(values[3:]))
    if case.axial_force_n is None:
        result = pair.evaluate(pose)
    else:
        result = pair.solve_load(pose, case.axial_force_n, case.free, case.medial_fraction)
    report = result.as_dict()
    report['saturated_elements'] = result.saturated_elements
    report['solved_pose_mm_deg'] = _pose_report(result.pose)
    if elements_path:
        write_elements(elements_path, pair, result)
    return StaticOutcome(result, report)


def _pose_report(pose: np.ndarray) -> list:
    from ..geometry.transforms import matrix_to_euler_xyz
    return [float(v) for v in np.concatenate([pose[:3, 3], np.degrees(matrix_to_euler_xyz(pose[:3, :3]))])]


def write_elements(path: str, pair: ContactPair, result: FrameResult) -> None:
    e = pair.elements
    path = Path(path)
    require(path.parent.is_dir(), f'--elements {path}: directory {path.parent} does not exist')
    partial = path.with_name(path.name + '.partial')
    with open(partial, 'wb') as handle:
        np.savez(handle, centres_mm=e.centres_mm, normals=e.normals, areas_mm2=e.areas_mm2,
                 thickness_mm=e.thickness_mm, compartment=e.compartment, face_index=e.face_index,
                 pressure_mpa=result.pressure_mpa,
                 # load mode leaves elements clear of contact uncast at the solved pose: cast them all
                 interpenetration_mm=pair.evaluate(result.pose).interpenetration_mm,
                 pose=result.pose)
    os.replace(partial, path)
