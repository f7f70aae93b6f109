"""Interpenetration of the undeformed surfaces, measured along each element's normal.

The opposing (target) surface is intersected by one ray per element. Rays are moved into the
target's frame instead of moving the target, so the acceleration structure is built once per
target geometry. Embree (embreex, through trimesh) finds the hit triangle in float32; the
distance is then recomputed in float64 on that triangle's plane, which makes it exact to
rounding for the faceted surface.
"""
from dataclasses import dataclass, field

import numpy as np
import trimesh

from ..errors import InputError
from ..geometry.transforms import dot_columns, dot_rows, homogeneous, into_frame_matrix

ENGINES = ('embree', 'trimesh')


class RayEngine:
    """First-hit ray queries against one target mesh (mm, target frame)."""

    name = 'base'

    def __init__(self, mesh: trimesh.Trimesh):
        self.mesh = mesh
        # plain arrays, not trimesh's tracked ones: each view of those runs Python code
        self._v0 = np.array(mesh.triangles[:, 0, :], float)
        self._normals = np.array(mesh.face_normals, float)
        self.face_normals = self._normals                               # (faces, 3)
        self.normal_columns = np.ascontiguousarray(self._normals.T)     # (3, faces)
        self.plane_offsets = dot_rows(self._v0, self._normals)          # each triangle's plane: n . x = offset

    def first_face(self, origins: np.ndarray, directions: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def first_face_columns(self, origins: np.ndarray, directions: np.ndarray, far=None) -> np.ndarray:
        """first_face of rays given as columns, (3, k) each; far: hits beyond it along the ray are
        misses (directions of unit length)."""
        origins, directions = np.ascontiguousarray(origins.T), np.ascontiguousarray(directions.T)
        face = self.first_face(origins, directions)
        if far is not None:
            hit = face >= 0
            cos = dot_rows(directions[hit], self._normals[face[hit]])
            t = self.hit_distance(face[hit], origins[hit], cos)
            face[np.flatnonzero(hit)[t > far]] = -1
        return face

    def first_face_rows(self, origins: np.ndarray, directions: np.ndarray, far: float) -> np.ndarray:
        """first_face of rays given as (k, 3) rows, hits beyond `far` along the ray misses."""
        return self.first_face_columns(origins.T, directions.T, far)

    def cast(self, origins: np.ndarray, directions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(face index or -1, distance along the direction) of each ray's first hit."""
        face = self.first_face(origins, directions)
        hit = face >= 0
        t = np.full(len(origins), np.inf)
        t[hit] = self.hit_distance(face[hit], origins[hit], dot_rows(directions[hit], self._normals[face[hit]]))
        return face, t

    def hit_distance(self, faces: np.ndarray, origins: np.ndarray, cos: np.ndarray) -> np.ndarray:
        """Distance along each ray to the plane of its hit triangle, in float64 (cos: the ray
        direction dotted with that triangle's normal)."""
        return dot_rows(self._v0[faces] - origins, self._normals[faces]) / cos


class EmbreeEngine(RayEngine):
    """Intel Embree (embreex), the engine trimesh uses when it is installed, called directly.

    Embree works in float32, so the mesh is shifted to start at the origin, as trimesh does;
    trimesh's own wrapper is skipped because its per-call copies and checks cost more than
    Embree itself on the few hundred rays a load-mode iteration casts.
    """

    name = 'embree'

    def __init__(self, mesh: trimesh.Trimesh):
        super().__init__(mesh)
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh
        vertices = np.array(mesh.vertices, float)
        self._shift = vertices.min(axis=0)
        self._scene = rtcore_scene.EmbreeScene()
        # plain arrays: embreex reads them element by element, and a tracked array runs Python per view
        TriangleMesh(scene=self._scene, vertices=np.array(vertices - self._shift, np.float32),
                     indices=np.array(mesh.faces, np.int32))
        self.first_face(np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]]))  # build the BVH now

    def first_face(self, origins, directions):
        if len(origins) == 0:
            return np.zeros(0, dtype=np.int64)
        return self._scene.run((origins - self._shift).astype(np.float32),
                               directions.astype(np.float32)).astype(np.int64)

    def first_face_columns(self, origins, directions, far=None):
        """Embree's float32 rows are written straight from the columns, one pass each; far: the
        rays' end (Embree's tfar), None for unbounded."""
        k = origins.shape[1]
        if k == 0:
            return np.zeros(0, dtype=np.int32)
        rows_origins, rows_directions = np.empty((k, 3), np.float32), np.empty((k, 3), np.float32)
        np.subtract(origins, self._shift[:, None], out=rows_origins.T, casting='unsafe')
        rows_directions.T[...] = directions
        if far is None:
            return self._scene.run(rows_origins, rows_directions)
        return self._scene.run(rows_origins, rows_directions, dists=np.full(k, far, np.float32))


    def first_face_rows(self, origins, directions, far):
        """Embree's float32 rows straight from float64 rows, one pass each; far: Embree's tfar."""
        k = len(origins)
        if k == 0:
            return np.zeros(0, dtype=np.int32)
        rows_origins, rows_directions = np.empty((k, 3), np.float32), np.empty((k, 3), np.float32)
        np.subtract(origins, self._shift, out=rows_origins, casting='unsafe')
        rows_directions[...] = directions
        return self._scene.run(rows_origins, rows_directions, dists=np.full(k, far, np.float32))


