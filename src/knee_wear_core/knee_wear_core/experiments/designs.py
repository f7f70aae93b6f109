"""The shipped joints' surfaces: the DM implant's meshes from data/, and parametric knees.

Frames follow the DM components (data/dm_tka/NOTICE.md): x anterior, y superior, z lateral for a
right knee, so the medial compartment lies towards -z. The parametric designs are generators that
build their meshes from a few dimensions.
"""
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
import trimesh

from ..errors import InputError, require
from ..geometry.surfaces import Surface, grid_mesh, load_mesh, orient_towards


def _data_path(*parts: str) -> Path:
    return Path(str(resources.files('knee_wear_core').joinpath('data', *parts)))


def data_file(*parts: str) -> Path:
    """A file shipped with the package (data/ with its NOTICE files)."""
    path = _data_path(*parts)
    require(path.is_file(), f'shipped data file {path} is missing from the installation')
    return path


MEDIAL_MINUS_Z = np.array([0.0, 0.0, -1.0])


def dm_insert() -> Surface:
    """DM tibial insert articular surface (right knee: medial towards -z)."""
    mesh = load_mesh(data_file('dm_tka', 'tibial_insert_contact.stl'), 'm', 'DM insert')
    return Surface('tibial_insert', mesh, MEDIAL_MINUS_Z.copy())


def dm_femur() -> Surface:
    mesh = load_mesh(data_file('dm_tka', 'femoral_component_contact.stl'), 'm', 'DM femoral component')
    return Surface('femoral_component', mesh, MEDIAL_MINUS_Z.copy())


def dm_patella() -> Surface:
    mesh = load_mesh(data_file('dm_tka', 'patellar_button_contact.stl'), 'm', 'DM patellar button')
    return Surface('patellar_button', mesh)


# ---------------------------------------------------------------- parametric surfaces


@dataclass(frozen=True)
class TkrDesign:
    """Parametric total knee: two spherical condyles on two spherical dishes."""

    condyle_radius_mm: float = 22.0
    conformity: float = 0.9
    """Femoral over insert dish radius (1 = fully conforming)."""
    condyle_spacing_mm: float = 40.0
    insert_thickness_mm: float = 6.8
    """Polyethylene thickness under the lowest point of each dish (seed 004: 6.8 mm)."""
    ap_half_length_mm: float = 20.0
    ml_half_width_mm: float = 38.0
    resolution_mm: float = 0.5


def _check_tkr(design: TkrDesign) -> None:
    require(0 < design.conformity <= 1, f'conformity must lie in (0, 1], got {design.conformity}')
    for name in ('condyle_radius_mm', 'condyle_spacing_mm', 'insert_thickness_mm', 'resolution_mm'):
        require(getattr(design, name) > 0, f'{name} must be > 0, got {getattr(design, name)}')


def tkr_insert(design: TkrDesign = TkrDesign()) -> Surface:
    """Insert surface (dish bottoms at y = 0, normals +y) over a flat backing at y = -thickness."""
    _check_tkr(design)
    dish_radius = design.condyle_radius_mm / design.conformity
    half = design.condyle_spacing_mm / 2

    def height(x, z):
        dz = np.abs(z) - half
        r2 = np.minimum(x * x + dz * dz, (0.95 * dish_radius) ** 2)
        return dish_radius - np.sqrt(dish_radius ** 2 - r2)

    xs = _axis(design.ap_half_length_mm, design.resolution_mm)
    zs = _axis(design.ml_half_width_mm, design.resolution_mm)
    mesh = grid_mesh(xs, zs, lambda x, z: np.stack([x, height(x, z), z], -1))
    bone = grid_mesh(xs, zs, lambda x, z: np.stack([x, np.full_like(x, -design.insert_thickness_mm), z], -1))
    return Surface('tibial_insert', orient_towards(mesh, [0, 1, 0]), MEDIAL_MINUS_Z.copy(),
                   bone=orient_towards(bone, [0, 1, 0]))


