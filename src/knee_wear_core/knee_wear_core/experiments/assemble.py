"""From an experiment file (schema.Experiment) to the joint the engines solve.

One pair with a rigid target: joint.model.Joint with one wearing surface (the DM insert on its
femoral component). One pair of two layers: Joint with its secondary surface (the patellofemoral
cartilage). More pairs: joint.paired.PairedJoint (a natural knee's femur against tibia and
patella). The first two are exactly what experiments.studies built in code, so the shipped
cases give the same numbers from their files.
"""
import numpy as np

from ..contact.elements import grid_elements, load_thickness_file, surface_thickness, triangle_elements
from ..contact.pair import ContactPair, TargetLayer
from ..contact.pressure import Material
from ..errors import InputError
from ..geometry.surfaces import MESH_UNITS_TO_MM, Surface, load_mesh
from ..joint.model import Joint, WearSurface
from ..joint.paired import PairedJoint, Side
from ..wear.crossing import CrossShearWearLaw
from .schema import Experiment, PairSpec, SurfaceSpec, read_experiment, sha256

DEFAULT_GRID = 50
"""Grid elements per compartment where neither the file nor the caller says (the seeds' 50)."""


def surface_of(spec: SurfaceSpec) -> Surface:
    """The Surface of a spec: its mesh in mm, compartments, and bone mesh if thickness is from one."""
    mesh = load_mesh(spec.mesh, spec.units, f'surface {spec.name} mesh')
    direction = None if spec.medial_direction is None else np.array(spec.medial_direction)
    bone = None
    if spec.layer is not None and spec.layer.thickness.kind == 'bone':
        bone = load_mesh(spec.layer.thickness.path, spec.layer.thickness.units, f'surface {spec.name} bone mesh')
    return Surface(spec.name, mesh, direction, np.array(spec.compartment_origin_mm, float), bone)


def thickness_of(spec: SurfaceSpec, surface: Surface):
    """Per-triangle (or uniform) layer thickness, mm."""
    t = spec.layer.thickness
    if t.kind == 'uniform':
        return t.uniform_mm
    if t.kind == 'file':
        return load_thickness_file(t.path, len(surface.mesh.faces), MESH_UNITS_TO_MM[t.units], f'surface {spec.name}')
    return surface_thickness(surface, t.method)


def elements_of(spec: SurfaceSpec, surface: Surface, grid: int | None = None):
    """grid: the caller's N per compartment (the pipeline's grid_per_compartment) for surfaces
    whose file says `elements: grid`; `{grid: N}` in the file fixes N."""
    thickness = thickness_of(spec, surface)
    if spec.elements == 'triangles':
        return triangle_elements(surface, thickness)
    return grid_elements(surface, thickness, spec.grid_per_compartment or grid or DEFAULT_GRID)


def material_of(spec: SurfaceSpec) -> Material:
    return Material(spec.layer.modulus_mpa, spec.layer.poisson)


def wearing(spec: SurfaceSpec, pair: ContactPair) -> WearSurface:
    wear = spec.wear
    law = None if wear is None or wear.cross_shear is None else CrossShearWearLaw(*wear.cross_shear)
    return WearSurface(pair, 0.0 if wear is None else wear.wear_factor, spec.creeps, law)


def build_joint(experiment: Experiment, grid: int | None = None, engine: str = 'embree'):
    """The experiment's joint, with no damage."""
    check_meshes(experiment)
    specs = experiment.surfaces
    used = [s for s in specs.values() if any(s.name in (p.casting, p.target) for p in experiment.pairs)]
    surfaces = {s.name: surface_of(s) for s in used}
    elements = {s.name: elements_of(s, surfaces[s.name], grid) for s in used if s.layer is not None}
    contact = experiment.contact
    pairs = [experiment.primary] + [p for p in experiment.pairs if p.name != contact.pair]
    if len(pairs) == 1:
        return _one_pair(experiment, pairs[0], surfaces, elements, engine)
    return _paired(experiment, pairs, surfaces, elements, engine)


def _pair(experiment, casting: str, target: str, surfaces, elements, engine, deformable: bool,
          pair: PairSpec) -> ContactPair:
    spec = experiment.surfaces[casting]
    layer = None
    if deformable:  # a placeholder; the joint's set_damage puts the target's elements' values in
        faces = len(surfaces[target].mesh.faces)
        layer = TargetLayer(np.ones(faces) * elements[target].thickness_mm.max(), np.zeros(faces))
    return ContactPair(surfaces[casting], elements[casting], surfaces[target], material_of(spec), spec.layer.law,
                       layer, engine, proximity=pair.proximity, max_proximity_mm=pair.max_proximity_mm)


def _one_pair(experiment, pair, surfaces, elements, engine) -> Joint:
    contact, specs = experiment.contact, experiment.surfaces
    forward = _pair(experiment, pair.casting, pair.target, surfaces, elements, engine, pair.target_deformable, pair)
    primary = wearing(specs[pair.casting], forward)
    secondary = None
    if pair.target_deformable:
        back = _pair(experiment, pair.target, pair.casting, surfaces, elements, engine, True, pair)
        secondary = wearing(specs[pair.target], back)
    return Joint(primary, secondary, contact.free, contact.medial_fraction)


def _paired(experiment, pairs, surfaces, elements, engine) -> PairedJoint:
    sides = []
    for pair in pairs:
        sides.append(Side(pair.name, _pair(experiment, pair.casting, pair.target, surfaces, elements, engine,
                                           pair.target_deformable, pair), False))
        if pair.target_deformable:
            sides.append(Side(pair.name, _pair(experiment, pair.target, pair.casting, surfaces, elements, engine,
                                               True, pair), True))
    first = {}
    for side in sides:
        first.setdefault(side.pair.casting.name, side.pair)
    wears = [wearing(experiment.surfaces[name], pair) for name, pair in first.items()]
    contact = experiment.contact
    return PairedJoint(wears, sides, contact.free, contact.medial_fraction)


def check_meshes(experiment: Experiment, recorded: dict | None = None) -> None:
    """Refuse a mesh whose sha256 differs from the one recorded (a bag's metadata names the
    experiment with its meshes' digests: a run on changed geometry is not the recorded experiment)."""
    for name, digest in (recorded or {}).items():
        path = experiment.path.parent / name
        if not path.is_file():
            raise InputError(f'experiment {experiment.path}: mesh {name} recorded in the bag is missing')
        if sha256(path) != digest:
            raise InputError(f'experiment {experiment.path}: mesh {name} has changed since the bag was recorded '
                             f'(sha256 {sha256(path)[:12]}..., the bag recorded {digest[:12]}...)')


__all__ = ['build_joint', 'check_meshes', 'read_experiment']
