"""Contact in worker processes gives what the calling process gives, bit for bit.

knee-sim run and simulate both solve a cycle's segments on a ContactPool; the segments do not
depend on the number of workers, so neither may the numbers.
"""
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from knee_wear_core.run import parallel, pipeline, slab
from knee_wear_core.bagio import open_bag
from knee_wear_core.joint.model import segments
from knee_wear_core.run.parallel import ContactPool

BAGS = 'bags'


def first_cycle(config, bag):
    framer = pipeline.make_framer(config, bag.metadata)
    streams = pipeline.pose_streams(config)
    for raw, msg in bag.decoded_messages(pipeline.topics(config)):
        cycles = pipeline.feed(framer, raw.channel.topic, msg, streams)
        if cycles:
            return pipeline.analysis_to_cycle(config, cycles[0])
    raise AssertionError('no cycle')


@pytest.fixture(scope='module')
def pool():
    pool = ContactPool(2)
    yield pool
    pool.close()


@pytest.mark.parametrize('geometry, bag, source', [('dm', 'dm_simulator_gait', 'actuators'),
                                                   ('patellofemoral', 'force5_patellofemoral', 'fluoroscopy')])
def test_pool_equals_in_process_bit_for_bit(pool, geometry, bag, source):
    config = pipeline.PipelineConfig.from_mapping({'geometry': geometry, 'pose_source': source,
                                                   'grid_per_compartment': 16})
    recorded = open_bag(f'{BAGS}/{bag}')
    joint = pipeline.build_joint(config)
    cycle = first_cycle(config, recorded)
    damage = {s.name: (np.linspace(0, 0.05, len(s.elements)), np.full(len(s.elements), 0.01)) for s in joint.surfaces}
    joint.set_damage(damage)  # the workers must solve on the caller's damage, not their own
    mine, theirs = joint.copy(), joint.copy()
    # several cycles each: a cycle's segments begin where the last cycle's solved (Joint.segment_starts)
    here = [pipeline.contact_cycle(mine, cycle) for _ in range(6)]
    before = set(leftover_files())
    there = [pipeline.contact_cycle(theirs, cycle, pool) for _ in range(3)]   # each cycle's arrays held
    for mine_, theirs_ in zip(here, there):
        assert_same(joint, mine_, theirs_)   # the later cycles wrote into none of the earlier ones' files
    made = set(leftover_files()) - before
    assert len(made) >= 3   # each held cycle had a file of its own
    del there, theirs_
    for k in range(3, 6):   # the cycles' arrays let go: their files are reused, none is made
        assert_same(joint, here[k], pipeline.contact_cycle(theirs, cycle, pool))
    assert set(leftover_files()) - before <= made   # (one of them let go: CycleFiles.KEPT)


def assert_same(joint, here, there, fields=slab.PER_ELEMENT):
    """Contact in this process `here` and on the pool `there`, the same bit for bit."""
    assert set(here) == set(there) == {s.name for s in joint.surfaces}
    for name in here:
        for mine, theirs in zip(here[name].results, there[name].results):
            for field in fields:  # these came back through the shared file
                assert np.array_equal(getattr(mine, field), getattr(theirs, field), equal_nan=True), field
                assert getattr(mine, field).dtype == getattr(theirs, field).dtype
        assert np.array_equal(here[name].frames.pressure_mpa, there[name].frames.pressure_mpa)
        if here[name].frames.target_points_mm is not None or there[name].frames.target_points_mm is not None:
            assert np.array_equal(here[name].frames.target_points_mm, there[name].frames.target_points_mm,
                                  equal_nan=True)
        # the stacked arrays are the shared file's own blocks, with every frame's row in place
        stacked = there[name].frames.pressure_mpa
        assert not stacked.flags.owndata
        assert all(np.shares_memory(stacked, r.pressure_mpa) for r in there[name].results)
        assert np.array_equal(here[name].sliding_velocity_mm_s, there[name].sliding_velocity_mm_s, equal_nan=True)
        assert [r.summary.total_force_n for r in here[name].results] == \
            [r.summary.total_force_n for r in there[name].results]
        assert [r.summary.as_dict() for r in here[name].results] == [r.summary.as_dict() for r in there[name].results]
    assert here[joint.primary.name].frames.pressure_mpa.max() > 0


