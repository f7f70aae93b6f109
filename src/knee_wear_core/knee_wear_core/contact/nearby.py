"""Which elements can touch the target at all: a conservative cull before bounded ray casting.

With OpenSim-JAM's proximity (raycast.probe_nearest) an element's ray is the segment from its
centre c to c - max_mm * n, so it can only find the target if the target crosses that segment.
The casting elements are grouped once into small cubes (side CUBE_MM); a cube's segments all lie
in one capsule (the axis from the cube's mean centre along its mean -normal, max_mm long, and the
radius that holds every segment's two ends), which SAMPLES spheres along the axis cover. The target
is described once by a distance field on a grid in its own frame (TargetField): a lower bound on
the distance from any point to the target's triangles. Per frame the few thousand sphere centres
are posed into the target frame and looked up in the field; an element is cast only if one of its
cube's spheres may reach the target. No element that could hit is skipped, so the contact is the
same as casting every element: a natural femur against the tibia casts about a quarter of its
29,782 triangles, where comparing 3 mm cubes' centres within max_mm cast a half.
"""
import numpy as np
from scipy.ndimage import distance_transform_edt

CUBE_MM = 2.0
SAMPLES = 3
VOXEL_MM = 0.75
SLACK_MM = 0.01
"""Room for Embree's float32 hits: a hit it reports lies within about 1e-5 mm of its triangle."""


def _groups(points_mm: np.ndarray, side_mm: float) -> tuple[np.ndarray, int]:
    """(cube index of each point, number of cubes), the cubes in the order of their (x, y, z) keys.
    The keys are folded into one integer in that order: unique over rows sorted the rows as
    records, a fifth of a natural knee's cull build."""
    keys = np.floor(points_mm / side_mm).astype(np.int64)
    if not len(keys):
        return np.zeros(0, np.int64), 0
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    _, index = np.unique((keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2], return_inverse=True)
    index = index.ravel()
    return index, int(index.max()) + 1


def _mean_rows(values: np.ndarray, index: np.ndarray, count: int) -> np.ndarray:
    out = np.zeros((count, values.shape[1]))
    np.add.at(out, index, values)
    return out / np.bincount(index, minlength=count)[:, None]


def _distance_to_axis(points: np.ndarray, start: np.ndarray, direction: np.ndarray, length: float) -> np.ndarray:
    """Distance of each point from the segment start -> start + length * direction (rows)."""
    along = np.clip(np.einsum('ij,ij->i', points - start, direction), 0.0, length)
    return np.linalg.norm(points - (start + along[:, None] * direction), axis=1)


class TargetField:
    """A lower bound on the distance from a point to a mesh's triangles, on a grid in the mesh's
    frame: the Euclidean distance transform of the voxels holding a triangle's centroid, less the
    voxel's and the triangle's own extent. Points off the grid are farther than `margin_mm`: they are
    clipped onto its rim, which is marked out of reach."""

    def __init__(self, triangles_mm: np.ndarray, margin_mm: float, voxel_mm: float = VOXEL_MM):
        middle = triangles_mm.mean(axis=1)
        reach = float(np.linalg.norm(triangles_mm - middle[:, None], axis=2).max())  # a triangle within reach of its centroid
        self.margin_mm = margin_mm
        pad = margin_mm + reach + voxel_mm
        self.origin, self.voxel_mm = middle.min(axis=0) - pad, voxel_mm
        shape = np.floor((middle.max(axis=0) + pad - self.origin) / voxel_mm).astype(np.int64) + 1
        empty = np.ones(shape, bool)
        empty[tuple(np.floor((middle - self.origin) / voxel_mm).astype(np.int64).T)] = False
        # a point to its voxel's centre, that centre to the nearest occupied one's, that one's centre to the centroid, the centroid to its triangle
        bound = distance_transform_edt(empty) * voxel_mm - np.sqrt(3) * voxel_mm - reach
        bound[[0, -1]] = bound[:, [0, -1]] = bound[:, :, [0, -1]] = np.inf   # the grid's rim: where points off it are clipped to
        self.lower_bound_mm, self.shape = bound.ravel(), shape
        self.strides = np.array([shape[1] * shape[2], shape[2], 1])

    def voxels(self, rotation: np.ndarray, offset_mm: np.ndarray):
        """(scale, shift) that take casting-frame points p to grid coordinates p @ scale + shift, for the
        target posed at (rotation, offset_mm) in the casting frame."""
        return rotation / self.voxel_mm, (-offset_mm @ rotation - self.origin) / self.voxel_mm

    def may_reach(self, points_mm: np.ndarray, radius_mm: np.ndarray, target_pose: np.ndarray) -> np.ndarray:
        """Whether the target, posed at target_pose in the points' frame, may come within radius_mm of
        each point (False: it certainly does not)."""
        scale, shift = self.voxels(target_pose[:3, :3], target_pose[:3, 3])
        voxel = (points_mm @ scale + shift).astype(np.int64)  # truncation towards 0 only matters off the grid
        np.clip(voxel, 0, self.shape - 1, out=voxel)
        return self.lower_bound_mm[voxel @ self.strides] <= radius_mm


