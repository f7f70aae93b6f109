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

Not solved on a contact pool (run.parallel): the pipeline solves these joints in its own process.
"""
import copy
from dataclasses import dataclass, replace

import numpy as np

from ..contact.pair import ContactPair, FrameResult, TargetLayer, _summarise_rows
from ..errors import require
from ..geometry.surfaces import COMPARTMENT_NAMES
from ..geometry.transforms import invert
from ..wear.cycle import Cycle
from ..wear.sliding_velocity import sliding_velocity
from .model import SurfaceFrames, WearSurface, faces_from_elements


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

    parallel = False

    def __init__(self, surfaces: list[WearSurface], sides: list[Side], free=('si',), medial_fraction=None):
        self.surfaces, self.sides = surfaces, sides
        self.primary = next(s for s in surfaces if s.name == sides[0].pair.casting.name)
        self.free, self.medial_fraction = tuple(free), medial_fraction
        self.recipe, self.last_free_dofs = None, None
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

    def run_cycle(self, cycle: Cycle) -> dict[str, SurfaceFrames]:
        return self.run_cycle_with_results(cycle)[0]

    def run_cycle_with_results(self, cycle: Cycle):
        """(SurfaceFrames with their sliding velocities, FrameResults) per surface, in frame order."""
        per_side = self.run_frames(cycle, range(len(cycle)))
        self.last_free_dofs = None
        frames, results = {}, {}
        for surface in self.surfaces:
            mine = [(side, per_side[k]) for k, side in enumerate(self.sides) if side.pair.casting.name == surface.name]
            frames[surface.name], results[surface.name] = self._merge(surface, cycle, mine)
        return frames, results

    def run_frames(self, cycle: Cycle, frames: range, start=None) -> list[list[FrameResult]]:
        """Per side, its FrameResult at each frame: the primary pair solved (load mode) or
        prescribed, every other pair prescribed; reverse sides at the inverse solved pose."""
        out = [[] for _ in self.sides]
        guess, rays = start, None
        for i in frames:
            solved = {}
            for k, side in enumerate(self.sides):
                if side.reverse:
                    result = side.pair.evaluate(invert(solved[side.pair_name]))
                elif k == 0 and cycle.load_mode:
                    result = side.pair.solve_load(cycle.poses[i], float(cycle.axial_force_n[i]), free=self.free,
                                                  medial_fraction=self.medial_fraction, start=guess, rays=rays)
                    guess, rays, result.rays = result.free_dofs, result.rays, None
                else:
                    result = side.pair.evaluate(pair_pose(cycle, side.pair_name, i, k == 0))
                solved.setdefault(side.pair_name, result.pose)
                out[k].append(result)
        return out

    def frame_results(self, cycle: Cycle) -> dict[str, FrameResult]:
        """Per surface its FrameResult at the cycle's first frame, the pairs' pressures summed
        (`knee-sim contact --experiment`: one instant, no sliding velocity)."""
        per_side = self.run_frames(cycle, range(1))
        out = {}
        for surface in self.surfaces:
            parts = [per_side[k][0] for k, side in enumerate(self.sides) if side.pair.casting.name == surface.name]
            if len(parts) == 1:
                out[surface.name] = parts[0]
                continue
            pressure = sum(r.pressure_mpa for r in parts)
            dominant = np.argmax(np.stack([r.pressure_mpa for r in parts]), axis=0)
            points = np.choose(dominant[:, None], [r.target_points_mm for r in parts])
            out[surface.name] = self._merged_result(surface, 0, pressure, points, parts)
        return out

    def _merge(self, surface: WearSurface, cycle: Cycle, mine: list):
        """One surface's frames and results from the sides it casts in (module docstring)."""
        stacks = []
        for side, results in mine:
            f = SurfaceFrames.from_results(surface.name, cycle.times_s, results, cycle.period_s)
            f.sliding_velocity_mm_s = sliding_velocity(f.times_s, f.poses, f.target_points_mm,
                                                       surface.elements.normals, f.period_s,
                                                       where=f.pressure_mpa > 0)
            stacks.append((f, results))
        if len(stacks) == 1:
            return stacks[0]
        pressure = sum(f.pressure_mpa for f, _ in stacks)
        weighted = sum(f.pressure_mpa[..., None] * f.sliding_velocity_mm_s for f, _ in stacks)
        velocity = np.divide(weighted, pressure[..., None], out=np.zeros_like(weighted),
                             where=pressure[..., None] > 0)
        dominant = np.argmax(np.stack([f.pressure_mpa for f, _ in stacks]), axis=0)   # (F, n)
        points = np.choose(dominant[..., None], [f.target_points_mm for f, _ in stacks])
        merged = [self._merged_result(surface, i, pressure[i], points[i], [r[i] for _, r in stacks])
                  for i in range(len(cycle))]
        frames = SurfaceFrames(surface.name, np.asarray(cycle.times_s, float), stacks[0][0].poses, pressure, points,
                               np.array([r.summary.total_force_n for r in merged]), cycle.period_s)
        frames.sliding_velocity_mm_s = velocity
        return frames, merged

    @staticmethod
    def _merged_result(surface: WearSurface, i: int, p: np.ndarray, points: np.ndarray, parts: list) -> FrameResult:
        e = surface.elements
        loaded = np.flatnonzero(p > 0)
        compartments = {name: _summarise_rows(e, p, loaded[e.compartment_masks[code][loaded]])
                        for code, name in COMPARTMENT_NAMES.items() if code in e.compartment_masks}
        first = parts[0]
        return FrameResult(first.pose, p, np.maximum.reduce([r.interpenetration_mm for r in parts]),
                           first.target_face, points, _summarise_rows(e, p, loaded), compartments,
                           sum(r.saturated_elements for r in parts), first.iterations, first.free_dofs,
                           first.load_axis)


def pair_pose(cycle: Cycle, pair: str, i: int, primary: bool) -> np.ndarray:
    """Frame i's pose of the pair (target in casting): Cycle.poses for the primary pair."""
    if primary:
        return cycle.poses[i]
    poses = (cycle.pair_poses or {}).get(pair)
    require(poses is not None, f'cycle {cycle.name}: no poses for contact pair {pair!r}')
    return poses[i]