def test_a_natural_knee_cycle_on_the_pool_equals_in_process_bit_for_bit():
    """A joint of several pairs (joint.paired: the femur against the tibia and the patella) is
    solved on the workers too: each surface's merged rows and sliding velocities come back through
    the shared file, and are the in-process ones bit for bit (a part cycle, for time)."""
    from dataclasses import replace
    config = pipeline.PipelineConfig.from_mapping({'geometry': 'lenhart2015'})
    joint = pipeline.build_joint(config)
    whole = first_cycle(config, open_bag(f'{BAGS}/lenhart2015_natural_gait'))
    part = slice(30, 54)   # stance, where both pairs load the femur
    cycle = replace(whole, times_s=whole.times_s[part], poses=whole.poses[part],
                    pair_poses={name: p[part] for name, p in whole.pair_poses.items()})
    assert joint.pool_solves(cycle) and len(joint.sides) == 4
    joint.set_damage({s.name: (np.linspace(0, 0.05, len(s.elements)), np.full(len(s.elements), 0.01))
                      for s in joint.surfaces})
    here = pipeline.contact_cycle(joint.copy(), cycle)
    before = set(leftover_files())   # the module's pool's
    pool = ContactPool(2, joint.recipe)
    try:
        there = pipeline.contact_cycle(joint.copy(), cycle, pool)
        assert_same(joint, here, there, joint.per_element)
        # located ahead (run.ahead): the contact no damage changes found first, then the cycle; and
        # a cycle whose damage comes while its segments are being located (the rest solved as usual)
        worn = joint.copy()
        assert pool.locate(worn, cycle)
        time.sleep(3.0)   # every segment located
        ahead = pipeline.contact_cycle(worn, cycle, pool)
        assert pool.locate(worn, cycle)
        interrupted = pipeline.contact_cycle(worn, cycle, pool)
        for solved in (ahead, interrupted):
            assert_same(joint, here, solved, joint.per_element)
        # streamed (run.streamed): the first frames' arrays given in order while the rest are solved
        given = []
        finish = pipeline.start_contact_cycle(worn, cycle, pool, lambda frames, arrays: given.append(
            (frames, {name: (p.copy(), v.copy()) for name, (p, v) in arrays.items()})))
        streamed = finish()
        assert_same(joint, here, streamed, joint.per_element)
        assert given and given[0][0].start == 0 and given[-1][0].stop < len(cycle)
        assert all(a[0].stop == b[0].start for a, b in zip(given, given[1:]))   # consecutive, once each
        for frames, arrays in given:
            for name, (pressure, velocity) in arrays.items():
                assert np.array_equal(pressure, streamed[name].frames.pressure_mpa[frames.start:frames.stop])
                assert np.array_equal(velocity, streamed[name].sliding_velocity_mm_s[frames.start:frames.stop])
        assert not pool.locate(worn, replace(cycle, axial_force_n=np.full(len(cycle), 500.0)))   # load mode: poses solved
    finally:
        pool.close()
    assert set(leftover_files()) == before
    assert all(r.target_points_mm is None for c in (here, there) for r in c['femur'].results)   # not kept
    femur = there['femur'].sliding_velocity_mm_s
    assert not femur.flags.owndata and np.abs(femur).max() > 0   # the file's block, computed in the workers
    assert there['femur'].frames.pressure_mpa.max() > 0


def leftover_files():
    return list(Path(slab._directory()).glob(f'{slab.PREFIX}{os.getpid()}-*'))


