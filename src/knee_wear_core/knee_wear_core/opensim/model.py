"""What a .osim file says about where its bodies are: bodies, joints, offset frames, coordinates.

A joint places its child body in its parent body as
    X_parent_child = X_parent_F * X_FM(q) * inverse(X_child_M)
with F and M the joint's parent and child frames (a body itself, or a PhysicalOffsetFrame on
one: translation in the body, orientation as OpenSim writes it, body-fixed x-y-z angles) and
X_FM the joint's own motion: a CustomJoint's SpatialTransform (three rotations applied in turn
about axes fixed in the moving frame, then three translations along axes of F, each axis's amount
a function of its coordinate), nothing for a WeldJoint, a turn about z for a PinJoint.
"""
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import InputError, require
from ..geometry.transforms import euler_xyz_matrix
from .functions import Function, numbers, read_function

GROUND = 'ground'
SUPPORTED_JOINTS = ('CustomJoint', 'WeldJoint', 'PinJoint')
BARE_AMPERSAND = re.compile(r'&(?!(?:amp|lt|gt|quot|apos|#[0-9]+|#x[0-9a-fA-F]+);)')
SCOPED_TAG = re.compile(r'<(/?)([A-Za-z_][A-Za-z0-9_]*)::')
"""OpenSim's own parser accepts a bare & in text and C++-scoped tag names
(`<Smith2018ArticularContactForce::ContactParameters>`); lenhart2015.osim has both; XML allows neither."""


def xml_text(path: Path) -> str:
    """The file's text made well-formed XML: & escaped, `A::B` tags read as `A.B`."""
    return SCOPED_TAG.sub(r'<\1\2.', BARE_AMPERSAND.sub('&amp;', path.read_text()))


@dataclass(frozen=True)
class TransformAxis:
    """One of a SpatialTransform's six axes: its kind, unit axis, coordinate (or none) and function."""
    kind: str  # 'rotation' or 'translation'
    axis: np.ndarray
    coordinate: str | None
    function: Function


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str
    parent_body: str
    child_body: str
    parent_offset: np.ndarray  # X_parent_F, 4x4, m
    child_offset: np.ndarray  # X_child_M
    axes: tuple[TransformAxis, ...]
    coordinates: dict[str, float] = field(default_factory=dict)  # name -> default value


@dataclass(frozen=True)
class Model:
    path: Path
    bodies: tuple[str, ...]
    joints: dict[str, Joint]  # by child body

    def joint_of(self, body: str) -> Joint:
        require(body in self.joints, f'{self.path}: body {body} has no joint to a parent')
        return self.joints[body]

    def require_body(self, body: str) -> None:
        require(body == GROUND or body in self.bodies,
                f'{self.path}: no body {body!r} (bodies: {", ".join(self.bodies)})')


def offset_matrix(translation, orientation_xyz) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = euler_xyz_matrix(*orientation_xyz)
    pose[:3, 3] = translation
    return pose


def _last_name(path: str) -> str:
    return path.strip().rstrip('/').split('/')[-1]


def _frame(reference: str, offsets: dict, bodies: set, where: str, depth: int = 0) -> tuple[str, np.ndarray]:
    """(body, X_body_frame) of a socket path: a body, ground, or an offset frame of the joint."""
    name = _last_name(reference)
    if name in bodies or name == GROUND:
        return name, np.eye(4)
    require(name in offsets and depth < 10, f'{where}: frame {reference!r} is neither a body nor one of the '
            f'joint\'s offset frames ({", ".join(offsets) or "none"})')
    parent, pose = offsets[name]
    body, base = _frame(parent, offsets, bodies, where, depth + 1)
    return body, base @ pose


def _offset_frames(joint: ET.Element, where: str) -> dict[str, tuple[str, np.ndarray]]:
    frames = {}
    for frame in joint.iter('PhysicalOffsetFrame'):
        name = frame.get('name')
        at = f'{where}/frames/{name}'
        parent = frame.findtext('socket_parent') or ''
        translation = numbers(frame.find('translation'), f'{at}/translation')
        orientation = numbers(frame.find('orientation'), f'{at}/orientation')
        require(translation.size == 3 and orientation.size == 3, f'{at}: translation and orientation need 3 values')
        frames[name] = (parent, offset_matrix(translation, orientation))
    return frames


