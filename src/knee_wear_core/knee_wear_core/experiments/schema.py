"""The experiment file (YAML, schema_version 1): a joint described completely, validated key by key.

read_experiment(path) returns an Experiment of small frozen dataclasses, or raises InputError
naming the file and the key path (`surfaces.tibia.layer.thickness.file`) of the first bad
entry: a missing mesh, units that are not m or mm, a thickness file of the wrong length, a pair
naming no surface, an unknown or misspelt key (with the nearest valid names). Paths in the file
are relative to the file. docs/experiments.md documents every key; building the joint from an
Experiment is experiments.assemble's work.
"""
import difflib
import os
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..contact.elements import load_thickness_file
from ..contact.pair import FREE_DOFS
from ..contact.pressure import LAWS
from ..errors import InputError
from ..geometry.surfaces import MESH_UNITS_TO_MM, load_mesh

SCHEMA_VERSION = 1
AXES = {'+x': (1, 0, 0), '-x': (-1, 0, 0), '+y': (0, 1, 0), '-y': (0, -1, 0), '+z': (0, 0, 1), '-z': (0, 0, -1)}
POSE_GIVES = ('target_in_casting', 'casting_in_target')
CONTACT_MODES = ('load', 'kinematic')
CROSS_SHEAR_KEYS = ('base', 'gain', 'cs_exponent', 'pressure_ref_mpa', 'pressure_exponent')


@dataclass(frozen=True)
class Thickness:
    kind: str                        # 'uniform' | 'file' | 'bone'
    uniform_mm: float | None = None
    path: Path | None = None         # the per-triangle file, or the bone mesh
    units: str = 'mm'                # of the file's values, or of the bone mesh
    method: str = 'closest'          # bone: closest point or along the inward normal


@dataclass(frozen=True)
class Layer:
    modulus_mpa: float
    poisson: float
    law: str
    thickness: Thickness


@dataclass(frozen=True)
class Wear:
    wear_factor: float               # Archard k, mm^3/(N m)
    cross_shear: tuple | None        # CrossShearWearLaw's fields in CROSS_SHEAR_KEYS order, or None


@dataclass(frozen=True)
class SurfaceSpec:
    name: str
    mesh: Path
    units: str
    body: str                        # the frame the mesh is fixed to (ROS frame id)
    medial_direction: tuple | None   # compartments: unit vector towards medial, or None
    compartment_origin_mm: tuple
    layer: Layer | None              # None: rigid
    elements: str                    # 'triangles' | 'grid'
    grid_per_compartment: int | None # the file's N (the pipeline's grid_per_compartment overrides it)
    wear: Wear | None                # None: does not wear
    creeps: bool


@dataclass(frozen=True)
class PoseSpec:
    topic: str | None                # TransformStamped stream of this pair's pose
    gives: str                       # what the stream holds: target_in_casting or casting_in_target
    actuators: tuple | None          # Grood & Suntay from the actuator channels: ((channel, default SI), ...)


@dataclass(frozen=True)
class PairSpec:
    name: str
    casting: str
    target: str
    target_deformable: bool
    pose: PoseSpec
    proximity: str = 'deepest'       # contact.raycast.PROXIMITIES
    max_proximity_mm: float | None = None


@dataclass(frozen=True)
class ContactSpec:
    mode: str
    pair: str                        # the pair load mode balances (the first pair by default)
    free: tuple
    load_channel: str
    medial_fraction: float | None


