"""Wear engine against closed forms: pin on plate, finite differences, creep, crossing, heat."""
import numpy as np
import pytest
from shapes import flat_layer

from knee_wear_core.contact.pair import ContactPair
from knee_wear_core.wear.creep import creep_depth_mm
from knee_wear_core.wear.crossing import CrossShearWearLaw, crossing, wang_factor
from knee_wear_core.wear.cycle import Cycle
from knee_wear_core.contact.elements import triangle_elements
from knee_wear_core.geometry.surfaces import orient_towards
from knee_wear_core.wear.heat import STANDARD_CONDITION, HeatCondition, _Kernel, heat_flux_w_m2, temperature_rise
from knee_wear_core.joint.model import Joint, WearSurface
from knee_wear_core.wear.sliding_velocity import frame_durations_s, pose_rates, sliding_velocity
from knee_wear_core.contact.pressure import Material
from knee_wear_core.joint.simulation import accumulate_cycle, apply_step, initial_state, simulate

K = 2.5e-5
MATERIAL = Material(10.0, 0.3)
THICKNESS_MM = 4.0
D_MM = 0.05
SPEED_MM_S = 12.0


def pin_on_plate(creeps=False):
    """A 10 x 10 mm plate under a 60 x 60 mm flat pin pressed D_MM in, sliding along x."""
    plate = flat_layer(5.0, 1.0, 'plate')
    pin = flat_layer(30.0, 5.0, 'pin')
    pin.mesh = orient_towards(pin.mesh, [0, 0, -1])  # towards the plate
    pair = ContactPair(plate, triangle_elements(plate, THICKNESS_MM), pin, MATERIAL)
    return Joint(WearSurface(pair, K, creeps=creeps))


def sliding_cycle(times):
    poses = np.repeat(np.eye(4)[None], len(times), axis=0)
    poses[:, 0, 3] = SPEED_MM_S * times - 10.0
    poses[:, 2, 3] = -D_MM
    return Cycle(times, poses)


UNEVEN = np.array([0.0, 0.05, 0.07, 0.2, 0.21, 0.5, 0.9, 1.0, 1.37, 1.5])


def test_pin_on_plate_depth_is_k_p_s():
    joint = pin_on_plate()
    cycle = sliding_cycle(UNEVEN)
    damage = accumulate_cycle(joint.surfaces, joint.run_cycle(cycle)).surfaces['plate']
    p = MATERIAL.foundation_modulus_mpa * D_MM / THICKNESS_MM
    s_m = SPEED_MM_S * 1.5 / 1000.0
    assert damage.wear_mm == pytest.approx(np.full(len(damage.wear_mm), K * p * s_m), rel=1e-12)
    assert damage.sliding_distance_m == pytest.approx(np.full(len(damage.wear_mm), s_m), rel=1e-12)


def test_non_progressive_extrapolates_n_cycles():
    joint = pin_on_plate()
    sim = simulate(joint, sliding_cycle(UNEVEN), 1000, steps=1)
    p = MATERIAL.foundation_modulus_mpa * D_MM / THICKNESS_MM
    assert sim.final.surfaces['plate'].wear_depth_mm == pytest.approx(1000 * K * p * SPEED_MM_S * 1.5e-3, rel=1e-12)


def test_progressive_wear_relieves_pressure_by_the_modified_law():
    """Two steps: the second cycle sees p = K0 (d - delta)/(h - delta)."""
    joint = pin_on_plate()
    cycles = 2000
    sim = simulate(joint, sliding_cycle(UNEVEN), cycles, steps=2)
    k0, s_m = MATERIAL.foundation_modulus_mpa, SPEED_MM_S * 1.5e-3
    first = cycles / 2 * K * k0 * D_MM / THICKNESS_MM * s_m
    second = cycles / 2 * K * k0 * (D_MM - first) / (THICKNESS_MM - first) * s_m
    assert sim.final.surfaces['plate'].wear_depth_mm == pytest.approx(first + second, rel=1e-12)
    assert len(sim.states) == 3 and sim.states[1].cycles == 1000


