"""Wear over many cycles: non-progressive and progressive simulation, activity mixing.

One cycle's contact gives, per element, the wear depth per cycle and the loading that drives
creep (CycleDamage). Seed 000 Eq. 2 extrapolates it over N cycles. Non-progressive: one cycle on
the unworn geometry, N = all cycles. Progressive: S steps of N/S cycles, the worn depth fed back
into the pressure law (d - delta)/(h - delta) and the cycle re-run each step.

The pieces are pure functions over small dataclasses so that a ROS node can drive them frame by
frame and step by step:
    frames = joint.run_cycle(cycle)            # or SurfaceFrames.from_results(...) from messages
    damage = accumulate_cycle(joint.surfaces, frames)
    state = apply_step(state, damage, cycles)  # state.save('wear_state.npz') / WearState.load
and simulate() runs the whole thing.
"""
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..wear.creep import SECONDS_PER_MINUTE, creep_increment_mm, mean_pressure_mpa
from ..wear.crossing import crossing
from ..wear.cycle import Cycle
from ..errors import InputError, require
from ..geometry.transforms import dot_rows
from .model import Joint, SurfaceFrames, WearSurface
from .schedule import DEFAULT_FIRST_STEP_CYCLES, step_cycles
from ..wear.sliding_velocity import frame_durations_s, sliding_velocity
from ..wear.archard import MM_PER_M, check_pressures, check_wear_factor


@dataclass
class SurfaceCycleDamage:
    """What one cycle does to each element of one surface."""

    wear_mm: np.ndarray                  # Archard depth per cycle
    pressure_time_mpa_min: np.ndarray    # sum p dt over loaded frames (creep)
    loaded_time_min: np.ndarray          # sum dt over loaded frames (creep)
    sliding_distance_m: np.ndarray       # sum |v| dt over loaded frames
    peak_pressure_mpa: np.ndarray


@dataclass
class CycleDamage:
    surfaces: dict[str, SurfaceCycleDamage]
    name: str = 'cycle'


