"""The shipped DM implant at 10 % gait under 2000 N in load mode (issue 2)."""
import numpy as np
import pytest

from knee_wear_core.contact.pair import ContactPair
from knee_wear_core.contact.elements import grid_elements, triangle_elements
from knee_wear_core.experiments.designs import data_file, dm_femur, dm_insert
from knee_wear_core.contact.pressure import Material
from knee_wear_core.geometry.transforms import pose_matrix

UHMWPE = Material(463.0, 0.46)


def dm_pose(percent: int) -> np.ndarray:
    table = np.loadtxt(data_file('dm_tka', 'fluoroscopic_gait_6dof.csv'), delimiter=',', skiprows=1)
    row = table[table[:, 0] == percent][0]
    return pose_matrix(row[1:4], row[4:7])


@pytest.fixture(scope='module')
def dm_pair():
    insert = dm_insert()
    return ContactPair(insert, triangle_elements(insert, 5.0), dm_femur(), UHMWPE)


def test_rotation_order_puts_both_condyles_on_the_insert(dm_pair):
    """NOTICE: with R = Rx Ry Rz the posed femur meets the insert in both compartments."""
    result = dm_pair.evaluate(dm_pose(10))
    d = result.interpenetration_mm
    for code in (1, 2):
        assert np.nanmax(np.where(dm_pair.elements.compartment == code, d, np.nan)) > 0
    assert np.nanmax(np.where(np.isfinite(d), d, np.nan)) < 1.5


@pytest.mark.parametrize('elements', ['triangles', 'grid'])
def test_load_mode_balances_2000_n_on_both_compartments(elements):
    insert = dm_insert()
    built = triangle_elements(insert, 5.0) if elements == 'triangles' else grid_elements(insert, 5.0, 50)
    pair = ContactPair(insert, built, dm_femur(), UHMWPE)
    result = pair.solve_load(dm_pose(10), 2000.0, free=('si', 'vv'), medial_fraction=0.7)
    assert abs(result.axial_force_n - 2000.0) <= 2.0  # 0.1 %
    medial, lateral = (result.as_dict()['compartments'][c]['axial_force_n'] for c in ('medial', 'lateral'))
    assert medial == pytest.approx(1400.0, rel=1e-3)
    assert lateral == pytest.approx(600.0, rel=2e-3)
    assert result.compartments['medial'].contact_area_mm2 > 0
    assert result.compartments['lateral'].contact_area_mm2 > 0
    # the solve moved the femur by a fluoroscopy-sized amount, not millimetres
    assert np.linalg.norm(result.pose[:3, 3] - dm_pose(10)[:3, 3]) < 1.0


def test_load_mode_with_free_medial_lateral_translation(dm_pair):
    result = dm_pair.solve_load(dm_pose(10), 2000.0, free=('si', 'vv', 'ml'), medial_fraction=0.7)
    assert abs(result.axial_force_n - 2000.0) <= 2.0
    axis = dm_pair.load_axis
    ml = np.array([0.0, 0.0, 1.0]) - axis[2] * axis  # medial-lateral, square to the load axis
    assert abs(result.summary.force_n @ ml / np.linalg.norm(ml)) < 2.0
