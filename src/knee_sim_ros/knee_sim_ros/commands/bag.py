"""`knee-sim bag`: make the shipped experiment bags, inspect a bag, check it against the contract.

    knee-sim bag make [--out bags/] [--only NAME ...]   regenerate (byte for byte) from data/
    knee-sim bag info BAG [--json]                      what `ros2 bag info` prints, + rate, metadata
    knee-sim bag check BAG [--require TOPIC ...]        the contract checks the replay runs first
    knee-sim bag import KIND FILE --out BAG             a lab's pose CSV, channel log or OpenSim motion

No ROS import: bags are read and written by knee_wear_core.bagio.
"""
import argparse

from . import bag_import


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest='action', metavar='ACTION', required=True)
    make = sub.add_parser('make', help='regenerate the shipped bags from the data in the package')
    make.add_argument('--out', default='bags', help='directory that receives one folder per bag (default bags/)')
    make.add_argument('--only', nargs='+', metavar='NAME', help='only these bags')
    info = sub.add_parser('info', help='summary of a bag directory or .mcap file')
    info.add_argument('bag', metavar='BAG')
    info.add_argument('--json', action='store_true', help='print one JSON object')
    check = sub.add_parser('check', help='verify a bag against the stream contract (docs/streams.md)')
    check.add_argument('bag', metavar='BAG')
    check.add_argument('--require', nargs='+', metavar='TOPIC', default=None, help='topics that must be present')
    bag_import.configure(sub)


def run(args) -> int:
    return {'make': _make, 'info': _info, 'check': _check, 'import': bag_import.run}[args.action](args)


def _make(args) -> int:
    from knee_wear_core.bagio import open_bag
    from knee_wear_core.bagio.info import format_size
    from knee_wear_core.experiments.bags import make_bags
    for path in make_bags(args.out, args.only):
        bag = open_bag(path)
        print(f'wrote {path}: {bag.message_count} messages, {format_size(bag.size_bytes)}')
    return 0


def _info(args) -> int:
    import json

    from knee_wear_core.bagio import format_info, open_bag
    info = open_bag(args.bag).info()
    print(json.dumps(info, indent=2) if args.json else format_info(info), end='\n' if args.json else '')
    return 0


def _check(args) -> int:
    import warnings

    from knee_wear_core.bagio import open_bag
    from knee_wear_core.bagio.check import check_experiment
    with warnings.catch_warnings():
        warnings.simplefilter('ignore')
        experiment = check_experiment(open_bag(args.bag), args.require)
    streams = [] if experiment.actuators is None else [
        f'actuators: {len(experiment.actuators.times_ns)} samples of {", ".join(experiment.actuators.names)}']
    streams += [f'{topic}: {len(p.times_ns)} poses of {p.child_frame} in {p.parent_frame}'
                for topic, p in experiment.poses.items()]
    print(f'{args.bag}: ok\n  ' + '\n  '.join(streams))
    return 0
