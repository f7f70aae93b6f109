"""The wearing joint: which surfaces wear, and how one cycle's contact is computed on each.

The primary surface receives the cycle's poses (and is balanced against the axial force in
load mode). If the opposing surface is deformable too (cartilage on cartilage, seed 000), it
is the secondary surface: its own elements are cast onto the primary at the inverse of the
primary's solved pose, with the lumped two-layer law both ways, h = h_1 + h_2 and
delta = delta_1 + delta_2, the opposite layer's values taken from its element nearest to each
of its triangles (seed 000 section 2.2), interpolated by inverse distance from its nearest
elements at each triangle centre.
"""
import copy
from dataclasses import dataclass, replace

import numpy as np

from ..contact.pair import ContactPair, FrameResult, TargetLayer
from ..wear.crossing import CrossShearWearLaw
from ..wear.cycle import Cycle
from ..contact.elements import ContactElements
from ..errors import require
from ..geometry.surfaces import Surface
from ..geometry.interpolate import Interpolation, inverse_distance
from ..contact.pressure import Material
from ..geometry.transforms import invert
from ..wear.archard import check_wear_factor


SEGMENTS = 8
"""A cycle's frames are solved in this many runs of consecutive frames, each starting afresh, so
that worker processes can solve them side by side (knee_wear_core.run.parallel). The number is fixed:
results never depend on how many processes there are, nor on which solves which segment. Eight
rather than four: a segment beginning where the last cycle solved its first frame
(Joint.segment_starts) costs no more than the frames it interrupts (a serial DM cycle takes as
long either way), and the smaller the last segment, the less a worker idles at a cycle's end."""


