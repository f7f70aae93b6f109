"""The one way this package reads a user's YAML file: safe loader, errors naming the file."""
from pathlib import Path

import yaml

from knee_wear_core.errors import InputError


def load_mapping(path, label: str, expected: str) -> dict:
    """The file's top-level mapping (empty file: {}); `label` names the file in every error."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f'{label} {path}: no such file')
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as error:
        raise InputError(f'{label} {path}: not YAML ({error})') from None
    if not isinstance(data, dict):
        raise InputError(f'{label} {path}: expected {expected}')
    return data
