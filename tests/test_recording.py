"""recording.py: the recorded resolution and the fixed-arithmetic poses, against closed forms and libm."""
import math

import numpy as np
import pytest

from knee_wear_core.errors import InputError
from knee_wear_core.bagio.recording import RESOLUTION, quantise, quaternion_xyz, rotate, rounding_margin, sin_cos
from knee_wear_core.geometry.transforms import euler_xyz_matrix, quaternion_to_matrix


def test_quantise_writes_the_double_nearest_the_decimal_record():
    values = quantise([0.21023502, -0.00490887, 1880.85210704, 2.5e-7, 3.5e-7], 'rad')
    assert values.tolist() == [0.210235, -0.004909, 1880.852107, 0.0, 0.0]  # ties to even counts (0, 0)
    assert quantise([-0.0049896049, 0.0421985], 'm').tolist() == [-0.0049896, 0.0421985]
    assert quantise([171.56835725], 'N').tolist() == [171.568]
    assert quantise([1.23456], 'N m').tolist() == [1.2346]


def test_rounding_margin_is_half_a_step_on_a_record_and_zero_on_a_boundary():
    margin = rounding_margin([0.25, 0.2505, 0.25025, -0.0015], 'N')
    assert margin == pytest.approx([0.5, 0.0, 0.25, 0.0], abs=1e-9)


def test_an_unknown_unit_is_refused_by_name():
    with pytest.raises(InputError, match="unit 'deg'.*rad, m, N, N m"):
        quantise([1.0], 'deg')
    with pytest.raises(InputError, match="unit 'mm'"):
        rounding_margin([1.0], 'mm')


def test_resolutions_are_those_the_contract_states():
    assert RESOLUTION == {'rad': 1e-6, 'm': 1e-7, 'N': 1e-3, 'N m': 1e-4}


def test_sin_cos_agrees_with_libm_to_two_ulp_over_its_whole_range():
    for x in np.linspace(-1.25 * math.pi, 1.25 * math.pi, 20_001):
        s, c = sin_cos(x)
        assert abs(s - math.sin(x)) <= 2 * math.ulp(max(abs(math.sin(x)), 1e-300)), x
        assert abs(c - math.cos(x)) <= 2 * math.ulp(max(abs(math.cos(x)), 1e-300)), x
    assert sin_cos(0.0) == (0.0, 1.0) and sin_cos(math.pi / 2) == (1.0, 6.123233995736766e-17)


def test_sin_cos_refuses_angles_beyond_its_reduction():
    with pytest.raises(InputError, match='outside'):
        sin_cos(4.0)


def test_quaternion_of_intrinsic_xyz_angles_is_the_rotation_matrix_of_transforms():
    for angles in np.random.default_rng(7).uniform(-3.0, 3.0, (500, 3)):
        q = quaternion_xyz(*angles)
        assert q[3] >= 0 and math.fsum(v * v for v in q) == pytest.approx(1.0, abs=1e-15)
        assert np.abs(quaternion_to_matrix(*q) - euler_xyz_matrix(*angles)).max() < 1e-15
        vector = (0.024, -0.003, 0.011)
        assert np.allclose(rotate(q, vector), euler_xyz_matrix(*angles) @ vector, rtol=0, atol=1e-16)
