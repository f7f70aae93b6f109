"""Load mode casts only the elements its bound cannot clear (knee_wear_core.contact.clearance).

The shortcut must change nothing: every frame's pressures equal a full cast at the solved pose,
the bound never falls below the true interpenetration, and on a flat target the prediction is
exact for any rigid motion.
"""
import numpy as np
import pytest

from knee_wear_core.contact.clearance import CLEARANCE_MM, predict
from knee_wear_core.contact.pair import ContactPair
from knee_wear_core.contact.elements import grid_elements, triangle_elements
from knee_wear_core.experiments.designs import dm_femur, dm_insert
from knee_wear_core.joint.model import Joint, WearSurface
from knee_wear_core.contact.pressure import Material
from knee_wear_core.experiments.profiles import dm_gait_cycle
from knee_wear_core.contact.raycast import probe
from knee_wear_core.geometry.transforms import homogeneous, pose_matrix
from shapes import flat_layer, sphere_cap

UHMWPE = Material(463.0, 0.46)


@pytest.fixture(scope='module')
def dm_cycle_results():
    insert = dm_insert()
    pair = ContactPair(insert, grid_elements(insert, 5.0, 30), dm_femur(), UHMWPE)
    joint = Joint(WearSurface(pair, 2.2e-7), free=('si', 'vv'), medial_fraction=0.7)
    _, results = joint.run_cycle_with_results(dm_gait_cycle(load=True))
    return pair, results[insert.name]


def test_every_frame_equals_a_full_cast_at_its_solved_pose(dm_cycle_results):
    pair, results = dm_cycle_results
    for result in results:
        full = pair.evaluate(result.pose)
        assert np.array_equal(full.pressure_mpa > 0, result.pressure_mpa > 0)
        np.testing.assert_allclose(result.pressure_mpa, full.pressure_mpa, rtol=1e-12, atol=1e-12)


def test_the_cycle_casts_fewer_rays_than_elements_per_frame(dm_cycle_results, monkeypatch):
    """The point of the bound: after the first cast, most elements are not cast again."""
    import knee_wear_core.contact.pair as contact
    import knee_wear_core.contact.raycast as raycast
    pair, results = dm_cycle_results
    counts = []
    real = raycast.recast

    def counted(found, rows, *args, **kwargs):
        counts.append(len(rows))
        return real(found, rows, *args, **kwargs)
    monkeypatch.setattr(raycast, 'recast', counted)
    monkeypatch.setattr(contact, 'recast', counted)
    Joint(WearSurface(pair, 2.2e-7), free=('si', 'vv'), medial_fraction=0.7).run_cycle_with_results(
        dm_gait_cycle(load=True))
    assert counts[0] == len(pair.elements)
    assert np.mean(counts) < 0.5 * len(pair.elements)
    assert len(counts) < 4 * len(results)


def _moved(pose, shift, angles_deg):
    return pose_matrix(shift, np.radians(angles_deg)) @ pose


def test_prediction_is_exact_on_a_flat_target():
    layer = flat_layer(20.0, 2.0)
    sphere = sphere_cap(30.0, 8.0, 0.5)
    elements = triangle_elements(sphere, 2.0)
    pair = ContactPair(sphere, elements, layer, UHMWPE)
    start = np.eye(4)
    start[2, 3] = -0.3
    last = probe(elements.centres_mm, elements.normals, pair.engine, start, pair.reach_mm)
    origins = elements.centres_mm - pair.reach_mm * elements.normals
    for shift, angles in [([0.4, -0.2, 0.1], [0, 0, 0]), ([1.0, 0.5, -0.2], [2.0, -1.0, 5.0])]:
        pose = _moved(start, shift, angles)
        guess = predict(last, elements.normals.T, homogeneous(origins).T, pose, pair.reach_mm)
        truth = probe(elements.centres_mm, elements.normals, pair.engine, pose, pair.reach_mm)
        both = last.hit & truth.hit
        assert both.sum() > 0.9 * len(elements)
        np.testing.assert_allclose(guess.interpenetration_mm[both], truth.interpenetration_mm[both], atol=1e-9)


@pytest.mark.parametrize('shift, angles', [([0.3, 0.0, 0.0], [0, 0, 0]), ([0.0, 0.2, -0.1], [1.5, 0.0, 0.0]),
                                           ([-0.5, 0.3, 0.2], [0.0, 2.0, 3.0]), ([0.8, -0.8, 0.0], [3, -3, 3])])
def test_bound_is_never_below_the_truth_on_the_dm_femur(shift, angles):
    insert = dm_insert()
    elements = grid_elements(insert, 5.0, 30)
    pair = ContactPair(insert, elements, dm_femur(), UHMWPE)
    start = dm_gait_cycle(load=False).poses[10]
    last = probe(elements.centres_mm, elements.normals, pair.engine, start, pair.reach_mm)
    pose = _moved(start, shift, angles)
    guess = predict(last, elements.normals.T, homogeneous(elements.centres_mm - pair.reach_mm * elements.normals).T,
                    pose, pair.reach_mm)
    truth = probe(elements.centres_mm, elements.normals, pair.engine, pose, pair.reach_mm)
    bounded = truth.hit & np.isfinite(guess.bound_mm)
    assert bounded.sum() > 0.5 * len(elements)
    # where the femur is smooth (the articular surface, within 2 mm of contact) it is a bound ...
    near = bounded & (truth.interpenetration_mm > -2.0)
    assert near.sum() > 100
    assert np.all(guess.bound_mm[near] >= truth.interpenetration_mm[near])
    # ... and nothing it calls clear of contact touches
    clear = guess.bound_mm <= -CLEARANCE_MM
    assert not np.any(truth.interpenetration_mm[clear] > 0)
    newly_hit = truth.hit & ~last.hit          # a ray that missed may only be left uncast if it barely moved
    assert np.all(np.isposinf(guess.bound_mm[newly_hit]))
