"""Full ros2msg definitions of installed message types, laid out as rosbag2 stores them.

The .msg files come from the interface packages' share/ directories (the PyPI ROS wheels
install them), so the recorded outputs carry the exact definitions Foxglove and rosbag2 expect.
"""
import sys
from functools import lru_cache
from pathlib import Path

from ament_index_python.packages import get_package_share_directory

from knee_wear_core.bagio.msgdef import PRIMITIVE_SIZES, STRING_TYPES, parse_fields
from knee_wear_core.errors import InputError

SEPARATOR = '=' * 80


@lru_cache(maxsize=None)
def msg_text(type_name: str) -> str:
    package, name = _split(type_name)
    for share in _share_dirs(package):
        path = share / 'msg' / f'{name}.msg'
        if path.is_file():
            return path.read_text()
    raise InputError(f'no definition file msg/{name}.msg of {type_name} in the ament index or {sys.prefix}/share')


def _share_dirs(package: str):
    """The ament index when sourced (a ROS install), else the venv's share/ (PyPI wheels)."""
    try:
        yield Path(get_package_share_directory(package))
    except (LookupError, ValueError, OSError):
        pass
    yield Path(sys.prefix) / 'share' / package


def definition(type_name: str) -> str:
    """The type's text followed by each dependency as '====\\nMSG: pkg/Type\\n<text>', depth first."""
    top = '/'.join(_split(type_name))
    parts = [msg_text(top)]
    for dependency in _dependencies(top, []):
        parts.append(f'\n{SEPARATOR}\nMSG: {dependency}\n{msg_text(dependency)}')
    return ''.join(parts)


def _dependencies(type_name: str, seen: list[str]) -> list[str]:
    package = type_name.split('/')[0]
    for field in parse_fields(package, msg_text(type_name)):
        if field.base in PRIMITIVE_SIZES or field.base in STRING_TYPES or field.base in seen:
            continue
        seen.append(field.base)
        _dependencies(field.base, seen)
    return seen


def _split(type_name: str) -> tuple[str, str]:
    parts = type_name.split('/')
    if len(parts) == 3:
        parts = [parts[0], parts[2]]
    if len(parts) != 2:
        raise InputError(f'not a message type name: {type_name!r}')
    return parts[0], parts[1]
