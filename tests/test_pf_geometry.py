"""The parametric patellofemoral joint: two facets per bone, smooth round, lateral facets larger."""
import numpy as np
import pytest

from knee_wear_core.errors import InputError
from knee_wear_core.experiments.designs import (PatellofemoralDesign, facet_profile, patella_pose, pf_patella, pf_trochlea)

DESIGN = PatellofemoralDesign()


def _normal_at(surface, point):
    closest, _, face = surface.mesh.nearest.on_surface([point])
    return surface.mesh.face_normals[face[0]]


def _facet_angle_deg(surface, medial_point, lateral_point):
    """Angle between the two facets, from their normals (180 deg minus the angle between normals)."""
    n_med, n_lat = _normal_at(surface, medial_point), _normal_at(surface, lateral_point)
    return 180.0 - np.degrees(np.arccos(np.clip(n_med @ n_lat, -1, 1)))


def test_profile_has_its_bottom_at_zero_its_slopes_and_its_rounding():
    z = np.linspace(-30, 30, 6001)
    for medial, lateral in ((20, 20), (28, 18)):
        h = facet_profile(z, medial, lateral, 5.0)
        assert h[np.argmin(h)] == pytest.approx(0.0, abs=1e-9) and abs(z[np.argmin(h)]) < 0.011
        assert np.gradient(h, z)[-1] == pytest.approx(np.tan(np.radians(lateral)), rel=0.01)
        assert np.gradient(h, z)[0] == pytest.approx(-np.tan(np.radians(medial)), rel=0.01)
    small = np.array([-0.01, 0.0, 0.01])
    curvature = (facet_profile(small, 20, 20, 5.0) @ [1, -2, 1]) / 0.01 ** 2
    assert 1 / curvature == pytest.approx(5.0, rel=1e-3)


def _local_angle_deg(profile, z_medial, z_lateral, step=1e-4):
    slope = lambda z: (profile(z + step) - profile(z - step)) / (2 * step)  # noqa: E731
    return 180.0 - np.degrees(np.arctan(-slope(z_medial)) + np.arctan(slope(z_lateral)))


def test_patella_ridge_and_trochlear_sulcus_angles_are_the_design_values():
    """The mesh facets have the profile's local angle, which tends to the design angle off the round."""
    patella, trochlea = pf_patella(DESIGN), pf_trochlea(DESIGN)
    x = lambda z: facet_profile(z, 25, 25, DESIGN.patella_ridge_rounding_mm)  # noqa: E731
    measured = _facet_angle_deg(patella, [x(-12), 0, -12], [x(18), 0, 18])
    assert measured == pytest.approx(_local_angle_deg(x, -12, 18), abs=0.3)
    assert measured == pytest.approx(130, abs=1.5)
    r = lambda z: DESIGN.trochlea_radius_mm + facet_profile(z, 20, 20, DESIGN.trochlea_sulcus_rounding_mm)  # noqa: E731
    measured = _facet_angle_deg(trochlea, [r(-15), 0, -15], [r(22), 0, 22])
    assert measured == pytest.approx(_local_angle_deg(r, -15, 22), abs=0.3)
    assert measured == pytest.approx(140, abs=1.5)


def test_lateral_facets_are_larger_and_compartments_are_the_facets():
    for surface in (pf_patella(DESIGN), pf_trochlea(DESIGN)):
        mesh = surface.mesh
        side = surface.compartment_of(mesh.triangles_center)
        medial, lateral = mesh.area_faces[side == 1].sum(), mesh.area_faces[side == 2].sum()
        assert 0.6 < medial / lateral < 0.8, surface.name
        assert np.all(mesh.triangles_center[side == 1, 2] < 0)   # medial is -z
    trochlea = pf_trochlea(DESIGN)
    vertices = trochlea.mesh.vertices
    radius = np.hypot(vertices[:, 0], vertices[:, 1])
    lateral_rim = radius[vertices[:, 2] == vertices[:, 2].max()]
    medial_rim = radius[vertices[:, 2] == vertices[:, 2].min()]
    assert lateral_rim.min() > medial_rim.max() + 2   # the lateral facet stands higher


def test_normals_are_continuous_and_the_round_is_resolved():
    for surface, rounding in ((pf_patella(DESIGN), DESIGN.patella_ridge_rounding_mm),
                              (pf_trochlea(DESIGN), DESIGN.trochlea_sulcus_rounding_mm)):
        kink = np.degrees(surface.mesh.face_adjacency_angles.max())
        assert kink < 1.1 * np.degrees(DESIGN.resolution_mm / rounding), surface.name


def test_cartilage_is_thickest_at_the_ridge_and_sulcus_and_the_ridge_seats_in_the_sulcus():
    patella, trochlea = pf_patella(DESIGN), pf_trochlea(DESIGN)
    depth = patella.bone.vertices[:, 0] - patella.mesh.vertices[:, 0]
    assert depth.max() == pytest.approx(3.5) and depth.min() > 0.5 * 3.5
    radial = np.hypot(*trochlea.mesh.vertices[:, :2].T) - np.hypot(*trochlea.bone.vertices[:, :2].T)
    assert radial.max() == pytest.approx(2.5) and radial.min() > 0.5 * 2.5
    apex = patella_pose(DESIGN, 0.3) @ np.array([0, 0, 0, 1.0])
    assert np.hypot(apex[0], apex[1]) == pytest.approx(DESIGN.trochlea_radius_mm) and apex[2] == 0


def test_bad_designs_are_refused():
    with pytest.raises(InputError, match='sulcus_angle'):
        pf_trochlea(PatellofemoralDesign(trochlea_sulcus_angle_deg=185))
    with pytest.raises(InputError, match='lateral_inclination'):
        pf_patella(PatellofemoralDesign(patella_lateral_inclination_deg=60))
    with pytest.raises(InputError, match='rounding'):
        pf_patella(PatellofemoralDesign(patella_ridge_rounding_mm=0))
