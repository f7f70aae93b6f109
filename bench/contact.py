"""Contact-frame throughput of the engine against the plain trimesh ray baseline, same run.

DM insert (grid elements) against the DM femoral component at 10 % gait, kinematic mode: one
frame = interpenetration of every element + pressure + resultants. Run:
    .venv/bin/python bench/contact.py
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import best_time_s, emit  # noqa: E402

from knee_wear_core.contact.pair import ContactPair  # noqa: E402
from knee_wear_core.contact.elements import grid_elements  # noqa: E402
from knee_wear_core.experiments.designs import data_file, dm_femur, dm_insert  # noqa: E402
from knee_wear_core.contact.pressure import Material  # noqa: E402
from knee_wear_core.geometry.transforms import pose_matrix  # noqa: E402

TARGETS = (2500, 10000, 40000)


def grid_for(insert, count: int):
    """Grid elements whose count is close to `count` (cells that miss the surface are dropped)."""
    per = int(np.sqrt(count / 2))
    for _ in range(6):
        elements = grid_elements(insert, 5.0, per)
        per = max(1, int(round(per * np.sqrt(count / len(elements)))))
    return elements


def main() -> None:
    table = np.loadtxt(data_file('dm_tka', 'fluoroscopic_gait_6dof.csv'), delimiter=',', skiprows=1)
    pose = pose_matrix(table[10, 1:4], table[10, 4:7])
    insert, femur = dm_insert(), dm_femur()
    material = Material(463.0, 0.46)
    rates, baseline, counts = {}, {}, {}
    for target in TARGETS:
        elements = grid_for(insert, target)
        n = len(elements)
        fast = ContactPair(insert, elements, femur, material, engine='embree')
        slow = ContactPair(insert, elements, femur, material, engine='trimesh')
        assert np.allclose(fast.evaluate(pose).pressure_mpa, slow.evaluate(pose).pressure_mpa, atol=1e-6)
        t_fast = best_time_s(lambda: fast.evaluate(pose), 20)
        t_slow = best_time_s(lambda: slow.evaluate(pose), 2 if n < 20000 else 1)
        rates[target], baseline[target], counts[target] = n / t_fast, n / t_slow, n
        print(f'{n:6d} elements: engine {t_fast * 1e3:8.2f} ms ({n / t_fast:11.0f} el/s), '
              f'trimesh ray {t_slow * 1e3:8.1f} ms ({n / t_slow:9.0f} el/s), ratio {t_slow / t_fast:6.1f}')
    per_element = [1 / rates[t] for t in TARGETS]
    print(f'cost per element (us) at {", ".join(map(str, counts.values()))}: '
          + ', '.join(f'{c * 1e6:.3f}' for c in per_element))
    emit({
        'elements': [counts[t] for t in TARGETS],
        'elements_per_s': rates[10000],
        'elements_per_s_by_size': [rates[t] for t in TARGETS],
        'baseline_elements_per_s_by_size': [baseline[t] for t in TARGETS],
        'speedup_vs_trimesh_ray': rates[10000] / baseline[10000],
        'speedup_by_size': [rates[t] / baseline[t] for t in TARGETS],
        'cost_per_element_ratio_40k_over_2_5k': per_element[2] / per_element[0],
    })


if __name__ == '__main__':
    main()
