"""The EF engine against closed forms (DOMAIN.md section 2): rigid sphere on a flat layer, flat punch."""
import numpy as np
import pytest
from shapes import flat_layer, pose_z, sphere_cap

from knee_wear_core.contact.pair import ContactPair, TargetLayer
from knee_wear_core.contact.elements import grid_elements, triangle_elements
from knee_wear_core.contact.pressure import Material

CASES = [  # R, h, d0 (mm), E (MPa), v
    (20.0, 5.0, 0.05, 10.0, 0.45),
    (40.0, 8.0, 0.10, 463.0, 0.46),
    (15.0, 3.0, 0.03, 1.5, 0.30),
    (30.0, 2.0, 0.08, 5.0, 0.0),
]


def sphere_pair(R, h, d0, E, v, law='linear', cells=40, target_layer_mm=None):
    a = np.sqrt(2 * R * d0)
    layer = flat_layer(1.3 * a, a / cells)
    cap = sphere_cap(R, 1.5 * a, a / 60)
    layer_spec = None
    if target_layer_mm is not None:
        layer_spec = TargetLayer(np.full(len(cap.mesh.faces), target_layer_mm), np.zeros(len(cap.mesh.faces)))
    pair = ContactPair(layer, triangle_elements(layer, h), cap, Material(E, v), law, layer_spec)
    return pair, a


@pytest.mark.parametrize('R,h,d0,E,v', CASES)
def test_sphere_on_flat_layer_linear(R, h, d0, E, v):
    pair, a = sphere_pair(R, h, d0, E, v)
    result = pair.evaluate(pose_z(-d0))
    K = Material(E, v).foundation_modulus_mpa / h
    assert result.summary.total_force_n == pytest.approx(np.pi * K * R * d0 ** 2, rel=0.02)
    assert result.summary.contact_area_mm2 == pytest.approx(np.pi * a * a, rel=0.02)
    r = np.hypot(*pair.elements.centres_mm[:, :2].T)
    expected = K * np.maximum(d0 - r * r / (2 * R), 0)
    assert np.max(np.abs(result.pressure_mpa - expected)) < 0.02 * K * d0
    assert result.summary.peak_pressure_mpa == pytest.approx(K * d0, rel=0.02)
    np.testing.assert_allclose(result.summary.cop_mm[:2], 0, atol=1e-3 * a)


@pytest.mark.parametrize('R,h,d0,E,v', CASES)
def test_interpenetration_is_micrometre_accurate(R, h, d0, E, v):
    pair, _ = sphere_pair(R, h, d0, E, v)
    result = pair.evaluate(pose_z(-d0))
    r2 = np.sum(pair.elements.centres_mm[:, :2] ** 2, axis=1)
    exact = d0 - (R - np.sqrt(R * R - r2))
    touching = result.pressure_mpa > 0
    assert np.max(np.abs(result.interpenetration_mm[touching] - exact[touching])) < 1e-3


@pytest.mark.parametrize('R,h,d0,E,v', [(40.0, 2.0, 0.5, 5.0, 0.45), (60.0, 4.0, 0.6, 10.0, 0.3)])
def test_sphere_on_flat_layer_nonlinear(R, h, d0, E, v):
    pair, _ = sphere_pair(R, h, d0, E, v, law='nonlinear')
    result = pair.evaluate(pose_z(-d0))
    k0 = Material(E, v).foundation_modulus_mpa
    paraboloid = 2 * np.pi * R * k0 * (d0 + (h - d0) * np.log(1 - d0 / h))
    assert result.summary.total_force_n == pytest.approx(paraboloid, rel=0.02)
    linear = np.pi * k0 / h * R * d0 ** 2
    assert result.summary.total_force_n > 1.05 * linear  # the stiffening is really there


def test_two_layer_lumped_thickness_adds():
    R, h1, h2, d0 = 25.0, 2.0, 3.0, 0.06
    pair, _ = sphere_pair(R, h1, d0, 5.0, 0.45, target_layer_mm=h2)
    result = pair.evaluate(pose_z(-d0))
    K = Material(5.0, 0.45).foundation_modulus_mpa / (h1 + h2)
    assert result.summary.total_force_n == pytest.approx(np.pi * K * R * d0 ** 2, rel=0.02)


