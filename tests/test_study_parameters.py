"""The parameters sensitivity studies vary: checked, reaching the joint and the cycle, and at
their defaults changing nothing. Plus the static-test bags regenerated bit for bit."""
import numpy as np
import pytest
from bag_reference import BAGS

from knee_wear_core.bagio.framing import AnalysisCycle
from knee_wear_core.errors import InputError
from knee_wear_core.experiments.bags import make_bags
from knee_wear_core.geometry.transforms import pose_matrix
from knee_wear_core.run.pipeline import PipelineConfig, analysis_to_cycle, build_joint, joint_recipe
from knee_wear_core.studies.plan import parse_vary, plan

PF = {'geometry': 'patellofemoral', 'grid_per_compartment': 6}


def layer(joint):
    pair = joint.primary.pair
    return pair.material, pair.elements.thickness_mm, joint.primary.wear_factor


def test_defaults_build_the_study_joint_and_the_changes_reach_it():
    nominal = layer(build_joint(PipelineConfig(**PF)))
    explicit = layer(build_joint(PipelineConfig(**PF, modulus_mpa=1.5, wear_factor_mm3_nm=2.5e-5)))
    assert nominal[0] == explicit[0] and nominal[2] == explicit[2]
    assert np.array_equal(nominal[1], explicit[1])
    changed = layer(build_joint(PipelineConfig(**PF, modulus_mpa=2.0, thickness_scale=1.15, wear_factor_mm3_nm=1e-5)))
    assert changed[0].modulus_mpa == 2.0 and changed[2] == 1e-5
    assert np.allclose(changed[1], 1.15 * nominal[1], rtol=1e-12)
    assert joint_recipe(PipelineConfig(**PF, load_scale=2.0)) == joint_recipe(PipelineConfig(**PF))


def test_pose_offset_and_load_scale_act_on_every_frame():
    poses = np.stack([pose_matrix([10.0, 0.0, 0.0], [0.0, 0.0, t]) for t in (0.0, 0.1)])
    analysis = AnalysisCycle(0, np.array([0, 500_000_000]), poses, np.array([100.0, 200.0]), 1.0)
    config = PipelineConfig(geometry='dm', pose_offset_x_mm=1.0, pose_offset_z_deg=1.0, load_scale=1.1)
    cycle = analysis_to_cycle(config, analysis)
    offset = pose_matrix([1.0, 0.0, 0.0], [0.0, 0.0, np.radians(1.0)])
    assert np.allclose(cycle.poses, offset @ poses)
    assert np.allclose(cycle.axial_force_n, [110.0, 220.0])
    plain = analysis_to_cycle(PipelineConfig(geometry='dm'), analysis)
    assert np.array_equal(plain.poses, poses) and np.array_equal(plain.axial_force_n, [100.0, 200.0])


@pytest.mark.parametrize('name, value', [('thickness_scale', 0.0), ('load_scale', -1.0), ('modulus_mpa', -2.0),
                                         ('pose_offset_y_deg', 120.0), ('wear_factor_mm3_nm', float('nan'))])
def test_out_of_range_values_are_refused_by_name(name, value):
    with pytest.raises(InputError, match=name):
        PipelineConfig(**{name: value})


def test_one_at_a_time_and_grid_plans():
    base = dict(PF, mode='progressive')
    vary = parse_vary(['pose_offset_x_mm=-1,1', 'mode=non-progressive,progressive'])
    names = [r.name for r in plan(base, vary)]
    assert names == ['nominal', 'pose_offset_x_mm=-1', 'pose_offset_x_mm=1', 'mode=non-progressive']
    grid = [r.name for r in plan(base, vary, grid=True)]
    assert grid == ['nominal', 'pose_offset_x_mm=-1__mode=non-progressive', 'pose_offset_x_mm=-1',
                    'pose_offset_x_mm=1__mode=non-progressive', 'pose_offset_x_mm=1']
    with pytest.raises(InputError, match="'steps': 'two' is not a int|steps"):
        parse_vary(['steps=two'])


def test_the_static_test_bags_regenerate_bit_for_bit(tmp_path):
    make_bags(tmp_path, ['pf_static_test', 'pf_static_measured'])
    for name in ('pf_static_test', 'pf_static_measured'):
        for file_name in ('metadata.yaml', f'{name}_0.mcap'):
            assert (tmp_path / name / file_name).read_bytes() == (BAGS / name / file_name).read_bytes()
