"""`knee-sim simulate`: the replay pipeline on the engines alone, no ROS transport.

Same options and outputs as `knee-sim run`; the two must agree to 1e-9 relative.
"""
import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', metavar='BAG', nargs='?', help='bag directory or .mcap (default: the DM fluoroscopy gait)')
    parser.add_argument('--params', metavar='FILE', help='ROS 2 parameter file (default: by the bag\'s geometry)')
    parser.add_argument('--out', metavar='DIR', default='out', help='output directory (default: out)')
    parser.add_argument('--mode', choices=('progressive', 'non-progressive'), help='simulation mode')
    parser.add_argument('--steps', type=int, metavar='S', help='progressive steps')
    parser.add_argument('--cycles', type=float, metavar='N', help='cycles the simulation represents')
    parser.add_argument('--rate', type=float, metavar='R', default=1.0, help=argparse.SUPPRESS)
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override one pipeline parameter (repeatable), e.g. --set grid_per_compartment=30')


def run(args) -> int:
    import time
    start = time.perf_counter()
    from knee_wear_core.run import pipeline  # noqa: F401 (studies: what build_joint and the workers use)
    from knee_wear_core.experiments import studies  # noqa: F401
    from knee_wear_core.run.report import write_outputs

    from .workers import EarlyPool
    with EarlyPool(args) as early:  # after those imports: forked, the workers share them
        from ..nodes.entry import freeze_heap
        from .progress import Progress
        from .setup import prepare
        job = prepare(args)
        pool = early.match(job.config)
        progress = Progress('simulate', job.config.step_count)
        freeze_heap()
        try:
            outcome = pipeline.simulate_bag(job.bag, job.config, job.joint, progress.update, pool)
        finally:
            progress.close()
        summary = pipeline.summary(job.config, job.joint, outcome.state, outcome.frames)
        summary['wall_time_s'] = time.perf_counter() - start
        curves = outcome.cycle_summaries[-1] if outcome.cycle_summaries else None
        written = write_outputs(job.out, job.joint, outcome.state, summary, curves, pool)
        from knee_wear_core.studies.execute import PARAMETERS, parameters_json
        (job.out / PARAMETERS).write_bytes(parameters_json(job.bag.path, job.config))
        written.append(job.out / PARAMETERS)
    for path in written:
        print(path)
    return 0
