"""The replay pipeline shared by the ROS nodes and `knee-sim simulate`: one config, one code path.

    config = PipelineConfig.from_mapping(params)         # the nodes' ROS parameters
    joint = build_joint(config)
    framer = make_framer(config, metadata)               # feed it samples, get AnalysisCycles
    cycle = analysis_to_cycle(config, analysis)
    contact = contact_cycle(joint, cycle)                # per surface: pressures, velocities
    damage = cycle_damage(joint, contact.arrays())       # what the wear node computes
    state = apply_step(state, damage, cycles_per_step(config, metadata, state.step))

The nodes run exactly these functions on the arrays that cross the wire, which is why
`knee-sim run` and `knee-sim simulate` give the same summary.
"""
from dataclasses import dataclass, field, fields

import numpy as np

from ..wear.cycle import Cycle
from ..errors import InputError, refuse_unknown, require
from ..bagio.framing import AnalysisCycle, CycleFramer
from ..joint.model import Joint, SurfaceFrames
from ..wear.sliding_velocity import sliding_velocity
from .parallel import DEFAULT_WORKERS, MAX_WORKERS
from . import experiment as experiments
from .experiment import Preset  # noqa: F401 (the pipeline's name for it)
from ..joint.simulation import CycleDamage, LoadedEntries, WearState, accumulate_cycle, apply_step, initial_state  # noqa: F401
from ..joint.schedule import DEFAULT_FIRST_STEP_CYCLES, DEFAULT_SCHEDULE, check_schedule, cycles_of_step
from ..geometry.transforms import invert
from ..wear.worn import DEFAULT_THRESHOLD_MM, surface_report

MODES = ('progressive', 'non-progressive')
CONTACT_MODES = ('load', 'kinematic')
PRESETS = experiments.SHORTHANDS
"""geometry values, each the shorthand of a shipped experiment file (data/experiments/)."""


