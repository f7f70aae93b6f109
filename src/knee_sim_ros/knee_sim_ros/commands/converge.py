"""`knee-sim simulate/run --converge`: the command repeated at rising refinement.

Each level is the command itself (its own outputs in OUT/levels/S<steps>_G<grid>/); the logic of
refining, judging and estimating the limit is knee_wear_core.run.convergence. OUT/summary.json is the
finest level's with a `convergence` section, and the finest level's other outputs are copied to OUT.
"""
import argparse
import json
import shutil
from pathlib import Path


def configure(parser: argparse.ArgumentParser) -> None:
    from knee_wear_core.run.convergence import DEFAULT_MAX_LEVELS, DEFAULT_TOLERANCE, REFINEMENTS
    group = parser.add_argument_group('convergence')
    group.add_argument('--converge', action='store_true',
                       help='repeat with S, 2S, 4S ... steps (or a finer grid) until every summary figure '
                            'changes by less than the tolerance; writes the sequences, observed order and '
                            'Richardson limit into summary.json')
    group.add_argument('--refine', choices=REFINEMENTS, default='steps',
                       help='what --converge refines: steps, grid (grid_per_compartment G, 2G, 4G) or both')
    group.add_argument('--tolerance', type=float, default=DEFAULT_TOLERANCE, metavar='T',
                       help=f'relative change that counts as converged (default {DEFAULT_TOLERANCE:g})')
    group.add_argument('--max-levels', type=int, default=DEFAULT_MAX_LEVELS, metavar='L',
                       help=f'most refinement levels run (>= 3, default {DEFAULT_MAX_LEVELS})')


def run(args, command) -> int:
    """Run `command` (the simulate or run module) at each level; 0 once written, converged or not
    (the summary and the report say which figures did not converge)."""
    from knee_wear_core.run.convergence import ConvergenceSettings, check_levels, converge, report_lines
    from knee_wear_core.errors import require
    from knee_wear_core.run.report import write_json

    from .setup import prepare
    settings = ConvergenceSettings(args.refine, args.tolerance, args.max_levels)
    config = prepare(args).config
    check_levels(config, settings)
    out = Path(args.out)

    def run_level(refined) -> dict:
        level_out = out / 'levels' / f'S{refined.step_count}_G{refined.grid_per_compartment}'
        level_args = argparse.Namespace(**{**vars(args), 'converge': False, 'out': str(level_out),
                                           'steps': refined.steps,
                                           'set': [*args.set, f'grid_per_compartment={refined.grid_per_compartment}']})
        code = command.run(level_args)
        require(code == 0, f'converge: the level of {refined.step_count} steps, grid {refined.grid_per_compartment} '
                           f'ended with {code}; nothing converged is written')
        return json.loads((level_out / 'summary.json').read_text())

    def announce(level, refined):
        print(f'converge: level {level + 1}/{settings.max_levels}: {refined.step_count} steps, '
              f'grid {refined.grid_per_compartment}', flush=True)

    record, summary, finest = converge(run_level, config, settings, announce)
    finest_out = out / 'levels' / f'S{finest.step_count}_G{finest.grid_per_compartment}'
    for path in sorted(finest_out.iterdir()):
        if path.is_file() and path.name != 'summary.json':
            shutil.copy2(path, out / path.name)
    summary['convergence'] = record.as_dict()
    write_json(out / 'summary.json', summary)
    for line in report_lines(record):
        print(line)
    print(out / 'summary.json')
    return 0
