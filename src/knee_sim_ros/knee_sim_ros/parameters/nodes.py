"""The parameters each node of the graph declares, by name, without importing rclpy.

knee-sim run and simulate check a parameter file and --set against these before any work (a
misspelt name is refused, not ignored), and hand each node only its own names. The nodes check
their own overrides against what they really declared (params.refuse_undeclared);
tests/test_faults.py keeps the two lists equal.
"""
from dataclasses import fields

from knee_wear_core.errors import InputError, refuse_unknown
from knee_wear_core.run.pipeline import PipelineConfig

PIPELINE = tuple(f.name for f in fields(PipelineConfig))
EVERY_NODE = ('use_sim_time', 'start_type_description_service')   # rclpy declares them on every node
REPLAY = ('bag', 'rate', 'loop', 'loops', 'start_offset', 'delay', 'playback_duration', 'topics', 'remap',
          'start_paused', 'clock_frequency', 'qos_profile_overrides_path', 'precise_timing', 'history_depth',
          'start_time_ns', 'publish_experiment')
NODES = {
    'replay_node': EVERY_NODE + REPLAY,
    'contact_node': EVERY_NODE + PIPELINE + ('first_cycle', 'state_dir'),
    'wear_node': EVERY_NODE + PIPELINE + ('state_dir', 'resume'),
}


def check_file(data: dict, path) -> None:
    """Every section of a parameter file names a node of the graph (or '/**'), and every name in
    it is a parameter of a node the section applies to."""
    for section, body in data.items():
        node = section.lstrip('/')
        if section == '/**':
            known = {name for names in NODES.values() for name in names}
        elif node in NODES:
            known = set(NODES[node])
        else:
            raise InputError(f'parameter file {path}: section {section!r} is not a node of the graph '
                             f'(one of /**, {", ".join(NODES)})')
        refuse_unknown((body or {}).get('ros__parameters', {}), known, f'parameter file {path}, section {section}')


def check_set(names) -> None:
    """--set NAME=VALUE sets pipeline parameters."""
    refuse_unknown(names, PIPELINE, '--set')


def own(node: str, values: dict) -> dict:
    """The values that are parameters of this node."""
    return {name: value for name, value in values.items() if name in NODES[node]}
