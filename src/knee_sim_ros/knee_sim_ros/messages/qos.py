"""QoS for replay, chosen the way rosbag2's player adapts to the recorded offered profiles.

All recorded publishers reliable -> reliable, else best effort; all transient_local ->
transient_local, else volatile. Overrides use rosbag2's --qos-profile-overrides-path YAML
(topic -> {history, depth, reliability, durability}).
"""
from pathlib import Path

import yaml
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from knee_wear_core.errors import InputError

from ..parameters.yaml_files import load_mapping

_RELIABILITY = {1: 'reliable', 2: 'best_effort', 'reliable': 'reliable', 'best_effort': 'best_effort'}
_DURABILITY = {1: 'transient_local', 2: 'volatile', 'transient_local': 'transient_local', 'volatile': 'volatile'}


def offered_profiles(qos_yaml: str) -> list[dict]:
    if not qos_yaml:
        return []
    try:
        profiles = yaml.safe_load(qos_yaml)
    except yaml.YAMLError:
        return []
    return [p for p in profiles if isinstance(p, dict)] if isinstance(profiles, list) else []


def adapted_qos(qos_yaml: str, depth: int = 1000) -> QoSProfile:
    profiles = offered_profiles(qos_yaml)
    reliability = [_RELIABILITY.get(p.get('reliability')) for p in profiles]
    durability = [_DURABILITY.get(p.get('durability')) for p in profiles]
    reliable = not profiles or all(r == 'reliable' for r in reliability)
    latched = bool(profiles) and all(d == 'transient_local' for d in durability)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def load_overrides(path: str) -> dict[str, QoSProfile]:
    """rosbag2-style QoS override file; a bad file or value is an error naming it."""
    if not path:
        return {}
    file = Path(path)
    table = load_mapping(file, 'qos_profile_overrides_path', 'a mapping of topic -> profile')
    return {topic: _profile(file, topic, spec) for topic, spec in table.items()}


def _profile(file: Path, topic: str, spec) -> QoSProfile:
    if not isinstance(spec, dict):
        raise InputError(f'qos_profile_overrides_path {file}: topic {topic}: expected a mapping')
    try:
        return QoSProfile(
            history=HistoryPolicy[str(spec.get('history', 'keep_last')).upper()],
            depth=int(spec.get('depth', 10)),
            reliability=ReliabilityPolicy[str(spec.get('reliability', 'reliable')).upper()],
            durability=DurabilityPolicy[str(spec.get('durability', 'volatile')).upper()])
    except (KeyError, ValueError) as error:
        raise InputError(f'qos_profile_overrides_path {file}: topic {topic}: bad value {error}') from None
