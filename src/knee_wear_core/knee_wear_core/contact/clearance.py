"""Which elements need a new ray at a new pose: a bound on interpenetration from the last ray.

On a conforming insert a few hundred of 5,000 elements touch, yet rays for all of them were most
of a load-mode frame's cost. Each element's last ray found a target triangle. At a new pose that
triangle's plane has moved rigidly with the target, so the interpenetration against the plane
is known exactly without a ray; the real surface leaves that plane only by its curvature over
the distance the target slid across the ray (the slip), at most slip^2 / (2 radius) along the
surface normal for a surface that bends no tighter than `radius`. An element whose bound stays
clear of contact cannot carry load at the new pose and needs no ray.
"""
from dataclasses import dataclass

import numpy as np

from .raycast import Probe
from ..geometry.transforms import dot_columns, into_frame_matrix

CLEARANCE_MM = 0.25
"""Elements closer than this to contact (by their bound) are cast and form load mode's linear
model, which so sees the elements a step is about to bring into contact."""
SMALLEST_RADIUS_MM = 2.0
"""The tightest bend assumed of the target surface near contact (mm). Femoral and patellar
components bend over radii of 10 mm and more; 2 mm leaves room for faceting and for ridges."""
SLIP_LIMIT_MM = 2.0
"""Beyond this slip since an element's last ray, the curvature allowance is not trusted: cast it."""
GRAZING = 0.2
"""|cos| between element and target normals below this: the bound is too sensitive; cast it."""
MISS_SHIFT_MM = 0.25
"""A ray that found no target is cast again once it has moved this far through the target frame."""


@dataclass
class Prediction:
    """Each element's interpenetration at a new pose, from its last ray, without casting."""

    interpenetration_mm: np.ndarray   # against the moved plane of the last hit triangle; -inf: last ray missed
    bound_mm: np.ndarray              # upper bound of the true value; +inf: none, cast the element
    ray_origins_mm: np.ndarray        # (3, n) each element's ray at the new pose, target frame
    ray_directions: np.ndarray        # (3, n) (raycast.recast casts these)


def predict(last: Probe, normal_columns: np.ndarray, ray_origin_columns: np.ndarray, target_pose: np.ndarray,
            reach_mm: float, radius_mm: float = SMALLEST_RADIUS_MM) -> Prediction:
    """Interpenetration and its upper bound at target_pose from each element's last ray (mm).

    The bound holds where the target bends no tighter than radius_mm: on articular surfaces
    near contact, not necessarily at a component's rim or in a notch (tested on the DM femur).
    normal_columns (3, n): the element normals; ray_origin_columns (4, n): each element's ray
    origin in the casting frame (centre - reach * normal), homogeneous (transforms.homogeneous),
    both as columns (contiguous rows are what make this fast; transposed views work too).
    A bound of -inf: the last ray missed the target and has barely moved since.
    """
    d = target_pose[:3, :3].T @ normal_columns              # the rays now, in the target frame (unit)
    o = into_frame_matrix(target_pose).T @ ray_origin_columns
    m = last.target_normals_local                           # NaN where the last ray missed
    to_point = last.target_points_mm - o
    cos = dot_columns(m, d)
    facing = cos < -GRAZING
    along_ray = dot_columns(to_point, d)
    along = dot_columns(m, to_point) / np.where(facing, cos, -1.0)
    # the slip: from the ray's foot on the moved plane to the old hit point, squared
    slip2 = np.maximum(dot_columns(to_point, to_point) - 2 * along * along_ray + along * along, 0.0)
    planar = np.where(facing, reach_mm - along, -np.inf)
    bound = np.where(facing & (slip2 <= SLIP_LIMIT_MM ** 2), planar + slip2 / (2 * radius_mm) / np.abs(cos), np.inf)
    miss = np.flatnonzero(last.target_face < 0)
    if len(miss):
        moved = np.linalg.norm(o[:, miss] - last.ray_origins_mm[:, miss], axis=0) + \
            2 * reach_mm * np.linalg.norm(d[:, miss] - last.ray_directions[:, miss], axis=0)
        bound[miss] = np.where(moved <= MISS_SHIFT_MM, -np.inf, np.inf)
    return Prediction(planar, bound, o, d)
