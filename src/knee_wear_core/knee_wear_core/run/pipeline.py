"""The replay pipeline shared by the ROS nodes and `knee-sim simulate`: one config, one code path.

    config = PipelineConfig.from_mapping(params)         # the nodes' ROS parameters
    joint = build_joint(config)
    framer = make_framer(config, metadata)               # feed it samples, get AnalysisCycles
    cycle = analysis_to_cycle(config, analysis)
    contact = contact_cycle(joint, cycle)                # per surface: pressures, velocities
    damage = cycle_damage(joint, contact.arrays())       # what the wear node computes
    state = apply_step(state, damage, cycles_per_step(config))

The nodes run exactly these functions on the arrays that cross the wire, which is why
`knee-sim run` and `knee-sim simulate` give the same summary.
"""
from dataclasses import dataclass, field, fields

import numpy as np

from ..wear.cycle import Cycle
from ..errors import InputError, require
from ..bagio.framing import AnalysisCycle, CycleFramer
from ..joint.model import Joint, SurfaceFrames
from ..wear.sliding_velocity import sliding_velocity
from .parallel import DEFAULT_WORKERS, MAX_WORKERS
from ..joint.simulation import CycleDamage, WearState, accumulate_cycle, apply_step, initial_state  # noqa: F401
from ..geometry.transforms import invert
from ..wear.worn import DEFAULT_THRESHOLD_MM, surface_report

MODES = ('progressive', 'non-progressive')
CONTACT_MODES = ('load', 'kinematic')


@dataclass(frozen=True)
class Preset:
    pose_topic: str
    invert_pose: bool           # the stream gives the casting in the target frame
    frames: tuple               # (parent, child) frame ids of the casting and target surfaces
    cycles: float
    joint_defaults: dict


PRESETS = {
    # DM: the femoral origin sits about 42 mm above the insert's (fluoroscopy ytrans 41.5-42.2 mm)
    'dm': Preset('/knee_sim/fluoroscopy', False, ('tibial_insert', 'femoral_component'), 1_000_000,
                 {'si_translation': 0.042}),
    'patellofemoral': Preset('/knee_sim/fluoroscopy/patella', True, ('patella', 'femoral_component'), 375_000, {}),
}


@dataclass(frozen=True)
class PipelineConfig:
    """Every setting of a replay. Defaults: seed 004's DM study (load mode, 70/30, 1 Mc)."""

    geometry: str = 'dm'
    grid_per_compartment: int = 50
    contact_mode: str = 'load'
    pose_source: str = 'fluoroscopy'
    load_channel: str = 'axial_force'
    frames_per_cycle: int = 101
    cycle_period_s: float = 0.0          # 0: from the experiment metadata
    mode: str = 'progressive'
    steps: int = 10
    cycles: float = 0.0                  # 0: the cycles the experiment represents
    damage_threshold_mm: float = DEFAULT_THRESHOLD_MM
    contact_workers: int = DEFAULT_WORKERS  # processes solving a cycle's segments; 0 = in this process
    # the study's own material and loading unless set (sensitivity studies: knee-sim sweep)
    modulus_mpa: float = 0.0             # 0: the study's (pf 1.5, dm 463)
    thickness_scale: float = 1.0
    wear_factor_mm3_nm: float = 0.0      # 0: the study's k, mm^3/(N m)
    load_scale: float = 1.0
    pose_offset_x_mm: float = 0.0        # the opposing surface moved in the primary's frame (pose_offset)
    pose_offset_y_mm: float = 0.0
    pose_offset_z_mm: float = 0.0
    pose_offset_x_deg: float = 0.0
    pose_offset_y_deg: float = 0.0
    pose_offset_z_deg: float = 0.0

    def __post_init__(self):
        require(self.geometry in PRESETS, f'parameter geometry: {self.geometry!r} is not one of {sorted(PRESETS)}')
        require(self.contact_mode in CONTACT_MODES, f'parameter contact_mode: must be one of {CONTACT_MODES}')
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

    @classmethod
    def from_mapping(cls, values: dict) -> 'PipelineConfig':
        known = {f.name: f for f in fields(cls)}
        unknown = sorted(set(values) - set(known))
        require(not unknown, f'unknown parameters {unknown}; known: {sorted(known)}')
        typed = {}
        for name, value in values.items():
            kind = type(known[name].default)
            try:
                typed[name] = kind(value)
            except (TypeError, ValueError):
                raise InputError(f'parameter {name}: {value!r} is not a {kind.__name__}') from None
        return cls(**typed)

    @property
    def preset(self) -> Preset:
        return PRESETS[self.geometry]

    @property
    def step_count(self) -> int:
        return 1 if self.mode == 'non-progressive' else int(self.steps)

    def build_joint(self, engine: str = 'embree') -> Joint:
        """The joint of these settings (build_joint): how a pool's workers, handed only the
        recipe, build the joint without the pool importing the pipeline."""
        return build_joint(self, engine)


