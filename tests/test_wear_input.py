"""Bad input to the wear engine: a clear InputError, nothing silently clipped, sorted or merged."""
import numpy as np
import pytest
from test_wear_closed_form import UNEVEN, pin_on_plate, sliding_cycle

from knee_wear_core.wear.crossing import CrossShearWearLaw
from knee_wear_core.wear.cycle import Cycle, Frame
from knee_wear_core.errors import InputError
from knee_wear_core.joint.model import WearSurface
from knee_wear_core.joint.simulation import (CycleDamage, SurfaceCycleDamage, WearState, accumulate_cycle, apply_step, initial_state, mix, simulate)
from knee_wear_core.wear.archard import archard_depth_mm, check_pressures


def poses(count):
    return np.repeat(np.eye(4)[None], count, axis=0)


def test_unsorted_timestamps():
    with pytest.raises(InputError, match=r'not sorted: frame 2 at 0\.1 s comes after frame 1 at 0\.2 s'):
        Cycle(np.array([0.0, 0.2, 0.1]), poses(3))


def test_duplicated_timestamps():
    with pytest.raises(InputError, match=r'duplicated timestamp 0\.2 s at frames 1 and 2'):
        Cycle(np.array([0.0, 0.2, 0.2, 0.3]), poses(4))


def test_cycle_of_fewer_than_two_frames():
    with pytest.raises(InputError, match='at least 2 frames'):
        Cycle(np.array([0.0]), poses(1))
    with pytest.raises(InputError, match='at least 2 frames'):
        Cycle.from_frames([Frame(0.0, np.eye(4))])


def test_non_finite_time_pose_force_and_period():
    with pytest.raises(InputError, match='timestamp of frame 1 is not finite'):
        Cycle(np.array([0.0, np.nan, 1.0]), poses(3))
    bad = poses(3)
    bad[2, 0, 3] = np.inf
    with pytest.raises(InputError, match='pose of frame 2 is not finite'):
        Cycle(np.array([0.0, 0.5, 1.0]), bad)
    with pytest.raises(InputError, match='axial force of frame 1'):
        Cycle(np.array([0.0, 0.5, 1.0]), poses(3), np.array([1.0, -2.0, 1.0]))
    with pytest.raises(InputError, match='period'):
        Cycle(np.array([0.0, 0.5, 1.0]), poses(3), period_s=0.9)


def test_mixed_load_and_kinematic_frames():
    with pytest.raises(InputError, match='every frame carries an axial force or none'):
        Cycle.from_frames([Frame(0.0, np.eye(4), 10.0), Frame(1.0, np.eye(4))])


@pytest.mark.parametrize('cycles, steps, message', [(0, 1, 'N must be >= 1'), (0.5, 1, 'N must be >= 1'),
                                                    (100, 0, 'S must be an integer >= 1'),
                                                    (100, 2.5, 'S must be an integer >= 1'),
                                                    (np.nan, 1, 'N must be >= 1')])
def test_cycles_and_steps_below_one(cycles, steps, message):
    with pytest.raises(InputError, match=message):
        simulate(pin_on_plate(), sliding_cycle(UNEVEN), cycles, steps)


def test_negative_wear_factor():
    joint = pin_on_plate()
    with pytest.raises(InputError, match=r'surface plate: wear factor k must be finite and >= 0'):
        WearSurface(joint.primary.pair, -1e-7)
    joint.primary.wear_factor = -1e-7
    with pytest.raises(InputError, match='wear factor k must be finite and >= 0'):
        accumulate_cycle(joint.surfaces, joint.run_cycle(sliding_cycle(UNEVEN)))


@pytest.mark.parametrize('value', [np.nan, np.inf, -0.5])
def test_non_finite_or_negative_pressures(value):
    pressure = np.ones((3, 4))
    pressure[1, 2] = value
    with pytest.raises(InputError, match=r'surface s: pressure at frame 1, element 2 is'):
        check_pressures(pressure, 's')


def test_non_finite_pressures_in_received_frames():
    joint = pin_on_plate()
    frames = joint.run_cycle(sliding_cycle(UNEVEN))
    frames['plate'].pressure_mpa[4, 7] = np.nan
    with pytest.raises(InputError, match='pressure at frame 4, element 7 is nan'):
        accumulate_cycle(joint.surfaces, frames)


def test_apply_step_checks_cycles_and_worn_through_layers():
    joint = pin_on_plate()
    state = initial_state(joint)
    n = len(joint.primary.elements)
    zero = np.zeros(n)
    damage = CycleDamage({'plate': SurfaceCycleDamage(np.full(n, 1e-3), zero, zero, zero, zero)})
    with pytest.raises(InputError, match='cycles per step must be finite and > 0'):
        apply_step(state, damage, 0)
    with pytest.raises(InputError, match=r'element 0 is worn through its layer at step 1'):
        apply_step(state, damage, 5000)


def test_mixing_fractions_must_add_up_to_one():
    joint = pin_on_plate()
    damage = accumulate_cycle(joint.surfaces, joint.run_cycle(sliding_cycle(UNEVEN)))
    with pytest.raises(InputError, match='add up to 1'):
        mix([damage, damage], [0.7, 0.7])
    with pytest.raises(InputError, match='one fraction per activity'):
        mix([damage, damage], [1.0])


def test_cross_shear_law_parameters():
    with pytest.raises(InputError, match='pressure_exponent must be > -1'):
        CrossShearWearLaw(pressure_exponent=-1.5)
    with pytest.raises(InputError, match='cs_exponent must be > 0'):
        CrossShearWearLaw(cs_exponent=0.0)


def test_state_file_that_is_not_a_state(tmp_path):
    path = tmp_path / 'other.npz'
    np.savez(path, a=np.zeros(3))
    with pytest.raises(InputError, match='not a wear state file'):
        WearState.load(path)
    with pytest.raises(InputError, match='no such file'):
        WearState.load(tmp_path / 'missing.npz')


def test_archard_has_no_hidden_clipping():
    """A zero-speed frame contributes nothing; no value is clipped."""
    p = np.array([[2.0], [2.0]])
    assert archard_depth_mm(p, np.array([[0.0], [10.0]]), np.array([0.5, 0.5]), 1e-6)[0] == pytest.approx(1e-8)
