"""ROS 2 parameter files (`--ros-args --params-file` format) for knee-sim run and simulate.

A file has a section per node name (or '/**' for all nodes) holding `ros__parameters`; the
sections that apply to a node are merged, the node's own last.
"""
from knee_wear_core.errors import InputError

from .yaml_files import load_mapping


def load(path) -> dict:
    data = load_mapping(path, 'parameter file', 'node sections with ros__parameters')
    for section, body in data.items():
        if not isinstance(body, dict) or not isinstance(body.get('ros__parameters', {}), dict):
            raise InputError(f'parameter file {path}: section {section!r} has no ros__parameters mapping')
    return data


def for_node(data: dict, node: str) -> dict:
    merged = {}
    for section in ('/**', node, '/' + node):
        merged.update((data.get(section) or {}).get('ros__parameters', {}))
    return merged