PARAMETERS = {  # name: (description, low, high) for the nodes' declared parameters
    'geometry': ('geometry preset: dm (DM TKR insert on femoral component) or patellofemoral', None, None),
    'grid_per_compartment': ('N x N contact elements per compartment (seeds: 50)', 4, 400),
    'contact_mode': ('load: free DOFs balance the axial force; kinematic: the whole pose prescribed', None, None),
    'pose_source': ('fluoroscopy: the pose stream; actuators: Grood & Suntay joint coordinates', None, None),
    'load_channel': ('actuator channel holding the applied axial force (N) in load mode', None, None),
    'frames_per_cycle': ('analysis frames per cycle (seeds: 101)', 2, 10000),
    'cycle_period_s': ('cycle period in s; 0 = the experiment metadata cycle_period_s', 0.0, 1e4),
    'mode': ('progressive (S steps of N/S cycles, geometry worn each step) or non-progressive', None, None),
    'steps': ('S, the number of progressive steps', 1, 100000),
    'cycles': ('N, the cycles the simulation represents; 0 = the experiment metadata cycles_represented',
               0.0, 1e12),
    'damage_threshold_mm': ('damage depth above which an element counts as damaged area (mm)', 0.0, 10.0),
    'contact_workers': ('worker processes solving each cycle\'s contact segments side by side; 0 = in the '
                        'calling process. Results do not depend on it', 0, MAX_WORKERS),
    'modulus_mpa': ('elastic modulus E of the layers in MPa; 0 = the study\'s (patellofemoral 1.5, dm 463)',
                    0.0, 1e6),
    'thickness_scale': ('factor on every layer thickness (1 = the study\'s)', 0.0, 100.0),
    'wear_factor_mm3_nm': ('Archard wear factor k in mm^3/(N m) of every wearing surface; 0 = the study\'s',
                           0.0, 1.0),
    'load_scale': ('factor on the applied axial force in load mode (1 = as recorded)', 0.0, 100.0),
    **{f'pose_offset_{axis}_{unit}': (f'{kind} of the opposing surface {how} the primary surface\'s {axis} axis '
                                      f'({unit}), applied to every pose; 0 = as recorded', -limit, limit)
       for axis in 'xyz' for unit, kind, how, limit in (('mm', 'translation', 'along', 100.0),
                                                         ('deg', 'rotation', 'about', 90.0))},
}
STUDY_PARAMETERS = ('modulus_mpa', 'thickness_scale', 'wear_factor_mm3_nm', 'load_scale',
                    *(f'pose_offset_{axis}_{unit}' for unit in ('mm', 'deg') for axis in 'xyz'))
