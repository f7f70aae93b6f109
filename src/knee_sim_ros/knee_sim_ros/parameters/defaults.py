"""Where the shipped bags and configs are, for a source checkout or a colcon install."""
import os
from pathlib import Path

from knee_wear_core.errors import InputError

DEFAULT_BAG = 'dm_fluoro_gait'


def _candidates(kind: str):
    if os.environ.get('KNEE_SIM_' + kind.upper()):
        yield Path(os.environ['KNEE_SIM_' + kind.upper()])
    here = Path(__file__).resolve()
    yield Path.cwd() / kind
    yield here.parents[4] / kind                      # source checkout: <repo>/src/knee_sim_ros/knee_sim_ros/parameters
    yield here.parents[2] / kind                      # <repo>/src/knee_sim_ros/config
    try:
        from ament_index_python.packages import get_package_share_directory
        yield Path(get_package_share_directory('knee_sim_ros')) / kind
    except (ImportError, LookupError, ValueError):
        pass


def shipped(kind: str, name: str) -> Path:
    for folder in _candidates(kind):
        if (folder / name).exists():
            return folder / name
    raise InputError(f'cannot find {kind}/{name}; set KNEE_SIM_{kind.upper()} to the folder holding it')