def test_without_room_for_the_shared_file_the_results_travel_pickled_and_agree(monkeypatch):
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 16})
    joint = pipeline.build_joint(config)
    cycle = first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))
    before = set(leftover_files())
    pool = ContactPool(1)   # files of its own, none free for reuse
    try:
        shared = pipeline.contact_cycle(joint.copy(), cycle, pool)
        monkeypatch.setattr(slab, 'create', lambda *layout: None)  # what a full tmpfs gives
        second = pipeline.contact_cycle(joint.copy(), cycle, pool)  # on the file made ahead; the next has none
        pickled = pipeline.contact_cycle(joint.copy(), cycle, pool)   # and both files' arrays are held
    finally:
        pool.close()
    assert pickled[joint.primary.name].frames.pressure_mpa.flags.owndata   # stacked from pickled rows
    assert not shared[joint.primary.name].frames.pressure_mpa.flags.owndata
    assert not second[joint.primary.name].frames.pressure_mpa.flags.owndata
    assert set(leftover_files()) == before
    for mine, theirs in zip(shared[joint.primary.name].results, pickled[joint.primary.name].results):
        for field in slab.PER_ELEMENT:
            assert np.array_equal(getattr(mine, field), getattr(theirs, field), equal_nan=True), field


def test_a_cycle_begun_and_never_finished_leaves_no_file():
    before = set(leftover_files())   # the module's pool keeps its files for reuse
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 8})
    joint = pipeline.build_joint(config)
    cycle = first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))
    pool = ContactPool(1, joint.recipe)
    pool.submit_cycle(joint, cycle)  # never finished: the command was stopped
    made = set(leftover_files()) - before
    assert len(made) == 3 and sum('-claims-' in p.name for p in made) == 1  # its file, the next cycle's, the claims
    pool.close()
    assert set(leftover_files()) == before


def test_a_new_pool_removes_the_cycle_files_no_live_run_holds(tmp_path):
    """A parent killed outright leaves its cycle files on tmpfs (tests/test_faults.py kills one):
    a file is removed when the pid in its name runs nothing and nobody holds its lock; a live
    run's files, and a locked file under a dead pid (a run in another pid namespace), stay."""
    import fcntl
    dead = subprocess.run([sys.executable, '-c', 'import os; print(os.getpid())'], capture_output=True,
                          text=True).stdout.strip()   # a pid that has ended
    stale, held_elsewhere, mine = (tmp_path / f'{slab.PREFIX}{dead}-a', tmp_path / f'{slab.PREFIX}{dead}-b',
                                   tmp_path / f'{slab.PREFIX}{os.getpid()}-c')
    for path in (stale, held_elsewhere, mine, tmp_path / 'other-file'):
        path.write_bytes(b'x')
    with open(held_elsewhere, 'rb') as holder:
        fcntl.flock(holder.fileno(), fcntl.LOCK_SH)
        assert slab.remove_stale(str(tmp_path)) == [str(stale)]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in (held_elsewhere, mine)) + ['other-file']
    made = slab.create(2, {'s': 5})
    try:
        assert made[0].path not in slab.remove_stale() and Path(made[0].path).exists()   # this run's own
    finally:
        slab.release(made[0])
    assert not Path(made[0].path).exists() and made[0].token not in slab._open


def test_a_worker_s_error_is_raised_by_finish_and_the_pool_serves_on():
    """A cycle the solve refuses (the femur a metre away: no element faces it) raises the workers'
    InputError where the cycle is finished, with its message; the next cycle is solved."""
    before = set(leftover_files())   # the module's pool keeps its files for reuse
    from dataclasses import replace

    from knee_wear_core.errors import InputError
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 8})
    joint = pipeline.build_joint(config)
    cycle = first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))
    away = cycle.poses.copy()
    away[:, :3, 3] += 1000.0
    pool = ContactPool(2, joint.recipe)
    try:
        with pytest.raises(InputError, match='do not face each other'):
            pool.run_cycle(joint, replace(cycle, poses=away))
        frames, _ = pool.run_cycle(joint, cycle)
        assert frames[joint.primary.name].pressure_mpa.max() > 0
        pool.submit_cycle(joint, cycle)
        with pytest.raises(InputError, match='one cycle at a time'):
            pool.submit_cycle(joint, cycle)
    finally:
        pool.close()
    assert set(leftover_files()) == before


