"""One contact frame: interpenetration, pressure per element, resultants, and load-mode equilibrium.

A ContactPair holds the casting surface's elements (which receive the pressure map) and the
target surface (rigid, or a second layer for the lumped two-layer law of seed 000 section 2.2).
Poses are the target frame in the casting frame (4x4, mm).
"""
import weakref
from dataclasses import dataclass, field

import numpy as np

from .elements import ContactElements
from ..errors import InputError, require
from ..geometry.surfaces import COMPARTMENT_NAMES, Surface
from .pressure import LAWS, Material, prescribed_pressure_mpa, pressure_mpa, saturated
from .clearance import CLEARANCE_MM, predict
from .located import LocatedAt, pose_key
from .nearby import Kept, Nearby, content_key
from .raycast import ENGINES, PROXIMITIES, Hits, Probe, make_engine, nearest_hits, probe, probe_from_hits, recast
from ..geometry.transforms import axis_angle_matrix, homogeneous

FREE_DOFS = ('si', 'vv', 'ml')


@dataclass
class TargetLayer:
    """Thickness and damage of a deformable target, per target triangle (mm)."""

    thickness_mm: np.ndarray
    damage_mm: np.ndarray


@dataclass
class Summary:
    """Resultants of a set of elements (the whole surface or one compartment)."""

    total_force_n: float
    force_n: np.ndarray          # contact force the casting exerts on the target, casting frame
    moment_nmm: np.ndarray       # about the casting origin
    contact_area_mm2: float
    peak_pressure_mpa: float
    mean_pressure_mpa: float
    cop_mm: np.ndarray
    elements_in_contact: int

    def as_dict(self) -> dict:
        return {
            'total_force_n': self.total_force_n,
            'contact_area_mm2': self.contact_area_mm2,
            'peak_pressure_mpa': self.peak_pressure_mpa,
            'mean_pressure_mpa': self.mean_pressure_mpa,
            'cop_mm': [float(c) for c in self.cop_mm],
            'elements_in_contact': self.elements_in_contact,
        }


@dataclass
class Loaded:
    """The elements a side loads at one frame, ascending, with their pressures and opposing
    points (target frame): all a paired joint's merge and sliding velocity read, where scanning
    and filling the full per-element arrays cost more than the few per cent loaded."""

    rows: np.ndarray
    pressure_mpa: np.ndarray
    target_points_mm: np.ndarray
    hits: Hits | None = None          # the bounded hits these are of, if any (joint.merge reuses them)
    of_hits: np.ndarray | None = None  # the position of each in hits


@dataclass
class FrameResult:
    pose: np.ndarray
    pressure_mpa: np.ndarray
    interpenetration_mm: np.ndarray
    target_face: np.ndarray
    target_points_mm: np.ndarray
    summary: Summary
    compartments: dict = field(default_factory=dict)
    saturated_elements: int = 0
    iterations: int = 0
    free_dofs: np.ndarray | None = None
    """Load mode: the solved free DOFs (si, vv, ml as requested; mm, rad) from the prescribed pose."""
    load_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 1.0, 0.0]))
    rays: Probe | None = None
    """Load mode: every element's last ray, where the next frame's solve starts from. Elements not
    cast at this pose (provably clear of contact) keep their last ray's values in the arrays above."""
    sliding_velocity_mm_s: np.ndarray | None = None
    """(n, 3), where the joint computes it with the frame (joint.paired); else from the cycle's frames."""
    loaded: Loaded | None = None
    """ContactPair.evaluate_loaded's: the loaded elements, in place of the full opposing points."""

    @property
    def axial_force_n(self) -> float:
        """Contact force component along the casting's mean normal (what load mode balances)."""
        return float(self.summary.force_n @ self.load_axis)

    def as_dict(self) -> dict:
        out = dict(self.summary.as_dict(), axial_force_n=self.axial_force_n)
        if self.compartments:
            out['compartments'] = {name: dict(s.as_dict(), axial_force_n=float(s.force_n @ self.load_axis))
                                   for name, s in self.compartments.items()}
        return out