def loaded_entries(pressure_mpa: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(frame, element, flat index) of each entry of (frames, elements) pressures > 0, frame by
    frame and by element within one: np.nonzero's order, at a seventh of its cost on 2-D arrays."""
    flat = np.flatnonzero(pressure_mpa > 0)
    frame, element = np.divmod(flat, pressure_mpa.shape[1])
    return frame, element, flat


@dataclass
class LoadedEntries:
    """One cycle of contact on one surface as its loaded (frame, element) entries only, in frame
    order and, within a frame, by element (what the element clouds carry: the wear node keeps
    them so, never filling (frames, elements) arrays that are 95 % zeros)."""

    times_s: np.ndarray          # (F,)
    frame: np.ndarray            # (m,) frame of each entry
    element: np.ndarray          # (m,) element of each entry
    pressure_mpa: np.ndarray     # (m,)
    sliding_velocity_mm_s: np.ndarray   # (m, 3)
    period_s: float | None = None

    @classmethod
    def from_dense(cls, times_s, pressure_mpa: np.ndarray, velocity_mm_s: np.ndarray, period_s=None) -> 'LoadedEntries':
        frame, element, flat = loaded_entries(pressure_mpa)
        return cls(np.asarray(times_s, float), frame, element, pressure_mpa.reshape(-1)[flat],
                   np.take(np.asarray(velocity_mm_s).reshape(-1, 3), flat, axis=0), period_s)

    def dense(self, count: int) -> tuple[np.ndarray, np.ndarray]:
        """(pressure (F, n), sliding velocity (F, n, 3)): what the cross-shear law reads."""
        pressure, velocity = np.zeros((len(self.times_s), count)), np.zeros((len(self.times_s), count, 3))
        pressure[self.frame, self.element] = self.pressure_mpa
        velocity[self.frame, self.element] = self.sliding_velocity_mm_s
        return pressure, velocity


def accumulate_surface(surface: WearSurface, frames: SurfaceFrames, velocity_mm_s=None) -> SurfaceCycleDamage:
    """Archard and creep loading of one surface over one cycle of frames.

    The sums run over the loaded (frame, element) entries alone, in frame order per element: a
    few per cent of the cycle's entries are in contact at all, and over zeros the dense sums gave
    the same numbers at thirty times the cost."""
    pressure = check_pressures(frames.pressure_mpa, surface.name)
    count = len(surface.elements)
    require(pressure.shape[1] == count,
            f'surface {surface.name}: {pressure.shape[1]} pressures per frame for {count} elements')
    if velocity_mm_s is None:
        velocity_mm_s = frames.sliding_velocity_mm_s
    if velocity_mm_s is None:
        velocity_mm_s = sliding_velocity(frames.times_s, frames.poses, frames.target_points_mm,
                                         surface.elements.normals, frames.period_s, where=pressure > 0)
    entries = LoadedEntries.from_dense(frames.times_s, pressure, velocity_mm_s, frames.period_s)
    return accumulate_entries(surface, entries, dense=(pressure, velocity_mm_s))


def accumulate_entries(surface: WearSurface, entries: LoadedEntries, dense=None) -> SurfaceCycleDamage:
    """accumulate_surface from the loaded entries (dense: the (pressure, velocity) arrays they
    came from, if at hand, for a cross-shear law)."""
    count = len(surface.elements)
    p, frame, element, velocity = entries.pressure_mpa, entries.frame, entries.element, entries.sliding_velocity_mm_s
    lowest = p.min(initial=np.inf)
    if not (lowest >= 0 and np.isfinite(p.max(initial=0.0))):   # a NaN fails both: min and max carry it
        bad = ~np.isfinite(p) | (p < 0)
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f'surface {surface.name}: pressure at frame {int(frame[i])}, element {int(element[i])} '
                         f'is {float(p[i])!r} MPa; pressures must be finite and >= 0 ({int(bad.sum())} bad values)')
    require(len(element) == 0 or (0 <= element.min() and element.max() < count),
            f'surface {surface.name}: an element index outside 0..{count - 1}')
    if not lowest > 0:   # an entry at zero pressure carries no load: it neither wears nor creeps
        keep = p > 0
        p, frame, element, velocity = p[keep], frame[keep], element[keep], np.compress(keep, velocity, axis=0)
    check_wear_factor(surface.wear_factor, surface.name)
    durations = frame_durations_s(entries.times_s, entries.period_s)
    dt = durations[frame]
    speed = np.sqrt(dot_rows(velocity, velocity))   # np.linalg.norm's numbers bit for bit, in 0.36-0.40 of its time
    k = surface.wear_factor
    if surface.wear_law is not None:
        pressure, velocity_mm_s = dense if dense is not None else entries.dense(count)
        shear = crossing(pressure, velocity_mm_s, durations, surface.elements.normals,
                         surface.pair.casting.medial_direction).cross_shear
        k = surface.wear_law.wear_factor(surface.wear_factor, shear, pressure)[frame, element]
    minutes = dt / SECONDS_PER_MINUTE
    distance_m = speed * dt / MM_PER_M   # sliding_distance_m, and below archard_depth_mm, per entry

    def per_element(values):
        return np.bincount(element, weights=values, minlength=count)
    return SurfaceCycleDamage(per_element(k * p * distance_m), per_element(p * minutes), per_element(minutes),
                              per_element(distance_m), _highest(p, frame, element, count))


def _highest(values: np.ndarray, frame: np.ndarray, element: np.ndarray, count: int) -> np.ndarray:
    """Each element's highest value over the entries (0 where it has none). Loaded entries name
    an element once a frame, in frame order (LoadedEntries), so a frame at a time is one gather,
    maximum and scatter: np.maximum.at over a natural femur's cycle took six times as long."""
    highest = np.zeros(count)
    steps = np.diff(frame)
    if np.any(steps < 0):   # not in frame order: element by element
        np.maximum.at(highest, element, values)
        return highest
    cuts = [0, *(np.flatnonzero(steps) + 1), len(frame)]
    for start, stop in zip(cuts[:-1], cuts[1:]):
        rows = element[start:stop]
        highest[rows] = np.maximum(highest[rows], values[start:stop])
    return highest


