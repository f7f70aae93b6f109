"""Which elements can touch the target at all: a conservative cull before bounded ray casting.

With OpenSim-JAM's proximity (raycast.probe_nearest) a ray ends at max_mm, so an element can only
find the target if some target point lies within max_mm of its centre. Both surfaces are binned
once into cubes (side CUBE_MM) in their own frames; per frame the few hundred cube centres of the
target are posed into the casting frame and compared with the casting's. An element is cast only
if its cube comes within (casting cube radius + target cube radius + max_mm) of a target cube, so
no element that could hit is skipped: the contact is the same as casting every element. A femur
against the tibia casts about half of its 29,782 triangles, against the patella about a third.
"""
import numpy as np
from scipy.spatial import cKDTree

CUBE_MM = 3.0


def _cubes(points_mm: np.ndarray, extent_mm: float = 0.0):
    """(cube index of each point, cube centres (k, 3), bounding radius of a cube's contents)."""
    keys = np.floor(points_mm / CUBE_MM).astype(np.int64)
    unique, index = np.unique(keys, axis=0, return_inverse=True)
    return index.ravel(), (unique + 0.5) * CUBE_MM, CUBE_MM * np.sqrt(3) / 2 + extent_mm


class Nearby:
    """The cubes of one casting surface's elements and one target mesh (mm, each in its frame)."""

    def __init__(self, centres_mm: np.ndarray, target_triangles_mm: np.ndarray, max_mm: float):
        self.element_cube, self.casting_centres, casting_radius = _cubes(centres_mm)
        middle = target_triangles_mm.mean(axis=1)
        reach = float(np.linalg.norm(target_triangles_mm - middle[:, None], axis=2).max())
        _, self.target_centres, target_radius = _cubes(middle, reach)   # a hit lies within reach of a centroid
        self.limit = casting_radius + target_radius + max_mm

    def rows(self, target_pose: np.ndarray) -> np.ndarray:
        """Indices of the elements that may find the target posed at target_pose (target in casting)."""
        posed = self.target_centres @ target_pose[:3, :3].T + target_pose[:3, 3]
        gap, _ = cKDTree(posed).query(self.casting_centres, distance_upper_bound=self.limit)
        return np.flatnonzero(np.isfinite(gap)[self.element_cube])
