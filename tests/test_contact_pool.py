"""Contact in worker processes gives what the calling process gives, bit for bit.

knee-sim run and simulate both solve a cycle's segments on a ContactPool; the segments do not
depend on the number of workers, so neither may the numbers.
"""
import numpy as np
import pytest

from knee_wear_core import pipeline
from knee_wear_core.bagio import open_bag
from knee_wear_core.joint import segments
from knee_wear_core.parallel import ContactPool

BAGS = 'bags'


def first_cycle(config, bag):
    framer = pipeline.make_framer(config, bag.metadata)
    for raw, msg in bag.decoded_messages(pipeline.topics(config)):
        cycles = pipeline.feed(framer, raw.channel.topic, msg)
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
    here = pipeline.contact_cycle(joint, cycle)
    there = pipeline.contact_cycle(joint, cycle, pool)
    assert set(here) == set(there) == {s.name for s in joint.surfaces}
    for name in here:
        assert np.array_equal(here[name].frames.pressure_mpa, there[name].frames.pressure_mpa)
        assert np.array_equal(here[name].sliding_velocity_mm_s, there[name].sliding_velocity_mm_s, equal_nan=True)
        assert [r.summary.total_force_n for r in here[name].results] == \
            [r.summary.total_force_n for r in there[name].results]
    assert here[joint.primary.name].frames.pressure_mpa.max() > 0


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