def small_cycle():
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 8})
    return pipeline.build_joint(config), first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))


def test_a_worker_killed_mid_cycle_is_replaced_and_its_segments_solved_again_bit_for_bit():
    before = set(leftover_files())   # the module's pool keeps its files for reuse
    joint, cycle = small_cycle()
    here = pipeline.contact_cycle(joint.copy(), cycle)
    pool = ContactPool(2, joint.recipe)
    try:
        for _ in range(2):  # the second cycle: the replacement serves like the others
            finish = pipeline.start_contact_cycle(joint, cycle, pool)
            pool._processes[1].kill()
            there = finish()
            for name in here:
                assert np.array_equal(here[name].frames.pressure_mpa, there[name].frames.pressure_mpa)
                assert [r.summary.total_force_n for r in here[name].results] == \
                    [r.summary.total_force_n for r in there[name].results]
    finally:
        pool.close()
    assert not any(p.is_alive() for p in pool._processes)
    assert set(leftover_files()) == before


def test_a_worker_whose_replacements_die_too_stops_the_cycle_by_name(monkeypatch):
    before = set(leftover_files())   # the module's pool keeps its files for reuse
    import time
    joint, cycle = small_cycle()
    pool = ContactPool(1, joint.recipe)  # (with two, the live one solves what the dead one left)
    finish = pool.submit_cycle(joint, cycle)
    started = ContactPool._start_worker

    def doomed(self, index, context):
        started(self, index, context)
        self._processes[index].kill()
    monkeypatch.setattr(ContactPool, '_start_worker', doomed)
    pool._processes[0].kill()
    with pytest.raises(parallel.WorkerLost, match=r'contact workers \[0\] ended unexpectedly, and so did their'):
        finish()
    start = time.monotonic()
    pool.close()
    assert time.monotonic() - start < 10
    assert not any(p.is_alive() for p in pool._processes)
    assert set(leftover_files()) == before


def test_a_worker_dead_between_cycles_is_replaced_before_the_next():
    joint, cycle = small_cycle()
    here = pipeline.contact_cycle(joint.copy(), cycle)
    pool = ContactPool(1, joint.recipe)
    try:
        pool._processes[0].kill()
        pool._processes[0].join()
        there = pipeline.contact_cycle(joint, cycle, pool)
    finally:
        pool.close()
    assert all(np.array_equal(here[n].frames.pressure_mpa, there[n].frames.pressure_mpa) for n in here)


def test_more_workers_than_segments_solve_each_segment_once():
    """The workers claim segments from a shared counter: those left without one report so, and
    every segment is solved by exactly one, giving what the calling process gives."""
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 8})
    joint = pipeline.build_joint(config)
    from dataclasses import replace
    cycle = first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))
    cycle = replace(cycle, times_s=cycle.times_s[:3], poses=cycle.poses[:3], axial_force_n=cycle.axial_force_n[:3])
    name, mine, theirs = joint.primary.name, joint.copy(), joint.copy()
    assert len(segments(len(cycle))) == 3
    pool = ContactPool(4, joint.recipe)
    try:
        for _ in range(2):  # the counter starts again with each cycle
            there, _ = pool.run_cycle(theirs, cycle)
            here, _ = mine.run_cycle_with_results(cycle)
            assert np.array_equal(here[name].pressure_mpa, there[name].pressure_mpa)
            assert np.array_equal(mine.last_free_dofs, theirs.last_free_dofs)
    finally:
        pool.close()


