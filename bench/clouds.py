"""The element clouds' bytes and their write and read cost, at the natural knee's size, in the
layout they had (eleven float64 fields) and the one they have (contact_node.ELEMENT_POINT). Run:
    .venv/bin/python bench/clouds.py
One cycle: 101 frames of 8,400 loaded elements of a 47,026-element surface. Written: the points
filled from columns and made CDR (fast_cdr.cloud_cdr), as the contact node does; read: RawCloud and
checked_fields and the columns the wear node keeps, as it does. No DDS: that cost scales with the
bytes, which the figures give.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import best_time_s, emit  # noqa: E402

from knee_sim_ros.messages.conversions import checked_fields  # noqa: E402
from knee_sim_ros.messages.fast_cdr import RawCloud, cloud_cdr  # noqa: E402
from knee_sim_ros.nodes.contact_node import ELEMENT_POINT  # noqa: E402
from knee_sim_ros.nodes.wear_node import ELEMENT_FIELDS as WEAR_FIELDS  # noqa: E402
from knee_wear_core.bagio import clouds  # noqa: E402

FRAMES, LOADED, ELEMENTS = 101, 8_400, 47_026
BEFORE = clouds.packed([(name, clouds.FLOAT64) for name in ('x', 'y', 'z', 'pressure', 'sliding_velocity',
                                                            'sliding_velocity_x', 'sliding_velocity_y',
                                                            'sliding_velocity_z', 'area', 'index', 'cycle')])


def columns(rng) -> dict:
    out = {name: rng.random(FRAMES * LOADED) for name in ELEMENT_POINT.names}
    out['index'] = np.tile(np.sort(rng.choice(ELEMENTS, LOADED, replace=False)), FRAMES)
    out['cycle'] = np.full(FRAMES * LOADED, 3)
    return out


def write(point, values) -> list[bytes]:
    data = clouds.records(values, point)
    return [cloud_cdr('femur', 1_000 + i, data[i * LOADED:(i + 1) * LOADED]) for i in range(FRAMES)]


def read(messages) -> None:
    for message in messages:
        fields = checked_fields(RawCloud(message), WEAR_FIELDS, ELEMENTS, indexed=True, where='bench')
        fields['index'].astype(np.int64), fields['pressure'] / 1e6
        np.stack([fields[f'sliding_velocity_{a}'] for a in 'xyz'], axis=1) / 1e-3


def main() -> None:
    values = columns(np.random.default_rng(0))
    figures = {}
    for label, point in (('before', BEFORE), ('now', ELEMENT_POINT)):
        messages = write(point, values)
        figures[f'{label}_bytes_per_point'] = point.itemsize
        figures[f'{label}_mb_per_cycle'] = round(sum(map(len, messages)) / 1e6, 1)
        figures[f'{label}_write_s'] = round(best_time_s(lambda: write(point, values), 5), 4)
        figures[f'{label}_read_s'] = round(best_time_s(lambda: read(messages), 5), 4)
        print(f'{label}: {point.itemsize} bytes a point, {figures[f"{label}_mb_per_cycle"]} MB a cycle, '
              f'write {figures[f"{label}_write_s"]:.4f} s, read {figures[f"{label}_read_s"]:.4f} s a cycle')
    for kind in ('write', 'read'):
        figures[f'{kind}_ratio'] = round(figures[f'now_{kind}_s'] / figures[f'before_{kind}_s'], 3)
    figures['bytes_ratio'] = round(figures['now_mb_per_cycle'] / figures['before_mb_per_cycle'], 3)
    emit(figures)


if __name__ == '__main__':
    main()