@dataclass(frozen=True)
class PipelineConfig:
    """Every setting of a replay. Defaults: seed 004's DM study (load mode, 70/30, 1 Mc)."""

    geometry: str = 'dm'
    experiment: str = ''                 # an experiment file; '' = the shipped file of `geometry`
    grid_per_compartment: int = 50
    contact_mode: str = ''               # '' = the experiment's contact.mode
    pose_source: str = 'fluoroscopy'
    load_channel: str = ''               # '' = the experiment's contact.load_channel
    frames_per_cycle: int = 101
    cycle_period_s: float = 0.0          # 0: from the experiment metadata
    mode: str = 'progressive'
    steps: int = 10
    cycles: float = 0.0                  # 0: the cycles the experiment represents
    damage_threshold_mm: float = DEFAULT_THRESHOLD_MM
    contact_workers: int = DEFAULT_WORKERS  # processes solving a cycle's segments; 0 = in this process
    # the experiment's own material and loading unless set (sensitivity studies: knee-sim sweep)
    modulus_mpa: float = 0.0             # 0: the experiment file's (pf 1.5, dm 463)
    thickness_scale: float = 1.0
    wear_factor_mm3_nm: float = 0.0      # 0: the experiment file's k, mm^3/(N m)
    load_scale: float = 1.0
    pose_offset_x_mm: float = 0.0        # the opposing surface moved in the primary's frame (pose_offset)
    pose_offset_y_mm: float = 0.0
    pose_offset_z_mm: float = 0.0
    pose_offset_x_deg: float = 0.0
    pose_offset_y_deg: float = 0.0
    pose_offset_z_deg: float = 0.0
    step_schedule: str = DEFAULT_SCHEDULE  # equal or log (knee_wear_core.joint.schedule)
    first_step_cycles: float = DEFAULT_FIRST_STEP_CYCLES  # log schedule: cycles of the first step (at most N/S)

    def __post_init__(self):
        require(self.geometry in PRESETS, f'parameter geometry: {self.geometry!r} is not one of {sorted(PRESETS)}')
        require(self.contact_mode in ('', *CONTACT_MODES),
                f'parameter contact_mode: must be one of {CONTACT_MODES} (or empty: the experiment\'s)')
        require(self.pose_source in ('fluoroscopy', 'actuators'),
                f'parameter pose_source: must be fluoroscopy or actuators, got {self.pose_source!r}')
        require(self.mode in MODES, f'parameter mode: must be one of {MODES}, got {self.mode!r}')
        require(int(self.steps) == self.steps and self.steps >= 1, f'parameter steps: must be an integer >= 1, got {self.steps}')
        require(self.cycles == 0 or self.cycles >= 1, f'parameter cycles: must be >= 1 (or 0 for the bag\'s), got {self.cycles}')
        require(self.frames_per_cycle >= 2, 'parameter frames_per_cycle: must be >= 2')
        require(self.grid_per_compartment >= 4, 'parameter grid_per_compartment: must be >= 4')
        require(self.cycle_period_s >= 0, 'parameter cycle_period_s: must be >= 0')
        require(0 <= self.contact_workers <= MAX_WORKERS, f'parameter contact_workers: must lie in 0..{MAX_WORKERS}')
        for name in STUDY_PARAMETERS:
            low, high = PARAMETERS[name][1:]
            value = getattr(self, name)
            require(np.isfinite(value) and low <= value <= high,
                    f'parameter {name}: must lie in {low}..{high}, got {value}')
        require(self.thickness_scale > 0 and self.load_scale > 0,
                'parameters thickness_scale and load_scale: must be > 0')
        check_schedule(self.step_schedule, self.first_step_cycles)

    @classmethod
    def from_mapping(cls, values: dict) -> 'PipelineConfig':
        known = {f.name: f for f in fields(cls)}
        refuse_unknown(values, known, 'pipeline')
        typed = {}
        for name, value in values.items():
            kind = type(known[name].default)
            try:
                typed[name] = kind(value)
            except (TypeError, ValueError):
                raise InputError(f'parameter {name}: {value!r} is not a {kind.__name__}') from None
        return cls(**typed)

    @property
    def spec(self):
        """The experiment file (schema.Experiment), read once per process."""
        return experiments.load(self.experiment, self.geometry)

    @property
    def preset(self) -> Preset:
        return experiments.preset_of(self.spec)

    @property
    def load_mode(self) -> bool:
        return (self.contact_mode or self.spec.contact.mode) == 'load'

    @property
    def step_count(self) -> int:
        return 1 if self.mode == 'non-progressive' else int(self.steps)

    def build_joint(self, engine: str = 'embree') -> Joint:
        """The joint of these settings (build_joint): how a pool's workers, handed only the
        recipe, build the joint without the pool importing the pipeline."""
        return build_joint(self, engine)


