"""What `knee-sim run` and `knee-sim simulate` share: the bag, the parameters, the pipeline config."""
from dataclasses import dataclass, fields
from pathlib import Path

from knee_wear_core.run import pipeline
from knee_wear_core.bagio import open_bag
from knee_wear_core.errors import InputError

from ..parameters import files as params_file
from ..parameters import nodes as node_parameters
from ..parameters.defaults import DEFAULT_BAG, shipped

CONFIG_BY_GEOMETRY = {'dm': 'dm_tkr.yaml', 'patellofemoral': 'patellofemoral.yaml'}


@dataclass
class Job:
    bag: object
    config: pipeline.PipelineConfig
    node_parameters: dict        # node name -> parameters for it (pipeline and its own)
    out: Path

    @property
    def joint(self):
        """The engines' joint, built on first use (knee-sim run's nodes build their own)."""
        if not hasattr(self, '_joint'):
            self._joint = pipeline.build_joint(self.config)
        return self._joint


def prepare(args) -> Job:
    """The job of these arguments; a misspelt parameter or an output folder that cannot be
    written is refused here, before any work."""
    out = writable_folder(args.out)
    if getattr(args, 'vtp', None):
        writable_folder(args.vtp)
    overrides = _overrides(args)
    node_parameters.check_set([item.partition('=')[0] for item in args.set])
    bag = open_bag(args.bag or shipped('bags', DEFAULT_BAG))
    experiment = _experiment(args, bag)
    if args.params:
        data = params_file.load(args.params)
        node_parameters.check_file(data, args.params)
    elif experiment:  # a lab's own experiment: the pipeline's defaults, unless a parameter file says
        data = {}
    else:
        data = params_file.load(shipped('config', _default_config(bag)))
    values = params_file.for_node(data, 'contact_node')
    values.update(overrides)
    if experiment:
        values['experiment'] = experiment
    known = {f.name for f in fields(pipeline.PipelineConfig)}
    if not args.params:
        values['pose_source'] = _pose_source(bag, {k: v for k, v in values.items() if k in known})
    config = pipeline.PipelineConfig.from_mapping({k: v for k, v in values.items() if k in known})
    check_recorded_meshes(bag, config)
    nodes = {name: node_parameters.own(name, {**params_file.for_node(data, name),
                                              **{k: getattr(config, k) for k in known}})
             for name in ('replay_node', 'contact_node', 'wear_node')}
    return Job(bag, config, nodes, out)


def writable_folder(folder) -> Path:
    """The output folder, made if need be, once a file could be written in it; else the reason
    in one line (InputError), before any work starts."""
    import os
    import tempfile
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
        descriptor, probe = tempfile.mkstemp(dir=path, prefix='.knee-sim-probe-')
        os.close(descriptor)
        os.unlink(probe)
    except OSError as error:
        raise InputError(f'--out {folder}: cannot write there ({error.strerror or error})') from None
    return path


def _default_config(bag) -> str:
    geometry = bag.metadata.get('geometry_preset', 'dm')
    if geometry not in CONFIG_BY_GEOMETRY:
        raise InputError(f'{bag.path}: metadata geometry_preset {geometry!r} has no shipped config; pass --params')
    if geometry == 'dm' and not _has(bag, pipeline.PipelineConfig(geometry='dm').preset.pose_topic):
        return 'dm_simulator.yaml'
    return CONFIG_BY_GEOMETRY[geometry]


def _has(bag, topic: str) -> bool:
    return any(c.topic == topic for c in bag.channels)


def _pose_source(bag, values: dict) -> str:
    preset = pipeline.PipelineConfig.from_mapping(values).preset
    return 'fluoroscopy' if preset.pose_topic and _has(bag, preset.pose_topic) else 'actuators'


def _experiment(args, bag) -> str:
    """--experiment, else the file the bag's metadata names (relative to the bag, or a shipped
    experiment by its name), else '' (geometry)."""
    if getattr(args, 'experiment', None):
        return str(Path(args.experiment).resolve())
    recorded = bag.metadata.get('experiment') if isinstance(bag.metadata.get('experiment'), dict) else {}
    if recorded.get('shipped'):
        from knee_wear_core.experiments.generate import shipped_experiment
        return str(shipped_experiment(str(recorded['shipped'])))
    named = recorded.get('file')
    if not named:
        return ''
    folder = Path(bag.path) if Path(bag.path).is_dir() else Path(bag.path).parent
    return str((folder / named).resolve())


def check_recorded_meshes(bag, config) -> None:
    """Refuse to replay a bag on meshes other than those its metadata recorded (experiment.mesh_sha256)."""
    recorded = bag.metadata.get('experiment')
    if isinstance(recorded, dict) and recorded.get('mesh_sha256'):
        from knee_wear_core.experiments.assemble import check_meshes
        check_meshes(config.spec, recorded['mesh_sha256'])


def _overrides(args) -> dict:
    out = {}
    for key in ('mode', 'steps', 'cycles'):
        if getattr(args, key) is not None:
            out[key] = getattr(args, key)
    for item in args.set:
        name, sep, text = item.partition('=')
        if not sep:
            raise InputError(f'--set {item!r}: expected NAME=VALUE')
        out[name] = _value(text)
    return out


def _value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text