class Kept:
    """What was built for a mesh, by the digest of its arrays, shared by the pairs that cast onto
    one mesh (a natural femur is the target of two); the last KEPT meshes', so a process that
    builds joint after joint (a sweep's worker) holds no more."""

    KEPT = 8

    def __init__(self):
        self._built = {}

    def get(self, key):
        value = self._built.pop(key, None)
        if value is not None:
            self._built[key] = value   # most recently used last
        return value

    def put(self, key, value):
        self._built[key] = value
        while len(self._built) > self.KEPT:
            self._built.pop(next(iter(self._built)))
        return value


def content_key(*arrays) -> bytes:
    import hashlib
    digest = hashlib.blake2b(digest_size=16)
    for array in arrays:
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.digest()


_FIELDS = Kept()   # the widest TargetField built for a mesh's triangles


def target_field(triangles_mm: np.ndarray, margin_mm: float) -> 'TargetField':
    """A TargetField of these triangles reaching at least margin_mm (the first built wide enough
    serves the other pairs that cast onto them)."""
    key = content_key(triangles_mm)
    field = _FIELDS.get(key)
    if field is None or field.margin_mm < margin_mm:
        field = _FIELDS.put(key, TargetField(triangles_mm, margin_mm))
    return field


class Nearby:
    """The capsules of one casting surface's rays (mm, casting frame) and the field of one target
    mesh (mm, its frame)."""

    def __init__(self, centres_mm: np.ndarray, normals: np.ndarray, target_triangles_mm: np.ndarray,
                 max_mm: float):
        self.element_cube, count = _groups(centres_mm, CUBE_MM)
        start = _mean_rows(centres_mm, self.element_cube, count)
        axis = -_mean_rows(normals, self.element_cube, count)
        size = np.linalg.norm(axis, axis=1)
        axis = np.where(size[:, None] > 1e-9, axis / np.maximum(size, 1e-300)[:, None], [0.0, 0.0, 1.0])  # any axis bounds
        ends = [centres_mm, centres_mm - max_mm * normals]
        each = np.maximum(*(_distance_to_axis(p, start[self.element_cube], axis[self.element_cube], max_mm) for p in ends))
        radius = np.zeros(count)
        np.maximum.at(radius, self.element_cube, each)
        step = max_mm / SAMPLES
        self.spheres = np.concatenate([start + ((j + 0.5) * step) * axis for j in range(SAMPLES)])
        self.radius_mm = np.tile(radius + step / 2 + SLACK_MM, SAMPLES)
        self.cubes = count
        self.margin_mm = float(self.radius_mm.max()) if count else 0.0
        self._target, self._field = target_triangles_mm, None

    @property
    def field(self) -> TargetField:
        """The target's field, on first use (run.parallel.warm_joint builds the widest of a mesh's
        first, which then serves its narrower culls: a natural femur's was built twice)."""
        if self._field is None:
            self._field = target_field(self._target, self.margin_mm)
        return self._field

    def rows(self, target_pose: np.ndarray) -> np.ndarray:
        """Indices of the elements that may find the target posed at target_pose (target in casting)."""
        near = self.field.may_reach(self.spheres, self.radius_mm, target_pose).reshape(SAMPLES, self.cubes).any(axis=0)
        return np.flatnonzero(near[self.element_cube])