PARAMETERS = {  # name: (description, low, high) for the nodes' declared parameters
    'geometry': ('shipped experiment: dm (DM TKR insert on femoral component), patellofemoral or lenhart2015 '
                 '(the natural knee)', None, None),
    'experiment': ('experiment file (YAML, docs/experiments.md); empty = the shipped one of geometry', None, None),
    'grid_per_compartment': ('N x N contact elements per compartment (seeds: 50)', 4, 400),
    'contact_mode': ('load: free DOFs balance the axial force; kinematic: the whole pose prescribed; '
                     'empty: the experiment\'s', None, None),
    'pose_source': ('fluoroscopy: the pose stream; actuators: Grood & Suntay joint coordinates', None, None),
    'load_channel': ('actuator channel holding the applied axial force (N) in load mode; empty: the '
                     'experiment\'s', None, None),
    'frames_per_cycle': ('analysis frames per cycle (seeds: 101)', 2, 10000),
    'cycle_period_s': ('cycle period in s; 0 = the experiment metadata cycle_period_s', 0.0, 1e4),
    'mode': ('progressive (S steps of N/S cycles, geometry worn each step) or non-progressive', None, None),
    'steps': ('S, the number of progressive steps', 1, 100000),
    'cycles': ('N, the cycles the simulation represents; 0 = the experiment metadata cycles_represented',
               0.0, 1e12),
    'damage_threshold_mm': ('damage depth above which an element counts as damaged area (mm)', 0.0, 10.0),
    'contact_workers': ('worker processes solving each cycle\'s contact segments side by side; 0 = in the '
                        'calling process. Results do not depend on it', 0, MAX_WORKERS),
    'modulus_mpa': ('elastic modulus E of every deformable layer in MPa; 0 = the experiment file\'s',
                    0.0, 1e6),
    'thickness_scale': ('factor on every layer thickness (1 = the experiment file\'s)', 0.0, 100.0),
    'wear_factor_mm3_nm': ('Archard wear factor k in mm^3/(N m) of every wearing surface; 0 = the experiment file\'s',
                           0.0, 1.0),
    'load_scale': ('factor on the applied axial force in load mode (1 = as recorded)', 0.0, 100.0),
    **{f'pose_offset_{axis}_{unit}': (f'{kind} of the opposing surface {how} the primary surface\'s {axis} axis '
                                      f'({unit}), applied to every pose; 0 = as recorded', -limit, limit)
       for axis in 'xyz' for unit, kind, how, limit in (('mm', 'translation', 'along', 100.0),
                                                         ('deg', 'rotation', 'about', 90.0))},
    'step_schedule': ('progressive step sizes: equal (N/S each) or log (a first step of first_step_cycles cycles, '
                      'then steps equal in log-cycles; creep is logarithmic in loaded time)', None, None),
    'first_step_cycles': ('log schedule: cycles of the first step (at most N/S), on the unworn geometry',
                          0.0, 1e12),
}
STUDY_PARAMETERS = ('modulus_mpa', 'thickness_scale', 'wear_factor_mm3_nm', 'load_scale',
                    *(f'pose_offset_{axis}_{unit}' for unit in ('mm', 'deg') for axis in 'xyz'))
JOINT_PARAMETERS = ('geometry', 'experiment', 'grid_per_compartment', 'modulus_mpa', 'thickness_scale',
                    'wear_factor_mm3_nm')


def contact_pool(config: PipelineConfig):
    """The config's worker processes (knee_wear_core.run.parallel), or None to solve in this process."""
    if config.contact_workers == 0:
        return None
    from .parallel import ContactPool
    return ContactPool(config.contact_workers, joint_recipe(config))


_BUILT = {}   # (recipe, engine) -> a joint as built, never handed out: copies of it are


def build_joint(config: PipelineConfig, engine: str = 'embree') -> Joint:
    """The config's joint, with no damage. Built once per process (elements are projected and
    measured by ray casting); every call gets its own copy (Joint.copy), so knee-sim run's
    contact and wear nodes do not pay for it twice."""
    from ..experiments.assemble import build_joint as assemble
    key = (joint_recipe(config), engine)
    if key not in _BUILT:
        spec = experiments.with_study_settings(config.spec, config.modulus_mpa or None, config.thickness_scale,
                                               config.wear_factor_mm3_nm or None)
        joint = assemble(spec, config.grid_per_compartment, engine)
        if engine == 'embree':
            joint.recipe = key[0]
        _BUILT[key] = joint
    return _BUILT[key].copy()


def joint_recipe(config: PipelineConfig) -> PipelineConfig:
    """The settings build_joint reads, the rest at their defaults: equal recipes, equal joints."""
    return PipelineConfig(**{name: getattr(config, name) for name in JOINT_PARAMETERS})


def total_cycles(config: PipelineConfig, metadata: dict) -> float:
    if config.cycles:
        return float(config.cycles)
    value = metadata.get('cycles_represented', config.spec.cycles_represented)
    require(value is not None, 'neither the experiment file nor the bag metadata gives cycles_represented; '
            'set parameter cycles')
    return float(value)


def cycles_per_step(config: PipelineConfig, metadata: dict, step: int = 0) -> float:
    """Cycles of the step taken from a state at `step` steps, by the config's step schedule."""
    return cycles_of_step(total_cycles(config, metadata), config.step_count, step, config.step_schedule,
                          config.first_step_cycles)