def test_a_segment_begins_where_the_last_cycle_solved_that_frame():
    """Joint.segment_starts: the second cycle's segments start from the first cycle's solution at
    their first frame, so those frames need no more re-casts than the frames around them; a copy
    of the joint starts afresh, and a cycle of another length ignores the last one's."""
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 16})
    joint = pipeline.build_joint(config)
    cycle = first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))
    assert joint.segment_starts(cycle) == {}
    _, first = joint.run_cycle_with_results(cycle)
    starts = joint.segment_starts(cycle)
    solved = first[joint.primary.name]
    assert sorted(starts) == [part.start for part in segments(len(cycle))]
    assert all(np.array_equal(starts[i], solved[i].free_dofs) for i in starts)
    _, second = joint.run_cycle_with_results(cycle)
    casts = lambda results: sum(results[joint.primary.name][i].iterations for i in starts)  # noqa: E731
    assert casts(second) < casts(first)
    assert joint.copy().segment_starts(cycle) == {}
    from dataclasses import replace
    shorter = replace(cycle, times_s=cycle.times_s[:50], poses=cycle.poses[:50],
                      axial_force_n=cycle.axial_force_n[:50])
    assert joint.segment_starts(shorter) == {}


def test_segments_cover_the_cycle_once_in_order():
    for frames in (1, 2, 5, 101, 1000):
        parts = segments(frames)
        assert [i for part in parts for i in part] == list(range(frames))
        assert all(len(part) > 0 for part in parts)


def test_a_joint_not_built_from_a_recipe_is_refused(pool):
    from knee_wear_core.errors import InputError
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 8})
    joint = pipeline.build_joint(config)
    joint.recipe = None
    with pytest.raises(InputError, match='pipeline.build_joint'):
        pool.run_cycle(joint, first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait')))


@pytest.mark.parametrize('bag, values', [('dm_simulator_gait', {'pose_source': 'actuators'}),
                                         ('dm_fluoro_gait', {}),
                                         ('force5_patellofemoral', {'geometry': 'patellofemoral'})])
def test_counting_cycles_by_stamps_agrees_with_framing_the_samples(bag, values):
    config = pipeline.PipelineConfig.from_mapping(values)
    recorded = open_bag(f'{BAGS}/{bag}')
    framer = pipeline.make_framer(config, recorded.metadata)
    framed = sum(len(pipeline.feed(framer, raw.channel.topic, msg))
                 for raw, msg in recorded.decoded_messages(pipeline.topics(config)))
    assert framed >= 1
    assert pipeline.cycles_in_bag(recorded, config) == framed


@pytest.mark.parametrize('value', ['-1', '70', 'two'])
def test_a_bad_worker_count_is_refused_by_name_before_any_work(value, tmp_path, capsys):
    from knee_sim_ros.cli import main
    code = main(['simulate', f'{BAGS}/dm_simulator_gait', '--set', f'contact_workers={value}', '--out', str(tmp_path)])
    assert code == 2
    assert 'contact_workers' in capsys.readouterr().err
    assert not (tmp_path / 'summary.json').exists()


def test_joints_built_twice_share_geometry_but_not_damage():
    """build_joint builds once per process and hands out copies: damage set on one stays there."""
    config = pipeline.PipelineConfig.from_mapping({'geometry': 'patellofemoral', 'grid_per_compartment': 8})
    a, b = pipeline.build_joint(config), pipeline.build_joint(config)
    assert a is not b and a.primary.pair is not b.primary.pair
    assert a.primary.pair.casting.mesh is b.primary.pair.casting.mesh
    wear = {s.name: (np.full(len(s.elements), 0.05), np.zeros(len(s.elements))) for s in a.surfaces}
    a.set_damage(wear)
    assert all(float(s.elements.damage_mm.max()) == 0.05 for s in a.surfaces)
    assert all(float(s.elements.damage_mm.max()) == 0.0 for s in b.surfaces)
    assert float(b.primary.pair.target_layer.damage_mm.max()) == 0.0
    assert pipeline.build_joint(config).primary.elements.damage_mm.max() == 0.0


FORKED = '''
import numpy as np
from knee_wear_core.run import parallel, pipeline
from knee_wear_core.bagio import open_bag
assert parallel.start_method() == 'fork', parallel.start_method()
config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 16})
pool = parallel.ContactPool(2, pipeline.joint_recipe(config))
joint = pipeline.build_joint(config)
bag = open_bag('bags/dm_simulator_gait')
framer = pipeline.make_framer(config, bag.metadata)
cycle = next(pipeline.analysis_to_cycle(config, c) for raw, msg in bag.decoded_messages(pipeline.topics(config))
             for c in pipeline.feed(framer, raw.channel.topic, msg))
here, there = pipeline.contact_cycle(joint, cycle), pipeline.contact_cycle(joint, cycle, pool)
pool.close()
name = joint.primary.name
assert np.array_equal(here[name].frames.pressure_mpa, there[name].frames.pressure_mpa)
assert np.array_equal(here[name].sliding_velocity_mm_s, there[name].sliding_velocity_mm_s)
print('forked workers agree', here[name].frames.pressure_mpa.max())
'''


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='workers are forked on Linux only')
def test_a_single_threaded_process_forks_its_workers_and_they_agree():
    done = subprocess.run([sys.executable, '-c', FORKED], capture_output=True, text=True,
                          env=dict(os.environ, OPENBLAS_NUM_THREADS='1'))
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'forked workers agree' in done.stdout


