"""A joint of several contact pairs, where one surface may take part in more than one (a natural
knee: the femoral cartilage against the tibial and the patellar, seed 000 and OpenSim-JAM).

Each pair is posed by its own stream (Cycle.pair_poses; the primary pair by Cycle.poses). A pair
whose target is deformable is solved both ways, as Joint does for its secondary surface: the
casting's elements at the pair's pose, the target's at its inverse, with the lumped two-layer
law (h = h1 + h2, delta = delta1 + delta2), so each surface of the pair has its own pressure map,
as OpenSim-JAM reports tri.pressure on each mesh. Load mode solves the primary pair (the file's
contact.pair); the other pairs are kinematic.

A surface in several pairs has one set of elements. Per frame its pressure is the sum of the
pairs' pressures on each element (the pairs touch different regions of it: condyles and trochlea),
its sliding velocity the pressure-weighted mean of the pairs' velocities (each from its own pair's
pose history), so its wear and creep accumulate from every pair through the one surface, as
wear_node and simulation.accumulate_surface do for any surface. An element loaded by two pairs at
once would need both slips apart; it gets their weighted mean.

A kinematic cycle is solved in segments (joint.model.SEGMENTS), each frame's pairs merged and its
sliding velocities computed with it (the poses of every pair are given at every frame, so each
pair's time derivative is known in any segment): a contact pool (run.parallel) solves them on its
workers, the merged per-element rows and the velocities coming back through its shared file
(PER_ELEMENT), and the results are the same bit for bit. In load mode the primary pair's poses
are solved frame by frame, so its velocities need the whole cycle's: such a cycle is solved in
this process, in one run of frames, as before.
"""
import copy
from dataclasses import dataclass, replace
from functools import partial

import numpy as np

from ..contact.pair import ContactPair, FrameResult, TargetLayer
from ..errors import require
from ..geometry.transforms import invert
from ..wear.cycle import Cycle
from ..wear.sliding_velocity import pose_rates
from .merge import merged_result, merged_velocity
from .model import Joint, WearSurface, faces_from_elements, segments

PER_ELEMENT = {'pressure_mpa': ('<f8', ()), 'sliding_velocity_mm_s': ('<f8', (3,))}
"""The per-element FrameResult fields its frames keep (name: dtype, trailing shape), which a pool's
shared file holds (run.slab.PER_ELEMENT: a Joint's). The opposing points and triangles have given
the velocity, and no reader of a cycle takes the interpenetration (a single frame's maps,
knee-sim contact --vtp, come from frame_results): they are not kept (None). 32 bytes per element
and frame where they were 72, 152 MB a natural knee's cycle file instead of 343, which costs
its size again in page zeroing each new file."""


@dataclass
class Side:
    """One direction of one pair: `pair.casting`'s elements cast onto `pair.target`."""

    pair_name: str
    pair: ContactPair
    reverse: bool            # cast at the inverse of the pair's pose (the pair's target side)


