"""The simulation API as a ROS wear node drives it: step by step, saved and resumed, mixed, worn."""
import numpy as np
import pytest
import trimesh
from shapes import flat_layer
from test_wear_closed_form import D_MM, K, MATERIAL, SPEED_MM_S, THICKNESS_MM, UNEVEN, pin_on_plate, sliding_cycle

from knee_wear_core.wear.crossing import CrossShearWearLaw
from knee_wear_core.wear.cycle import Cycle
from knee_wear_core.contact.elements import triangle_elements
from knee_wear_core.geometry.surfaces import orient_towards
from knee_wear_core.joint.model import SurfaceFrames, two_layer_joint
from knee_wear_core.wear.sliding_velocity import sliding_velocity
from knee_wear_core.joint.simulation import WearState, accumulate_cycle, apply_step, initial_state, mix, simulate
from knee_wear_core.wear.worn import export_worn, summarise_damage, surface_report, worn_mesh


def test_step_by_step_equals_simulate():
    cycle = sliding_cycle(UNEVEN)
    expected = simulate(pin_on_plate(), cycle, 3000, steps=3).final
    joint = pin_on_plate()
    state = initial_state(joint)
    for _ in range(3):
        joint.set_damage({n: (s.wear_depth_mm, s.creep_mm) for n, s in state.surfaces.items()})
        state = apply_step(state, accumulate_cycle(joint.surfaces, joint.run_cycle(cycle)), 1000)
    assert state.surfaces['plate'].wear_depth_mm == pytest.approx(expected.surfaces['plate'].wear_depth_mm, rel=1e-14)
    assert state.cycles == 3000 and state.step == 3


def test_state_saves_and_resumes(tmp_path):
    cycle = sliding_cycle(UNEVEN)
    whole = simulate(pin_on_plate(creeps=True), cycle, 4000, steps=4).final
    half = simulate(pin_on_plate(creeps=True), cycle, 2000, steps=2).final
    path = half.save(tmp_path / 'wear_state.npz')
    resumed = WearState.load(path)
    assert resumed.cycles == 2000 and resumed.step == 2 and resumed.surfaces['plate'].creeps
    rest = simulate(pin_on_plate(creeps=True), cycle, 2000, steps=2, state=resumed).final
    for key in ('wear_depth_mm', 'creep_mm', 'loaded_time_min'):
        assert getattr(rest.surfaces['plate'], key) == pytest.approx(getattr(whole.surfaces['plate'], key), rel=1e-12)
    assert rest.step == 4 and rest.cycles == 4000


def test_frames_from_received_results_match_run_cycle():
    joint = pin_on_plate()
    cycle = sliding_cycle(UNEVEN)
    results = [joint.primary.pair.evaluate(pose) for pose in cycle.poses]
    received = {'plate': SurfaceFrames.from_results('plate', cycle.times_s, results)}
    direct = accumulate_cycle(joint.surfaces, joint.run_cycle(cycle)).surfaces['plate'].wear_mm
    assert accumulate_cycle(joint.surfaces, received).surfaces['plate'].wear_mm == pytest.approx(direct, rel=1e-14)


def test_activity_mixing_is_a_rule_of_mixtures():
    joint = pin_on_plate()
    slow = sliding_cycle(UNEVEN)
    fast = Cycle(UNEVEN / 2, slow.poses, name='fast')   # same path in half the time: same wear, half the creep time
    parts = [accumulate_cycle(joint.surfaces, joint.run_cycle(c), c.name) for c in (slow, fast)]
    mixed = mix(parts, [0.7, 0.3]).surfaces['plate']
    assert mixed.wear_mm == pytest.approx(parts[0].surfaces['plate'].wear_mm, rel=1e-12)
    assert mixed.loaded_time_min == pytest.approx(0.85 * parts[0].surfaces['plate'].loaded_time_min, rel=1e-12)
    sim = simulate(pin_on_plate(), [slow, fast], 1000, steps=1, fractions=[0.7, 0.3])
    assert sim.damages[0].name == '0.7 cycle+0.3 fast'