class TrimeshRayEngine(RayEngine):
    """trimesh's pure numpy ray-triangle engine: the slow baseline the benchmarks compare with."""

    name = 'trimesh'

    def __init__(self, mesh: trimesh.Trimesh):
        super().__init__(mesh)
        from trimesh.ray.ray_triangle import RayMeshIntersector
        self._intersector = RayMeshIntersector(mesh)

    def first_face(self, origins, directions):
        faces = np.full(len(origins), -1, dtype=np.int64)
        tri, ray = self._intersector.intersects_id(origins, directions, multiple_hits=False)[:2]
        faces[ray] = tri
        return faces


def make_engine(mesh: trimesh.Trimesh, name: str = 'embree') -> RayEngine:
    if name == 'embree':
        return EmbreeEngine(mesh)
    if name == 'trimesh':
        return TrimeshRayEngine(mesh)
    raise InputError(f'ray engine must be one of {", ".join(ENGINES)}, got {name!r}')


def first_hits(mesh: trimesh.Trimesh, origins, directions) -> tuple[np.ndarray, np.ndarray]:
    """One-off ray query (set-up work such as projecting grids or measuring thickness)."""
    origins = np.ascontiguousarray(origins, float)
    directions = np.ascontiguousarray(directions, float)
    return EmbreeEngine(mesh).cast(origins, directions)


@dataclass
class Probe:
    """What one ray per element found on the posed target. Points, normals and rays are in the
    target's own frame, which is where a later pose's prediction needs them (clearance.py).

    Vectors are stored as columns, (3, n): each coordinate of all elements is one contiguous
    row, so the prediction over every element, run before each cast, works on whole rows.
    """

    interpenetration_mm: np.ndarray   # (n,) > 0 overlap, < 0 gap, -inf no target along the normal
    target_face: np.ndarray           # (n,) hit triangle of the target, -1 where none
    target_points_mm: np.ndarray      # (3, n) hit point, NaN where none
    target_normals_local: np.ndarray  # (3, n) normal of the hit triangle, NaN where none
    ray_origins_mm: np.ndarray        # (3, n) where each ray started (kept up to date where it missed)
    ray_directions: np.ndarray        # (3, n) and its direction (likewise)

    @property
    def hit(self) -> np.ndarray:
        return self.target_face >= 0

    def copy(self) -> 'Probe':
        return Probe(*(getattr(self, name).copy() for name in PROBE_FIELDS))


PROBE_FIELDS = ('interpenetration_mm', 'target_face', 'target_points_mm', 'target_normals_local', 'ray_origins_mm',
                'ray_directions')


def probe(centres_mm: np.ndarray, normals: np.ndarray, engine: RayEngine, target_pose: np.ndarray,
          reach_mm: float) -> Probe:
    """Cast from reach_mm behind each element centre along its normal towards the posed target.

    target_pose is the target frame in the casting frame. A hit on the back of the target
    (target normal along the element normal) is not a contact and counts as a miss.
    """
    rotation = target_pose[:3, :3]
    directions = rotation.T @ normals.T
    origins = into_frame_matrix(target_pose).T @ homogeneous(centres_mm - reach_mm * normals).T
    n = len(normals)
    found = Probe(np.full(n, -np.inf), np.full(n, -1, dtype=np.int64), np.full((3, n), np.nan),
                  np.full((3, n), np.nan), origins, directions)
    recast(found, np.arange(n), origins, directions, engine, reach_mm, fresh=True)
    return found


def recast(found: Probe, rows: np.ndarray, origins: np.ndarray, directions: np.ndarray, engine: RayEngine,
           reach_mm: float, fresh: bool = False) -> None:
    """Cast the rays of elements `rows` again and write what they find into `found`, in place.

    origins, directions: (3, len(rows)), those elements' rays at the new pose in the target
    frame (clearance.predict has them). fresh: `found` holds no earlier ray for these rows yet
    (misses then need no writing: its arrays start as misses).
    """
    face = engine.first_face_columns(origins, directions)
    hit = np.flatnonzero(face >= 0)
    faces = face[hit]
    m = engine.normal_columns[:, faces]
    ray = directions[:, hit]
    cos = dot_columns(m, ray)
    front = cos < 0
    if not front.all():
        hit, faces, m, ray, cos = hit[front], faces[front], m[:, front], ray[:, front], cos[front]
    start = origins[:, hit]
    t = (engine.plane_offsets[faces] - dot_columns(start, m)) / cos
    if not fresh and len(hit) < len(rows):
        missed = np.ones(len(rows), bool)
        missed[hit] = False
        lost = rows[missed]
        found.interpenetration_mm[lost] = -np.inf
        found.target_face[lost] = -1
        found.target_points_mm[:, lost] = np.nan
        found.target_normals_local[:, lost] = np.nan
        found.ray_origins_mm[:, lost] = origins[:, missed]   # what the prediction of a miss starts from
        found.ray_directions[:, lost] = directions[:, missed]
    kept = rows[hit]
    found.interpenetration_mm[kept] = reach_mm - t
    found.target_face[kept] = faces
    found.target_points_mm[:, kept] = start + t * ray
    found.target_normals_local[:, kept] = m