@dataclass(frozen=True)
class Experiment:
    path: Path
    name: str
    surfaces: dict                   # name -> SurfaceSpec, in file order
    pairs: tuple                     # PairSpec, in file order (the first is the primary)
    contact: ContactSpec
    cycles_represented: float | None
    cycle_period_s: float | None
    mesh_sha256: dict                # every mesh file the experiment reads (relative name -> sha256)

    @property
    def primary(self) -> PairSpec:
        return next(p for p in self.pairs if p.name == self.contact.pair)

    def __hash__(self):
        return hash(self.path)


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class _Reader:
    """Typed access to one mapping of the file, every error naming the file and the key path."""

    def __init__(self, path: Path, data, where: str = ''):
        self.path, self.where = path, where
        if not isinstance(data, dict):
            self.fail(f'expected a mapping, got {type(data).__name__}')
        self.data = data

    def fail(self, message: str, key: str | None = None):
        at = '.'.join(p for p in (self.where, key) if p) or 'top level'
        raise InputError(f'experiment {self.path}: {at}: {message}')

    def keys(self, required=(), optional=()) -> None:
        allowed = list(required) + list(optional)
        for key in self.data:
            if key not in allowed:
                near = difflib.get_close_matches(str(key), allowed, n=3, cutoff=0.5)
                hint = f'; did you mean {" or ".join(near)}?' if near else f'; valid keys: {", ".join(allowed)}'
                self.fail(f'unknown key {key!r}{hint}')
        for key in required:
            if key not in self.data:
                self.fail('is required', key)

    def child(self, key: str) -> '_Reader':
        return _Reader(self.path, self.data[key], '.'.join(p for p in (self.where, key) if p))

    def number(self, key: str, low=None, high=None, default=None, open_low=False, integer=False):
        value = self.data.get(key, default)
        if value is None:
            return None
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
            self.fail(f'expected a number, got {value!r}', key)
        if integer and int(value) != value:
            self.fail(f'expected an integer, got {value!r}', key)
        if low is not None and (value <= low if open_low else value < low):
            self.fail(f'must be {">" if open_low else ">="} {low}, got {value!r}', key)
        if high is not None and value >= high:
            self.fail(f'must be < {high}, got {value!r}', key)
        return int(value) if integer else float(value)

    def text(self, key: str, choices=None, default=None) -> str | None:
        value = self.data.get(key, default)
        if value is None:
            return None
        if not isinstance(value, str) or not value:
            self.fail(f'expected a string, got {value!r}', key)
        if choices is not None and value not in choices:
            near = difflib.get_close_matches(value, choices, n=2, cutoff=0.5)
            hint = f' (did you mean {" or ".join(near)}?)' if near else ''
            self.fail(f'{value!r} is not one of {", ".join(choices)}{hint}', key)
        return value

    def flag(self, key: str, default: bool) -> bool:
        value = self.data.get(key, default)
        if not isinstance(value, bool):
            self.fail(f'expected true or false, got {value!r}', key)
        return value

    def vector(self, key: str) -> tuple:
        value = self.data[key]
        if isinstance(value, str) and value in AXES:
            return tuple(float(v) for v in AXES[value])
        if not (isinstance(value, list) and len(value) == 3 and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value)):
            self.fail(f'expected one of {", ".join(AXES)} or [x, y, z], got {value!r}', key)
        return tuple(float(v) for v in value)

    def file(self, key: str, what: str) -> Path:
        value = self.text(key)
        path = (self.path.parent / value).resolve()
        if not path.is_file():
            self.fail(f'{what} {path}: no such file', key)
        return path


def read_experiment(path) -> Experiment:
    path = Path(path).resolve()
    if not path.is_file():
        raise InputError(f'experiment {path}: no such file')
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise InputError(f'experiment {path}: not YAML ({error})') from None
    top = _Reader(path, data if data is not None else {})
    top.keys(('schema_version', 'surfaces', 'pairs'),
             ('name', 'description', 'cycles_represented', 'cycle_period_s', 'contact'))
    if top.data['schema_version'] != SCHEMA_VERSION:
        top.fail(f'this knee-sim reads schema_version {SCHEMA_VERSION}, got {top.data["schema_version"]!r}',
                 'schema_version')
    surfaces_in = top.child('surfaces')
    if not surfaces_in.data:
        top.fail('needs at least one surface', 'surfaces')
    meshes = {}
    surfaces = {str(name): _surface(surfaces_in.child(name), str(name), meshes) for name in surfaces_in.data}
    pairs_in = top.child('pairs')
    if not pairs_in.data:
        top.fail('needs at least one contact pair', 'pairs')
    pairs = tuple(_pair(pairs_in.child(name), str(name), surfaces) for name in pairs_in.data)
    contact = _contact(top.child('contact') if 'contact' in top.data else _Reader(path, {}, 'contact'), pairs)
    digests = {_relative(path, p): sha256(p) for p in meshes}
    return Experiment(path, top.text('name', default=path.stem), surfaces, pairs, contact,
                      top.number('cycles_represented', low=1), top.number('cycle_period_s', low=0, open_low=True),
                      digests)


def _relative(experiment: Path, mesh: Path) -> str:
    return os.path.relpath(mesh, experiment.parent)