def test_uneven_central_differences_are_exact_for_quadratic_motion():
    times = UNEVEN
    poses = np.repeat(np.eye(4)[None], len(times), axis=0)
    poses[:, 1, 3] = 3.0 * times ** 2 - 2.0 * times + 1.0
    rates = pose_rates(times, poses)
    assert rates[:, 1, 3] == pytest.approx(6.0 * times - 2.0, rel=1e-12, abs=1e-12)
    assert frame_durations_s(times).sum() == pytest.approx(1.5)


def test_periodic_differences_and_durations_wrap_round():
    period = 2 * np.pi
    times = np.sort(np.random.default_rng(0).uniform(0, period, 400))
    poses = np.repeat(np.eye(4)[None], len(times), axis=0)
    poses[:, 0, 3] = np.sin(times)
    rates = pose_rates(times, poses, period)
    assert np.max(np.abs(rates[:, 0, 3] - np.cos(times))) < 1e-3
    assert frame_durations_s(times, period).sum() == pytest.approx(period)


def test_rotation_gives_omega_cross_r_in_the_tangent_plane():
    """Target spinning about the element normal at omega: |v| = omega r at radius r."""
    omega, times = 2.0, np.linspace(0, 0.5, 501)
    c, s = np.cos(omega * times), np.sin(omega * times)
    poses = np.repeat(np.eye(4)[None], len(times), axis=0)
    poses[:, 0, 0], poses[:, 0, 1], poses[:, 1, 0], poses[:, 1, 1] = c, -s, s, c
    points = np.array([[3.0, 0.0, 0.0], [0.0, 5.0, 0.0]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    local = np.broadcast_to(points, (len(times), 2, 3))
    v = sliding_velocity(times, poses, local, normals)
    assert np.linalg.norm(v, axis=-1)[1:-1] == pytest.approx(omega * np.array([3.0, 5.0])[None].repeat(499, 0),
                                                            rel=1e-5)


def test_creep_matches_eqn_3_4_by_hand():
    joint = pin_on_plate(creeps=True)
    cycles = 1e6
    sim = simulate(joint, sliding_cycle(UNEVEN), cycles, steps=1)
    p = MATERIAL.foundation_modulus_mpa * D_MM / THICKNESS_MM
    minutes = cycles * 1.5 / 60.0
    by_hand = (3.491e-3 + 7.996e-4 * (np.log10(minutes) - 4)) * p * THICKNESS_MM
    assert sim.final.surfaces['plate'].creep_mm == pytest.approx(by_hand, rel=1e-12)


def test_creep_uses_the_time_averaged_pressure():
    """Loaded half the time at p: p_mean = p (not sum p / sum dt)."""
    got = creep_depth_mm(1e5, pressure_time_mpa_min=np.array([2.0 * 0.5]), loaded_time_min=np.array([0.5]),
                         thickness_mm=np.array([6.8]))
    coefficient = 3.491e-3 + 7.996e-4 * (np.log10(1e5 * 0.5) - 4)
    assert got == pytest.approx(coefficient * 2.0 * 6.8, rel=1e-12)


def test_progressive_creep_telescopes_to_eqn_3_4():
    """The same cycle applied in 4 steps gives Eqn 3.4 for all the cycles at once."""
    joint = pin_on_plate(creeps=True)
    damage = accumulate_cycle(joint.surfaces, joint.run_cycle(sliding_cycle(UNEVEN)))
    one = apply_step(initial_state(joint), damage, 1e5)
    four = initial_state(joint)
    for _ in range(4):
        four = apply_step(four, damage, 2.5e4)
    assert four.surfaces['plate'].creep_mm == pytest.approx(one.surfaces['plate'].creep_mm, rel=1e-12)
    assert four.cycles == one.cycles == 1e5 and four.step == 4


def test_creep_feeds_back_into_the_pressure():
    """Progressive creep relieves the later cycles' pressure: less creep than non-progressive."""
    runs = []
    for steps in (1, 4):
        joint = pin_on_plate(creeps=True)
        joint.primary.wear_factor = 0.0
        runs.append(simulate(joint, sliding_cycle(UNEVEN), 1e5, steps=steps).final.surfaces['plate'].creep_mm)
    assert np.all(runs[1] < runs[0]) and runs[1] == pytest.approx(runs[0], rel=0.02)


# ---------------------------------------------------------------- crossing


def path_crossing(points_xy: np.ndarray):
    """One element (normal +z, ML = -z projected -> x axis chosen) under a counterface path."""
    velocity = np.diff(points_xy, axis=0)
    frames = len(velocity)
    v = np.zeros((frames, 1, 3))
    v[:, 0, :2] = velocity
    pressure = np.ones((frames, 1))
    return crossing(pressure, v, np.ones(frames), np.array([[0.0, 0.0, 1.0]]), medial_direction=[1.0, 0.0, 0.0])


def test_reciprocating_path_has_zero_crossing():
    x = np.concatenate([np.linspace(0, 10, 50), np.linspace(10, 0, 50)[1:]])
    result = path_crossing(np.stack([np.zeros_like(x), x], axis=1))
    assert result.s_star[0] == pytest.approx(0.0, abs=1e-12)
    assert result.cross_shear[0] == pytest.approx(0.0, abs=1e-12)
    assert result.dominant_direction_rad[0] == pytest.approx(np.pi / 2)


def test_reciprocating_along_ml_is_not_split_by_the_angle_wrap():
    x = np.concatenate([np.linspace(0, 10, 50), np.linspace(10, 0, 50)[1:]])
    result = path_crossing(np.stack([x, 1e-13 * np.sin(x)], axis=1))
    assert result.s_star[0] == pytest.approx(0.0, abs=1e-9)


def test_circular_path_has_unit_crossing():
    angle = np.linspace(0, 2 * np.pi, 721)
    result = path_crossing(np.stack([np.cos(angle), np.sin(angle)], axis=1))
    assert result.s_star[0] == pytest.approx(1.0, abs=0.01)
    assert result.cross_shear[0] == pytest.approx(0.5, abs=0.01)


def diamond(half_angle_rad: float, per_side: int = 50) -> np.ndarray:
    """Rhombus with its long diagonal along AP (y); sides at half_angle from AP."""
    a, b = np.sin(half_angle_rad), np.cos(half_angle_rad)
    corners = np.array([[0, -b], [a, 0], [0, b], [-a, 0], [0, -b]])
    return np.concatenate([np.linspace(p, q, per_side, endpoint=False) for p, q in zip(corners[:-1], corners[1:])]
                          + [corners[-1:]])


def test_diamond_paths_lie_between_and_widen_with_the_crossing_angle():
    values = [path_crossing(diamond(np.radians(a))).s_star[0] for a in (5, 15, 30, 45)]
    assert all(0 < v < 1 for v in values)
    assert values == sorted(values)
    # two orientations at +-alpha about the dominant one: s* = alpha sqrt(12 n / (n^2 - 1)) / pi
    n = 200
    assert values[-1] == pytest.approx(np.pi / 4 * np.sqrt(12 * n / (n * n - 1)) / np.pi * np.sqrt(n), rel=1e-9)


def test_single_contact_frame_has_zero_crossing():
    result = path_crossing(np.array([[0.0, 0.0], [1.0, 1.0]]))
    assert result.s_star[0] == 0.0


def test_wang_factor_and_cross_shear_law():
    assert wang_factor(0.0) == pytest.approx(0.0)
    assert wang_factor(np.pi) == pytest.approx(1.0)
    law = CrossShearWearLaw(base=0.5, gain=2.0, cs_exponent=1.0, pressure_ref_mpa=10.0, pressure_exponent=-0.5)
    k = law.wear_factor(1e-6, np.array([0.25]), np.array([[40.0], [0.0]]))
    assert k[0, 0] == pytest.approx(1e-6 * (0.5 + 0.5) * 2.0 ** -1)
    assert k[1, 0] == pytest.approx(1e-6 * 1.0)


# ---------------------------------------------------------------- heat


def heat_case(condition: HeatCondition, speed=SPEED_MM_S):
    """A 20 x 20 grid of 1 mm elements; the middle 6 x 6 rub at 5 MPa for the whole cycle."""
    xs = np.arange(20) - 9.5
    centres = np.stack(np.meshgrid(xs, xs, indexing='ij'), -1).reshape(-1, 2)
    centres = np.column_stack([centres, np.zeros(len(centres))])
    areas = np.ones(len(centres))
    hot = (np.abs(centres[:, 0]) < 3) & (np.abs(centres[:, 1]) < 3)
    frames = 11
    pressure = np.where(hot, 5.0, 0.0)[None].repeat(frames, 0)
    speed_mm_s = np.full(pressure.shape, speed)
    durations = frame_durations_s(np.linspace(0, 1, frames))
    cycle_time = condition.cycle_time_s
    flux = heat_flux_w_m2(pressure, speed_mm_s, durations, cycle_time, condition)
    return temperature_rise(flux, centres, areas, condition)


def test_heat_flux_is_eqn_3_7():
    result = heat_case(STANDARD_CONDITION)
    expected = 0.06 / (1 + 13 / 0.4) * 5e6 * SPEED_MM_S * 1e-3  # mu P |V| / (1 + kf/kt), W/m^2
    assert result.heat_flux_w_m2.max() == pytest.approx(expected, rel=1e-12)
    assert result.converged and result.max_rise_k > 0
    assert np.all(result.cooling_flux_w_m2 <= 0) and np.all(result.temperature_rise_k >= 0)


def test_heat_rise_is_linear_in_frequency_and_friction():
    base = heat_case(STANDARD_CONDITION).temperature_rise_k
    twice_as_often = heat_case(HeatCondition(cycle_time_s=0.5)).temperature_rise_k
    half_friction = heat_case(HeatCondition(friction=0.03)).temperature_rise_k
    assert twice_as_often == pytest.approx(2 * base, rel=1e-9)
    assert half_friction == pytest.approx(0.5 * base, rel=1e-9)


def test_convection_cools_and_cannot_exceed_the_heat():
    still = heat_case(HeatCondition(convection_w_m2k=0.0))
    cooled = heat_case(HeatCondition(convection_w_m2k=3000.0))
    assert cooled.converged and cooled.max_rise_k < still.max_rise_k
    heat_power = still.heat_flux_w_m2.sum()
    assert -cooled.cooling_flux_w_m2.sum() <= heat_power * (1 + 1e-12)


def test_fixed_point_reaches_the_linear_solution_when_no_constraint_binds():
    """theta = G (q_f - h P theta) solved directly: (I + h G P) theta = G q_f."""
    condition = HeatCondition(convection_w_m2k=300.0)
    result = heat_case(condition)
    xs = np.arange(20) - 9.5
    centres = np.stack(np.meshgrid(xs, xs, indexing='ij'), -1).reshape(-1, 2)
    centres = np.column_stack([centres, np.zeros(len(centres))])
    g = _Kernel(centres, np.ones(len(centres)), condition.conductivity_bearing_w_mk).dense
    cooling = (result.heat_flux_w_m2 <= 0).astype(float)
    direct = np.linalg.solve(np.eye(len(centres)) + condition.convection_w_m2k * g * cooling[None, :],
                             g @ result.heat_flux_w_m2)
    assert np.all(direct > 0)   # constraint 2 does not bind here
    assert result.temperature_rise_k == pytest.approx(direct, rel=1e-8)