def _transform_axes(joint: ET.Element, where: str) -> tuple[TransformAxis, ...]:
    axes = []
    for element in joint.iter('TransformAxis'):
        name = element.get('name', '')
        at = f'{where}/SpatialTransform/{name}'
        kind = 'rotation' if name.startswith('rotation') else 'translation'
        require(name[:-1] in ('rotation', 'translation'), f'{at}: unknown TransformAxis name')
        coordinates = (element.findtext('coordinates') or '').split()
        require(len(coordinates) <= 1, f'{at}: functions of more than one coordinate are not supported')
        axis = numbers(element.find('axis'), f'{at}/axis')
        require(axis.size == 3 and np.linalg.norm(axis) > 0, f'{at}/axis: needs 3 values, not all zero')
        functions = [child for child in element if child.tag not in ('coordinates', 'axis')]
        require(len(functions) == 1, f'{at}: needs one function')
        axes.append(TransformAxis(kind, axis / np.linalg.norm(axis), coordinates[0] if coordinates else None,
                                  read_function(functions[0], f'{at}/function')))
    require(not axes or [a.kind for a in axes] == ['rotation'] * 3 + ['translation'] * 3,
            f'{where}/SpatialTransform: expected rotation1..3 then translation1..3')
    return tuple(axes)


def _pin_axes(coordinates: dict, where: str) -> tuple[TransformAxis, ...]:
    require(len(coordinates) == 1, f'{where}: a PinJoint has one coordinate')
    return (TransformAxis('rotation', np.array([0.0, 0.0, 1.0]), next(iter(coordinates)), lambda q: q),)


def _joint(element: ET.Element, bodies: set, path: Path) -> Joint:
    name, kind = element.get('name'), element.tag
    where = f'{path}: joint {name}'
    require(kind in SUPPORTED_JOINTS, f'{where}: {kind} not supported (supported: {", ".join(SUPPORTED_JOINTS)})')
    offsets = _offset_frames(element, where)
    parent_body, parent_offset = _frame(element.findtext('socket_parent_frame') or '', offsets, bodies, where)
    child_body, child_offset = _frame(element.findtext('socket_child_frame') or '', offsets, bodies, where)
    coordinates = {c.get('name'): float(c.findtext('default_value') or 0.0) for c in element.iter('Coordinate')}
    axes = {'CustomJoint': lambda: _transform_axes(element, where), 'WeldJoint': tuple,
            'PinJoint': lambda: _pin_axes(coordinates, where)}[kind]()
    unknown = [a.coordinate for a in axes if a.coordinate is not None and a.coordinate not in coordinates]
    require(not unknown, f'{where}: transform axes name coordinates the joint lacks: {", ".join(unknown)}')
    return Joint(name, kind, parent_body, child_body, parent_offset, child_offset, axes, coordinates)


def load_model(path) -> Model:
    """Parse a .osim file (OpenSim 4 format) into its bodies and joints."""
    path = Path(path)
    require(path.is_file(), f'{path}: no such model file')
    try:
        root = ET.fromstring(xml_text(path))
    except ET.ParseError as error:
        raise InputError(f'{path}: not an XML file ({error})') from None
    model = root.find('Model')
    require(root.tag == 'OpenSimDocument' and model is not None, f'{path}: not an OpenSim model (no <Model>)')
    require(int(root.get('Version', '0')) >= 40000, f'{path}: OpenSim 4 model files only (Version >= 40000)')
    bodies = tuple(b.get('name') for b in model.iterfind('BodySet/objects/Body'))
    joints = [_joint(j, set(bodies), path) for j in (model.find('JointSet/objects') or [])]
    by_child = {}
    for joint in joints:
        require(joint.child_body not in by_child, f'{path}: body {joint.child_body} is the child of two joints')
        by_child[joint.child_body] = joint
    return Model(path, bodies, by_child)