def tkr_femur(design: TkrDesign = TkrDesign()) -> Surface:
    """Two spherical condyle caps, lowest points at the origin of the femoral frame, normals -y."""
    _check_tkr(design)
    radius = design.condyle_radius_mm
    half = design.condyle_spacing_mm / 2
    cap = 0.8 * radius
    xs = _axis(cap, design.resolution_mm)
    zs = _axis(cap, design.resolution_mm)
    inside = lambda x, z: x * x + z * z <= cap * cap  # noqa: E731

    def condyle(centre_z):
        return grid_mesh(xs, zs, lambda x, z: np.stack(
            [x, radius - np.sqrt(np.maximum(radius ** 2 - x * x - z * z, 0.0)), z + centre_z], -1), inside)

    mesh = trimesh.util.concatenate([condyle(-half), condyle(half)])
    return Surface('femoral_component', orient_towards(mesh, [0, -1, 0]), MEDIAL_MINUS_Z.copy())


def _axis(half_span: float, step: float) -> np.ndarray:
    count = int(np.ceil(2 * half_span / step)) + 1
    return np.linspace(-half_span, half_span, count)


@dataclass(frozen=True)
class PatellofemoralDesign:
    """Parametric patellofemoral joint: a two-facet patella riding in a two-facet trochlear groove.

    Femoral frame: x anterior, y superior, z lateral (right knee), flexion axis along z through
    the origin; the patella frame has its median ridge apex at the origin, the ridge along y,
    the cartilage convex towards -x (the femur). Medial is -z on both (MEDIAL_MINUS_Z) and the
    compartment plane z = 0 runs through the trochlear sulcus and the patellar median ridge, so
    'medial' and 'lateral' are the medial and lateral facets of each bone.

    Cross-section (axial plane) of each surface: two straight facets inclined at the given
    angles to the medial-lateral line, joined by a smooth hyperbolic round (a concave sulcus on
    the trochlea, a convex median ridge on the patella) whose radius of curvature at the bottom
    is the rounding radius; the profile is C-infinity, so the mesh normals are continuous.
    The trochlea sweeps that profile round the flexion axis (radius = trochlea_radius_mm at the
    sulcus floor), the patella adds a sagittal curvature.

    Values, chosen from anatomy before any wear run (not fitted to seed 000):
    - sulcus angle 140 deg: normal bony sulcus angle 138 +- 6 deg (Brattstroem 1964, Merchant
      1974), 135-145 deg in adults (DOMAIN notes / brief); the cartilage groove is a little
      shallower than the bone, so the middle of the range. The two trochlear facets share the
      remaining 40 deg equally (20 deg each; no data to prefer an asymmetry).
    - patellar facet angle 130 deg: normal 120-140 deg, about 130 deg mean (Wiberg 1941,
      Ficat); 25 deg per facet.
    - lateral facets larger: lateral facet the broader (Gray's; Wiberg type II, the commonest,
      has a smaller medial facet); medial / lateral width about 0.7 on both bones (trochlear facet
      asymmetry, Pfirrmann 2000: normal medial/lateral facet length well above the 0.4 of
      dysplasia). Patella 15 / 21 mm (articular width 36 mm of a 40-45 mm patella), trochlea
      18 / 26 mm; with equal inclinations the wider lateral trochlear facet rises higher.
    - rounding radii (ridge 5 mm, sulcus 10 mm): not anatomy values but smoothing, so that the
      round spans a few mm (under a quarter of each facet); the ridge round is the tighter one so
      the ridge seats in the sulcus. Off the round a facet approaches its inclination
      asymptotically (the patellar facets are at 24.4 deg 10 mm from the ridge).
    - cartilage 3.5 mm patella, 2.5 mm trochlea at the ridge/sulcus (DOMAIN.md section 4:
      about 3-4 / 2-3 mm), thinning towards the rims as before (radial offset of the bone).
    - radii (trochlea 24 mm about the flexion axis, patella 30 mm sagittal) and patellar height
      (30 mm) as in the previous circular design.
    """

    trochlea_radius_mm: float = 24.0
    """Sulcus floor radius about the flexion axis."""
    trochlea_sulcus_angle_deg: float = 140.0
    trochlea_lateral_inclination_deg: float = 20.0
    """Lateral facet to the medial-lateral line; the medial facet takes 180 - sulcus - this."""
    trochlea_sulcus_rounding_mm: float = 10.0
    trochlea_medial_width_mm: float = 18.0
    trochlea_lateral_width_mm: float = 26.0
    trochlea_arc_deg: tuple = (-80.0, 35.0)
    patella_facet_angle_deg: float = 130.0
    patella_lateral_inclination_deg: float = 25.0
    """Lateral facet to the medial-lateral line; the medial facet takes 180 - facet angle - this."""
    patella_ridge_rounding_mm: float = 5.0
    patella_medial_width_mm: float = 15.0
    patella_lateral_width_mm: float = 21.0
    patella_sagittal_radius_mm: float = 30.0
    patella_half_height_mm: float = 15.0
    patella_cartilage_mm: float = 3.5
    trochlea_cartilage_mm: float = 2.5
    resolution_mm: float = 0.5