PROXIMITIES = ('deepest', 'nearest')
"""How an element's interpenetration is found. deepest (probe): the deepest crossing of the target
facing the element within reach behind its centre, met by a ray cast from there along the normal.
nearest (probe_nearest): OpenSim-JAM's proximity (Smith et al. 2018; Smith2018ArticularContactForce),
the first crossing met going from the centre into the element's own layer (along -normal), either
facing, at a depth in (0, max). The two agree where the normal line crosses the target once; where
it crosses twice (an edge of one cartilage through a ridge of the other), they differ."""


@dataclass
class Hits:
    """What a bounded probe found, its hits only: the few per cent of a natural knee's elements
    that meet the target, kept compact where a frame's contact is found ahead of its pressures
    (joint.paired.PairedJoint.locate_frames). Probe.from_hits gives the full per-element Probe."""

    count: int                    # elements of the casting surface
    rows: np.ndarray              # (k,) the elements hit
    depth_mm: np.ndarray          # (k,) their interpenetration
    target_face: np.ndarray       # (k,)
    target_points_mm: np.ndarray  # (k, 3) target frame
    target_normals_local: np.ndarray   # (k, 3)
    ray_directions: np.ndarray    # (k, 3) target frame
    velocities: tuple | None = field(default=None, repr=False, compare=False)
    """(pose rate's bytes, (k, 3) sliding velocity of every hit at that rate), kept by joint.merge:
    a looped cycle's later steps meet these hits at the same rate again."""


def probe_from_hits(hits: Hits) -> Probe:
    """The Probe of the elements: misses everywhere but at the hits; the ray arrays hold the hits'
    rays (a bounded ray predicts nothing later)."""
    n = hits.count
    points, target_normals = np.full((n, 3), np.nan), np.full((n, 3), np.nan)
    points[hits.rows], target_normals[hits.rows] = hits.target_points_mm, hits.target_normals_local
    depth, target_face = np.full(n, -np.inf), np.full(n, -1, dtype=np.int64)
    depth[hits.rows], target_face[hits.rows] = hits.depth_mm, hits.target_face
    origins = hits.target_points_mm - hits.depth_mm[:, None] * hits.ray_directions
    return Probe(depth, target_face, points.T, target_normals.T, origins.T, hits.ray_directions.T)


def probe_nearest(centres_mm: np.ndarray, normals: np.ndarray, engine: RayEngine, target_pose: np.ndarray,
                  max_mm: float, rows: np.ndarray | None = None) -> Probe:
    """OpenSim-JAM's proximity of each element (PROXIMITIES): one ray per element, cast from its
    centre along -normal and stopped at max_mm; misses (and gaps) have no target.

    rows: cast only these elements (contact.nearby: the others cannot reach the target); the
    rest are misses."""
    return probe_from_hits(nearest_hits(centres_mm, normals, engine, target_pose, max_mm, rows))


def nearest_hits(centres_mm: np.ndarray, normals: np.ndarray, engine: RayEngine, target_pose: np.ndarray,
                 max_mm: float, rows: np.ndarray | None = None) -> Hits:
    """probe_nearest's hits. The rays are worked on as (k, 3) rows, the layout Embree reads, and
    only the hits' as more: a natural knee's frame casts some 23,000 rays, of which a third hit."""
    n = len(normals)
    rows = np.arange(n) if rows is None else rows
    rotation = target_pose[:3, :3]
    origins = (np.take(centres_mm, rows, axis=0) - target_pose[:3, 3]) @ rotation    # the target's frame
    directions = np.take(normals, rows, axis=0) @ -rotation   # rows by take and compress: transforms.put_rows
    face = engine.first_face_rows(origins, directions, max_mm)
    hit = np.flatnonzero(face >= 0)
    faces = face[hit]
    m, ray, start = (np.take(engine.face_normals, faces, axis=0), np.take(directions, hit, axis=0),
                     np.take(origins, hit, axis=0))
    t = (engine.plane_offsets[faces] - dot_rows(start, m)) / dot_rows(m, ray)
    keep = (t > 0) & (t < max_mm)
    hit, faces, t = hit[keep], faces[keep], t[keep]
    m, ray, start = (np.compress(keep, a, axis=0) for a in (m, ray, start))
    return Hits(n, rows[hit], t, faces, start + t[:, None] * ray, m, ray)
