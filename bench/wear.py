"""Wall time of a 10-step progressive wear simulation, against the plain trimesh ray baseline.

DM insert with about 5,000 grid elements against the DM femoral component, the DM fluoroscopic
gait as a 101-frame cycle (0..100 %), wear only (k 2.2e-7, no creep: the prescribed poses
interpenetrate up to 1.3 mm, whose kinematic-mode pressures would creep through the layer).
A step = run the cycle's contact on the current damage, sliding velocity, Archard, state update.

- kinematic mode (every pose prescribed) is the headline: it times the wear engine and the ray
  engine, which is what the baseline comparison is about; load mode (si, vv free, 70/30,
  seed 004's axial force) is timed too, as a second figure.
- the trimesh baseline takes about 1.4 s per frame here, so by default it is run for
  --baseline-steps 1 step and scaled by 10/steps (the cost is linear in steps, measured below);
  --baseline-steps 10 runs it in full (about 25 minutes).
- linearity: the same simulation at 2 and 4 steps and at 51 and 101 frames (exponent of each, 1
  = linear), and at ~1,250, ~2,500 and ~5,000 elements: the time per frame and step fitted as
  a + b E (a fixed per-frame cost plus a cost per element), with its largest residual.
Run: .venv/bin/python bench/wear.py [--baseline-steps N]
"""
import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from common import emit  # noqa: E402
from contact import grid_for  # noqa: E402

from knee_wear_core.contact.pair import ContactPair  # noqa: E402
from knee_wear_core.wear.cycle import Cycle  # noqa: E402
from knee_wear_core.experiments.designs import dm_femur, dm_insert  # noqa: E402
from knee_wear_core.joint.model import Joint, WearSurface  # noqa: E402
from knee_wear_core.experiments.profiles import dm_gait_cycle  # noqa: E402
from knee_wear_core.joint.simulation import simulate  # noqa: E402
from knee_wear_core.experiments.studies import DM_MATERIAL, DM_MEDIAL_FRACTION, DM_WEAR_FACTOR  # noqa: E402

ELEMENTS = 5000
CYCLES = 1e5
STEPS = 10


def joint_for(elements, engine: str) -> Joint:
    pair = ContactPair(dm_insert(), elements, dm_femur(), DM_MATERIAL, 'linear', engine=engine)
    pair.engine  # noqa: B018  (the BVH is built on first use: build it here, outside the timing)
    return Joint(WearSurface(pair, DM_WEAR_FACTOR), free=('si', 'vv'), medial_fraction=DM_MEDIAL_FRACTION)


def cycle_of(frames: int, load: bool) -> Cycle:
    """The DM gait as `frames` frames over the stride (101: every 1 %, 51: every 2 %)."""
    full = dm_gait_cycle(load=load, periodic=False)
    pick = np.linspace(0, len(full) - 1, frames).round().astype(int)
    return Cycle(full.times_s[pick], full.poses[pick], None if not load else full.axial_force_n[pick], full.name)


def wall_s(elements, engine: str, steps: int, frames: int = 101, load: bool = False) -> float:
    joint, cycle = joint_for(elements, engine), cycle_of(frames, load)
    start = time.perf_counter()
    simulate(joint, cycle, CYCLES * steps / STEPS, steps)
    return time.perf_counter() - start


def exponent(t_small: float, t_large: float, factor: float) -> float:
    return float(np.log(t_large / t_small) / np.log(factor))


def best_wall_s(*args, **kwargs) -> float:
    """Best of 5: on this VM single runs of half a second swing by a third, and with the best of
    2 the exponents below came out anywhere from 0.9 to 1.2 for the same code."""
    return min(wall_s(*args, **kwargs) for _ in range(5))


def linearity(insert, elements_large) -> dict:
    """Exponents in steps and frames; in elements, an affine fit t = S F (a + b E) and its residual.

    A fixed cost per frame (ray-engine call, resultants) makes the element exponent below 1 at
    these sizes; linear means the per-frame-step time is a + b E with a small residual.
    """
    base = best_wall_s(elements_large, 'embree', 4)
    figures = {'cost_exponent_steps': exponent(best_wall_s(elements_large, 'embree', 2), base, 2),
               'cost_exponent_frames': exponent(best_wall_s(elements_large, 'embree', 4, 51), base, 100 / 50)}
    sizes = [grid_for(insert, count) for count in (ELEMENTS // 4, ELEMENTS // 2)] + [elements_large]
    counts = np.array([len(e) for e in sizes], float)
    per_frame = np.array([best_wall_s(e, 'embree', 4) for e in sizes[:2]] + [base]) / (4 * 101)
    slope, intercept = np.polyfit(counts, per_frame, 1)
    residual = np.max(np.abs(intercept + slope * counts - per_frame) / per_frame)
    figures.update({'cost_exponent_elements': exponent(per_frame[0], per_frame[-1], counts[-1] / counts[0]),
                    'frame_overhead_ms': 1e3 * intercept, 'per_element_frame_us': 1e6 * slope,
                    'element_fit_max_residual': residual})
    return {key: round(float(value), 4) for key, value in figures.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--baseline-steps', type=int, default=1, choices=range(1, STEPS + 1), metavar='1..10')
    args = parser.parse_args()
    insert = dm_insert()
    elements = grid_for(insert, ELEMENTS)
    wall_s(elements, 'embree', 1, 11)  # warm-up: imports, caches
    fast = min(wall_s(elements, 'embree', STEPS) for _ in range(2))
    print(f'progressive {STEPS} steps x 101 frames x {len(elements)} elements, kinematic mode, embree: {fast:.2f} s')
    load = wall_s(elements, 'embree', STEPS, load=True)
    print(f'the same in load mode (si, vv free, 70/30 split): {load:.2f} s')
    measured = wall_s(elements, 'trimesh', args.baseline_steps)
    baseline = measured * STEPS / args.baseline_steps
    scaled = '' if args.baseline_steps == STEPS else \
        f' ({measured:.1f} s for {args.baseline_steps} step(s), x {STEPS / args.baseline_steps:g})'
    print(f'the same with the trimesh ray baseline: {baseline:.1f} s{scaled}; speed-up {baseline / fast:.1f}x')
    shape = linearity(insert, elements)
    print(f'cost exponents (1 = linear): steps {shape["cost_exponent_steps"]}, '
          f'frames {shape["cost_exponent_frames"]}, elements {shape["cost_exponent_elements"]}; '
          f'per frame and step {shape["frame_overhead_ms"]:.3f} ms + {shape["per_element_frame_us"]:.3f} us '
          f'x elements (max residual {100 * shape["element_fit_max_residual"]:.1f} %)')
    linear = (all(0.9 <= shape[f'cost_exponent_{k}'] <= 1.1 for k in ('steps', 'frames'))
              and shape['element_fit_max_residual'] < 0.1 and shape['per_element_frame_us'] > 0)
    print(f'linear in steps x frames x elements: {linear}; target < 3 s: {fast < 3.0}')
    emit({'progressive_10_step_s': round(fast, 3), 'progressive_10_step_load_mode_s': round(load, 3),
          'baseline_10_step_s': round(baseline, 1), 'baseline_steps_measured': args.baseline_steps,
          'speedup_vs_baseline': round(baseline / fast, 1), 'elements': len(elements), 'frames': 101,
          'steps': STEPS, 'mode': 'kinematic', 'linear': linear, **shape})


if __name__ == '__main__':
    main()