def summarise(elements: ContactElements, pressure: np.ndarray, mask=None) -> Summary:
    """Force, moment, area, peak and mean pressure and centre of pressure (seed 002)."""
    touching = pressure > 0 if mask is None else (pressure > 0) & mask
    return _summarise_rows(elements, pressure, np.flatnonzero(touching))


def _summarise_rows(elements: ContactElements, pressure: np.ndarray, rows: np.ndarray) -> Summary:
    return _summary(pressure[rows], elements.resultant_weights[rows])


def _summary(p: np.ndarray, weights: np.ndarray) -> Summary:
    """Summary of loaded elements with pressures p and their rows of ContactElements.resultant_weights:
    one product gives force, moment, the centre of pressure's sum and the total load."""
    sums = p @ weights
    force, moment, total, area = sums[0:3], sums[3:6], float(sums[9]), float(weights[:, 9].sum())
    cop = sums[6:9] / total if total > 0 else np.full(3, np.nan)
    return Summary(float(np.linalg.norm(force)), force, moment, area,
                   float(p.max(initial=0.0)), total / area if area > 0 else 0.0, cop, len(p))


def summaries(elements: ContactElements, pressure: np.ndarray) -> tuple[Summary, dict]:
    """The whole surface's Summary and each compartment's, from its loaded elements gathered once."""
    loaded = np.flatnonzero(pressure > 0)
    return summaries_of(elements, loaded, pressure[loaded])


def summaries_of(elements: ContactElements, loaded: np.ndarray, p: np.ndarray) -> tuple[Summary, dict]:
    """summaries from the loaded elements' rows (ascending) and pressures alone."""
    weights = np.take(elements.resultant_weights, loaded, axis=0)   # rows by take: transforms.put_rows
    present = [(code, name) for code, name in COMPARTMENT_NAMES.items() if code in elements.compartment_masks]
    codes = elements.compartment[loaded] if present else None
    compartments = {}
    for code, name in present:
        mine = codes == code
        compartments[name] = _summary(np.compress(mine, p), np.compress(mine, weights, axis=0))
    return _summary(p, weights), compartments