def _surface(r: _Reader, name: str, meshes: dict) -> SurfaceSpec:
    r.keys(('mesh', 'units', 'body'), ('compartments', 'layer', 'elements', 'wear', 'creep'))
    units = r.text('units', tuple(MESH_UNITS_TO_MM))
    mesh_path = r.file('mesh', 'mesh')
    try:
        mesh = load_mesh(mesh_path, units, f'surface {name} mesh')
    except InputError as error:
        r.fail(str(error), 'mesh')
    meshes[mesh_path] = mesh
    direction, origin = _compartments(r)
    layer = _layer(r.child('layer'), name, units, len(mesh.faces), meshes) if r.data.get('layer') is not None else None
    kind, count = _elements(r)
    wear = _wear(r.child('wear')) if r.data.get('wear') is not None else None
    creeps = r.flag('creep', False)
    if creeps and layer is None:
        r.fail('a rigid surface (no layer) cannot creep', 'creep')
    if wear is not None and layer is None:
        r.fail('a rigid surface (no layer) cannot wear: give it a layer', 'wear')
    return SurfaceSpec(name, mesh_path, units, r.text('body'), direction, origin, layer, kind, count, wear, creeps)


def _compartments(r: _Reader):
    value = r.data.get('compartments', 'none')
    if value == 'none' or value is None:
        return None, (0.0, 0.0, 0.0)
    c = r.child('compartments')
    c.keys(('medial_direction',), ('origin_mm',))
    direction = np.asarray(c.vector('medial_direction'))
    if np.linalg.norm(direction) == 0:
        c.fail('must not be zero', 'medial_direction')
    direction = tuple(float(v) for v in direction / np.linalg.norm(direction))
    origin = c.vector('origin_mm') if 'origin_mm' in c.data else (0.0, 0.0, 0.0)
    return direction, origin


def _layer(r: _Reader, name: str, units: str, faces: int, meshes: dict) -> Layer:
    r.keys(('modulus_mpa', 'poisson', 'thickness'), ('law',))
    modulus = r.number('modulus_mpa', low=0, open_low=True)
    poisson = r.number('poisson', low=-1, high=0.5, open_low=True)
    law = r.text('law', LAWS, default='linear')
    return Layer(modulus, poisson, law, _thickness(r.child('thickness'), name, units, faces, meshes))


def _thickness(r: _Reader, name: str, units: str, faces: int, meshes: dict) -> Thickness:
    kinds = [k for k in ('uniform_mm', 'file', 'bone') if k in r.data]
    if len(kinds) != 1:
        r.fail('give exactly one of uniform_mm, file, bone')
    kind = kinds[0]
    if kind == 'uniform_mm':
        r.keys(('uniform_mm',))
        return Thickness('uniform', r.number('uniform_mm', low=0, open_low=True))
    if kind == 'file':
        r.keys(('file',), ('units',))
        values_units = r.text('units', tuple(MESH_UNITS_TO_MM), default=units)
        path = r.file('file', 'thickness file')
        try:
            load_thickness_file(path, faces, MESH_UNITS_TO_MM[values_units], f'surface {name}')
        except InputError as error:
            r.fail(str(error), 'file')
        return Thickness('file', path=path, units=values_units)
    r.keys(('bone',), ('method', 'units'))
    bone_units = r.text('units', tuple(MESH_UNITS_TO_MM), default=units)
    path = r.file('bone', 'bone mesh')
    try:
        meshes[path] = load_mesh(path, bone_units, f'surface {name} bone mesh')
    except InputError as error:
        r.fail(str(error), 'bone')
    return Thickness('bone', path=path, units=bone_units, method=r.text('method', ('closest', 'normal'),
                                                                      default='closest'))


def _elements(r: _Reader):
    value = r.data.get('elements', 'triangles')
    if value in ('triangles', 'grid'):
        return value, None
    if isinstance(value, dict):
        e = r.child('elements')
        e.keys(('grid',))
        return 'grid', e.number('grid', low=1, integer=True)
    r.fail(f'expected triangles, grid or {{grid: N}}, got {value!r}', 'elements')


def _wear(r: _Reader) -> Wear:
    r.keys(('wear_factor',), ('cross_shear',))
    k = r.number('wear_factor', low=0)
    law = r.data.get('cross_shear', 'none')
    if law == 'none' or law is None:
        return Wear(k, None)
    c = r.child('cross_shear')
    c.keys((), CROSS_SHEAR_KEYS)
    from ..wear.crossing import CrossShearWearLaw
    defaults = CrossShearWearLaw()
    values = tuple(c.number(key, default=getattr(defaults, key)) for key in CROSS_SHEAR_KEYS)
    try:
        CrossShearWearLaw(*values)
    except InputError as error:
        c.fail(str(error))
    return Wear(k, values)