def test_a_process_with_threads_spawns_its_workers():
    stop = threading.Event()
    thread = threading.Thread(target=stop.wait)
    thread.start()
    try:
        assert parallel.start_method() == 'spawn'
    finally:
        stop.set()
        thread.join()


@pytest.mark.skipif(not sys.platform.startswith('linux'), reason='glibc only')
def test_the_allocator_keeps_large_blocks_on_glibc():
    script = 'from knee_sim_ros.allocator import keep_large_blocks; print(keep_large_blocks())'
    env = {k: v for k, v in os.environ.items() if not k.startswith('MALLOC_')}
    assert subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, env=env).stdout.strip() == 'True'
    env['MALLOC_ARENA_MAX'] = '2'  # the user's own glibc settings win
    assert subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, env=env).stdout.strip() == 'False'


def test_pictures_drawn_by_the_workers_are_the_pictures_drawn_here(pool, tmp_path):
    from knee_wear_core.run.report import write_outputs
    from knee_wear_core.joint.simulation import initial_state
    config = pipeline.PipelineConfig.from_mapping({'pose_source': 'actuators', 'grid_per_compartment': 16})
    joint = pipeline.build_joint(config)
    cycle = first_cycle(config, open_bag(f'{BAGS}/dm_simulator_gait'))
    curves = pipeline.cycle_summary(pipeline.contact_cycle(joint, cycle))
    state = initial_state(joint)
    here = write_outputs(tmp_path / 'here', joint, state, {'mode': 'test'}, curves)
    there = write_outputs(tmp_path / 'there', joint, state, {'mode': 'test'}, curves, pool)
    assert [p.name for p in here] == [p.name for p in there] and sum(p.suffix == '.png' for p in here) == 3
    for mine, theirs in zip(here, there):
        assert mine.read_bytes() == theirs.read_bytes(), mine.name


def test_worn_geometry_built_on_the_painters_is_the_wear_node_s_own(pool):
    """knee-sim run's wear node has its Mesh and Marker built on the painter processes, from the
    joint they build from the recipe: the messages are those its own thread builds (the Mesh
    bytes too; the Marker's fields come through rclpy, which leaves its padding unwritten)."""
    from rclpy.serialization import deserialize_message
    from visualization_msgs.msg import Marker

    from knee_sim_ros.nodes.worn_geometry import worn_geometry_cdr, worn_geometry_cdr_of
    config = pipeline.PipelineConfig.from_mapping({'grid_per_compartment': 16})
    joint = pipeline.build_joint(config)
    surface = joint.primary
    damage = np.linspace(0.0, 0.08, len(surface.elements))
    here = worn_geometry_cdr(surface, damage, 123_456_789)
    there = pool.submit_call(worn_geometry_cdr_of, joint.recipe, surface.name, damage, 123_456_789).result()
    assert set(here) == set(there) == {'mesh', 'marker'} and here['mesh'] == there['mesh']
    assert deserialize_message(here['marker'], Marker) == deserialize_message(there['marker'], Marker)