def test_cross_shear_law_scales_k_for_reciprocating_motion():
    joint = pin_on_plate()
    plain = accumulate_cycle(joint.surfaces, joint.run_cycle(sliding_cycle(UNEVEN))).surfaces['plate'].wear_mm
    joint.primary.wear_law = CrossShearWearLaw(base=0.2, gain=5.0)   # CS = 0 for straight sliding
    scaled = accumulate_cycle(joint.surfaces, joint.run_cycle(sliding_cycle(UNEVEN))).surfaces['plate'].wear_mm
    assert scaled == pytest.approx(0.2 * plain, rel=1e-9)


def two_plates():
    """Both layers deformable: a 10 x 10 plate (k) under a 40 x 40 plate (2k) sliding over it."""
    small = flat_layer(5.0, 1.0, 'small')
    big = flat_layer(20.0, 1.0, 'big')
    big.mesh = orient_towards(big.mesh, [0, 0, -1])
    return two_layer_joint(small, triangle_elements(small, THICKNESS_MM), K, big,
                           triangle_elements(big, THICKNESS_MM), 2 * K, MATERIAL)


def test_both_layers_wear_with_the_swapped_pair():
    joint = two_plates()
    cycle = sliding_cycle(np.linspace(0.0, 1.5, 31))
    cycle.poses[:, 0, 3] -= cycle.poses[:, 0, 3].mean()  # big plate centred over the small one mid-cycle
    frames = joint.run_cycle(cycle)
    small, big = joint.surfaces
    v_small = sliding_velocity(cycle.times_s, frames['small'].poses, frames['small'].target_points_mm,
                               small.elements.normals)
    v_big = sliding_velocity(cycle.times_s, frames['big'].poses, frames['big'].target_points_mm, big.elements.normals)
    touching = frames['big'].pressure_mpa > 0
    assert v_small[..., 0] == pytest.approx(SPEED_MM_S, rel=1e-9)         # the big plate moves +x over it
    assert v_big[touching][:, 0] == pytest.approx(-SPEED_MM_S, rel=1e-9)  # the small one moves -x over it
    p = MATERIAL.foundation_modulus_mpa * D_MM / (2 * THICKNESS_MM)      # lumped h = h1 + h2
    assert frames['small'].pressure_mpa == pytest.approx(p, rel=1e-12)
    damage = accumulate_cycle(joint.surfaces, frames)
    volume = {s.name: damage.surfaces[s.name].wear_mm @ s.elements.areas_mm2 for s in joint.surfaces}
    assert volume['big'] == pytest.approx(2 * volume['small'], rel=0.05)   # same frictional work, k twice


def test_worn_mesh_moves_vertices_into_the_material(tmp_path):
    joint = pin_on_plate()
    state = simulate(joint, sliding_cycle(UNEVEN), 1e5, steps=1).final.surfaces['plate']
    surface = joint.primary.pair.casting
    worn = worn_mesh(surface, joint.primary.elements, state.damage_mm)
    assert worn.vertices[:, 2] == pytest.approx(-state.damage_mm[0], rel=1e-9)
    for suffix in ('.stl', '.ply'):
        back = trimesh.load(export_worn(worn, tmp_path / f'worn{suffix}'), force='mesh')
        assert back.vertices[:, 2].min() == pytest.approx(-state.damage_mm[0], rel=1e-6)