def period_s(config: PipelineConfig, metadata: dict) -> float:
    """The cycle period: the config's, else the experiment's metadata; the same for every node."""
    if config.cycle_period_s:
        return config.cycle_period_s
    value = metadata.get('cycle_period_s', config.spec.cycle_period_s)
    require(value is not None, 'neither the experiment file nor the bag metadata gives cycle_period_s; '
            'set parameter cycle_period_s')
    value = float(value)
    require(np.isfinite(value) and value > 0, f'experiment metadata cycle_period_s must be > 0, got {value}')
    return value


def make_framer(config: PipelineConfig, metadata: dict) -> CycleFramer:
    load = (config.load_channel or config.spec.contact.load_channel) if config.load_mode else None
    preset = config.preset
    require(config.pose_source == 'actuators' or preset.pose_topic is not None,
            f'experiment {config.spec.path}: the primary pair has no pose topic; set parameter pose_source to actuators')
    return CycleFramer(period_s(config, metadata), config.frames_per_cycle, config.pose_source, load,
                       joint_defaults=preset.joint_defaults,
                       pair_streams=[s.pair for s in experiments.pair_streams(config.spec)])


def analysis_to_cycle(config: PipelineConfig, analysis: AnalysisCycle) -> Cycle:
    poses = analysis.poses
    if config.preset.invert_pose and config.pose_source == 'fluoroscopy':
        poses = _inverted(poses)
    offset = pose_offset(config)
    if offset is not None:
        poses = offset @ poses
    force = analysis.axial_force_n
    if config.load_scale != 1.0 and force is not None:
        force = np.asarray(force) * config.load_scale
    pairs = None
    if analysis.pair_poses:
        inverted = {s.pair: s.invert_pose for s in experiments.pair_streams(config.spec)}
        pairs = {name: _inverted(p) if inverted[name] else p for name, p in analysis.pair_poses.items()}
    return Cycle(analysis.times_s, poses, force, f'cycle {analysis.index}', analysis.period_s, pairs)


def _inverted(poses) -> np.ndarray:
    return np.array([invert(p) for p in poses])


def pose_offset(config: PipelineConfig) -> np.ndarray | None:
    """The 4x4 that moves the opposing surface in the primary surface's frame (mm), or None.

    Rotation R = Rx Ry Rz about the primary surface's origin (the patella's ridge apex, the
    insert's origin), then the translation, as seed 000 perturbs the bone pose by +-1 mm / +-1 deg.
    It moves the primary pair only."""
    shift = [getattr(config, f'pose_offset_{axis}_mm') for axis in 'xyz']
    turn = [getattr(config, f'pose_offset_{axis}_deg') for axis in 'xyz']
    if not any(shift) and not any(turn):
        return None
    from ..geometry.transforms import pose_matrix
    return pose_matrix(shift, np.radians(turn))


@dataclass
class SurfaceContact:
    """One cycle on one wearing surface: what the contact node publishes frame by frame."""

    frames: SurfaceFrames
    sliding_velocity_mm_s: np.ndarray   # (F, n, 3)
    results: list = field(default_factory=list)


def contact_cycle(joint: Joint, cycle: Cycle, pool=None) -> dict[str, SurfaceContact]:
    """Contact at every frame on every wearing surface, with the sliding velocities where loaded.

    pool: a ContactPool (contact_pool) to solve the segments on; the results are the same."""
    return start_contact_cycle(joint, cycle, pool)()


def start_contact_cycle(joint: Joint, cycle: Cycle, pool=None, on_frames=None):
    """contact_cycle, begun on the pool; returns the call that finishes it (computes it all
    without a pool), so the caller can publish the previous cycle's outputs meanwhile.
    on_frames: given the first frames' per-element arrays while the pool solves the rest
    (run.streamed; perhaps never: the caller publishes what it was not given from the cycle)."""
    if pool is None or not joint.pool_solves(cycle):  # joint.paired in load mode: solved here
        return lambda: _with_velocities(joint, *joint.run_cycle_with_results(cycle))
    finish = pool.submit_cycle(joint, cycle, on_frames)
    return lambda: _with_velocities(joint, *finish())