def accumulate_cycle(surfaces: list[WearSurface], frames: dict, name: str = 'cycle',
                     velocities: dict | None = None) -> CycleDamage:
    """CycleDamage of every wearing surface from its frames, SurfaceFrames (and optionally
    precomputed velocities) or LoadedEntries."""
    velocities = velocities or {}
    missing = [s.name for s in surfaces if s.name not in frames]
    require(not missing, f'no contact frames for surface(s) {missing}')
    return CycleDamage({s.name: accumulate_entries(s, frames[s.name]) if isinstance(frames[s.name], LoadedEntries)
                        else accumulate_surface(s, frames[s.name], velocities.get(s.name)) for s in surfaces}, name)


def mix(damages: list[CycleDamage], fractions) -> CycleDamage:
    """Rule of mixtures over activities by fractions of cycles (seed 004: 70 % gait + 30 % stair)."""
    fractions = np.asarray(fractions, float)
    require(len(damages) >= 1 and fractions.shape == (len(damages),),
            f'activity mixing needs one fraction per activity, got {fractions.size} for {len(damages)}')
    require(bool(np.all(np.isfinite(fractions) & (fractions >= 0))) and abs(fractions.sum() - 1) < 1e-9,
            f'activity fractions must be >= 0 and add up to 1, got {fractions.tolist()}')
    names = damages[0].surfaces.keys()
    mixed = {}
    for name in names:
        parts = [d.surfaces[name] for d in damages]
        sums = {key: sum(f * getattr(p, key) for f, p in zip(fractions, parts))
                for key in ('wear_mm', 'pressure_time_mpa_min', 'loaded_time_min', 'sliding_distance_m')}
        peak = np.max([p.peak_pressure_mpa for f, p in zip(fractions, parts) if f > 0], axis=0)
        mixed[name] = SurfaceCycleDamage(peak_pressure_mpa=peak, **sums)
    return CycleDamage(mixed, '+'.join(f'{f:g} {d.name}' for f, d in zip(fractions, damages)))


# ---------------------------------------------------------------- state


@dataclass
class SurfaceState:
    thickness_mm: np.ndarray       # initial layer thickness (creep's h)
    wear_depth_mm: np.ndarray
    creep_mm: np.ndarray
    loaded_time_min: np.ndarray    # total time under load so far (creep's log-time)
    creeps: bool = False

    @property
    def damage_mm(self) -> np.ndarray:
        return self.wear_depth_mm + self.creep_mm


STATE_FIELDS = ('thickness_mm', 'wear_depth_mm', 'creep_mm', 'loaded_time_min')


@dataclass
class WearState:
    """Accumulated damage after some cycles: small, and saved/resumed as .npz by the wear node."""

    surfaces: dict[str, SurfaceState]
    cycles: float = 0.0
    step: int = 0

    def save(self, path) -> Path:
        path = Path(path)
        arrays = {'cycles': np.array(self.cycles), 'step': np.array(self.step),
                  'surfaces': np.array(list(self.surfaces))}
        for name, s in self.surfaces.items():
            arrays.update({f'{name}/{key}': getattr(s, key) for key in STATE_FIELDS})
            arrays[f'{name}/creeps'] = np.array(s.creeps)
        np.savez(path, **arrays)
        return path if path.suffix == '.npz' else path.with_name(path.name + '.npz')

    @classmethod
    def load(cls, path) -> 'WearState':
        path = Path(path)
        require(path.is_file(), f'wear state {path}: no such file')
        try:
            with np.load(path, allow_pickle=False) as data:
                surfaces = {str(name): SurfaceState(*(data[f'{name}/{key}'].copy() for key in STATE_FIELDS),
                                                    creeps=bool(data[f'{name}/creeps']))
                            for name in data['surfaces']}
                return cls(surfaces, float(data['cycles']), int(data['step']))
        except (KeyError, ValueError, OSError) as error:
            raise InputError(f'wear state {path}: not a wear state file ({error})') from None


def initial_state(joint: Joint) -> WearState:
    """The unworn state (or whatever damage the elements already carry)."""
    return WearState({s.name: SurfaceState(s.elements.thickness_mm.copy(), s.elements.wear_depth_mm.copy(),
                                           s.elements.creep_mm.copy(), np.zeros(len(s.elements)), s.creeps)
                      for s in joint.surfaces})


class WornThrough(InputError):
    """A layer's damage reached its thickness: the step is refused, and the steps before it are a
    result (the layer wears through there). A resumed run of the same settings meets it again."""