def _check_pf(design: PatellofemoralDesign) -> None:
    for name in ('trochlea_radius_mm', 'trochlea_sulcus_rounding_mm', 'trochlea_medial_width_mm',
                 'trochlea_lateral_width_mm', 'patella_ridge_rounding_mm', 'patella_medial_width_mm',
                 'patella_lateral_width_mm', 'patella_sagittal_radius_mm', 'patella_half_height_mm',
                 'patella_cartilage_mm', 'trochlea_cartilage_mm', 'resolution_mm'):
        require(getattr(design, name) > 0, f'{name} must be > 0, got {getattr(design, name)}')
    for angle, lateral in (('trochlea_sulcus_angle_deg', 'trochlea_lateral_inclination_deg'),
                           ('patella_facet_angle_deg', 'patella_lateral_inclination_deg')):
        total, lat = getattr(design, angle), getattr(design, lateral)
        require(90 < total < 180, f'{angle} must lie in (90, 180) deg, got {total}')
        require(0 < lat < 180 - total, f'{lateral} must lie in (0, {180 - total:g}) deg, got {lat}')


def facet_profile(z, medial_inclination_deg: float, lateral_inclination_deg: float, rounding_mm: float):
    """Height of a two-facet cross-section above its bottom at z (lateral = +z): 0 and level at z = 0.

    Far from the bottom the slopes are tan(lateral inclination) for z > 0 and tan(medial) for
    z < 0; in between a hyperbola a u + b (sqrt(u^2 + c^2) - c), shifted so its minimum lies at
    z = 0, with radius of curvature rounding_mm there.
    """
    s_lat, s_med = np.tan(np.radians(lateral_inclination_deg)), np.tan(np.radians(medial_inclination_deg))
    b, a = (s_lat + s_med) / 2, (s_lat - s_med) / 2
    c = rounding_mm * (b * b - a * a) ** 1.5 / (b * b)
    shift = -a * c / np.sqrt(b * b - a * a)

    def g(u):
        return a * u + b * (np.sqrt(u * u + c * c) - c)

    return g(np.asarray(z, float) + shift) - g(shift)


def _side_fraction(z, medial_width: float, lateral_width: float):
    """z over the facet width on its own side: -1 at the medial rim, +1 at the lateral rim."""
    return np.where(z < 0, z / medial_width, z / lateral_width)


def _span(lo: float, hi: float, step: float) -> np.ndarray:
    return np.linspace(lo, hi, int(np.ceil((hi - lo) / step)) + 1)


