"""`knee-sim bag import KIND FILE --out BAG`: a lab's recording as a bag that obeys docs/streams.md.

    knee-sim bag import poses POSES.csv --out BAG [--rotation-order xyz] [--translation-unit mm] ...
    knee-sim bag import channels LOG.csv --out BAG [--unit 'Flexion=deg'] [--rename 'Flexion=flexion']
    knee-sim bag import opensim MOTION.mot --out BAG [--model MODEL.osim]
        --pose /knee_sim/fluoroscopy=tibia_proximal_r:femur_distal_r [--pose TOPIC=PARENT:CHILD ...]

Units and columns not given are read from the CSV header (`tx [mm]`, `flexion [deg]`); metadata
given as --meta KEY=VALUE (VALUE parsed as JSON where it is JSON: numbers, lists).
"""
import json
from pathlib import Path

from knee_wear_core.errors import require


def configure(sub) -> None:
    parser = sub.add_parser('import', help="turn a lab's recording (pose CSV, channel log, OpenSim motion) into a bag")
    kinds = parser.add_subparsers(dest='kind', metavar='KIND', required=True)
    poses = _common(kinds.add_parser('poses', help='CSV of 6-DOF poses -> TransformStamped'))
    poses.add_argument('--translation', nargs=3, metavar='COL', default=['tx', 'ty', 'tz'])
    poses.add_argument('--rotation', nargs='+', metavar='COL', help='3 angle columns or 4 quaternion columns (x y z w)')
    poses.add_argument('--translation-unit', help='m, mm, cm (default: from the header)')
    poses.add_argument('--rotation-unit', help='rad or deg (default: from the header)')
    poses.add_argument('--rotation-order', help='body-fixed axis order, e.g. xyz = Rx Ry Rz')
    poses.add_argument('--topic', default='/knee_sim/fluoroscopy')
    poses.add_argument('--parent-frame')
    poses.add_argument('--child-frame')
    channels = _common(kinds.add_parser('channels', help='channel log CSV -> JointState on /knee_sim/actuators'))
    channels.add_argument('--unit', nargs='+', default=[], metavar='COL=UNIT', help='units the header lacks')
    channels.add_argument('--rename', nargs='+', default=[], metavar='COL=NAME', help="the contract's channel names")
    opensim = _common(kinds.add_parser('opensim', help='.mot/.sto of coordinates + .osim -> body poses'), time=False)
    opensim.add_argument('--model', help='the .osim file (default: the one beside the motion)')
    opensim.add_argument('--pose', nargs='+', required=True, metavar='TOPIC=PARENT:CHILD',
                         help='child body in the parent body frame on TOPIC')
    opensim.add_argument('--start', type=float, help='first time (s) of the motion to import')
    opensim.add_argument('--stop', type=float, help='last time (s)')


def _common(parser, time: bool = True):
    parser.add_argument('file', metavar='FILE')
    parser.add_argument('--out', required=True, metavar='BAG', help='new bag directory (must not exist)')
    parser.add_argument('--meta', nargs='+', default=[], metavar='KEY=VALUE', help='experiment metadata')
    if time:
        parser.add_argument('--time', default='time', metavar='COL', help='time column (default: time)')
        parser.add_argument('--time-unit', help='s or ms (default: from the header)')
    return parser


def pairs(items: list[str], option: str) -> dict[str, str]:
    """KEY=VALUE options as a dict; anything else is refused, naming the option."""
    bad = [item for item in items if '=' not in item]
    require(not bad, f'{option}: expected KEY=VALUE, got {", ".join(bad)}')
    return dict(item.split('=', 1) for item in items)


def _metadata(items: list[str]) -> dict:
    def value(text):
        try:
            return json.loads(text)
        except ValueError:
            return text
    return {key: value(text) for key, text in pairs(items, '--meta').items()}


def run(args) -> int:
    from knee_wear_core.bagio import open_bag
    out = Path(args.out)
    require(not out.exists() or not any(out.iterdir()), f'--out {out}: exists and is not empty; choose a new folder')
    path = {'poses': _poses, 'channels': _channels, 'opensim': _opensim}[args.kind](args, _metadata(args.meta))
    print(f'wrote {path}: {open_bag(path).message_count} messages')
    return 0


def _poses(args, metadata) -> Path:
    from knee_wear_core.bagio.importers import PoseColumns, import_pose_csv
    columns = PoseColumns(args.time, tuple(args.translation), tuple(args.rotation) if args.rotation else None,
                          args.time_unit, args.translation_unit, args.rotation_unit, args.rotation_order, args.topic,
                          args.parent_frame, args.child_frame)
    return import_pose_csv(args.file, args.out, columns, metadata)


def _channels(args, metadata) -> Path:
    from knee_wear_core.bagio.importers import import_channel_log
    return import_channel_log(args.file, args.out, args.time, pairs(args.unit, '--unit'),
                              pairs(args.rename, '--rename'), args.time_unit, metadata)


def _opensim(args, metadata) -> Path:
    from knee_wear_core.bagio.importers import BodyPair, import_opensim_motion
    chosen = []
    for topic, bodies in pairs(args.pose, '--pose').items():
        parent, colon, child = bodies.partition(':')
        require(bool(colon and parent and child), f'--pose {topic}={bodies}: expected TOPIC=PARENT_BODY:CHILD_BODY')
        chosen.append(BodyPair(topic, parent, child))
    return import_opensim_motion(args.file, args.out, chosen, args.model, args.start, args.stop, metadata)
