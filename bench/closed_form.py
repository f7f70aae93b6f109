"""Closed-form errors of the contact engine: sphere on a flat layer (linear and nonlinear EF),
flat punch, grid refinement, and the DM load-mode balance at 10 % gait. Run:
    .venv/bin/python bench/closed_form.py
The tests (tests/test_contact_closed_form.py, tests/test_contact_dm.py) assert the same cases.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parents[1] / 'tests'))
from common import emit  # noqa: E402
from shapes import flat_layer, pose_z, sphere_cap  # noqa: E402

from knee_wear_core.contact.pair import ContactPair  # noqa: E402
from knee_wear_core.contact.elements import grid_elements, triangle_elements  # noqa: E402
from knee_wear_core.experiments.designs import data_file, dm_femur, dm_insert  # noqa: E402
from knee_wear_core.contact.pressure import Material  # noqa: E402
from knee_wear_core.geometry.transforms import pose_matrix  # noqa: E402

LINEAR = [(20.0, 5.0, 0.05, 10.0, 0.45), (40.0, 8.0, 0.10, 463.0, 0.46), (15.0, 3.0, 0.03, 1.5, 0.30),
          (30.0, 2.0, 0.08, 5.0, 0.0)]
NONLINEAR = [(40.0, 2.0, 0.5, 5.0, 0.45), (60.0, 4.0, 0.6, 10.0, 0.3)]


def sphere(R, h, d0, E, v, law, cells=40):
    a = np.sqrt(2 * R * d0)
    layer = flat_layer(1.3 * a, a / cells)
    pair = ContactPair(layer, triangle_elements(layer, h), sphere_cap(R, 1.5 * a, a / 60), Material(E, v), law)
    return pair, pair.evaluate(pose_z(-d0)), a


def main() -> None:
    worst = {'force': 0.0, 'area': 0.0, 'pressure': 0.0, 'nonlinear_force': 0.0, 'interpenetration_um': 0.0}
    for R, h, d0, E, v in LINEAR:
        pair, result, a = sphere(R, h, d0, E, v, 'linear')
        K = Material(E, v).foundation_modulus_mpa / h
        r2 = np.sum(pair.elements.centres_mm[:, :2] ** 2, axis=1)
        force = result.summary.total_force_n / (np.pi * K * R * d0 ** 2) - 1
        area = result.summary.contact_area_mm2 / (np.pi * a * a) - 1
        pressure = np.max(np.abs(result.pressure_mpa - K * np.maximum(d0 - r2 / (2 * R), 0))) / (K * d0)
        touching = result.pressure_mpa > 0
        exact = d0 - (R - np.sqrt(R * R - r2))
        interp_um = 1000 * np.max(np.abs(result.interpenetration_mm - exact)[touching])
        print(f'linear  R {R:4.0f} h {h:3.0f} d {d0:.2f} E {E:5.1f} v {v:.2f}: force {100 * force:+.2f} %, '
              f'area {100 * area:+.2f} %, max p error {100 * pressure:.2f} % of peak, d error {interp_um:.3f} um')
        worst['force'] = max(worst['force'], abs(force))
        worst['area'] = max(worst['area'], abs(area))
        worst['pressure'] = max(worst['pressure'], pressure)
        worst['interpenetration_um'] = max(worst['interpenetration_um'], interp_um)
    for R, h, d0, E, v in NONLINEAR:
        _, result, _ = sphere(R, h, d0, E, v, 'nonlinear')
        k0 = Material(E, v).foundation_modulus_mpa
        closed = 2 * np.pi * R * k0 * (d0 + (h - d0) * np.log(1 - d0 / h))
        error = result.summary.total_force_n / closed - 1
        print(f'nonlinear R {R:.0f} h {h:.0f} d {d0:.2f}: force {100 * error:+.2f} % against the paraboloid form')
        worst['nonlinear_force'] = max(worst['nonlinear_force'], abs(error))
    refinement = []
    R, h, d0, E, v = LINEAR[0]
    a = np.sqrt(2 * R * d0)
    cap, layer = sphere_cap(R, 1.5 * a, a / 60), flat_layer(1.3 * a, a / 80)
    exact = np.pi * Material(E, v).foundation_modulus_mpa / h * R * d0 ** 2
    for cells in (5, 10, 20, 40, 80):
        pair = ContactPair(layer, grid_elements(layer, h, cells), cap, Material(E, v))
        refinement.append(pair.evaluate(pose_z(-d0)).summary.total_force_n / exact - 1)
        print(f'grid {cells:3d} x {cells:<3d} cells over the layer: force error {100 * refinement[-1]:+.3f} %')
    table = np.loadtxt(data_file('dm_tka', 'fluoroscopic_gait_6dof.csv'), delimiter=',', skiprows=1)
    insert = dm_insert()
    dm = ContactPair(insert, triangle_elements(insert, 5.0), dm_femur(), Material(463.0, 0.46))
    result = dm.solve_load(pose_matrix(table[10, 1:4], table[10, 4:7]), 2000.0, ('si', 'vv'), 0.7)
    parts = result.as_dict()['compartments']
    balance = result.axial_force_n / 2000.0 - 1
    print(f'DM 10 % gait, 2000 N, si+vv free, 70/30: axial {result.axial_force_n:.3f} N ({100 * balance:+.4f} %), '
          f'medial {parts["medial"]["axial_force_n"]:.2f} N / {parts["medial"]["contact_area_mm2"]:.1f} mm2, '
          f'lateral {parts["lateral"]["axial_force_n"]:.2f} N / {parts["lateral"]["contact_area_mm2"]:.1f} mm2, '
          f'peak {result.summary.peak_pressure_mpa:.1f} MPa, {result.iterations} casts')
    alone = dm.solve_load(pose_matrix(table[10, 1:4], table[10, 4:7]), 2000.0, ('si',)).as_dict()['compartments']
    print(f'DM 10 % gait, 2000 N, si free alone: medial {alone["medial"]["axial_force_n"]:.1f} N, '
          f'lateral {alone["lateral"]["axial_force_n"]:.1f} N (why varus-valgus is free by default)')
    emit({'sphere_force_error_max': worst['force'], 'sphere_area_error_max': worst['area'],
          'sphere_pressure_error_max_of_peak': worst['pressure'], 'nonlinear_force_error_max': worst['nonlinear_force'],
          'interpenetration_error_max_um': worst['interpenetration_um'], 'grid_refinement_force_errors': refinement,
          'dm_balance_error': balance, 'dm_medial_n': parts['medial']['axial_force_n'],
          'dm_lateral_n': parts['lateral']['axial_force_n']})


if __name__ == '__main__':
    main()