JOINT_PARAMETERS = ('geometry', 'grid_per_compartment', 'modulus_mpa', 'thickness_scale', 'wear_factor_mm3_nm')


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
    from ..experiments.studies import dm_joint, pf_joint
    key = (joint_recipe(config), engine)
    if key not in _BUILT:
        study = {'modulus_mpa': config.modulus_mpa or None, 'thickness_scale': config.thickness_scale,
                 'wear_factor': config.wear_factor_mm3_nm or None, 'engine': engine}
        if config.geometry == 'dm':
            joint = dm_joint(config.grid_per_compartment, **study)
        else:
            joint = pf_joint(per_compartment=config.grid_per_compartment, **study)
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
    return float(metadata.get('cycles_represented', config.preset.cycles))


def cycles_per_step(config: PipelineConfig, metadata: dict) -> float:
    return total_cycles(config, metadata) / config.step_count


def period_s(config: PipelineConfig, metadata: dict) -> float:
    """The cycle period: the config's, else the experiment's metadata; the same for every node."""
    if config.cycle_period_s:
        return config.cycle_period_s
    value = metadata.get('cycle_period_s')
    require(value is not None, 'the experiment metadata has no cycle_period_s; set parameter cycle_period_s')
    value = float(value)
    require(np.isfinite(value) and value > 0, f'experiment metadata cycle_period_s must be > 0, got {value}')
    return value


def make_framer(config: PipelineConfig, metadata: dict) -> CycleFramer:
    load = config.load_channel if config.contact_mode == 'load' else None
    return CycleFramer(period_s(config, metadata), config.frames_per_cycle, config.pose_source, load,
                       joint_defaults=config.preset.joint_defaults)


def analysis_to_cycle(config: PipelineConfig, analysis: AnalysisCycle) -> Cycle:
    poses = analysis.poses
    if config.preset.invert_pose and config.pose_source == 'fluoroscopy':
        poses = np.array([invert(p) for p in poses])
    offset = pose_offset(config)
    if offset is not None:
        poses = offset @ poses
    force = analysis.axial_force_n
    if config.load_scale != 1.0 and force is not None:
        force = np.asarray(force) * config.load_scale
    return Cycle(analysis.times_s, poses, force, f'cycle {analysis.index}', analysis.period_s)


def pose_offset(config: PipelineConfig) -> np.ndarray | None:
    """The 4x4 that moves the opposing surface in the primary surface's frame (mm), or None.

    Rotation R = Rx Ry Rz about the primary surface's origin (the patella's ridge apex, the
    insert's origin), then the translation, as seed 000 perturbs the bone pose by +-1 mm / +-1 deg."""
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


def start_contact_cycle(joint: Joint, cycle: Cycle, pool=None):
    """contact_cycle, begun on the pool; returns the call that finishes it (computes it all
    without a pool), so the caller can publish the previous cycle's outputs meanwhile."""
    if pool is None:
        return lambda: _with_velocities(joint, *joint.run_cycle_with_results(cycle))
    finish = pool.submit_cycle(joint, cycle)
    return lambda: _with_velocities(joint, *finish())


def _with_velocities(joint: Joint, frames, results) -> dict[str, SurfaceContact]:
    out = {}
    for surface in joint.surfaces:
        f = frames[surface.name]
        velocity = sliding_velocity(f.times_s, f.poses, f.target_points_mm, surface.elements.normals, f.period_s,
                                    where=f.pressure_mpa > 0)  # only loaded elements wear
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


def set_state(joint: Joint, state: WearState) -> None:
    joint.set_damage({name: (s.wear_depth_mm, s.creep_mm) for name, s in state.surfaces.items()})


def summary(config: PipelineConfig, joint: Joint, state: WearState, frames: int) -> dict:
    """summary.json: mode, steps, cycles, frames, and per surface and compartment the damage."""
    surfaces = {}
    for surface in joint.surfaces:
        s = state.surfaces[surface.name]
        report = surface_report(surface.elements, s.wear_depth_mm, s.creep_mm, config.damage_threshold_mm)
        entry = _summary_keys(report['total'])
        entry['compartments'] = {name: _summary_keys(r) for name, r in report.items() if name != 'total'}
        surfaces[surface.name] = entry
    return {'mode': config.mode, 'steps': state.step, 'cycles': state.cycles, 'frames': frames,
            'surfaces': surfaces}


