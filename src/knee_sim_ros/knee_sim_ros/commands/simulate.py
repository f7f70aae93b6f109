"""`knee-sim simulate`: the replay pipeline on the engines alone, no ROS transport.

Same options and outputs as `knee-sim run`; the two must agree to 1e-9 relative.
"""
import argparse


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('bag', metavar='BAG', nargs='?', help='bag directory or .mcap (default: the DM fluoroscopy gait)')
    parser.add_argument('--params', metavar='FILE', help='ROS 2 parameter file (default: by the bag\'s geometry)')
    parser.add_argument('--experiment', metavar='FILE', help='experiment file (docs/experiments.md; default: the one '
                        'the bag\'s metadata names, else the shipped one of parameter geometry)')
    parser.add_argument('--out', metavar='DIR', default='out', help='output directory (default: out)')
    parser.add_argument('--mode', choices=('progressive', 'non-progressive'), help='simulation mode')
    parser.add_argument('--steps', type=int, metavar='S', help='progressive steps')
    parser.add_argument('--cycles', type=float, metavar='N', help='cycles the simulation represents')
    parser.add_argument('--rate', type=float, metavar='R', default=1.0, help=argparse.SUPPRESS)
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override one pipeline parameter (repeatable), e.g. --set grid_per_compartment=30')
    parser.add_argument('--vtp', metavar='DIR', help='write each wearing surface as VTP after each step (run: '
                        'after the last) with wear, creep, damage, thickness, the cycle\'s peak pressure (SI cell data)')
    from . import converge
    converge.configure(parser)
    from .outcome import configure as configure_outcome
    configure_outcome(parser)


def run(args) -> int:
    if args.converge:
        import sys

        from . import converge
        return converge.run(args, sys.modules[__name__])  # each level is this command once more
    from .outcome import Interrupted, StopRequests, interrupted_early
    with StopRequests() as stops:
        try:
            return _simulate(args, stops)
        except Interrupted as error:
            return interrupted_early('simulate', error)


def _simulate(args, stops) -> int:
    import time
    start = time.perf_counter()
    from knee_wear_core.run import checkpoint, pipeline  # noqa: F401 (studies: what build_joint and the workers use)
    from knee_wear_core.experiments import studies  # noqa: F401
    from knee_wear_core.run.report import start_triangulations, write_outputs
    from knee_wear_core.run.vtp_maps import write_step
    from knee_wear_core.joint.simulation import WornThrough, step_refused

    from . import outcome
    from .outcome import Interrupted
    from .workers import EarlyPool
    from .setup import prepare
    args = outcome.resumed(args)
    job = prepare(args)
    with EarlyPool(args) as early:  # after those imports: forked, the workers share them
        from ..nodes.entry import freeze_heap
        from .progress import Progress
        begun = outcome.begin(job, args)
        pool = early.match(job.config)
        triangulations = start_triangulations(job.joint, pool)   # on the painters, idle meanwhile
        progress = Progress('simulate', job.config.step_count)
        freeze_heap()
        steps = pipeline.Outcome(begun or pipeline.initial_state(job.joint), 0)
        steps.frames = steps.state.step * job.config.frames_per_cycle
        folder = checkpoint.state_path(job.out).parent
        if begun is not None:   # where the cycle before began its segments
            job.joint.last_free_dofs = checkpoint.load_free_dofs(folder, begun.step - 1)
        why, resumable = None, True
        try:
            for state, contact in pipeline.simulate_steps(job.bag, job.config, job.joint, pool, steps.state):
                stops.raising = False  # the step is done: it is kept whole
                steps.add(state, contact, job.config)
                if args.vtp:
                    write_step(args.vtp, job.joint, state, steps.cycle_summaries[-1])
                checkpoint.save_free_dofs(folder, state.step - 1, job.joint.last_free_dofs)
                checkpoint.save(state, checkpoint.state_path(job.out))
                progress.update(state.step)
                stops.raising = stops.signum is None
                if stops.signum is not None:
                    break
        except Interrupted:
            pass
        except outcome.LOST as error:
            why = str(error)
        except WornThrough as error:
            why, resumable = step_refused(steps.state.step + 1, error), False
        finally:
            stops.raising = False
            progress.close()
        summary = outcome.mark(pipeline.summary(job.config, job.joint, steps.state, steps.frames), why)
        summary['wall_time_s'] = time.perf_counter() - start
        if not summary['complete']:
            return outcome.report('simulate', job.out, summary, why, stops.signum, outcome.keep(job.out, summary),
                                  resumable)
        curves = steps.cycle_summaries[-1] if steps.cycle_summaries else None
        written = write_outputs(job.out, job.joint, steps.state, summary, curves, pool, triangulations=triangulations)
        from knee_wear_core.studies.execute import PARAMETERS, parameters_json
        (job.out / PARAMETERS).write_bytes(parameters_json(job.bag.path, job.config))
        written.append(job.out / PARAMETERS)
    for path in written:
        print(path)
    return outcome.report('simulate', job.out, summary, why, stops.signum, written)