def _with_velocities(joint: Joint, frames, results) -> dict[str, SurfaceContact]:
    out = {}
    for surface in joint.surfaces:
        f = frames[surface.name]
        velocity = f.sliding_velocity_mm_s
        if velocity is None:
            velocity = sliding_velocity(f.times_s, f.poses, f.target_points_mm, surface.elements.normals,
                                        f.period_s, where=f.pressure_mpa > 0)  # only loaded elements wear
        out[surface.name] = SurfaceContact(f, velocity, results[surface.name])
    return out


def cycle_damage(joint: Joint, arrays: dict[str, tuple], period: float) -> CycleDamage:
    """CycleDamage from per-surface (times_s, pressure_mpa (F, n), sliding_velocity_mm_s (F, n, 3)).

    This is all the wear node receives, and all simulate passes on, so both compute the same.
    """
    frames, velocities = {}, {}
    for name, (times_s, pressure, velocity) in arrays.items():
        frames[name] = SurfaceFrames(name, np.asarray(times_s, float), None, np.asarray(pressure, float), None,
                                     None, period)
        velocities[name] = np.asarray(velocity, float)
    return accumulate_cycle(joint.surfaces, frames, velocities=velocities)


def cycle_damage_of_entries(joint: Joint, entries: dict[str, tuple], period: float) -> CycleDamage:
    """cycle_damage from per-surface (times_s, frame, element, pressure_mpa, sliding_velocity_mm_s)
    of the loaded entries alone, as the wear node keeps the element clouds: the same numbers."""
    return accumulate_cycle(joint.surfaces, {name: LoadedEntries(np.asarray(times_s, float), *arrays, period)
                                             for name, (times_s, *arrays) in entries.items()})


def set_state(joint: Joint, state: WearState) -> None:
    joint.set_damage({name: (s.wear_depth_mm, s.creep_mm) for name, s in state.surfaces.items()})


def summary(config: PipelineConfig, joint: Joint, state: WearState, frames: int) -> dict:
    """summary.json: mode, steps (planned), steps_done, complete (every step done), cycles (so
    far), frames, and per surface and compartment the damage."""
    surfaces = {}
    for surface in joint.surfaces:
        s = state.surfaces[surface.name]
        report = surface_report(surface.elements, s.wear_depth_mm, s.creep_mm, config.damage_threshold_mm)
        entry = _summary_keys(report['total'])
        entry['compartments'] = {name: _summary_keys(r) for name, r in report.items() if name != 'total'}
        surfaces[surface.name] = entry
    return {'mode': config.mode, 'steps': config.step_count, 'steps_done': state.step,
            'complete': state.step >= config.step_count, 'cycles': state.cycles, 'frames': frames,
            'surfaces': surfaces}


def _summary_keys(damage) -> dict:
    return {'max_wear_depth_mm': damage.max_wear_depth_mm, 'max_creep_mm': damage.max_creep_mm,
            'max_damage_mm': damage.max_damage_mm, 'damaged_area_mm2': damage.damaged_area_mm2,
            'wear_volume_mm3': damage.wear_volume_mm3}


# ---------------------------------------------------------------- engines only (knee-sim simulate)

ACTUATOR_TOPIC = '/knee_sim/actuators'


def feed(framer: CycleFramer, topic: str, msg, streams: dict | None = None) -> list[AnalysisCycle]:
    """Give one decoded message to the framer (the contact node does the same with rclpy's).

    streams: pose topic -> framer stream (pose_streams); by default every pose is the primary's."""
    from ..bagio.samples import actuator_channels, pose_mm, stamp_ns
    t = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if topic == ACTUATOR_TOPIC:
        return framer.add_actuators(t, actuator_channels(msg.name, msg.position, msg.effort))
    tr, q = msg.transform.translation, msg.transform.rotation
    return framer.add_pose(t, pose_mm((tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w)), (streams or {}).get(topic, 'pose'))


def topics(config: PipelineConfig) -> list[str]:
    return [ACTUATOR_TOPIC, *pose_streams(config)]


