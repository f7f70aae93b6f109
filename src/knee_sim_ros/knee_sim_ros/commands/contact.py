"""`knee-sim contact`: static elastic-foundation solve of two meshes (no ROS).

This is what a user runs to sanity-check their own meshes, and what scripts call, so the
interface is fixed (issue 2). Pose: TARGET in CASTING's frame, mm and degrees, intrinsic x-y-z.
"""
import argparse

AXES = {'+x': (1, 0, 0), '-x': (-1, 0, 0), '+y': (0, 1, 0), '-y': (0, -1, 0), '+z': (0, 0, 1), '-z': (0, 0, -1)}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('casting', metavar='CASTING', help='surface that receives the pressure map (STL/PLY/OBJ)')
    parser.add_argument('target', metavar='TARGET', help='opposing surface (rigid unless a target thickness is given)')
    parser.add_argument('--modulus-mpa', type=float, required=True, help='Young modulus E of the layer (MPa)')
    parser.add_argument('--poisson', type=float, required=True, help='Poisson ratio v, in (-1, 0.5)')
    _thickness_options(parser, '', 'CASTING', required=True)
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
