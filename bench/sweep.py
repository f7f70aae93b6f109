"""Speed-up of `knee-sim sweep --jobs 2` over `--jobs 1` on a seed-000-shaped study.

The patellofemoral experiment, nominal progressive run, then one at a time: the trochlea's pose
+-1 mm and +-1 deg on x, y, z, E +-0.5 MPa, non-progressive. Each --jobs is timed as a whole
command (cluster start included) into a fresh folder; the ratio is the figure (a 2-core machine
shared with other work gives less than a quiet one).

    .venv/bin/python bench/sweep.py [--grid N] [--steps S] [--out DIR]
"""
import argparse
import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import emit

REPO = Path(__file__).resolve().parents[1]
VARY = [f'pose_offset_{axis}_{unit}=-1,1' for unit in ('mm', 'deg') for axis in 'xyz'] + \
       ['modulus_mpa=1.0,2.0', 'mode=non-progressive']


def study(out: Path, jobs: int, grid: int, steps: int) -> tuple[float, float]:
    """(wall s, CPU s of the command and every process it started)."""
    command = [str(Path(sys.executable).parent / 'knee-sim'), 'sweep', str(REPO / 'bags' / 'force5_patellofemoral'),
               '--set', f'grid_per_compartment={grid}', '--set', f'steps={steps}', '--jobs', str(jobs),
               '--out', str(out)]
    for item in VARY:
        command += ['--vary', item]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, stdout=subprocess.DEVNULL)
    if done.returncode not in (0, 1):   # 1: some run failed (reported; the others are in the table)
        raise SystemExit(f'sweep --jobs {jobs} ended with {done.returncode}')
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--grid', type=int, default=20)
    parser.add_argument('--steps', type=int, default=2)
    parser.add_argument('--out', help='keep the --jobs 2 sweep here (its table, for the note)')
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        serial, serial_cpu = study(Path(tmp) / 'jobs1', 1, args.grid, args.steps)
        parallel, parallel_cpu = study(Path(tmp) / 'jobs2', 2, args.grid, args.steps)
        record = json.loads((Path(tmp) / 'jobs2' / 'sweep.json').read_text())
        runs, failed = len(record['runs']), sorted(record['failed'])
        print((Path(tmp) / 'jobs2' / 'sweep_table.md').read_text())
        if args.out:
            shutil.copytree(Path(tmp) / 'jobs2', args.out, dirs_exist_ok=True)
    print(f'failed runs (reported by the sweep): {failed or "none"}')
    print(f'{runs} runs: --jobs 1 {serial:.1f} s, --jobs 2 {parallel:.1f} s, speed-up {serial / parallel:.2f}; '
          f'CPU {serial_cpu:.1f} s and {parallel_cpu:.1f} s (equal work: a shortfall is other load on the cores)')
    emit({'runs': runs, 'failed': failed, 'grid_per_compartment': args.grid, 'steps': args.steps, 'jobs1_s': round(serial, 2),
          'jobs2_s': round(parallel, 2), 'speedup': round(serial / parallel, 3), 'jobs1_cpu_s': round(serial_cpu, 2),
          'jobs2_cpu_s': round(parallel_cpu, 2), 'load_average_1min': round(os.getloadavg()[0], 2)})


if __name__ == '__main__':
    main()
