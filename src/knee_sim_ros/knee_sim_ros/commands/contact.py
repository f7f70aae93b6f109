"""`knee-sim contact`: static elastic-foundation solve of two meshes, or one frame of an experiment (no ROS).

This is what a user runs to sanity-check their own meshes, and what scripts call, so the
interface is fixed (issue 2). Pose: TARGET in CASTING's frame, mm and degrees, intrinsic x-y-z.
With --experiment FILE BAG --time T: the experiment's contact at bag time T (knee_wear_core.run.frame),
one report per surface.
"""
import argparse

AXES = {'+x': (1, 0, 0), '-x': (-1, 0, 0), '+y': (0, 1, 0), '-y': (0, -1, 0), '+z': (0, 0, 1), '-z': (0, 0, -1)}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('casting', metavar='CASTING', nargs='?',
                        help='surface that receives the pressure map (STL/PLY/OBJ); with --experiment: the BAG')
    parser.add_argument('target', metavar='TARGET', nargs='?',
                        help='opposing surface (rigid unless a target thickness is given)')
    parser.add_argument('--experiment', metavar='FILE', help='solve this experiment file at --time T of the bag '
                        'given as the only positional argument (docs/experiments.md)')
    parser.add_argument('--time', type=float, metavar='T', help='with --experiment: seconds from the bag\'s start')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='with --experiment: a pipeline parameter, e.g. --set grid_per_compartment=30')
    parser.add_argument('--modulus-mpa', type=float, help='Young modulus E of the layer (MPa)')
    parser.add_argument('--poisson', type=float, help='Poisson ratio v, in (-1, 0.5)')
    _thickness_options(parser, '', 'CASTING', required=False)
    _thickness_options(parser, 'target-', 'TARGET', required=False)
    parser.add_argument('--law', choices=('linear', 'nonlinear'), default='linear', help='EF pressure law')
    parser.add_argument('--pose', type=float, nargs=6, metavar=('X', 'Y', 'Z', 'RX', 'RY', 'RZ'),
                        default=[0, 0, 0, 0, 0, 0], help='TARGET pose in CASTING frame: mm, deg, intrinsic x-y-z')
    parser.add_argument('--axial-force-n', type=float, help='solve the superior-inferior offset for this axial force (N)')
    parser.add_argument('--free', default='si', help='free DOFs in load mode, comma-separated from si,vv,ml (default si)')
    parser.add_argument('--medial-fraction', type=float, help='with vv free: share of the axial force on the medial side')
    parser.add_argument('--medial-axis', choices=(*AXES, 'none'), default='-z',
                        help='direction of the medial compartment in CASTING frame (default -z: DM right knee)')
    parser.add_argument('--grid', type=int, metavar='N', help='N x N grid elements per compartment instead of triangles')
    parser.add_argument('--mesh-units', choices=('m', 'mm'), default='m', help='units of the mesh files (default m)')
    parser.add_argument('--engine', choices=('embree', 'trimesh'), default='embree', help=argparse.SUPPRESS)
    parser.add_argument('--elements', metavar='OUT.npz', help='write the per-element arrays')
    parser.add_argument('--json', action='store_true', help='print one JSON object')
    parser.add_argument('--vtp', metavar='DIR', help='with --experiment: write the frame\'s per-triangle maps as VTP')


def _thickness_options(parser, prefix: str, what: str, required: bool) -> None:
    group = parser.add_mutually_exclusive_group(required=required)
    group.add_argument(f'--{prefix}thickness-mm', type=float, help=f'uniform layer thickness of {what} (mm)')
    group.add_argument(f'--{prefix}thickness-file', metavar='H.npy',
                       help=f'one thickness per {what} triangle, in the mesh units')
    group.add_argument(f'--{prefix}thickness-from', metavar='BONE', help=f'bone/backing mesh under {what}')
    parser.add_argument(f'--{prefix}thickness-method', choices=('closest', 'normal'), default='closest',
                        help='with --thickness-from: closest point (seed 000) or along the inward normal')


def run(args) -> int:
    import json

    if args.experiment:
        return _experiment_frame(args)
    _require_two_mesh_options(args)
    from knee_wear_core.contact.static_solve import StaticCase, solve_static
    case = StaticCase(
        casting=args.casting, target=args.target, modulus_mpa=args.modulus_mpa, poisson=args.poisson,
        thickness=_thickness_source(args, ''), target_thickness=_thickness_source(args, 'target_'),
        law=args.law, pose=tuple(args.pose), axial_force_n=args.axial_force_n,
        free=tuple(s.strip() for s in args.free.split(',') if s.strip()), medial_fraction=args.medial_fraction,
        medial_axis=None if args.medial_axis == 'none' else AXES[args.medial_axis],
        grid=args.grid, mesh_units=args.mesh_units, engine=args.engine)
    outcome = solve_static(case, elements_path=args.elements)
    if args.json:
        print(json.dumps(outcome.report))
    else:
        print(outcome.text())
    return 0


def _thickness_source(args, prefix: str):
    """('uniform', mm) | ('file', path) | ('from', path, method) | None."""
    value = getattr(args, f'{prefix}thickness_mm')
    if value is not None:
        return ('uniform', value)
    if getattr(args, f'{prefix}thickness_file') is not None:
        return ('file', getattr(args, f'{prefix}thickness_file'))
    if getattr(args, f'{prefix}thickness_from') is not None:
        return ('from', getattr(args, f'{prefix}thickness_from'), getattr(args, f'{prefix}thickness_method'))
    return None


def _require_two_mesh_options(args) -> None:
    from knee_wear_core.errors import InputError
    missing = [name for name, value in (('CASTING', args.casting), ('TARGET', args.target),
                                        ('--modulus-mpa', args.modulus_mpa), ('--poisson', args.poisson),
                                        ('--thickness-mm, --thickness-file or --thickness-from',
                                         _thickness_source(args, ''))) if value is None]
    if missing:
        raise InputError(f'the two-mesh form needs {", ".join(missing)} (or use --experiment FILE BAG --time T)')


def _experiment_frame(args) -> int:
    """One frame of an experiment: per surface the two-mesh form's report."""
    import json
    import sys
    from pathlib import Path

    from knee_wear_core.bagio import open_bag
    from knee_wear_core.errors import InputError
    from knee_wear_core.run.frame import frame_reports
    from knee_wear_core.run.pipeline import PipelineConfig

    from .setup import _overrides, _pose_source, check_recorded_meshes
    if args.casting is None or args.target is not None or args.time is None:
        raise InputError('--experiment FILE takes one BAG and --time T (seconds from the bag\'s start)')
    bag = open_bag(args.casting)
    values = {'experiment': str(Path(args.experiment).resolve()), 'contact_workers': 0}
    args.mode = args.steps = args.cycles = None
    values.update(_overrides(args))
    values.setdefault('pose_source', _pose_source(bag, values))
    config = PipelineConfig.from_mapping(values)
    check_recorded_meshes(bag, config)
    reports, results = frame_reports(bag, config, args.time)
    if args.vtp:
        from knee_wear_core.run.vtp_maps import write_frame
        from knee_wear_core.run.pipeline import build_joint
        for path in write_frame(args.vtp, build_joint(config), results):
            print(path, file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps({'time_s': args.time, 'surfaces': reports}))
    else:
        from knee_wear_core.contact.static_solve import StaticOutcome
        for name, result in results.items():
            print(f'{name}:')
            print('\n'.join('  ' + line for line in StaticOutcome(result, reports[name]).text().splitlines()))
    return 0
