"""The two wear studies of the seeds, set up on the shipped geometry.

pf_joint(): seed 000, patellofemoral cartilage on cartilage. Both layers wear with the same k;
E 1.5 MPa (seed 000's calibrated value), v 0.45 (OpenSim-JAM's cartilage; seed 000 gives none),
linear law, thickness = distance to the closest subchondral bone point (seed 000). The patella
is the primary surface and floats along its normal under the patellar force (free 'si').

dm_joint(): seed 004's setting on the DM implant. UHMWPE insert (E 463 MPa, v 0.46, uniform
5 mm thickness, k 2.2e-7 mm^3/(N m), creep on) against the rigid CoCr femoral component, load
mode with axial translation and varus-valgus free and a 70/30 medial/lateral split.

pf_static_split(): seed 000's static contact test (Table 1) on the parametric joint: the unworn
patella in load mode at one flexion (femur against patella) under the test's total force, per facet.
"""
import numpy as np

from ..contact.pair import ContactPair
from ..contact.elements import grid_elements, surface_thickness, triangle_elements
from .designs import PatellofemoralDesign, dm_femur, dm_insert, patella_pose, pf_patella, pf_trochlea
from ..joint.model import Joint, WearSurface, two_layer_joint
from ..contact.pressure import Material
from ..errors import require
from ..geometry.transforms import invert

PF_MATERIAL = Material(1.5, 0.45)
PF_WEAR_FACTOR = 2.5e-5
DM_MATERIAL = Material(463.0, 0.46)
DM_WEAR_FACTOR = 2.2e-7
DM_THICKNESS_MM = 5.0
DM_MEDIAL_FRACTION = 0.7
PF_STATIC_FLEXION_DEG = 30.0
PF_STATIC_FORCE_N = 423.0   # seed 000 Table 1: 182 + 241 N measured


def elements_of(surface, thickness_mm, per_compartment: int, kind: str = 'grid'):
    """A per_compartment^2 grid per compartment, or (kind 'triangle') one element per mesh triangle."""
    if kind == 'triangle':
        return triangle_elements(surface, thickness_mm)
    require(kind == 'grid', f'elements: {kind!r} is not one of [\'grid\', \'triangle\']')
    return grid_elements(surface, thickness_mm, per_compartment)


def pf_joint(design: PatellofemoralDesign = PatellofemoralDesign(), per_compartment: int = 50,
             wear_factor: float = PF_WEAR_FACTOR, material: Material = PF_MATERIAL, engine: str = 'embree',
             elements: str = 'grid') -> Joint:
    """Patella (primary) and trochlea, each with a per_compartment^2 grid per compartment."""
    patella, trochlea = pf_patella(design), pf_trochlea(design)
    kind = elements
    elements = [elements_of(s, surface_thickness(s, 'closest'), per_compartment, kind) for s in (patella, trochlea)]
    return two_layer_joint(patella, elements[0], wear_factor, trochlea, elements[1], wear_factor, material,
                           'linear', engine, free=('si',))


def dm_joint(per_compartment: int = 50, wear_factor: float = DM_WEAR_FACTOR, material: Material = DM_MATERIAL,
             thickness_mm: float = DM_THICKNESS_MM, medial_fraction: float = DM_MEDIAL_FRACTION,
             engine: str = 'embree', creeps: bool = True, elements: str = 'grid') -> Joint:
    """DM insert (wears and creeps) against the rigid DM femoral component."""
    insert, femur = dm_insert(), dm_femur()
    pair = ContactPair(insert, elements_of(insert, thickness_mm, per_compartment, elements), femur, material, 'linear',
                       engine=engine)
    return Joint(WearSurface(pair, wear_factor, creeps=creeps), free=('si', 'vv'), medial_fraction=medial_fraction)


def pf_static_split(design, per_compartment, flexion_deg=PF_STATIC_FLEXION_DEG, force_n=PF_STATIC_FORCE_N) -> dict:
    """Load-mode solve of the unworn patella at one flexion: axial force and area per facet."""
    joint = pf_joint(design, per_compartment)
    result = joint.primary.pair.solve_load(invert(patella_pose(design, np.radians(flexion_deg))), force_n,
                                           free=joint.free)
    out = {'flexion_deg': flexion_deg, 'force_n': force_n}
    for side, summary in result.compartments.items():
        out[side] = {'axial_force_n': round(float(summary.force_n @ result.load_axis), 1),
                     'area_mm2': round(summary.contact_area_mm2, 1),
                     'peak_pressure_mpa': round(summary.peak_pressure_mpa, 2)}
    return out
