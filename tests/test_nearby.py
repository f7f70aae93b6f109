"""The cull before bounded ray casting (contact.nearby) skips no element that could find the target.

Checked on the natural knee's cartilage, at its gait poses and at poses pushed around them (so far
more of each surface overlaps than in walking): casting only the rows the cull keeps gives the
same probe, bit for bit, as casting every element; and the target's distance field never exceeds
the true distance to the mesh (trimesh's closest point), the bound the cull rests on.
"""
import numpy as np
import pytest
import trimesh

from knee_wear_core.bagio import open_bag
from knee_wear_core.contact.nearby import TargetField
from knee_wear_core.contact.raycast import PROBE_FIELDS, probe_nearest
from knee_wear_core.geometry.transforms import axis_angle_matrix, invert
from knee_wear_core.run.frame import frame_cycle
from knee_wear_core.run.pipeline import PipelineConfig, build_joint

from test_lenhart2015_contact import REPO


@pytest.fixture(scope='module')
def knee():
    config = PipelineConfig(geometry='lenhart2015')
    joint = build_joint(config)
    bag = open_bag(REPO / 'bags' / 'lenhart2015_natural_gait')
    cycles = [frame_cycle(bag, config, t) for t in (0.0, 0.3, 0.6, 0.9)]
    return joint, cycles


def side_poses(joint, cycle, rng, pushed: int):
    """(side, pose) at the cycle's first frame and `pushed` poses moved by up to 4 mm and 6 degrees."""
    solved = {}
    for side in joint.sides:
        if side.reverse:
            base = invert(solved[side.pair_name])
        else:
            base = cycle.poses[0] if side is joint.sides[0] else cycle.pair_poses[side.pair_name][0]
            solved[side.pair_name] = base
        yield side, base
        for _ in range(pushed):
            move = np.eye(4)
            move[:3, :3] = axis_angle_matrix(rng.normal(size=3), np.radians(rng.uniform(0, 6)))
            move[:3, 3] = rng.uniform(-4, 4, 3)
            yield side, base @ move


def test_casting_the_kept_rows_finds_what_casting_every_element_finds(knee):
    joint, cycles = knee
    rng = np.random.default_rng(3)
    kept = hits = 0
    for cycle in cycles:
        for side, pose in side_poses(joint, cycle, rng, pushed=3):
            pair = side.pair
            e = pair.elements
            rows = pair.nearby.rows(pose)
            every = probe_nearest(e.centres_mm, e.normals, pair.engine, pose, pair.max_proximity_mm)
            culled = probe_nearest(e.centres_mm, e.normals, pair.engine, pose, pair.max_proximity_mm, rows)
            found = np.flatnonzero(every.target_face >= 0)
            assert np.isin(found, rows).all(), f'{pair.casting.name}: the cull dropped elements that hit'
            for name in PROBE_FIELDS[:4]:
                assert np.array_equal(getattr(every, name), getattr(culled, name), equal_nan=True), name
            kept, hits = kept + len(rows), hits + len(found)
    assert hits > 10_000           # the poses do load the surfaces
    assert kept < 0.9 * sum(len(s.pair.elements) for s in joint.sides) * len(cycles) * 4  # and it does cull


def test_the_distance_field_is_a_lower_bound_of_the_distance_to_the_mesh(knee):
    joint, _ = knee
    mesh = joint.sides[0].pair.target.mesh   # the femoral cartilage
    triangles = np.asarray(mesh.triangles, float)
    field = TargetField(triangles, margin_mm=6.0)
    rng = np.random.default_rng(5)
    near = mesh.vertices[rng.integers(len(mesh.vertices), size=4000)] + rng.normal(scale=3.0, size=(4000, 3))
    far = mesh.bounds[0] - 20 + rng.uniform(0, 1, (1000, 3)) * (mesh.extents + 40)
    points = np.vstack([near, far])
    _, distance, _ = trimesh.proximity.closest_point(mesh, points)
    for radius in (0.5, 2.0, 6.0):
        reach = field.may_reach(points, np.full(len(points), radius), np.eye(4))
        assert reach[distance <= radius].all(), f'a point within {radius} mm of the mesh was ruled out'
        assert not reach[distance > radius + 5.0].any(), f"a point 5 mm beyond {radius} mm was kept"  # not vacuous