def _summary_keys(damage) -> dict:
    return {'max_wear_depth_mm': damage.max_wear_depth_mm, 'max_creep_mm': damage.max_creep_mm,
            'max_damage_mm': damage.max_damage_mm, 'damaged_area_mm2': damage.damaged_area_mm2,
            'wear_volume_mm3': damage.wear_volume_mm3}


# ---------------------------------------------------------------- engines only (knee-sim simulate)

ACTUATOR_TOPIC = '/knee_sim/actuators'


def feed(framer: CycleFramer, topic: str, msg) -> list[AnalysisCycle]:
    """Give one decoded message to the framer (the contact node does the same with rclpy's)."""
    from ..bagio.samples import actuator_channels, pose_mm, stamp_ns
    t = stamp_ns(msg.header.stamp.sec, msg.header.stamp.nanosec)
    if topic == ACTUATOR_TOPIC:
        return framer.add_actuators(t, actuator_channels(msg.name, msg.position, msg.effort))
    tr, q = msg.transform.translation, msg.transform.rotation
    return framer.add_pose(t, pose_mm((tr.x, tr.y, tr.z), (q.x, q.y, q.z, q.w)))


def topics(config: PipelineConfig) -> list[str]:
    wanted = [ACTUATOR_TOPIC]
    if config.pose_source == 'fluoroscopy':
        wanted.append(config.preset.pose_topic)
    return wanted


def cycles_in_bag(bag, config: PipelineConfig) -> int:
    """Complete analysis cycles in one pass of the bag (knee-sim run loops the replay to get S).

    Framing depends on the samples' times alone, so only their header stamps are read."""
    from ..bagio.cdr import header_stamp_ns
    from ..bagio.framing import ACTUATORS, POSE
    framer = make_framer(config, bag.metadata)
    framer.count_only = True
    count = 0
    for raw in bag.messages(topics(config)):
        stream = ACTUATORS if raw.channel.topic == ACTUATOR_TOPIC else POSE
        count += len(framer.add_stamp(stream, header_stamp_ns(raw.data)))
    return count


@dataclass
class Outcome:
    state: WearState
    frames: int
    cycle_summaries: list = field(default_factory=list)   # per analysed cycle: per surface, per frame dicts


def simulate_bag(bag, config: PipelineConfig, joint: Joint | None = None, progress=None, pool=None) -> Outcome:
    """The replay on the engines alone: the bag's cycles, looped until the steps are done."""
    joint = joint or build_joint(config)
    framer = make_framer(config, bag.metadata)
    period = framer.period_ns / 1e9
    state = initial_state(joint)
    per_step = cycles_per_step(config, bag.metadata)
    outcome = Outcome(state, 0)
    messages = [(raw.channel.topic, msg) for raw, msg in bag.decoded_messages(topics(config))]  # decoded once
    while state.step < config.step_count:
        produced = 0
        for topic, msg in messages:
            if state.step >= config.step_count:
                break
            for analysis in feed(framer, topic, msg)[:config.step_count - state.step]:
                produced += 1
                set_state(joint, state)
                contact = contact_cycle(joint, analysis_to_cycle(config, analysis), pool)
                damage = cycle_damage(joint, contact_arrays(contact), period)
                state = apply_step(state, damage, per_step)
                outcome.frames += config.frames_per_cycle
                outcome.cycle_summaries.append(cycle_summary(contact))
                if progress:
                    progress(state.step, config.step_count)
        require(produced > 0, f'{bag.path}: holds no complete cycle of {period} s')
    outcome.state = state
    return outcome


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