def test_load_mode_finds_closed_form_depth():
    R, h, E, v, force = 30.0, 6.0, 463.0, 0.46, 800.0
    K = Material(E, v).foundation_modulus_mpa / h
    d0 = np.sqrt(force / (np.pi * K * R))
    pair, _ = sphere_pair(R, h, d0, E, v)
    result = pair.solve_load(pose_z(0.5), force)  # starts 0.5 mm apart
    assert result.axial_force_n == pytest.approx(force, rel=1e-3)
    assert -result.pose[2, 3] == pytest.approx(d0, rel=0.01)


@pytest.mark.parametrize('law', ['linear', 'nonlinear'])
def test_flat_punch_gives_uniform_pressure(law):
    h, d, material = 4.0, 0.2, Material(20.0, 0.4)
    layer = flat_layer(10.0, 0.5)
    punch = flat_layer(5.0, 0.25, 'punch')
    punch.mesh.faces = punch.mesh.faces[:, ::-1]  # the punch faces down, at the layer
    pair = ContactPair(layer, triangle_elements(layer, h), punch, material, law)
    result = pair.evaluate(pose_z(-d))
    loaded = result.pressure_mpa[result.pressure_mpa > 0]
    k0 = material.foundation_modulus_mpa
    expected = k0 * d / h if law == 'linear' else -k0 * np.log(1 - d / h)
    np.testing.assert_allclose(loaded, expected, rtol=1e-9)
    assert result.summary.contact_area_mm2 == pytest.approx(100.0, rel=0.01)


def test_grid_refinement_converges():
    """Force error falls as the projected element grid is refined (figures in the issue note)."""
    R, h, d0, E, v = 20.0, 5.0, 0.05, 10.0, 0.45
    a = np.sqrt(2 * R * d0)
    cap = sphere_cap(R, 1.5 * a, a / 60)
    layer = flat_layer(1.3 * a, a / 80)
    exact = np.pi * Material(E, v).foundation_modulus_mpa / h * R * d0 ** 2
    errors = []
    for cells in (5, 10, 20, 40):
        pair = ContactPair(layer, grid_elements(layer, h, cells), cap, Material(E, v))
        errors.append(abs(pair.evaluate(pose_z(-d0)).summary.total_force_n / exact - 1))
    assert errors[-1] < 0.01
    assert errors[-1] < errors[0] / 4


def test_no_contact_reports_zero_not_nan():
    pair, _ = sphere_pair(20.0, 5.0, 0.05, 10.0, 0.45)
    result = pair.evaluate(pose_z(1.0))
    assert result.summary.total_force_n == 0.0
    assert result.summary.contact_area_mm2 == 0.0
    assert result.summary.mean_pressure_mpa == 0.0
    assert np.all(result.pressure_mpa == 0.0)


@pytest.mark.parametrize('law', ['linear', 'nonlinear'])
def test_a_prescribed_pose_takes_the_pressure_and_saturation_of_the_general_law_bit_for_bit(law):
    """prescribed_pressure_mpa (one strain, no derivative) against pressure_mpa's pressure and the
    saturated() count, over layers clear, touching, worn and crushed past saturation."""
    from knee_wear_core.contact.pressure import prescribed_pressure_mpa, pressure_mpa, saturated
    rng = np.random.default_rng(12)
    h = rng.uniform(1.0, 3.0, 5000)
    delta = rng.uniform(0.0, 0.3, 5000)
    d = rng.uniform(-0.5, 1.2, 5000) * h   # clear, touching and through the layer
    material = Material(10.0, 0.45)
    p, count = prescribed_pressure_mpa(law, material, d, h, delta)
    assert p.tobytes() == pressure_mpa(law, material, d, h, delta)[0].tobytes()
    assert count == int(saturated(law, d, h, delta).sum()) and count > 0
