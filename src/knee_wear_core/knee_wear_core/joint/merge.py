"""One surface's contact at one frame from the several pairs it takes part in (joint.paired).

Its pressure is the pairs' sum; the opposing point and the target triangle are those of the pair
pressing hardest there (the first where none does), the interpenetration the deepest; the sliding
velocity is the pressure-weighted mean of the pairs' velocities. Each is one numpy pass over the
surface's elements, or over those a pair loads.
"""
import numpy as np

from ..contact.elements import ContactElements
from ..contact.pair import FrameResult, Loaded, summaries
from ..geometry.transforms import put_rows
from ..wear.sliding_velocity import sliding_velocity_at


def merged_result(elements: ContactElements, parts: list[FrameResult], points: bool = True) -> FrameResult:
    """The pairs' FrameResults `parts` on one surface's elements as one (the first gives the pose,
    target face, iterations and free DOFs). points: merge the opposing points too (False: None,
    where the velocity is taken from the parts and the points are not kept)."""
    p = sum(r.pressure_mpa for r in parts)
    points = _hardest_points(parts) if points else None
    summary, compartments = summaries(elements, p)
    first = parts[0]
    depths = [r.interpenetration_mm for r in parts]
    deepest = None if any(d is None for d in depths) else np.maximum.reduce(depths)   # None: not kept
    return FrameResult(first.pose, p, deepest,
                       first.target_face, points, summary, compartments,
                       sum(r.saturated_elements for r in parts), first.iterations, first.free_dofs,
                       first.load_axis)


def _hardest_points(parts: list[FrameResult]) -> np.ndarray:
    points, best = np.array(parts[0].target_points_mm), parts[0].pressure_mpa
    for part in parts[1:]:
        harder = part.pressure_mpa > best   # ties stay with the earlier pair
        np.copyto(points, part.target_points_mm, where=harder[:, None])
        best = np.maximum(best, part.pressure_mpa)
    return points


def merged_velocity(parts: list[FrameResult], rates: list[np.ndarray], normals: np.ndarray,
                    pressure_mpa: np.ndarray) -> np.ndarray:
    """(n, 3) sliding velocity at one frame: each pair's where it loads the element (its rate
    dT/dt at this frame, its opposing points), weighted by its pressure where several pairs are
    merged; pressure_mpa their sum; 0 where none loads."""
    out = np.zeros((len(normals), 3))
    for part, rate in zip(parts, rates):
        rows, pressure, points = _loaded(part)
        velocity = _velocity(part.loaded, rate, normals) if part.loaded is not None else \
            sliding_velocity_at(rate, points, normals[rows])
        if len(parts) == 1:
            put_rows(out, rows, velocity)
            return out
        put_rows(out, rows, np.take(out, rows, axis=0) + pressure[:, None] * velocity)
    rows = np.flatnonzero(pressure_mpa > 0)   # row by row, not out[rows] /= ...: 2-D fancy updates are slow
    put_rows(out, rows, np.take(out, rows, axis=0) / np.take(pressure_mpa, rows)[:, None])
    return out


def _velocity(loaded: Loaded, rate: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """sliding_velocity_at of a side's loaded elements. Where they come from kept hits
    (contact.located), the velocity of every hit at this rate is kept with the hits: a looped
    cycle's later steps meet the same hits at the same rates, and only which of them are loaded
    changes with the wear. The same numbers, row by row (tests/test_located.py)."""
    if loaded.hits is None:
        return sliding_velocity_at(rate, loaded.target_points_mm, normals[loaded.rows])
    key = np.ascontiguousarray(rate).tobytes()
    kept = loaded.hits.velocities
    if kept is None or kept[0] != key:
        kept = (key, sliding_velocity_at(rate, loaded.hits.target_points_mm, normals[loaded.hits.rows]))
        loaded.hits.velocities = kept
    return np.take(kept[1], loaded.of_hits, axis=0)


def _loaded(part: FrameResult) -> tuple:
    """(rows, pressures, opposing points) of the elements the part loads: FrameResult.loaded's
    where it was evaluated so (ContactPair.evaluate_loaded), else from its full arrays."""
    if part.loaded is not None:
        return part.loaded.rows, part.loaded.pressure_mpa, part.loaded.target_points_mm
    rows = np.flatnonzero(part.pressure_mpa > 0)
    return rows, part.pressure_mpa[rows], np.take(part.target_points_mm, rows, axis=0)