def test_damage_summary_by_hand():
    joint = pin_on_plate()
    elements = joint.primary.elements
    wear = np.where(elements.centres_mm[:, 0] > 0, 0.2, 0.005)
    creep = np.full(len(elements), 0.01)
    summary = summarise_damage(elements, wear, creep, threshold_mm=0.1)
    right = elements.centres_mm[:, 0] > 0
    assert summary.max_wear_depth_mm == 0.2 and summary.max_damage_mm == pytest.approx(0.21)
    assert summary.damaged_area_mm2 == pytest.approx(elements.areas_mm2[right].sum())
    assert summary.wear_volume_mm3 == pytest.approx(wear @ elements.areas_mm2)
    assert summary.damage_volume_mm3 == pytest.approx((wear + creep) @ elements.areas_mm2)
    assert summary.max_damage_location_mm[0] > 0
    assert set(surface_report(elements, wear, creep)) == {'total'}


def test_the_sums_over_loaded_entries_equal_the_dense_formulas():
    """accumulate_surface sums only where p > 0; the dense Archard and creep sums of wear.py over
    every frame and element must give the same numbers (zeros add nothing)."""
    from knee_wear_core.wear.creep import SECONDS_PER_MINUTE
    from knee_wear_core.wear.sliding_velocity import frame_durations_s
    from knee_wear_core.wear.archard import archard_depth_mm, sliding_distance_m
    joint = pin_on_plate()
    surface = joint.surfaces[0]
    n, frames = len(surface.elements), 40
    rng = np.random.default_rng(7)
    pressure = np.where(rng.random((frames, n)) < 0.1, rng.random((frames, n)) * 20, 0.0)  # a few per cent loaded
    velocity = rng.normal(size=(frames, n, 3)) * 30
    times = np.linspace(0, 1, frames, endpoint=False)
    cycle = SurfaceFrames(surface.name, times, None, pressure, None, None, 1.0)
    damage = accumulate_cycle(joint.surfaces, {surface.name: cycle}, velocities={surface.name: velocity}).surfaces[surface.name]
    durations = frame_durations_s(times, 1.0)
    speed = np.linalg.norm(velocity, axis=-1)
    minutes = durations[:, None] / SECONDS_PER_MINUTE * (pressure > 0)
    np.testing.assert_allclose(damage.wear_mm, archard_depth_mm(pressure, speed, durations, surface.wear_factor),
                               rtol=1e-14, atol=0)
    np.testing.assert_allclose(damage.pressure_time_mpa_min, (pressure * minutes).sum(axis=0), rtol=1e-14, atol=0)
    np.testing.assert_allclose(damage.loaded_time_min, minutes.sum(axis=0), rtol=1e-14, atol=0)
    np.testing.assert_allclose(damage.sliding_distance_m,
                               (sliding_distance_m(speed, durations) * (pressure > 0)).sum(axis=0), rtol=1e-14, atol=0)
    assert np.array_equal(damage.peak_pressure_mpa, pressure.max(axis=0))
    assert np.count_nonzero(damage.wear_mm) > n // 2   # the sums are not trivially zero


def test_the_peak_pressure_of_loaded_entries_is_each_element_s_highest_in_frame_order_or_not():
    """The peak is taken a frame at a time where the entries come in frame order (as the element
    clouds bring them), element by element where they do not: the same numbers either way."""
    from knee_wear_core.joint.simulation import LoadedEntries, accumulate_entries
    joint = pin_on_plate()
    surface = joint.surfaces[0]
    n, frames = len(surface.elements), 30
    rng = np.random.default_rng(11)
    pressure = np.where(rng.random((frames, n)) < 0.2, rng.random((frames, n)) * 20, 0.0)
    entries = LoadedEntries.from_dense(np.linspace(0, 1, frames, endpoint=False), pressure,
                                       rng.normal(size=(frames, n, 3)), 1.0)
    shuffled = rng.permutation(len(entries.element))
    unordered = LoadedEntries(entries.times_s, entries.frame[shuffled], entries.element[shuffled],
                              entries.pressure_mpa[shuffled], entries.sliding_velocity_mm_s[shuffled], 1.0)
    for given in (entries, unordered):
        assert np.array_equal(accumulate_entries(surface, given).peak_pressure_mpa, pressure.max(axis=0))
    assert np.count_nonzero(pressure.max(axis=0)) > n // 2