class ContactPair:
    """Casting elements against one target surface, with a material and a pressure law."""

    def __init__(self, casting: Surface, elements: ContactElements, target: Surface, material: Material,
                 law: str = 'linear', target_layer: TargetLayer | None = None, engine: str = 'embree',
                 reach_mm: float | None = None, proximity: str = 'deepest', max_proximity_mm: float | None = None):
        """proximity, max_proximity_mm: how interpenetration is found (raycast.PROXIMITIES); nearest
        is OpenSim-JAM's, up to max_proximity_mm (default: the reach), kinematic mode only."""
        require(law in LAWS, f'pressure law must be one of {", ".join(LAWS)}, got {law!r}')
        require(len(elements) > 0, f'surface {casting.name}: no contact elements')
        self.casting, self.elements, self.target = casting, elements, target
        self.material, self.law, self.target_layer = material, law, target_layer
        require(engine in ENGINES, f'ray engine must be one of {", ".join(ENGINES)}, got {engine!r}')
        self.engine_name, self._engine = engine, None
        total = float(elements.thickness_mm.max())
        if target_layer is not None:
            require(len(target_layer.thickness_mm) == len(target.mesh.faces),
                    f'surface {target.name}: target thickness needs one value per triangle')
            total += float(target_layer.thickness_mm.max())
        self.reach_mm = reach_mm if reach_mm is not None else 2.0 * total + 2.0
        require(proximity in PROXIMITIES, f'proximity must be one of {", ".join(PROXIMITIES)}, got {proximity!r}')
        self.proximity = proximity
        self.max_proximity_mm = max_proximity_mm if max_proximity_mm is not None else self.reach_mm
        axis = elements.normals.T @ elements.areas_mm2
        self.load_axis = axis / np.linalg.norm(axis)

    @property
    def engine(self):
        """The ray engine, built on first use: a joint that only carries elements (the wear
        node's, or one whose contact runs in worker processes) never pays for the BVH."""
        if self._engine is None:
            self._engine = shared_engine(self.target.mesh, self.engine_name)
        return self._engine

    @property
    def nearby(self) -> Nearby:
        """The cull of elements that cannot reach the target (bounded rays only), built on first use."""
        if getattr(self, '_nearby', None) is None:
            self._nearby = Nearby(self.elements.centres_mm, self.elements.normals,
                                  np.asarray(self.target.mesh.triangles, float), self.max_proximity_mm)
        return self._nearby

    # ------------------------------------------------------------ kinematic mode

    def layer(self, target_face: np.ndarray, rows=None) -> tuple[np.ndarray, np.ndarray]:
        """Lumped thickness and damage: own values plus the target's at the hit triangle.

        rows: only these elements, an integer array (target_face then holds just their hits)."""
        e = self.elements
        if rows is None:
            h, delta = e.thickness_mm.copy(), e.damage_mm.copy()
        else:
            h, delta = e.thickness_mm[rows], e.damage_mm[rows]   # gathered: copies already
        layer = self.target_layer
        if layer is not None:
            hit = slice(None) if target_face.min(initial=0) >= 0 else target_face >= 0   # all hit (Hits): no mask
            h[hit] += layer.thickness_mm[target_face[hit]]
            delta[hit] += layer.damage_mm[target_face[hit]]
        return h, delta

    def locate(self, pose: np.ndarray):
        """Kinematic mode's geometry at a prescribed pose, before any pressure: the elements' rays
        and what they meet, which no damage changes (Hits with bounded rays, else a Probe).
        Bounded hits are kept by pose (contact.located): a looped cycle's later steps find them."""
        check_pose(pose)
        if self.proximity != 'nearest':
            return probe(self.elements.centres_mm, self.elements.normals, self.engine, pose, self.reach_mm)
        kept, key = self.located_at(), pose_key(pose)
        hits = kept.get(key)
        if hits is None:
            hits = nearest_hits(self.elements.centres_mm, self.elements.normals, self.engine, pose,
                                self.max_proximity_mm, self.nearby.rows(pose))
            kept.put(key, hits)
        return hits

    def has_located(self, pose: np.ndarray) -> bool:
        """Whether locate(pose) is kept (a worker takes the segments it has found before first)."""
        return self.proximity == 'nearest' and pose_key(pose) in self.located_at()

    def located_at(self) -> LocatedAt:
        """This pair's kept hits; new ones where its geometry is not that they were found with (a
        copy of the pair, given other elements or another target, shares the attribute)."""
        geometry = (self.elements.centres_mm, self.elements.normals, self.target.mesh, self.max_proximity_mm)
        kept = getattr(self, '_located', None)
        if kept is None or not kept.found_with(geometry):
            kept = self._located = LocatedAt(geometry)
        return kept

    def evaluate(self, pose: np.ndarray, located=None) -> FrameResult:
        """Kinematic mode: the whole pose is prescribed. located: locate(pose), if found before."""
        found = located if located is not None else self.locate(pose)
        if isinstance(found, Hits):
            found = probe_from_hits(found)
        hit = np.flatnonzero(found.target_face >= 0)  # only these can press: a miss's strain is 0 (a few %)
        h, delta = self.layer(found.target_face[hit], hit)
        p = np.zeros(len(self.elements))
        p[hit] = pressure_mpa(self.law, self.material, found.interpenetration_mm[hit], h, delta)[0]
        return self._result(pose, found, p, h, delta, rows=hit)

    def evaluate_loaded(self, pose: np.ndarray, located=None, summarised: bool = True) -> FrameResult:
        """evaluate, the same pressures and resultants, with the loaded elements (FrameResult.loaded)
        in place of the full interpenetration, target faces and opposing points: a paired joint's
        cycle keeps no more (joint.paired.PER_ELEMENT). summarised False: no resultants (summary
        None, no compartments), for a side whose pressures are summed with another's and summarised
        only then (joint.merge.merged_result)."""
        found = located if located is not None else self.locate(pose)
        n = len(self.elements)
        hits = found if isinstance(found, Hits) else None
        if hits is not None:
            rows, depth, faces, points = found.rows, found.depth_mm, found.target_face, found.target_points_mm
        else:
            rows = np.flatnonzero(found.target_face >= 0)
            depth, faces, points = found.interpenetration_mm[rows], found.target_face[rows], found.target_points_mm.T[rows]
        h, delta = self.layer(faces, rows)
        if hits is not None:   # a bounded hit's depth is finite
            pressure, saturated_count = prescribed_pressure_mpa(self.law, self.material, depth, h, delta)
        else:
            pressure = pressure_mpa(self.law, self.material, depth, h, delta)[0]
            saturated_count = int(saturated(self.law, depth, h, delta).sum())
        p = np.zeros(n)
        p[rows] = pressure
        loaded = np.flatnonzero(pressure > 0)
        loaded = Loaded(rows[loaded], pressure[loaded], np.take(points, loaded, axis=0), hits,
                        loaded if hits is not None else None)
        summary, compartments = summaries_of(self.elements, loaded.rows, loaded.pressure_mpa) if summarised else (None, {})
        return FrameResult(pose, p, None, None, None, summary, compartments, saturated_count, 0,
                           load_axis=self.load_axis, loaded=loaded)

    def _result(self, pose, found, p, h, delta, iterations=0, rows=None) -> FrameResult:
        """rows: the elements h and delta hold (default: all); the others are clear of the target."""
        e = self.elements
        d = found.interpenetration_mm if rows is None else found.interpenetration_mm[rows]
        summary, compartments = summaries(e, p)
        return FrameResult(pose, p, found.interpenetration_mm, found.target_face, found.target_points_mm.T,
                           summary, compartments,
                           int(saturated(self.law, d, h, delta).sum()), iterations,
                           load_axis=self.load_axis)

    # ------------------------------------------------------------ load mode

    def solve_load(self, pose: np.ndarray, axial_force_n: float, free=('si',), medial_fraction=None,
                   tolerance: float = 1e-4, max_iterations: int = 60, start=None,
                   rays: Probe | None = None) -> FrameResult:
        """Load mode: the free DOFs balance the applied load, the others stay as prescribed.

        si: translation along the casting's mean normal so the axial contact force equals the
        applied axial force; vv: rotation about the antero-posterior axis so the medial
        compartment carries medial_fraction of it (or, if None, zero varus-valgus moment);
        ml: medial-lateral translation with zero applied medial-lateral force.
        """
        check_pose(pose)
        require(self.proximity == 'deepest', f'surface {self.casting.name}: load mode needs proximity deepest '
                f'(its Newton steps predict the deepest crossing), got {self.proximity}')
        require(np.isfinite(axial_force_n) and axial_force_n >= 0,
                f'axial force must be finite and >= 0 N, got {axial_force_n}')
        free = tuple(free)
        unknown = set(free) - set(FREE_DOFS)
        require(not unknown and 'si' in free, f'free DOFs must include si and be among {FREE_DOFS}, got {free}')
        if 'vv' in free or 'ml' in free:
            require(self.casting.medial_direction is not None,
                    f'surface {self.casting.name}: vv and ml need a surface with medial and lateral compartments')
        if medial_fraction is not None:
            require(0 < medial_fraction < 1, f'medial fraction must lie in (0, 1), got {medial_fraction}')
        solver = _LoadSolver(self, pose, axial_force_n, free, medial_fraction)
        return solver.run(tolerance, max_iterations, start, rays)


