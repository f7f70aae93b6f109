"""A kinematic cycle's contact found ahead of its damage (knee_wear_core.run.ahead): the same
numbers as solving it in one go, bit for bit, however much of it was found ahead; and the order
in which the pool's workers claim segments, so little is found twice."""
import concurrent.futures
import multiprocessing
import os
import signal
import time
from dataclasses import replace

import numpy as np
import pytest

from knee_wear_core.bagio import open_bag
from knee_wear_core.run import pipeline
from knee_wear_core.run.ahead import Claims, Located

from test_contact_pool import BAGS, first_cycle


def natural_knee():
    config = pipeline.PipelineConfig.from_mapping({'geometry': 'lenhart2015'})
    joint = pipeline.build_joint(config)
    whole = first_cycle(config, open_bag(f'{BAGS}/lenhart2015_natural_gait'))
    part = slice(30, 40)   # stance: both pairs load the femur
    cycle = replace(whole, times_s=whole.times_s[part], poses=whole.poses[part],
                    pair_poses={name: p[part] for name, p in whole.pair_poses.items()})
    joint.set_damage({s.name: (np.linspace(0, 0.05, len(s.elements)), np.full(len(s.elements), 0.01))
                      for s in joint.surfaces})
    return joint, cycle


def same(a: dict, b: dict) -> None:
    for name in a:
        for x, y in zip(a[name], b[name]):
            for field in ('pressure_mpa', 'sliding_velocity_mm_s'):   # joint.paired.PER_ELEMENT
                assert np.array_equal(getattr(x, field), getattr(y, field), equal_nan=True), (name, field)
            assert x.summary.as_dict() == y.summary.as_dict() and x.compartments.keys() == y.compartments.keys()


def test_frames_located_ahead_give_the_numbers_of_frames_solved_in_one_go():
    joint, cycle = natural_knee()
    frames = range(len(cycle))
    direct = natural_knee()[0].run_frames(cycle, frames)   # on a joint of its own: it keeps its hits (contact.located)
    assert joint.locates(cycle) and direct['femur'][0].pressure_mpa.max() > 0
    located = joint.locate_frames(cycle, frames)
    same(direct, joint.run_frames(cycle, frames, located=located))
    calls = iter(range(100))
    partly = joint.locate_frames(cycle, frames, until=lambda: next(calls) >= 4)   # the damage came at frame 4
    assert len(partly) == 4
    same(direct, joint.run_frames(cycle, frames, located=partly))


def test_a_worker_claims_its_own_located_segments_first_and_another_s_last():
    claims = Claims()
    claims.reset(8)
    claims.reset_located(8)
    assert [claims.claim_to_locate(8, worker=1) for _ in range(3)] == [0, 1, 2]
    assert list(claims.located_by[:4]) == [2, 2, 2, 0]
    order = [claims.claim(8, mine=[5, 6], others=[0, 1]) for _ in range(9)]
    assert order == [5, 6, 2, 3, 4, 7, 0, 1, 8]   # 8: none left
    claims.reset(8)
    assert claims.claim(8) == 0


def test_what_a_worker_located_serves_only_the_cycle_it_was_located_for():
    parts = [range(0, 13), range(13, 25), range(25, 38)]
    claims = Claims()
    claims.reset_located(3)
    located = Located()
    located.begin(7, parts)
    located.frames = {0: ['a'], 25: ['b', 'c']}
    claims.located_by[:3] = bytes([1, 2, 1])   # worker 0 located 0 and 25, worker 1 located 13
    assert located.take(8, parts, claims, worker=0) == ({}, [], [])   # another cycle's token: nothing
    located.begin(7, parts)
    located.frames = {0: ['a'], 25: ['b', 'c']}
    frames, mine, others = located.take(7, parts, claims, worker=0)
    assert frames == {0: ['a'], 25: ['b', 'c']} and mine == [2, 0] and others == [1]   # the most found first
    assert located.take(7, parts, claims, worker=0) == ({}, [], [])   # taken once


def _hold_and_wait(claims, held) -> None:
    with claims._held():
        held.set()
        time.sleep(60)


@pytest.mark.parametrize('method', ['fork', 'spawn'])
def test_a_worker_killed_while_it_claims_leaves_the_claims_free(method):
    """The lock a worker holds as it claims goes with it, however it dies: under a lock that
    outlived its holder, a worker killed mid-claim left the other and its replacement waiting."""
    claims = Claims(2)
    claims.reset(4)
    context = multiprocessing.get_context(method)
    held = context.Event()
    holder = context.Process(target=_hold_and_wait, args=(claims, held), daemon=True)
    holder.start()
    assert held.wait(30)
    waiter = concurrent.futures.ThreadPoolExecutor(1).submit(claims.claim, 4, (), (), 1)
    with pytest.raises(concurrent.futures.TimeoutError):
        waiter.result(timeout=0.5)   # the holder excludes this process: its own description
    os.kill(holder.pid, signal.SIGKILL)
    holder.join(10)
    assert waiter.result(timeout=10) == 1
    claims.close()
    assert not os.path.exists(claims.path)