class PairedJoint:
    """Several pairs; `surfaces` are the deformable surfaces that cast in at least one of them.

    surfaces: WearSurface per deformable surface (its `pair` is its first side's);
    sides: every Side, the primary pair's forward side first."""

    per_element = PER_ELEMENT

    def __init__(self, surfaces: list[WearSurface], sides: list[Side], free=('si',), medial_fraction=None):
        self.surfaces, self.sides = surfaces, sides
        self.primary = next(s for s in surfaces if s.name == sides[0].pair.casting.name)
        self.free, self.medial_fraction = tuple(free), medial_fraction
        self.recipe, self.last_free_dofs = None, None
        self._pose_rates = {}   # (pair, reverse) -> (the poses' key, their rates): _rates
        names = [s.name for s in surfaces]
        require(len(set(names)) == len(names), f'surfaces need distinct names, got {names}')
        self._maps = {s.name: faces_from_elements(s.pair.casting, s.elements) for s in surfaces}
        self.set_damage({s.name: (s.elements.wear_depth_mm, s.elements.creep_mm) for s in surfaces})

    def copy(self) -> 'PairedJoint':
        new = copy.copy(self)
        new.last_free_dofs = None
        new.sides = [replace(s, pair=copy.copy(s.pair)) for s in self.sides]
        first = {}
        for side in new.sides:
            first.setdefault(side.pair.casting.name, side.pair)
        new.surfaces = [replace(s, pair=first[s.name]) for s in self.surfaces]
        new.primary = next(s for s in new.surfaces if s.name == self.primary.name)
        return new

    def set_damage(self, damage: dict) -> None:
        """Each surface's (wear_depth_mm, creep_mm) into its elements in every pair it casts in,
        and into the target layer of every pair it is the deformable target of."""
        elements = {}
        for surface in self.surfaces:
            wear, creep = damage[surface.name]
            elements[surface.name] = surface.elements.with_damage(wear, creep)
        for surface in self.surfaces:
            surface.pair.elements = elements[surface.name]
        for side in self.sides:
            side.pair.elements = elements[side.pair.casting.name]
        for side in self.sides:
            target = side.pair.target.name
            if side.pair.target_layer is not None and target in elements:
                at_faces = self._maps[target]
                e = elements[target]
                side.pair.target_layer = TargetLayer(at_faces(e.thickness_mm), at_faces(e.damage_mm))

    def run_cycle(self, cycle: Cycle) -> dict:
        return self.run_cycle_with_results(cycle)[0]

    def run_cycle_with_results(self, cycle: Cycle):
        """(SurfaceFrames with their sliding velocities, FrameResults) per surface, in frame order."""
        parts = segments(len(cycle)) if self.pool_solves(cycle) else [range(len(cycle))]
        return self.assemble(cycle, [self.run_frames(cycle, part) for part in parts])

    def pool_solves(self, cycle: Cycle) -> bool:
        """Kinematic cycles (module docstring)."""
        return not cycle.load_mode

    def segment_starts(self, cycle: Cycle) -> dict:
        """None: kinematic segments solve nothing; load mode runs the cycle in one piece, from the nominal pose."""
        return {}

    def assemble(self, cycle: Cycle, parts: list[dict], stacked: dict | None = None):
        """As Joint.assemble: the velocities come with the results (SurfaceFrames.from_results)."""
        return Joint.assemble(self, cycle, parts, stacked)

    def run_frames(self, cycle: Cycle, frames: range, start=None, located=None) -> dict[str, list[FrameResult]]:
        """Per surface its FrameResult at each of the frames, the pairs it casts in merged, with
        its sliding velocity. start: load mode's free DOFs to begin from; located: the frames'
        locate_frames, found before."""
        return self._frames(cycle, frames, start, velocities=True, located=located)

    def frame_results(self, cycle: Cycle) -> dict[str, FrameResult]:
        """Per surface its FrameResult at the cycle's first frame, the pairs' pressures summed
        (`knee-sim contact --experiment`: one instant, no sliding velocity)."""
        return {name: rows[0] for name, rows in self._frames(cycle, range(1), None, velocities=False).items()}

    def _frames(self, cycle: Cycle, frames: range, start, velocities: bool, located=None) -> dict[str, list[FrameResult]]:
        per_side = self.side_frames(cycle, frames, start, located, loaded=velocities,
                                    merged=self._merged_sides() if velocities else ())
        rates = [self._rates(cycle, side, per_side[k]) for k, side in enumerate(self.sides)] if velocities else None
        out = {}
        for surface in self.surfaces:
            mine = [k for k, side in enumerate(self.sides) if side.pair.casting.name == surface.name]
            rows = []
            for j, i in enumerate(frames):
                parts = [per_side[k][j] for k in mine]
                result = parts[0] if len(parts) == 1 else merged_result(surface.elements, parts, points=rates is None)
                if rates is not None:
                    result.sliding_velocity_mm_s = merged_velocity(parts, [rates[k][i] for k in mine],
                                                                   surface.elements.normals, result.pressure_mpa)
                    result.target_points_mm = result.target_face = result.loaded = None   # PER_ELEMENT
                    result.interpenetration_mm = None
                rows.append(result)
            out[surface.name] = rows
        return out

    def _rates(self, cycle: Cycle, side: Side, results: list[FrameResult]) -> np.ndarray:
        """dT/dt of the side's pose at every frame of the cycle (wear.sliding_velocity.pose_rates):
        from the poses given, or in load mode (the primary pair's solved) from its results."""
        primary = side.pair_name == self.sides[0].pair_name
        if primary and cycle.load_mode:
            require(len(results) == len(cycle), 'load mode: a paired joint solves the whole cycle at once')
            return pose_rates(cycle.times_s, np.array([r.pose for r in results]), cycle.period_s)
        given = np.asarray(cycle.poses if primary else pair_poses(cycle, side.pair_name))
        key = (np.asarray(cycle.times_s, float).tobytes(), given.tobytes(), cycle.period_s)
        kept = self._pose_rates   # every segment of a cycle asks, and every step of a looped one
        if kept.get((side.pair_name, side.reverse), (None,))[0] != key:
            poses = np.array([invert(p) for p in given]) if side.reverse else given
            kept[(side.pair_name, side.reverse)] = (key, pose_rates(cycle.times_s, poses, cycle.period_s))
        return kept[(side.pair_name, side.reverse)][1]

    def _merged_sides(self) -> set[int]:
        """The sides whose surface casts in other sides too: merged_result sums and summarises them."""
        casting = [side.pair.casting.name for side in self.sides]
        return {k for k, name in enumerate(casting) if casting.count(name) > 1}

    def side_frames(self, cycle: Cycle, frames: range, start=None, located=None,
                    loaded: bool = False, merged=()) -> list[list[FrameResult]]:
        """Per side, its FrameResult at each frame: the primary pair solved (load mode) or
        prescribed, every other pair prescribed; reverse sides at the inverse solved pose.
        located: locate_frames(cycle, frames), if found before (kinematic cycles); loaded: the
        prescribed sides' FrameResult.loaded in place of their full opposing points; merged: (with
        loaded) the sides to leave unsummarised, whose pressures are summed and summarised later."""
        out = [[] for _ in self.sides]
        evaluators = [partial(side.pair.evaluate_loaded, summarised=k not in merged) if loaded else side.pair.evaluate
                      for k, side in enumerate(self.sides)]
        guess, rays = start, None
        for j, i in enumerate(frames):
            solved = {}
            for k, side in enumerate(self.sides):
                found = located[j][k] if located is not None and j < len(located) else None
                evaluate = evaluators[k]
                if side.reverse:
                    result = evaluate(invert(solved[side.pair_name]), found)
                elif k == 0 and cycle.load_mode:
                    result = side.pair.solve_load(cycle.poses[i], float(cycle.axial_force_n[i]), free=self.free,
                                                  medial_fraction=self.medial_fraction, start=guess, rays=rays)
                    guess, rays, result.rays = result.free_dofs, result.rays, None
                else:
                    result = evaluate(pair_pose(cycle, side.pair_name, i, k == 0), found)
                solved.setdefault(side.pair_name, result.pose)
                out[k].append(result)
        return out

    def locates(self, cycle: Cycle) -> bool:
        """Whether a cycle's contact can be found ahead of its damage: every pose is prescribed."""
        return not cycle.load_mode

    def locate_frames(self, cycle: Cycle, frames: range, until=None) -> list[list]:
        """Per frame, per side, ContactPair.locate at the frame's poses: the part of the contact no
        damage changes, which a pool finds for the next cycle while the last one's wear is summed
        (run.parallel.ContactPool.locate); run_frames(..., located=) finishes it, the same numbers.
        until: called before each frame; True stops there (the first frames' are given back)."""
        require(self.locates(cycle), 'a cycle solved in load mode cannot be located ahead')
        out = []
        for i in frames:
            if until is not None and until():
                break
            out.append([side.pair.locate(pose) for side, pose in zip(self.sides, self._side_poses(cycle, i))])
        return out

    def has_located(self, cycle: Cycle, frames: range) -> bool:
        """Whether every side's contact at these frames is kept from before (contact.located: the
        same poses came in an earlier step of a looped cycle)."""
        return self.locates(cycle) and all(side.pair.has_located(pose) for i in frames
                                           for side, pose in zip(self.sides, self._side_poses(cycle, i)))

    def _side_poses(self, cycle: Cycle, i: int) -> list[np.ndarray]:
        """Frame i's pose of each side, as side_frames poses a kinematic frame."""
        poses = {}
        for k, side in enumerate(self.sides):
            if not side.reverse:
                poses[side.pair_name] = np.asarray(pair_pose(cycle, side.pair_name, i, k == 0), float)
        return [invert(poses[side.pair_name]) if side.reverse else poses[side.pair_name] for side in self.sides]


def pair_pose(cycle: Cycle, pair: str, i: int, primary: bool) -> np.ndarray:
    """Frame i's pose of the pair (target in casting): Cycle.poses for the primary pair."""
    return cycle.poses[i] if primary else pair_poses(cycle, pair)[i]


def pair_poses(cycle: Cycle, pair: str) -> np.ndarray:
    """The cycle's (F, 4, 4) poses of a pair but the primary."""
    poses = (cycle.pair_poses or {}).get(pair)
    require(poses is not None, f'cycle {cycle.name}: no poses for contact pair {pair!r}')
    return poses