_ENGINES = Kept()


def shared_engine(mesh, name: str):
    """One ray engine per target mesh and engine name, whichever pairs cast onto it (a natural
    femur is the target of two pairs: its BVH was built twice)."""
    key = (content_key(mesh.vertices, mesh.faces), name)
    return _ENGINES.get(key) or _ENGINES.put(key, make_engine(mesh, name))


def check_pose(pose: np.ndarray) -> None:
    pose = np.asarray(pose)
    require(pose.shape == (4, 4), f'pose must be a 4x4 matrix, got shape {pose.shape}')
    require(bool(np.all(np.isfinite(pose))), 'pose is not finite')


class _LoadSolver:
    """Newton iterations on a linearisation of d(q), re-cast at each new pose.

    For a small rigid displacement u of the target at the hit point, the interpenetration along
    the element normal n changes by -(m . u)/(m . n), m being the target normal there. Solving
    the balance on that linear model costs no ray casts; a re-cast then corrects the model.
    """

    def __init__(self, pair: ContactPair, pose, force, free, medial_fraction):
        self.pair, self.pose0, self.force = pair, np.asarray(pose, float), float(force)
        self.free, self.medial_fraction = free, medial_fraction
        self.__dict__.update(self._static(pair, free, medial_fraction))
        self.targets = self.force * self.target_scales

    _STATIC = weakref.WeakKeyDictionary()   # elements -> {(pair id, free, fraction): the arrays below}

    @classmethod
    def _static(cls, pair, free, medial_fraction) -> dict:
        """What depends only on the elements and the free DOFs, computed once, not every frame."""
        e = pair.elements
        per_elements = cls._STATIC.setdefault(e, {})
        key = (id(pair), pair.reach_mm, free, medial_fraction)
        if key not in per_elements:
            per_elements[key] = cls._compute_static(pair, free, medial_fraction)
        return per_elements[key]

    @staticmethod
    def _compute_static(pair, free, medial_fraction) -> dict:
        e, axis = pair.elements, pair.load_axis
        out = {'axis': axis, 'centre': e.centres_mm.T @ e.areas_mm2 / e.areas_mm2.sum(),
               'ray_origin_columns': np.ascontiguousarray(homogeneous(e.centres_mm - pair.reach_mm * e.normals).T),
               'normal_columns': np.ascontiguousarray(e.normals.T), 'medial_mask': e.compartment == 1,
               'compartments': [e.compartment == code for code in np.unique(e.compartment)],
               'axial_weight': e.areas_mm2 * (e.normals @ axis), 'ml_weight': None}
        medial = pair.casting.medial_direction
        if medial is not None:
            medial = medial - (medial @ axis) * axis
            medial /= np.linalg.norm(medial)
            out.update(ml_axis=medial, ap_axis=np.cross(medial, axis), ml_weight=e.areas_mm2 * (e.normals @ medial))
        columns, scales = [out['axial_weight']], [1.0]   # targets: the force times these
        if 'vv' in free:
            if medial_fraction is not None:
                columns.append(np.where(out['medial_mask'], out['axial_weight'], 0.0))
                scales.append(medial_fraction)      # the medial compartment's share of the force
            else:
                arm = np.cross(e.centres_mm - out['centre'], e.normals) @ out['ap_axis']
                columns.append(e.areas_mm2 * arm)
                scales.append(0.0)
        if 'ml' in free:
            columns.append(out['ml_weight'])
            scales.append(0.0)
        out.update(weights=np.stack(columns, axis=1), target_scales=np.array(scales))
        return out

    def pose_at(self, q: np.ndarray) -> np.ndarray:
        values = dict(zip(self.free, q))
        rotation = axis_angle_matrix(self.ap_axis, values['vv']) if 'vv' in values else np.eye(3)
        shift = np.eye(4)
        shift[:3, :3] = rotation
        shift[:3, 3] = self.centre - rotation @ self.centre + values['si'] * self.axis
        if 'ml' in values:
            shift[:3, 3] += values['ml'] * self.ml_axis
        return shift @ self.pose0

    def jacobian(self, target_normals, hit, rows) -> np.ndarray:
        """d(interpenetration)/dq of the elements `rows` (their target normals, casting frame), zero
        where the ray found no target."""
        e = self.pair.elements
        m, normals, centres = target_normals, e.normals[rows], e.centres_mm[rows]
        mn = np.where(hit, np.einsum('ij,ij->i', m, normals), -1.0)
        columns = []
        for dof in self.free:
            if dof == 'si':
                u = np.broadcast_to(self.axis, centres.shape)
            elif dof == 'ml':
                u = np.broadcast_to(self.ml_axis, centres.shape)
            else:
                u = np.cross(self.ap_axis, centres - self.centre)
            columns.append(np.where(hit, -np.einsum('ij,ij->i', m, u) / mn, 0.0))
        return np.stack(columns, axis=1)

    def scale(self) -> np.ndarray:
        return np.array([max(self.force, 1.0)] * len(self.free))

    def run(self, tolerance, max_iterations, start=None, rays=None) -> FrameResult:
        """start: free DOFs to begin from (the previous frame's, which are usually close).

        rays: the previous frame's rays. With them, each cast covers only the elements whose
        interpenetration bound (knee_wear_core.contact.clearance) comes within CLEARANCE_MM of contact;
        without them, the first cast covers every element. Only elements cast and near contact
        form the linear model.
        """
        pair = self.pair
        q = np.zeros(len(self.free)) if start is None else np.asarray(start, float).copy()
        require(q.shape == (len(self.free),), f'load-mode start needs {len(self.free)} values, got {q.shape}')
        found = None if rays is None else rays.copy()
        for iteration in range(1, max_iterations + 1):
            pose = self.pose_at(q)
            found, rows = self._cast(pose, found)
            d0 = found.interpenetration_mm[rows]
            h, delta = pair.layer(found.target_face[rows], rows)
            p, _ = pressure_mpa(pair.law, pair.material, d0, h, delta)
            r = p @ self.weights[rows] - self.targets
            if np.all(np.abs(r) <= tolerance * self.scale()):
                return self._finish(q, found, rows, p, iteration)
            jac = self.jacobian((pose[:3, :3] @ found.target_normals_local[:, rows]).T, found.hit[rows], rows)
            q = q + self._trust(self._linear_step(d0, jac, h, delta, rows))
        raise InputError(f'load mode did not balance {self.force:.6g} N within {max_iterations} iterations '
                         f'(residuals {r.tolist()}); the free DOFs {self.free} cannot carry this load at this pose')

    def _predict(self, pose, last):
        return predict(last, self.normal_columns, self.ray_origin_columns, pose, self.pair.reach_mm)

    def _finish(self, q, found, rows, p_rows, iteration) -> FrameResult:
        """The frame's result over all elements: the uncast ones carry no pressure, by their bound."""
        h, delta = self.pair.layer(found.target_face)
        p = np.zeros(len(self.pair.elements))
        p[rows] = p_rows
        result = self.pair._result(self.pose_at(q), found, p, h, delta, iteration)
        result.free_dofs, result.rays = q, found
        return result

    def _cast(self, pose, found):
        """(rays at pose, the elements cast there that are near contact: the linear model's rows).

        found: the rays so far, updated in place. Every element is cast without them, or when
        no element cast had a target.
        """
        pair, e = self.pair, self.pair.elements
        if found is not None:
            prediction = self._predict(pose, found)
            clear = prediction.bound_mm - e.damage_mm  # target damage only adds clearance
            cast = np.flatnonzero(clear > self._threshold(clear, self.compartments))
            recast(found, cast, prediction.ray_origins_mm[:, cast], prediction.ray_directions[:, cast], pair.engine,
                   pair.reach_mm)
            near = self._near(found, cast)
            if len(near):
                return found, near
        found = probe(e.centres_mm, e.normals, pair.engine, pose, pair.reach_mm)
        if not np.any(found.hit):
            raise InputError(f'surfaces {pair.casting.name} and {pair.target.name} do not face each other '
                             'along any element normal; check the pose and the mesh normals')
        return found, self._near(found, np.arange(len(e)))

    def _near(self, found, cast) -> np.ndarray:
        d = found.interpenetration_mm[cast]
        _, delta = self.pair.layer(found.target_face[cast], cast)
        overlap = np.where(np.isfinite(d), d - delta, -np.inf)
        return cast[overlap > self._threshold(overlap, [mask[cast] for mask in self.compartments])]

    def _threshold(self, overlap, compartments) -> np.ndarray:
        """Overlap (mm, d - delta) above which an element is near contact: -CLEARANCE_MM, or in a
        compartment lifted off (its nearest element not touching) CLEARANCE_MM below its nearest,
        so the solve always sees where each compartment would touch first.

        compartments: one mask per compartment over the elements of `overlap`."""
        threshold = np.full(len(overlap), -self.CLEARANCE_MM)
        finite = np.isfinite(overlap)
        for mine in compartments:
            top = overlap[mine & finite].max(initial=-np.inf)
            if np.isfinite(top) and top < 0:
                threshold[mine] = top - self.CLEARANCE_MM
        return threshold

    TRUST = {'si': 0.5, 'vv': np.radians(1.0), 'ml': 0.5}
    """Largest change of each free DOF per re-cast (mm, rad): the linear model of d(q) is only
    trusted that far, which keeps light swing-phase loads from rotating the contact away."""

    def _trust(self, step: np.ndarray) -> np.ndarray:
        limits = np.array([self.TRUST[dof] for dof in self.free])
        return step / max(1.0, float(np.max(np.abs(step) / limits)))

    CLEARANCE_MM = CLEARANCE_MM

    def _linear_step(self, d0, jac, h, delta, index) -> np.ndarray:
        """Solve the balance on the linearised interpenetration d0 + J dq by damped Newton.

        The arrays hold the elements `index`, those near contact."""
        pair = self.pair
        finite = np.isfinite(d0)
        dq = np.zeros(jac.shape[1])
        if self.force == 0 or not finite.any():
            return dq
        p0, _ = pressure_mpa(pair.law, pair.material, d0, h, delta)
        overloaded = p0 @ self.axial_weight[index] > 2 * self.force  # e.g. a nominal pose millimetres deep
        local = np.flatnonzero(finite)
        d0, jac, h, delta, rows = d0[local], jac[local], h[local], delta[local], index[local]
        gap = d0 - delta
        if overloaded or not np.any(gap > 0):  # restart from light contact
            i = int(np.argmax(gap))
            dq[0] = -(gap[i] - 1e-3) / jac[i, 0] if jac[i, 0] != 0 else 0.0
        dq = self._touch_both_compartments(gap, jac, dq, rows)
        weights, tolerance = self.weights[rows], 0.1 * 1e-4 * self.scale()
        for _ in range(60):
            d = d0 + jac @ dq
            p, dp = pressure_mpa(pair.law, pair.material, d, h, delta)
            r = p @ weights - self.targets
            if np.all(np.abs(r) <= tolerance):
                break
            g = (weights * dp[:, None]).T @ jac
            try:
                step = np.linalg.solve(g, -r)
            except np.linalg.LinAlgError:
                step = np.linalg.lstsq(g, -r, rcond=None)[0]
            dq = dq + self._limit(step, d0, jac, dq, h, delta)
        return dq

    def _touch_both_compartments(self, gap, jac, dq, rows) -> np.ndarray:
        """With a medial fraction to meet, start with both compartments in light contact.

        Otherwise a compartment lifted off (e.g. in swing) has no pressure derivative, the
        Newton matrix is singular and the vv rotation that would close the gap is never found.
        """
        if 'vv' not in self.free or self.medial_fraction is None:
            return dq
        gap = gap + jac @ dq
        medial = self.medial_mask[rows]
        sides = [np.flatnonzero(medial), np.flatnonzero(~medial)]
        if any(len(side) == 0 for side in sides) or all(np.any(gap[side] > 0) for side in sides):
            return dq
        rows = [side[np.argmax(gap[side])] for side in sides]
        columns = [0, self.free.index('vv')]
        matrix = jac[np.ix_(rows, columns)]
        if abs(np.linalg.det(matrix)) < 1e-12:
            return dq
        dq = dq.copy()
        dq[columns] += np.linalg.solve(matrix, -(gap[rows] - 1e-3))
        return dq

    def _limit(self, step, d0, jac, dq, h, delta) -> np.ndarray:
        """Backtrack so the step does not push any element through its remaining layer."""
        if self.pair.law == 'linear':
            return step
        for _ in range(30):
            d = d0 + jac @ (dq + step)
            if np.all(d - delta < h - delta):
                return step
            step = step / 2
        return step
