"""Bounded hits kept by pose (contact.located): a looped cycle's later steps take them, the same
numbers; only the very same pose and geometry are answered from them; they hold a bounded memory."""
import copy
import dataclasses

import numpy as np
import pytest

from knee_wear_core.bagio import open_bag
from knee_wear_core.contact.located import LocatedAt
from knee_wear_core.run.ahead import Claims
from knee_wear_core.run.pipeline import PipelineConfig, analysis_to_cycle, build_joint, feed, make_framer, pose_streams, topics

from test_lenhart2015_contact import REPO

FRAMES = range(0, 6)


@pytest.fixture(scope='module')
def knee():
    config = PipelineConfig(geometry='lenhart2015')
    bag = open_bag(REPO / 'bags' / 'lenhart2015_natural_gait')
    framer, streams = make_framer(config, bag.metadata), pose_streams(config)
    return config, next(analysis_to_cycle(config, analysis) for raw, msg in bag.decoded_messages(topics(config))
                        for analysis in feed(framer, raw.channel.topic, msg, streams))   # the bag's gait cycle


def per_element(results: dict) -> dict:
    return {(name, i, key): getattr(r, key) for name, rows in results.items() for i, r in enumerate(rows)
            for key in ('pressure_mpa', 'sliding_velocity_mm_s')}


def test_a_looped_step_takes_the_kept_hits_and_gets_what_casting_again_gets(knee):
    config, cycle = knee
    joint, fresh = build_joint(config), build_joint(config)
    assert not joint.has_located(cycle, FRAMES)
    joint.run_frames(cycle, FRAMES)                     # the first step casts
    assert joint.has_located(cycle, FRAMES)
    wear = {s.name: (np.full(len(s.elements), 0.02), np.full(len(s.elements), 0.01)) for s in joint.surfaces}
    joint.set_damage(wear)
    fresh.set_damage(wear)
    pair = joint.sides[0].pair
    kept = len(pair.located_at())
    again, cast = per_element(joint.run_frames(cycle, FRAMES)), per_element(fresh.run_frames(cycle, FRAMES))
    assert len(pair.located_at()) == kept               # nothing cast again
    for key, value in cast.items():
        assert np.array_equal(again[key], value), key   # bit for bit, worn


def test_only_the_same_pose_and_geometry_are_answered(knee):
    config, cycle = knee
    joint = build_joint(config)
    pair = joint.sides[0].pair
    pose = np.array(cycle.poses[0], float)
    hits = pair.locate(pose)
    assert pair.locate(pose.copy()) is hits
    moved = pose.copy()
    moved[0, 3] = np.nextafter(moved[0, 3], np.inf)     # one ulp away: cast again
    assert not pair.has_located(moved) and pair.locate(moved) is not hits
    other = copy.copy(pair)                             # a copy shares them while its geometry is the same
    assert other.locate(pose) is hits
    e = other.elements
    other.elements = dataclasses.replace(e, centres_mm=e.centres_mm + 0.5)
    assert not other.has_located(pose) and other.locate(pose) is not hits
    assert pair.locate(pose) is hits                    # the original's are untouched


def test_the_kept_hits_hold_at_most_their_bytes_their_velocities_included(knee):
    config, cycle = knee
    pair = build_joint(config).sides[0].pair
    one = pair.locate(np.array(cycle.poses[0], float))
    arrays = sum(v.nbytes for v in vars(one).values() if isinstance(v, np.ndarray))
    size = arrays + len(one.rows) * 3 * 8   # and the (k, 3) float64 velocities joint.merge keeps with them
    kept = LocatedAt((), kept_bytes=int(2.5 * size))
    for k in range(4):
        kept.put(bytes([k]), one)
    assert len(kept) == 2 and kept.bytes == 2 * size <= 2.5 * size
    assert bytes([0]) not in kept and bytes([3]) in kept   # the least recently used went first
    one.velocities = (b'rate', np.zeros((len(one.rows), 3)))   # what joint.merge attaches
    held = sum(sum(v.nbytes for v in vars(h).values() if isinstance(v, np.ndarray)) + h.velocities[1].nbytes
               for h in kept._hits.values())
    assert held == kept.bytes <= kept.kept_bytes


def test_a_worker_takes_the_segments_it_has_found_before_to_locate_first():
    claims = Claims()
    claims.reset_located(8)
    assert [claims.claim_to_locate(8, worker=0, known=[3, 5]) for _ in range(3)] == [3, 5, 0]
    assert [claims.claim_to_locate(8, worker=1, known=[0, 6]) for _ in range(3)] == [6, 1, 2]
    assert list(claims.located_by[:8]) == [1, 2, 2, 1, 0, 1, 2, 0]
    claims.reset_located(8)
    assert claims.claim_to_locate(8, worker=1) == 0


def test_workers_share_a_cycle_s_segments_every_other_one_so_its_frames_come_back_in_order():
    claims = Claims(2)
    claims.reset(8)
    claims.reset_located(8)
    assert [claims.claim_to_locate(8, worker=1) for _ in range(5)] == [1, 3, 5, 7, 0]
    assert [claims.claim(8, worker=0) for _ in range(5)] == [0, 2, 4, 6, 1]
    assert [claims.claim(8, mine=[7], worker=1) for _ in range(4)] == [7, 3, 5, 8]   # 8: none left


