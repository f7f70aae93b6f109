"""The wear state of the last finished step, on disk: what a stopped run keeps and resumes from.

The state (simulation.WearState) holds the damage arrays, the loaded time that drives creep,
the cycles so far and the step index; and load mode's solve of cycle k begins each segment
where cycle k - 1 solved that frame (Joint.segment_starts), so the free DOFs of each cycle are
kept too (free_dofs_<cycle>.npy, the last two). There is no random number in the pipeline, and
the cycle schedule (N/S cycles a step, the bag's cycles in order) follows from the settings, so
a run resumed at step k computes what the uninterrupted run computed from step k on, bit for bit.
"""
import os
from pathlib import Path

from ..joint.simulation import WearState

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


def save_free_dofs(folder, cycle: int, free_dofs) -> None:
    """Cycle `cycle`'s solved free DOFs (Joint.last_free_dofs; None in kinematic mode: nothing),
    the file of the cycle two before removed."""
    import numpy as np
    if free_dofs is None:
        return
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f'free_dofs_{cycle}.npy'
    partial = folder / f'free_dofs_{cycle}.partial.npy'
    np.save(partial, free_dofs)
    os.replace(partial, path)
    (folder / f'free_dofs_{cycle - 2}.npy').unlink(missing_ok=True)


def load_free_dofs(folder, cycle: int):
    """What save_free_dofs kept of that cycle, or None."""
    import numpy as np
    path = Path(folder) / f'free_dofs_{cycle}.npy'
    return np.load(path) if path.is_file() else None