def segments(frames: int, count: int = SEGMENTS) -> list[range]:
    edges = np.linspace(0, frames, min(count, frames) + 1).round().astype(int)
    return [range(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


@dataclass
class WearSurface:
    """A surface that wears: its contact pair (its elements as casting) and its wear law."""

    pair: ContactPair
    wear_factor: float                          # Archard k, mm^3/(N m)
    creeps: bool = False                        # UHMWPE creep (Lee & Pienkowski), seed 004
    wear_law: CrossShearWearLaw | None = None   # None: constant k

    def __post_init__(self):
        check_wear_factor(self.wear_factor, self.name)

    @property
    def name(self) -> str:
        return self.pair.casting.name

    @property
    def elements(self) -> ContactElements:
        return self.pair.elements


@dataclass
class SurfaceFrames:
    """One cycle of contact on one surface, as the wear accumulation needs it."""

    name: str
    times_s: np.ndarray               # (F,)
    poses: np.ndarray                 # (F, 4, 4) opposing surface's frame in this surface's frame
    pressure_mpa: np.ndarray          # (F, n)
    target_points_mm: np.ndarray | None   # (F, n, 3) opposing material point, opposing frame (None: not kept)
    total_force_n: np.ndarray         # (F,)
    period_s: float | None = None
    sliding_velocity_mm_s: np.ndarray | None = None
    """(F, n, 3), where the joint computed it already (joint.paired: a surface in several pairs)."""

    @classmethod
    def from_results(cls, name: str, times_s, results: list[FrameResult], period_s=None,
                     stacked: dict | None = None) -> 'SurfaceFrames':
        """Stack contact FrameResults (e.g. as a ROS node receives them) into arrays.

        stacked: field -> the (F, n, ...) array the results' per-element rows already are
        (a worker pool's shared cycle file), used as it is rather than copied row by row."""
        stacked = stacked or {}

        def rows(field):
            if field in stacked:
                return stacked[field]
            if results and getattr(results[0], field) is None:   # not kept (joint.paired.PER_ELEMENT)
                return None
            return np.array([getattr(r, field) for r in results])
        frames = cls(name, np.asarray(times_s, float), np.array([r.pose for r in results]),
                     rows('pressure_mpa'), rows('target_points_mm'),
                     np.array([r.summary.total_force_n for r in results]), period_s)
        frames.sliding_velocity_mm_s = rows('sliding_velocity_mm_s')
        return frames


def faces_from_elements(surface: Surface, elements: ContactElements) -> Interpolation:
    """Element values at the surface's triangle centres (the opposite layer's h and delta)."""
    return inverse_distance(surface.mesh.triangles_center, elements.centres_mm)


class Joint:
    """One or two wearing surfaces and how the cycle's free DOFs are solved."""

    def __init__(self, primary: WearSurface, secondary: WearSurface | None = None, free=('si',),
                 medial_fraction: float | None = None):
        self.primary, self.secondary = primary, secondary
        self.free, self.medial_fraction = tuple(free), medial_fraction
        self.surfaces = [primary] if secondary is None else [primary, secondary]
        self.recipe = None
        """What builds this joint again in another process (pipeline.build_joint sets its config)."""
        self.last_free_dofs = None
        """Load mode: the free DOFs solved at each frame of the last cycle assembled, (F, free),
        where the next cycle's segments begin (segment_starts)."""
        names = [s.name for s in self.surfaces]
        require(len(set(names)) == len(names), f'wearing surfaces need distinct names, got {names}')
        if secondary is not None:
            self._maps = {s.name: faces_from_elements(s.pair.casting, s.elements) for s in self.surfaces}
            self.set_damage({s.name: (s.elements.wear_depth_mm, s.elements.creep_mm) for s in self.surfaces})

    def copy(self) -> 'Joint':
        """Another joint on the same geometry and elements, with damage of its own: set_damage
        replaces the elements and layers of its own pairs and never changes arrays in place, so
        the two share everything that does not change."""
        new = copy.copy(self)
        new.last_free_dofs = None  # a copy starts as a fresh joint does
        new.surfaces = [replace(s, pair=copy.copy(s.pair)) for s in self.surfaces]
        new.primary = new.surfaces[0]
        new.secondary = new.surfaces[1] if self.secondary is not None else None
        return new

    def set_damage(self, damage: dict) -> None:
        """Load each surface's (wear_depth_mm, creep_mm) into its elements and the opposite layer."""
        for surface in self.surfaces:
            wear, creep = damage[surface.name]
            surface.pair.elements = surface.elements.with_damage(wear, creep)
        if self.secondary is not None:
            self.primary.pair.target_layer = self._layer(self.secondary)
            self.secondary.pair.target_layer = self._layer(self.primary)

    def _layer(self, surface: WearSurface) -> TargetLayer:
        at_faces = self._maps[surface.name]
        return TargetLayer(at_faces(surface.elements.thickness_mm), at_faces(surface.elements.damage_mm))

    def run_cycle(self, cycle: Cycle) -> dict[str, SurfaceFrames]:
        """Contact on every wearing surface at every frame of the cycle."""
        return self.run_cycle_with_results(cycle)[0]

    def run_cycle_with_results(self, cycle: Cycle) -> tuple[dict[str, SurfaceFrames], dict[str, list[FrameResult]]]:
        """run_cycle, also keeping each frame's FrameResult (resultants, solved pose) per surface."""
        starts = self.segment_starts(cycle)
        parts = [self.run_frames(cycle, part, starts.get(part.start)) for part in segments(len(cycle))]
        return self.assemble(cycle, parts)

    def pool_solves(self, cycle: Cycle) -> bool:
        """Whether a contact pool (run.parallel) can solve this cycle's segments: always."""
        return True

    def locates(self, cycle: Cycle) -> bool:
        """Whether a cycle's contact can be found ahead of its damage (run.ahead): not yet for this
        joint (joint.paired.PairedJoint can)."""
        return False

    def has_located(self, cycle: Cycle, frames: range) -> bool:
        """Whether these frames' contact is kept from an earlier step (PairedJoint's): never here."""
        return False

    def segment_starts(self, cycle: Cycle) -> dict:
        """First frame of a segment -> the free DOFs to begin it from: the last cycle's at that
        frame, if it had as many frames. A segment starts afresh, with no frame before it to
        carry on from; the same phase of the last cycle is close (the gait repeats, the geometry
        wears by microns a cycle), so its first frame solves in about as few re-casts as any
        other, instead of up to three times as many (from the nominal pose in swing). Results
        so depend on the cycles solved before, the same way in every process."""
        last = self.last_free_dofs
        if not cycle.load_mode or last is None or len(last) != len(cycle):
            return {}
        return {part.start: last[part.start] for part in segments(len(cycle))}

    def assemble(self, cycle: Cycle, parts: list[dict[str, list[FrameResult]]], stacked: dict | None = None):
        """(SurfaceFrames, FrameResults) per surface from the segments' results, in frame order.
        Every cycle, in this process or on a pool, passes here: so it is where the joint keeps
        the cycle's solved free DOFs for the next one's segment_starts.

        stacked: surface -> field -> the whole cycle's array of that field (SurfaceFrames.from_results)."""
        results = {s.name: [r for part in parts for r in part[s.name]] for s in self.surfaces}
        primary = results[self.primary.name]
        self.last_free_dofs = np.array([r.free_dofs for r in primary]) if cycle.load_mode and primary and \
            all(r.free_dofs is not None for r in primary) else None
        frames = {name: SurfaceFrames.from_results(name, cycle.times_s, frame_results, cycle.period_s,
                                                   (stacked or {}).get(name))
                  for name, frame_results in results.items()}
        return frames, results

    def run_frames(self, cycle: Cycle, frames: range, start=None) -> dict[str, list[FrameResult]]:
        """Contact at the given consecutive frames; load mode carries each frame's solution to the
        next. start: load mode's free DOFs to begin the first frame from (segment_starts)."""
        results = {s.name: [] for s in self.surfaces}
        rays = None
        for i in frames:
            solved = results[self.primary.name]
            guess = self._start(cycle, i, solved) if solved else start
            current = self._primary_frame(cycle, i, guess, rays)
            rays, current.rays = current.rays, None  # the next frame starts from them; results keep no copy
            solved.append(current)
            if self.secondary is not None:
                results[self.secondary.name].append(self.secondary.pair.evaluate(invert(current.pose)))
        return results

    @staticmethod
    def _start(cycle: Cycle, i: int, solved: list[FrameResult]):
        """Load mode's first guess of frame i's free DOFs: the last two frames' solutions carried on
        in time (linearly), or the last one's. Only where the solve begins: it converges to the same
        tolerance, in fewer re-casts (a fifth fewer frames need a third on the DM gait)."""
        if not cycle.load_mode or not solved:
            return None
        last = solved[-1].free_dofs
        if len(solved) < 2:
            return last
        t = cycle.times_s
        span = t[i - 1] - t[i - 2]
        return last + (last - solved[-2].free_dofs) * ((t[i] - t[i - 1]) / span) if span > 0 else last

    def _primary_frame(self, cycle: Cycle, i: int, start=None, rays=None) -> FrameResult:
        """Load mode starts from a guess of the free DOFs (_start) and the previous frame's rays."""
        pair = self.primary.pair
        if cycle.load_mode:
            return pair.solve_load(cycle.poses[i], float(cycle.axial_force_n[i]), free=self.free,
                                   medial_fraction=self.medial_fraction, start=start, rays=rays)
        return pair.evaluate(cycle.poses[i])


def two_layer_joint(surface_a: Surface, elements_a: ContactElements, wear_factor_a: float,
                    surface_b: Surface, elements_b: ContactElements, wear_factor_b: float,
                    material: Material, law: str = 'linear', engine: str = 'embree', free=('si',)) -> Joint:
    """Two deformable layers that both wear (cartilage on cartilage); a is the primary."""
    layer_a = TargetLayer(np.ones(len(surface_a.mesh.faces)) * elements_a.thickness_mm.max(),
                          np.zeros(len(surface_a.mesh.faces)))
    layer_b = TargetLayer(np.ones(len(surface_b.mesh.faces)) * elements_b.thickness_mm.max(),
                          np.zeros(len(surface_b.mesh.faces)))
    pair_a = ContactPair(surface_a, elements_a, surface_b, material, law, layer_b, engine)
    pair_b = ContactPair(surface_b, elements_b, surface_a, material, law, layer_a, engine)
    return Joint(WearSurface(pair_a, wear_factor_a), WearSurface(pair_b, wear_factor_b), free)
