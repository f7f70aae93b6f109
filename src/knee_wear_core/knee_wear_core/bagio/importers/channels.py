"""A simulator's channel log (CSV: a time column and named channels with units) as JointState.

Each channel's unit (from the header, `flexion [deg]`, or an option) sets its slot: lengths and
angles go to `position` (m, rad), forces and torques to `effort` (N, N m); the other slot holds
NaN, as docs/streams.md says. `rename` maps the log's channel names onto the contract's
(`Flexion Angle` -> `flexion`).
"""
from pathlib import Path

import numpy as np

from ...errors import require
from ..contract import ACTUATORS, JOINT_STATE
from .streams import joint_state_message, rounded, sources, stamps_ns, write_streams
from .table import SI, quantity_of, read_table

SLOTS = {'length': 'position', 'angle': 'position', 'force': 'effort', 'torque': 'effort'}
SLOT_OF_SI_UNIT = {SI[quantity]: slot for quantity, slot in SLOTS.items()}


def read_channels(path, time: str = 'time', units: dict | None = None, rename: dict | None = None,
                  time_unit: str | None = None):
    """(times_s, {channel: SI values}, {channel: SI unit}) of a channel log."""
    table = read_table(path)
    units, rename = dict(units or {}), dict(rename or {})
    unknown = sorted(set(units) | set(rename) - set(table.names))
    require(not unknown, f'{path}: no column {", ".join(map(repr, unknown))} (columns: {", ".join(table.names)})')
    times = table.column(time, time_unit, 'time')
    table.increasing(times, time)
    values, si = {}, {}
    for name in table.names:
        if name == time:
            continue
        unit = units.get(name) or table.units.get(name)
        require(unit is not None, f'{path}: column {name}: no unit (header `{name} [unit]` or an option)')
        quantity = quantity_of(unit, f'{path}: column {name}')
        require(quantity in SLOTS, f'{path}: column {name}: a {quantity} is not a machine channel')
        channel = rename.get(name, name)
        values[channel] = table.column(name, unit)
        si[channel] = SI[quantity]
    require(bool(values), f'{path}: no channels besides {time}')
    return times, values, si


def import_channel_log(path, out, time: str = 'time', units: dict | None = None, rename: dict | None = None,
                       time_unit: str | None = None, metadata: dict | None = None) -> Path:
    """Write the channel log as /knee_sim/actuators JointState messages in a new bag at `out`."""
    times, values, si = read_channels(path, time, units, rename, time_unit)
    names = list(values)
    slots = {name: SLOT_OF_SI_UNIT[si[name]] for name in names}
    position = np.stack([rounded(values[n]) if slots[n] == 'position' else np.full(len(times), np.nan) for n in names], 1)
    effort = np.stack([rounded(values[n]) if slots[n] == 'effort' else np.full(len(times), np.nan) for n in names], 1)
    keep_position, keep_effort = 'position' in slots.values(), 'effort' in slots.values()
    stamps = stamps_ns(times)
    stream = [(int(t), ACTUATORS, joint_state_message(int(t), names, position[i] if keep_position else [],
                                                      effort[i] if keep_effort else []))
              for i, t in enumerate(stamps)]
    info = {'units': si, 'time_offset_s': float(times[0]), **(metadata or {}), 'sources': sources(metadata, path)}
    return write_streams(out, info, {ACTUATORS: JOINT_STATE}, stream)
