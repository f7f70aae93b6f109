"""The natural knee (lenhart2015) at full mesh resolution, progressive, 10 steps: knee-sim run's
real-time factor (bag seconds analysed per wall second; target >= 1), its transport overhead (run
wall / simulate wall) and the elements per frame, plus where one cycle's time goes.

Run: .venv/bin/python bench/natural.py [--repeats N] [--rate R]. Each repeat runs `knee-sim
simulate` and `knee-sim run --rate R` (default 32) on bags/lenhart2015_natural_gait with no other
flag but --out (the bag names its experiment) on a private ROS domain, and the same-run baseline:
`knee-sim simulate --set contact_workers=0`, every cycle solved in the calling process; the
medians are reported; --steady adds a 20-step run, for the steady-state factor. As in bench/graph.py, the rate only sets how fast the bag may be read: the
graph paces the replay itself (two cycles framed ahead at most), so the factor is the graph's own
speed; at rate 1 a replay of 12.4 s of bag can never take less than 12.4 s. The machine is shared:
compare ratios within one run (in_process_over_run: how many times faster knee-sim run is than
the engines alone in one process), not wall times across runs; machine_reference_s (a fixed
Python loop, timed first) says how fast the machine was.
"""
import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import emit

REPO = Path(__file__).resolve().parents[1]
BAG = REPO / 'bags' / 'lenhart2015_natural_gait'
KNEE_SIM = Path(sys.executable).with_name('knee-sim')   # as users run it


def timed(command: str, out: Path, *extra: str) -> tuple[float, dict]:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(100 + random.randrange(100)))
    start = time.perf_counter()
    done = subprocess.run([str(KNEE_SIM), command, str(BAG), '--out', str(out), *extra],
                          env=env, capture_output=True, text=True, timeout=3600)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f'knee-sim {command} failed ({done.returncode}): {done.stderr[-2000:]}')
    return wall, json.loads((out / 'summary.json').read_text())


def same_summary(got: dict, want: dict) -> bool:
    """Every surface's damage figures within 1e-9 of the other's."""
    return all(abs(got['surfaces'][n][key] - v) <= 1e-9 * abs(v) for n, s in want['surfaces'].items()
               for key, v in s.items() if isinstance(v, float))


def elements_per_frame() -> dict:
    """Per frame: every side of every pair has one ray per element of its casting surface, of which
    it casts those the cull keeps (contact.nearby; the mean over the bag's first cycle)."""
    from knee_wear_core.bagio import open_bag
    from knee_wear_core.geometry.transforms import invert
    from knee_wear_core.joint.paired import pair_pose
    from knee_wear_core.run.pipeline import (PipelineConfig, analysis_to_cycle, build_joint, feed, make_framer,
                                             pose_streams, topics)
    config = PipelineConfig(geometry='lenhart2015')
    joint, bag = build_joint(config), open_bag(BAG)
    framer, streams = make_framer(config, bag.metadata), pose_streams(config)
    cycle = next(analysis_to_cycle(config, a) for raw, msg in bag.decoded_messages(topics(config))
                 for a in feed(framer, raw.channel.topic, msg, streams))
    per_side, cast = {}, {}
    for k, side in enumerate(joint.sides):
        name = f'{side.pair.casting.name}->{side.pair.target.name}'
        per_side[name] = len(side.pair.elements)
        primary = side.pair_name == joint.sides[0].pair_name
        poses = [pair_pose(cycle, side.pair_name, i, primary) for i in range(len(cycle))]
        cast[name] = statistics.mean(len(side.pair.nearby.rows(invert(p) if side.reverse else p)) for p in poses)
    return {'surfaces': {s.name: len(s.elements) for s in joint.surfaces}, 'rays_per_frame': per_side,
            'elements': sum(len(s.elements) for s in joint.surfaces), 'rays': sum(per_side.values()),
            'rays_cast': sum(cast.values()), 'rays_cast_per_side': cast}


def machine_reference_s() -> float:
    """Seconds for a fixed pure-Python loop (best of three): the run is mostly Python, and this
    VM's speed drifts (by half between two days), so factors from different days are compared
    through it, not by their wall times."""
    best = float('inf')
    for _ in range(3):
        start, total = time.perf_counter(), 0
        for i in range(2_000_000):
            total += i
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=1)
    parser.add_argument('--rate', type=float, default=32.0, help='replay rate of knee-sim run (default 32)')
    parser.add_argument('--steady', action='store_true',
                        help='also run 20 steps, for the steady-state factor: bag time over the wall time the '
                             '10 more cycles take (start-up, first cycle and pictures cancel out)')
    args = parser.parse_args()
    sizes = elements_per_frame()
    reference = machine_reference_s()
    sims, runs, alone, equal, longs = [], [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.repeats):
            sim_wall, sim = timed('simulate', Path(tmp) / f'sim{k}')
            run_wall, run = timed('run', Path(tmp) / f'run{k}', '--rate', str(args.rate))
            if args.steady:
                longs.append(timed('run', Path(tmp) / f'long{k}', '--rate', str(args.rate), '--steps', '20')[0])
            alone_wall, single = timed('simulate', Path(tmp) / f'alone{k}', '--set', 'contact_workers=0')
            same = all(same_summary(other, sim) for other in (run, single))
            sims.append(sim_wall), runs.append(run_wall), alone.append(alone_wall)
            equal.append(same and run['steps'] == sim['steps'])
            print(f'repeat {k + 1}: simulate {sim_wall:.1f} s, run {run_wall:.1f} s, simulate in one process '
                  f'{alone_wall:.1f} s, {run["steps"]} steps, summaries equal to 1e-9: {equal[-1]}')
    from knee_wear_core.bagio import open_bag
    period = float(open_bag(BAG).metadata['cycle_period_s'])
    bag_time = run['steps'] * period
    sim_wall, run_wall, alone_wall = statistics.median(sims), statistics.median(runs), statistics.median(alone)
    print(f'elements {sizes["elements"]} ({sizes["surfaces"]}), rays per frame {sizes["rays"]}, of which cast '
          f'(kept by the cull) {sizes["rays_cast"]:.0f}')
    print(f'real-time factor {bag_time / run_wall:.3f} (target >= 1), transport overhead {run_wall / sim_wall:.2f}, '
          f'in one process / run {alone_wall / run_wall:.2f}; machine reference {reference:.3f} s (a fixed Python loop)')
    steady = {}
    if longs:
        extra = statistics.median(longs) - run_wall
        steady = {'steady_state_real_time_factor': bag_time / extra if extra > 0 else float('nan'),
                  'run_20_steps_walls_s': longs}
        print(f'steady state: 10 more cycles take {extra:.2f} s, {steady["steady_state_real_time_factor"]:.2f} '
              'times real time')
    emit({**steady, 'real_time_factor': bag_time / run_wall, 'transport_overhead': run_wall / sim_wall,
          'in_process_over_run': alone_wall / run_wall, 'in_process_simulate_wall_s': alone_wall,
          'run_wall_s': run_wall, 'simulate_wall_s': sim_wall, 'bag_time_s': bag_time, 'steps': run['steps'],
          'elements_per_frame': sizes['elements'], 'rays_per_frame': sizes['rays'],
          'rays_cast_per_frame': sizes['rays_cast'],
          'summaries_equal': all(equal), 'repeats': args.repeats, 'rate': args.rate,
          'machine_reference_s': reference})


if __name__ == '__main__':
    main()