def step_refused(step: int, error: Exception) -> str:
    """Why a run stopped at a step it could not take (summary.json's "stopped"; run and simulate alike)."""
    return f'step {step} not taken: {error}'


def apply_step(state: WearState, damage: CycleDamage, cycles: float) -> WearState:
    """Extrapolate one cycle's damage over `cycles` cycles (seed 000 Eq. 2); returns a new state."""
    require(np.isfinite(cycles) and cycles > 0, f'cycles per step must be finite and > 0, got {cycles}')
    surfaces = {}
    for name, s in state.surfaces.items():
        require(name in damage.surfaces, f'cycle damage has no surface {name!r}')
        surfaces[name] = _advance(name, s, damage.surfaces[name], cycles, state.step + 1)
    return WearState(surfaces, state.cycles + cycles, state.step + 1)


def _advance(name: str, s: SurfaceState, d: SurfaceCycleDamage, cycles: float, step: int) -> SurfaceState:
    require(len(d.wear_mm) == len(s.wear_depth_mm),
            f'surface {name}: cycle damage has {len(d.wear_mm)} elements, the state {len(s.wear_depth_mm)}')
    loaded = s.loaded_time_min + cycles * d.loaded_time_min
    creep = s.creep_mm
    if s.creeps:
        p_mean = mean_pressure_mpa(d.pressure_time_mpa_min, d.loaded_time_min)
        creep = creep + creep_increment_mm(s.loaded_time_min, loaded, p_mean, s.thickness_mm)
    new = replace(s, wear_depth_mm=s.wear_depth_mm + cycles * d.wear_mm, creep_mm=creep, loaded_time_min=loaded)
    through = np.flatnonzero(new.damage_mm >= new.thickness_mm)
    if len(through):
        i = int(through[0])
        raise WornThrough(f'surface {name}: element {i} is worn through its layer at step {step} '
                         f'(damage {new.damage_mm[i]:.4g} mm >= thickness {new.thickness_mm[i]:.4g} mm, '
                         f'{len(through)} elements); use fewer cycles or a smaller wear factor')
    return new


# ---------------------------------------------------------------- whole simulations


@dataclass
class Simulation:
    """Every step's state (states[0] unworn) and the cycle damage that produced the next one."""

    states: list[WearState]
    damages: list[CycleDamage] = field(default_factory=list)
    frames: list[dict] = field(default_factory=list)   # per step, per activity: SurfaceFrames (if kept)

    @property
    def final(self) -> WearState:
        return self.states[-1]


def simulate(joint: Joint, activities, cycles: float, steps: int = 1, fractions=None,
             keep_frames: bool = False, state: WearState | None = None, schedule: str = 'equal',
             first_step_cycles: float = DEFAULT_FIRST_STEP_CYCLES) -> Simulation:
    """Run `steps` steps splitting the cycles by `schedule` (knee_wear_core.joint.schedule; equal by
    default here, seed 000's definition; the pipeline's default is its own); steps=1 is the
    non-progressive simulation.

    activities: one Cycle or a list of them, mixed by `fractions` of the cycles (default: equal).
    """
    activities = [activities] if isinstance(activities, Cycle) else list(activities)
    require(len(activities) >= 1, 'simulation needs at least one activity cycle')
    require(np.isfinite(cycles) and cycles >= 1, f'number of cycles N must be >= 1, got {cycles}')
    require(int(steps) == steps and steps >= 1, f'number of steps S must be an integer >= 1, got {steps}')
    fractions = np.full(len(activities), 1 / len(activities)) if fractions is None else fractions
    per_step = step_cycles(cycles, steps, schedule, first_step_cycles)
    state = state or initial_state(joint)
    sim = Simulation([state])
    for step_cycles_n in per_step:
        joint.set_damage({name: (s.wear_depth_mm, s.creep_mm) for name, s in state.surfaces.items()})
        runs = [joint.run_cycle(cycle) for cycle in activities]
        parts = [accumulate_cycle(joint.surfaces, frames, cycle.name) for frames, cycle in zip(runs, activities)]
        damage = parts[0] if len(parts) == 1 else mix(parts, fractions)
        state = apply_step(state, damage, step_cycles_n)
        sim.states.append(state)
        sim.damages.append(damage)
        if keep_frames:
            sim.frames.append({cycle.name: frames for frames, cycle in zip(runs, activities)})
    return sim