def test_the_loaded_elements_alone_give_the_full_arrays_numbers(knee):
    """ContactPair.evaluate_loaded against evaluate: the same pressures and resultants, its loaded
    rows, pressures and opposing points those of the full arrays, and the same sliding velocity."""
    from knee_wear_core.joint.merge import merged_velocity
    config, cycle = knee
    joint = build_joint(config)
    frames = range(30, 34)   # stance: both pairs load the femur
    full, loaded = joint.side_frames(cycle, frames), joint.side_frames(cycle, frames, loaded=True)
    rates = [joint._rates(cycle, side, full[k]) for k, side in enumerate(joint.sides)]
    for k, side in enumerate(joint.sides):
        for a, b in zip(full[k], loaded[k]):
            rows = np.flatnonzero(a.pressure_mpa > 0)
            assert len(rows) > 0 and np.array_equal(a.pressure_mpa, b.pressure_mpa)
            assert a.summary.as_dict() == b.summary.as_dict() and a.saturated_elements == b.saturated_elements
            assert {n: c.as_dict() for n, c in a.compartments.items()} == {n: c.as_dict() for n, c in b.compartments.items()}
            assert np.array_equal(b.loaded.rows, rows) and np.array_equal(b.loaded.pressure_mpa, a.pressure_mpa[rows])
            assert np.array_equal(b.loaded.target_points_mm, a.target_points_mm[rows])
    femur = [k for k, side in enumerate(joint.sides) if side.pair.casting.name == 'femur']
    normals = joint.sides[femur[0]].pair.elements.normals
    for j, i in enumerate(frames):
        pressure = sum(full[k][j].pressure_mpa for k in femur)
        velocities = [merged_velocity([per_side[k][j] for k in femur], [rates[k][i] for k in femur], normals, pressure)
                      for per_side in (full, loaded)]
        assert np.abs(velocities[0]).max() > 0 and np.array_equal(*velocities)


def test_kept_hits_keep_their_velocities_and_a_worn_step_gets_the_velocities_of_its_loaded_elements(knee):
    """joint.merge keeps every kept hit's sliding velocity at its frame's rate: the next step, worn,
    loads other elements of the same hits and takes theirs from it, the numbers of computing them
    for those elements alone (bit for bit), on a single side's surface and on the femur's two."""
    from knee_wear_core.joint.merge import merged_velocity
    from knee_wear_core.wear.sliding_velocity import sliding_velocity_at
    config, cycle = knee
    joint = build_joint(config)
    frames = range(30, 33)
    first = joint.side_frames(cycle, frames, loaded=True)
    rates = [joint._rates(cycle, side, first[k]) for k, side in enumerate(joint.sides)]
    for surface in joint.surfaces:   # the first step fills each hit's velocities
        mine = [k for k, side in enumerate(joint.sides) if side.pair.casting.name == surface.name]
        for j, i in enumerate(frames):
            merged_velocity([first[k][j] for k in mine], [rates[k][i] for k in mine], surface.elements.normals,
                            sum(first[k][j].pressure_mpa for k in mine))
    kept = {(k, j): first[k][j].loaded.hits.velocities[1] for k in range(len(joint.sides)) for j in range(len(frames))}
    joint.set_damage({s.name: (np.full(len(s.elements), 0.05), np.zeros(len(s.elements))) for s in joint.surfaces})
    worn = joint.side_frames(cycle, frames, loaded=True)
    for surface in joint.surfaces:
        mine = [k for k, side in enumerate(joint.sides) if side.pair.casting.name == surface.name]
        normals = surface.elements.normals
        for j, i in enumerate(frames):
            parts = [worn[k][j] for k in mine]
            assert all(part.loaded.hits is first[k][j].loaded.hits for k, part in zip(mine, parts))
            pressure = sum(part.pressure_mpa for part in parts)
            got = merged_velocity(parts, [rates[k][i] for k in mine], normals, pressure)
            want = np.zeros_like(got)
            for k, part in zip(mine, parts):
                v = sliding_velocity_at(rates[k][i], part.loaded.target_points_mm, normals[part.loaded.rows])
                want[part.loaded.rows] += v if len(mine) == 1 else part.loaded.pressure_mpa[:, None] * v
            if len(mine) > 1:
                rows = np.flatnonzero(pressure > 0)
                want[rows] /= pressure[rows, None]
            assert np.abs(got).max() > 0 and got.tobytes() == want.tobytes(), (surface.name, i)
            assert all(worn[k][j].loaded.hits.velocities[1] is kept[(k, j)] for k in mine)   # reused, not recomputed
    assert any(len(worn[k][j].loaded.rows) != len(first[k][j].loaded.rows)
               for k in range(len(joint.sides)) for j in range(len(frames)))   # the wear changed what is loaded


def test_a_cycle_s_pose_rates_are_computed_once_for_all_its_segments_and_again_for_other_poses(knee):
    from knee_wear_core.geometry.transforms import invert
    from knee_wear_core.joint.paired import pair_poses
    from knee_wear_core.wear.sliding_velocity import pose_rates
    config, cycle = knee
    joint = build_joint(config)
    for k, side in enumerate(joint.sides):
        rates = joint._rates(cycle, side, [])
        given = cycle.poses if side.pair_name == joint.sides[0].pair_name else pair_poses(cycle, side.pair_name)
        poses = np.array([invert(p) for p in given]) if side.reverse else np.asarray(given)
        assert rates.tobytes() == pose_rates(cycle.times_s, poses, cycle.period_s).tobytes()
        assert joint._rates(cycle, side, []) is rates   # the next segment's
    moved = dataclasses.replace(cycle, poses=np.array(cycle.poses) + np.eye(4)[None] * 0.0)
    moved.poses[3, 0, 3] += 0.5
    primary = joint.sides[0]
    assert not np.array_equal(joint._rates(moved, primary, []), joint._rates(cycle, primary, []))