def pf_trochlea(design: PatellofemoralDesign = PatellofemoralDesign()) -> Surface:
    """Femoral trochlear cartilage over bone; normals face the patella (outwards)."""
    _check_pf(design)
    radius = design.trochlea_radius_mm
    lateral = design.trochlea_lateral_inclination_deg
    medial = 180.0 - design.trochlea_sulcus_angle_deg - lateral
    lo, hi = np.radians(design.trochlea_arc_deg)
    phis = np.linspace(lo, hi, int(np.ceil((hi - lo) * radius / design.resolution_mm)) + 1)
    zs = _span(-design.trochlea_medial_width_mm, design.trochlea_lateral_width_mm, design.resolution_mm)

    def surface(offset_mm):
        def points(phi, z):
            side = _side_fraction(z, design.trochlea_medial_width_mm, design.trochlea_lateral_width_mm)
            taper = 1.0 - 0.4 * side ** 2
            r = radius + facet_profile(z, medial, lateral, design.trochlea_sulcus_rounding_mm) - offset_mm * taper
            return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)
        return points

    cartilage = grid_mesh(phis, zs, surface(0.0))
    bone = grid_mesh(phis, zs, surface(design.trochlea_cartilage_mm))
    return Surface('trochlea', orient_towards(cartilage, [1, 0, 0]), MEDIAL_MINUS_Z.copy(),
                   bone=orient_towards(bone, [1, 0, 0]))


def pf_patella(design: PatellofemoralDesign = PatellofemoralDesign()) -> Surface:
    """Patellar cartilage in the patella frame: ridge apex at the origin, convex towards -x (the femur)."""
    _check_pf(design)
    lateral = design.patella_lateral_inclination_deg
    medial = 180.0 - design.patella_facet_angle_deg - lateral
    ys = _axis(design.patella_half_height_mm, design.resolution_mm)
    zs = _span(-design.patella_medial_width_mm, design.patella_lateral_width_mm, design.resolution_mm)

    def extent(y, z):
        side = _side_fraction(z, design.patella_medial_width_mm, design.patella_lateral_width_mm)
        return (y / design.patella_half_height_mm) ** 2 + side ** 2

    def inside(y, z):
        return extent(y, z) <= 1.0

    def surface(offset_mm):
        def points(y, z):
            x = y * y / (2 * design.patella_sagittal_radius_mm) + facet_profile(
                z, medial, lateral, design.patella_ridge_rounding_mm)
            taper = 1.0 - 0.45 * extent(y, z)
            return np.stack([x + offset_mm * taper, y, z], -1)
        return points

    cartilage = grid_mesh(ys, zs, surface(0.0), inside)
    bone = grid_mesh(ys, zs, surface(design.patella_cartilage_mm), inside)
    return Surface('patella', orient_towards(cartilage, [-1, 0, 0]), MEDIAL_MINUS_Z.copy(),
                   bone=orient_towards(bone, [-1, 0, 0]))


def patella_pose(design: PatellofemoralDesign, patellar_flexion_rad: float, gap_mm: float = 0.0) -> np.ndarray:
    """Patella frame in the femur frame: ridge apex on the sulcus floor arc, rotated with patellar flexion.

    Knee flexion carries the patella distally (towards -y), so positive flexion rotates it by a
    negative angle about z.
    """
    from ..geometry.transforms import rotation_z
    pose = np.eye(4)
    rotation = rotation_z(-patellar_flexion_rad)
    pose[:3, :3] = rotation
    pose[:3, 3] = rotation @ np.array([design.trochlea_radius_mm + gap_mm, 0.0, 0.0])
    return pose


PRESETS = ('dm', 'tkr', 'patellofemoral')


def preset(name: str) -> tuple[Surface, Surface]:
    """(casting, target) pairs shipped with the project."""
    if name == 'dm':
        return dm_insert(), dm_femur()
    if name == 'tkr':
        return tkr_insert(), tkr_femur()
    if name == 'patellofemoral':
        return pf_patella(), pf_trochlea()
    raise InputError(f'unknown geometry preset {name!r}; choose one of {", ".join(PRESETS)}')