def pose_streams(config: PipelineConfig) -> dict[str, str]:
    """Pose topic -> the framer stream it feeds: the primary pair's (unless posed by the actuators)
    and every other pair's."""
    from ..bagio.framing import POSE
    out = {config.preset.pose_topic: POSE} if config.pose_source == 'fluoroscopy' else {}
    for stream in experiments.pair_streams(config.spec):
        require(stream.topic not in out, f'experiment {config.spec.path}: pairs {stream.pair} and another '
                f'are posed by the same topic {stream.topic}')
        out[stream.topic] = stream.pair
    return out


def cycles_in_bag(bag, config: PipelineConfig) -> int:
    """Complete analysis cycles in one pass of the bag (knee-sim run loops the replay to get S).

    Framing depends on the samples' times alone, so only their header stamps are read."""
    from ..bagio.cdr import header_stamp_ns
    from ..bagio.framing import ACTUATORS
    framer = make_framer(config, bag.metadata)
    framer.count_only = True
    count = 0
    streams = pose_streams(config)
    for raw in bag.messages(topics(config)):
        stream = ACTUATORS if raw.channel.topic == ACTUATOR_TOPIC else streams[raw.channel.topic]
        count += len(framer.add_stamp(stream, header_stamp_ns(raw.data)))
    return count


@dataclass
class Outcome:
    state: WearState
    frames: int
    cycle_summaries: list = field(default_factory=list)   # per analysed cycle: per surface, per frame dicts

    def add(self, state: WearState, contact: dict, config: PipelineConfig) -> None:
        """One more step (simulate_steps' yield)."""
        self.state = state
        self.frames += config.frames_per_cycle
        self.cycle_summaries.append(cycle_summary(contact))


def simulate_bag(bag, config: PipelineConfig, joint: Joint | None = None, progress=None, pool=None) -> Outcome:
    """The replay on the engines alone: the bag's cycles, looped until the steps are done."""
    joint = joint or build_joint(config)
    outcome = Outcome(initial_state(joint), 0)
    for state, contact in simulate_steps(bag, config, joint, pool):
        outcome.add(state, contact, config)
        if progress:
            progress(state.step, config.step_count)
    return outcome


def simulate_steps(bag, config: PipelineConfig, joint: Joint, pool=None, state: WearState | None = None):
    """Yields (state, contact) after each step, from state (default: unworn). A resumed state
    of k steps skips the bag's first k cycles unsolved: step k + 1 analyses cycle k, as it did
    in the uninterrupted run."""
    framer = make_framer(config, bag.metadata)
    streams = pose_streams(config)
    period = framer.period_ns / 1e9
    state = state or initial_state(joint)
    first = state.step
    messages = [(raw.channel.topic, msg) for raw, msg in bag.decoded_messages(topics(config))]  # decoded once
    while state.step < config.step_count:
        produced = 0
        for topic, msg in messages:
            if state.step >= config.step_count:
                break
            for analysis in feed(framer, topic, msg, streams):
                produced += 1
                if analysis.index < first or analysis.index >= config.step_count:
                    continue
                set_state(joint, state)
                contact = contact_cycle(joint, analysis_to_cycle(config, analysis), pool)
                damage = cycle_damage(joint, contact_arrays(contact), period)
                state = apply_step(state, damage, cycles_per_step(config, bag.metadata, state.step))
                yield state, contact
        require(produced > 0, f'{bag.path}: holds no complete cycle of {period} s')


def contact_arrays(contact: dict[str, SurfaceContact]) -> dict[str, tuple]:
    return {name: (c.frames.times_s, c.frames.pressure_mpa, c.sliding_velocity_mm_s) for name, c in contact.items()}


def cycle_summary(contact: dict[str, SurfaceContact]) -> dict:
    """Force, area and peak pressure over the cycle, per surface (for the plots)."""
    from .frames import surface_frames
    return {name: {'time_s': c.frames.times_s.tolist(),
                   'frames': surface_frames(c.frames.times_s, c.results),
                   'force_n': [r.summary.total_force_n for r in c.results],
                   'contact_area_mm2': [r.summary.contact_area_mm2 for r in c.results],
                   'peak_pressure_mpa': [r.summary.peak_pressure_mpa for r in c.results],
                   'peak_pressure_map_mpa': np.max(c.frames.pressure_mpa, axis=0)}
            for name, c in contact.items()}
