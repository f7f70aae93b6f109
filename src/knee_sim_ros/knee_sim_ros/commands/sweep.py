"""`knee-sim sweep`: a sensitivity study, each run `knee-sim simulate`'s pipeline on a dask worker.

The nominal run is the bag with its parameters (as `knee-sim simulate` would take them); each
--vary NAME=V1,V2 changes one parameter at a time (or every combination, --grid). Runs are kept
in DIR, one folder each, so the same command started again goes on where it stopped."""
import argparse
import json
import sys
import time

from knee_wear_core.errors import InputError


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', metavar='BAG', nargs='?', help='bag directory or .mcap (default: the DM fluoroscopy gait)')
    parser.add_argument('--params', metavar='FILE', help='ROS 2 parameter file of the nominal run')
    parser.add_argument('--experiment', metavar='FILE', help='experiment file of the nominal run (docs/experiments.md; '
                        'default: the one the bag names, else the shipped one of parameter geometry)')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='change one parameter of the nominal run (repeatable)')
    parser.add_argument('--vary', action='append', default=[], metavar='NAME=LIST', required=True,
                        help='a parameter and its values, comma separated (repeatable), e.g. '
                             '--vary pose_offset_x_mm=-1,1 --vary modulus_mpa=1.0,2.0')
    layout = parser.add_mutually_exclusive_group()
    layout.add_argument('--one-at-a-time', dest='grid', action='store_false', help='each value alone (default)')
    layout.add_argument('--grid', dest='grid', action='store_true', help='every combination of the values')
    parser.set_defaults(grid=False)
    parser.add_argument('--jobs', type=int, default=1, metavar='J', help='local worker processes (default 1)')
    parser.add_argument('--scheduler', metavar='ADDRESS', help='a running dask scheduler, e.g. tcp://127.0.0.1:8786')
    parser.add_argument('--out', metavar='DIR', required=True, help='the sweep folder (resumed if it exists)')


def run(args) -> int:
    from pathlib import Path

    from knee_wear_core.studies import cluster, plan, table

    from .progress import Progress
    from .setup import prepare
    if args.jobs < 1:
        raise InputError(f'--jobs must be >= 1, got {args.jobs}')
    _stop_on_signals()
    start = time.perf_counter()
    args.mode = args.steps = args.cycles = None
    job = prepare(args)
    base = _base(job.config)
    runs = plan.plan(base, plan.parse_vary(args.vary), args.grid)
    out = Path(args.out)
    _record(out, job.bag.path, base, runs, args)
    progress = Progress('sweep', len(runs), unit='run')
    try:
        with cluster.dask_client(args.jobs, args.scheduler) as client:
            outcome = cluster.run_sweep(runs, job.bag.path, base, out, client, progress.update, _say)
    except KeyboardInterrupt:
        progress.close()
        finished = sum(cluster.store.finished(out, r.name) for r in runs)
        _say(f'interrupted: {finished} of {len(runs)} runs finished in {out}; the same command resumes')
        raise
    progress.close()
    written = table.write_tables(table.rows(runs, out), out)
    wall = time.perf_counter() - start
    _update(out, {'last_wall_time_s': wall, 'last_stored': outcome.stored, 'skipped': outcome.skipped,
                  'failed': outcome.failed})
    print(f'{len(outcome.stored)} runs made, {len(outcome.skipped)} already finished, {len(outcome.failed)} failed; '
          f'{wall:.1f} s')
    for path in written:
        print(path)
    return 1 if outcome.failed else 0


def _stop_on_signals() -> None:
    """SIGINT and SIGTERM stop the sweep the same way (cluster closed, finished runs kept), also
    where a shell started the command in the background with SIGINT ignored."""
    import signal

    def stop(number, frame):
        raise KeyboardInterrupt(signal.Signals(number).name)

    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)


def _base(config) -> dict:
    from dataclasses import asdict
    values = asdict(config)
    values['contact_workers'] = 0
    return values


def _record(out, bag_path, base: dict, runs, args) -> None:
    """sweep.json: what the folder's runs are runs of; a folder of another study is refused."""
    path = out / 'sweep.json'
    record = {'bag': str(bag_path), 'base': base, 'grid': args.grid, 'vary': args.vary,
              'runs': [{'name': r.name, 'parameter': r.parameter, 'value': r.value,
                        'changes': [list(c) for c in r.changes]} for r in runs]}
    if path.exists():
        before = json.loads(path.read_text())
        if before.get('base') != base or before.get('bag') != str(bag_path):
            raise InputError(f'{path}: holds a sweep of another bag or nominal parameters; choose another --out')
        record = {**before, **record}
    out.mkdir(parents=True, exist_ok=True)
    _write(path, record)


def _update(out, values: dict) -> None:
    path = out / 'sweep.json'
    _write(path, {**json.loads(path.read_text()), **values})


def _write(path, data: dict) -> None:
    from knee_wear_core.run.report import write_json
    write_json(path, data)


def _say(text: str) -> None:
    sys.stderr.write(f'\n{text}\n')
    sys.stderr.flush()