def _pair(r: _Reader, name: str, surfaces: dict) -> PairSpec:
    r.keys(('casting', 'target', 'pose'), ('target_layer', 'proximity'))
    ends = {}
    for key in ('casting', 'target'):
        surface = r.text(key)
        if surface not in surfaces:
            near = difflib.get_close_matches(surface, list(surfaces), n=2, cutoff=0.5)
            hint = f'did you mean {" or ".join(near)}? ' if near else ''
            r.fail(f'names no surface: {surface!r} ({hint}surfaces: {", ".join(surfaces)})', key)
        ends[key] = surfaces[surface]
    if ends['casting'].name == ends['target'].name:
        r.fail('a surface cannot contact itself', 'target')
    if ends['casting'].layer is None:
        r.fail(f'surface {ends["casting"].name} casts the rays and receives the pressure: it needs a layer', 'casting')
    target = ends['target']
    choice = r.text('target_layer', ('deformable', 'rigid'), default='deformable' if target.layer else 'rigid')
    if choice == 'deformable':
        if target.layer is None:
            r.fail(f'surface {target.name} has no layer to deform', 'target_layer')
        a, b = ends['casting'].layer, target.layer
        if (a.modulus_mpa, a.poisson, a.law) != (b.modulus_mpa, b.poisson, b.law):
            r.fail('the lumped two-layer law needs one material: the two layers differ in modulus_mpa, '
                   'poisson or law', 'target_layer')
    method, cutoff = _proximity(r)
    return PairSpec(name, ends['casting'].name, target.name, choice == 'deformable', _pose(r.child('pose')),
                    method, cutoff)


def _proximity(r: _Reader):
    """proximity: deepest (default) or {method: nearest, max_mm: M}: OpenSim-JAM's (contact.raycast)."""
    from ..contact.raycast import PROXIMITIES
    value = r.data.get('proximity', 'deepest')
    if value in PROXIMITIES:
        return value, None
    if not isinstance(value, dict):
        r.fail(f'expected one of {", ".join(PROXIMITIES)} or {{method: nearest, max_mm: M}}, got {value!r}',
               'proximity')
    p = r.child('proximity')
    p.keys(('method',), ('max_mm',))
    return p.text('method', PROXIMITIES), p.number('max_mm', low=0, open_low=True)


def _pose(r: _Reader) -> PoseSpec:
    r.keys((), ('topic', 'gives', 'actuators'))
    if 'topic' not in r.data and 'actuators' not in r.data:
        r.fail('give a pose topic, actuator channels (actuators: {}), or both')
    actuators = None
    if 'actuators' in r.data:
        from ..geometry.joint_coordinates import CHANNELS
        a = r.child('actuators') if r.data['actuators'] is not None else _Reader(r.path, {}, r.where + '.actuators')
        a.keys((), CHANNELS)
        actuators = tuple((key, a.number(key)) for key in a.data)
    topic = r.text('topic')
    if topic is not None and not topic.startswith('/'):
        r.fail(f'a topic name starts with /, got {topic!r}', 'topic')
    return PoseSpec(topic, r.text('gives', POSE_GIVES, default='target_in_casting'), actuators)


def _contact(r: _Reader, pairs: tuple) -> ContactSpec:
    r.keys((), ('mode', 'pair', 'free', 'load_channel', 'medial_fraction'))
    names = [p.name for p in pairs]
    pair = r.text('pair', names, default=names[0])
    free = r.data.get('free', ['si'])
    if not (isinstance(free, list) and free and all(f in FREE_DOFS for f in free) and len(set(free)) == len(free)):
        r.fail(f'expected a list of distinct DOFs from {", ".join(FREE_DOFS)}, got {free!r}', 'free')
    fraction = r.number('medial_fraction', low=0, high=1, open_low=True)
    if fraction is not None and 'vv' not in free:
        r.fail('needs vv among the free DOFs (the split is balanced by varus-valgus)', 'medial_fraction')
    mode = r.text('mode', CONTACT_MODES, default='load')
    primary = next(p for p in pairs if p.name == pair)
    if mode == 'load' and primary.proximity != 'deepest':
        r.fail(f'load mode solves pair {pair}, whose proximity is {primary.proximity}: load mode needs deepest',
               'mode')
    return ContactSpec(mode, pair, tuple(free), r.text('load_channel', default='axial_force'), fraction)
