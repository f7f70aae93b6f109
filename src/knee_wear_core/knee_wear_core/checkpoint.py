"""The wear state of the last finished step, on disk: what a stopped run keeps and resumes from.

The state (simulation.WearState) is all a step needs besides the run's settings: the damage
arrays, the loaded time that drives creep, the cycles so far and the step index. There is no
random number in the pipeline, and the cycle schedule (N/S cycles a step, the bag's cycles in
order) follows from the settings, so a run resumed at step k computes what the uninterrupted
run computed from step k on.
"""
import os
from pathlib import Path

from .simulation import WearState

STATE_FILE = 'wear_state.npz'


def state_path(out_dir) -> Path:
    """Where a run's wear state lives in its output folder (the wear node's state_dir)."""
    return Path(out_dir) / 'state' / STATE_FILE


def save(state: WearState, path) -> Path:
    """Written whole or not at all: a run killed while saving keeps the step before."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.stem + '.partial.npz')
    state.save(partial)
    os.replace(partial, path)
    return path


def load(path) -> WearState | None:
    """The saved state, or None if there is none (a run stopped before its first step)."""
    return WearState.load(path) if Path(path).is_file() else None
