"""`knee-sim bag import`: pose CSVs, channel logs and OpenSim motions become contract bags.

Values are checked against closed forms (rotation sequences, unit factors, a natural cubic
spline), the bags against two independent readers, and every refusal names file, row and column.
"""
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from bag_reference import ours, with_mcap_ros2, with_rosbags

from knee_wear_core.bagio import open_bag
from knee_wear_core.bagio.check import check_experiment
from knee_wear_core.bagio.contract import ACTUATORS, FLUOROSCOPY, PATELLA
from knee_wear_core.bagio.importers import BodyPair, PoseColumns, import_channel_log, import_opensim_motion, import_pose_csv
from knee_wear_core.errors import InputError
from knee_wear_core.experiments.designs import data_file
from knee_wear_core.experiments.lenhart2015 import PAIRS
from knee_wear_core.geometry.transforms import quaternion_to_matrix, rotation_x, rotation_y, rotation_z
from knee_wear_core.opensim import load_model
from knee_wear_core.opensim.functions import read_function
from knee_sim_ros.cli import main

POSES = """# rotation_order: xyz
time [s],tx [mm],ty [mm],tz [mm],rx [deg],ry [deg],rz [deg]
0.00,1.0,40.0,-2.0,1.0,3.0,-10.0
0.01,1.5,41.0,-2.5,2.0,4.0,-20.0
0.02,2.0,42.0,-3.0,3.0,5.0,-30.0
"""
LOG = """time [ms],Flexion [deg],AP [mm],Axial [kN],IE torque [N mm]
0,10,1.0,1.5,100
1,11,1.1,1.6,110
2,12,1.2,1.7,120
"""


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def matrices(series):
    return np.array([quaternion_to_matrix(*q) for q in series.quaternion_xyzw])


def test_pose_csv_with_units_and_order_in_its_header(tmp_path):
    bag = import_pose_csv(write(tmp_path, 'poses.csv', POSES), tmp_path / 'bag')
    series = check_experiment(open_bag(bag), [FLUOROSCOPY]).poses[FLUOROSCOPY]
    assert (series.parent_frame, series.child_frame) == ('tibial_insert', 'femoral_component')
    assert np.array_equal(series.times_ns - series.times_ns[0], [0, 10_000_000, 20_000_000])
    assert np.allclose(series.translation_m[2], [0.002, 0.042, -0.003], atol=1e-7)
    x, y, z = np.radians([3.0, 5.0, -30.0])
    assert np.allclose(matrices(series)[2], rotation_x(x) @ rotation_y(y) @ rotation_z(z), atol=1e-7)
    for theirs in (with_rosbags(bag), with_mcap_ros2(bag)):
        assert [m[2] for m in theirs[FLUOROSCOPY]] == [m[2] for m in ours(bag)[FLUOROSCOPY]]


def test_pose_csv_options_override_the_header_other_order_and_quaternions(tmp_path):
    path = write(tmp_path, 'p.csv', POSES.replace('[deg]', '').replace('[mm]', '[m]').split('\n', 1)[1])
    columns = PoseColumns(rotation_unit='deg', rotation_order='zxy', translation_unit='mm', child_frame='femur')
    series = check_experiment(open_bag(import_pose_csv(path, tmp_path / 'b', columns))).poses[FLUOROSCOPY]
    x, y, z = np.radians([1.0, 3.0, -10.0])
    assert np.allclose(matrices(series)[0], rotation_z(z) @ rotation_x(x) @ rotation_y(y), atol=1e-7)
    assert series.child_frame == 'femur' and np.allclose(series.translation_m[0], [0.001, 0.04, -0.002])
    quaternion = write(tmp_path, 'q.csv', 'time [s],tx [m],ty [m],tz [m],qx,qy,qz,qw\n0,0,0,0,0,0,0.6,0.8\n')
    series = check_experiment(open_bag(import_pose_csv(quaternion, tmp_path / 'c'))).poses[FLUOROSCOPY]
    assert np.allclose(series.quaternion_xyzw[0], [0, 0, 0.6, 0.8])


def test_channel_log_goes_to_jointstate_slots_in_si(tmp_path):
    bag = import_channel_log(write(tmp_path, 'log.csv', LOG), tmp_path / 'bag',
                             rename={'Flexion': 'flexion', 'AP': 'ap_translation', 'Axial': 'axial_force',
                                     'IE torque': 'ie_torque'})
    experiment = check_experiment(open_bag(bag), [ACTUATORS])
    values = experiment.actuators.values
    assert np.allclose(values['flexion'], np.radians([10, 11, 12]))
    assert np.allclose(values['ap_translation'], [0.001, 0.0011, 0.0012])
    assert np.allclose(values['axial_force'], [1500, 1600, 1700]) and np.allclose(values['ie_torque'], [0.1, 0.11, 0.12])
    assert experiment.metadata['units'] == {'flexion': 'rad', 'ap_translation': 'm', 'axial_force': 'N',
                                            'ie_torque': 'N m'}
    message = ours(bag)[ACTUATORS][0][2]
    assert message['position'][2] == 'nan' and message['effort'][0] == 'nan'  # slots per unit, NaN elsewhere
    assert np.array_equal(experiment.actuators.times_ns - experiment.actuators.times_ns[0], [0, 1_000_000, 2_000_000])


@pytest.mark.parametrize('text, message', [
    (LOG.replace('1,11,1.1', '1,eleven,1.1'), r'log.csv: row 3, column Flexion: not a number'),
    (LOG.replace('[kN]', '[furlong]'), r"log.csv: column Axial: unknown unit 'furlong'"),
    (LOG.replace('2,12,1.2', '0,12,1.2'), r'log.csv: row 4, column time: time does not increase'),
    (LOG.replace('Flexion [deg]', 'Flexion'), r'log.csv: column Flexion: no unit'),
    (LOG.replace('1,11,1.1,1.6,110', '1,11,1.1,1.6'), r'log.csv: row 3 has 4 values, the header 5'),
    (LOG.replace('time [ms]', 'clock [ms]'), r"log.csv: missing column 'time'"),
])
def test_channel_log_refusals_name_file_row_and_column(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        import_channel_log(write(tmp_path, 'log.csv', text), tmp_path / 'bag')


@pytest.mark.parametrize('text, message', [
    (POSES.replace('# rotation_order: xyz\n', ''), 'rotation order not given'),
    (POSES.replace('tz [mm]', 'tz [mm/s]'), "column tz: unknown unit 'mm/s'"),
    (POSES.replace('rx [deg]', 'rx [mm]'), 'column rx: unit mm is a length, a angle is needed'),
    (POSES.replace('tx [mm]', 'x [mm]'), "missing column 'tx'"),
])
def test_pose_csv_refusals(tmp_path, text, message):
    with pytest.raises(InputError, match=message):
        import_pose_csv(write(tmp_path, 'poses.csv', text), tmp_path / 'bag')


def test_cli_import_refuses_with_exit_2_and_writes_the_same_messages_as_bag_make(tmp_path, capsys):
    assert main(['bag', 'import', 'poses', str(write(tmp_path, 'p.csv', POSES.replace('ty [mm]', 'ty [ft]'))),
                 '--out', str(tmp_path / 'x')]) == 2
    assert "column ty: unknown unit 'ft'" in capsys.readouterr().err
    motion = data_file('lenhart2015', 'fluoro_kinematics.mot')
    assert main(['bag', 'import', 'opensim', str(motion), '--out', str(tmp_path / 'cli'), '--pose',
                 f'{FLUOROSCOPY}=tibia_proximal_r:femur_distal_r', f'{PATELLA}=femur_distal_r:patella_r']) == 0
    made = import_opensim_motion(motion, tmp_path / 'api', PAIRS)
    assert ours(tmp_path / 'cli') == ours(made)
    assert main(['bag', 'import', 'opensim', str(motion), '--out', str(tmp_path / 'cli'), '--pose', 'a=b:c']) == 2
    assert 'exists and is not empty' in capsys.readouterr().err


def test_opensim_refusals_name_the_file_and_the_missing_piece(tmp_path):
    motion = data_file('lenhart2015', 'fluoro_kinematics.mot')
    text = motion.read_text().replace('/jointset/knee_r/knee_add_r/value', '/jointset/knee_r/knee_add_r/valu')
    broken = write(tmp_path, 'broken.mot', text)
    model = data_file('lenhart2015', 'lenhart2015.osim')
    with pytest.raises(InputError, match='broken.mot: no column for coordinate knee_add_r of joint knee_r'):
        import_opensim_motion(broken, tmp_path / 'bag', PAIRS, model_path=model)
    lines = motion.read_text().splitlines()
    lines[8], lines[9] = lines[9], lines[8]
    with pytest.raises(InputError, match=r'backwards.mot: row 10, column time: time does not increase'):
        import_opensim_motion(write(tmp_path, 'backwards.mot', '\n'.join(lines)), tmp_path / 'b', PAIRS, model_path=model)
    with pytest.raises(InputError, match="no body 'tibia'"):
        import_opensim_motion(motion, tmp_path / 'c', [BodyPair(FLUOROSCOPY, 'tibia', 'femur_distal_r')], model)


def test_spline_functions_against_closed_forms():
    spline = read_function(ET.fromstring('<SimmSpline><x>0 1 2</x><y>0 1 0</y></SimmSpline>'), 'f')
    # natural cubic through (0,0) (1,1) (2,0): M1 = -3, so S(x) = 1.5 x - 0.5 x^3 on [0, 1]
    assert spline(np.array([0.5, 1.0, 1.5])) == pytest.approx([0.6875, 1.0, 0.6875])
    assert spline(np.array([-1.0, 3.0])) == pytest.approx([-1.5, -1.5])  # straight on with the end slopes
    linear = read_function(ET.fromstring('<NaturalCubicSpline><x>0 1 3 4</x><y>1 3 7 9</y></NaturalCubicSpline>'), 'f')
    assert linear(np.array([-2.0, 0.3, 2.2, 6.0])) == pytest.approx([-3.0, 1.6, 5.4, 13.0])
    with pytest.raises(InputError, match='g: function StepFunction not supported'):
        read_function(ET.fromstring('<StepFunction/>'), 'g')


def test_model_reads_lenhart_joints_and_its_splines_pass_their_knots():
    model = load_model(data_file('lenhart2015', 'lenhart2015.osim'))
    knee = model.joint_of('tibia_proximal_r')
    assert knee.name == 'knee_r' and knee.parent_body == 'femur_distal_r' and len(knee.axes) == 6
    assert [a.coordinate for a in knee.axes] == ['knee_flex_r', 'knee_add_r', 'knee_rot_r', 'knee_tx_r',
                                                 'knee_ty_r', 'knee_tz_r']
    assert knee.axes[0].function(np.array([1.0])) == pytest.approx([-1.0])  # LinearFunction -1 0
    left = model.joint_of('tibia_l')  # the left knee couples everything to knee_flex_l by SimmSplines
    knots = np.array([-0.174533, 0, 0.174533, 0.349066, 0.523599, 0.698132, 0.872665, 1.0472, 1.22173, 1.39626,
                      1.5708, 1.74533, 1.91986, 2.0944])
    assert left.axes[4].function(knots)[:3] == pytest.approx([-0.403959, -0.404425, -0.40548])
    hip = model.joint_of('femur_r')
    assert hip.parent_body == 'pelvis' and hip.parent_offset[:3, 3] == pytest.approx([-0.056276, -0.07849, 0.07726])


def test_a_weld_alone_gives_its_offset_and_the_knee_joint_its_spatial_transform():
    from knee_wear_core.opensim.kinematics import relative_pose
    model = load_model(data_file('lenhart2015', 'lenhart2015.osim'))
    weld = relative_pose(model, 'femur_r', 'femur_distal_r', {}, 3)
    assert weld.shape == (3, 4, 4) and weld[2, :3, 3] == pytest.approx([-0.00600005, -0.404425, -0.00126524])
    q = {'knee_flex_r': np.array([0.3]), 'knee_add_r': np.array([0.05]), 'knee_rot_r': np.array([-0.1]),
         'knee_tx_r': np.array([0.001]), 'knee_ty_r': np.array([-0.4]), 'knee_tz_r': np.array([0.002])}
    tibia = relative_pose(model, 'femur_distal_r', 'tibia_proximal_r', q)[0]
    # rotation1 about z with LinearFunction -1 0, then x, then y (body-fixed); translations in the femur frame
    assert np.allclose(tibia[:3, :3], rotation_z(-0.3) @ rotation_x(0.05) @ rotation_y(-0.1), atol=1e-15)
    assert np.allclose(tibia[:3, 3], [0.001, -0.4, 0.002], atol=1e-15)


def test_an_opensim3_style_motion_in_degrees_gives_the_same_poses(tmp_path):
    """Plain coordinate names and inDegrees=yes, as older .mot files have them."""
    from knee_wear_core.bagio.importers.opensim_motion import motion_poses
    from knee_wear_core.opensim import read_motion
    source, model = data_file('lenhart2015', 'fluoro_kinematics.mot'), data_file('lenhart2015', 'lenhart2015.osim')
    motion = read_motion(source)
    names = ['knee_flex_r', 'knee_add_r', 'knee_rot_r', 'knee_tx_r', 'knee_ty_r', 'knee_tz_r']
    columns = [motion.columns[f'/jointset/knee_r/{n}/value'] for n in names]
    columns = [np.degrees(c) if i < 3 else c for i, c in enumerate(columns)]
    rows = '\n'.join('\t'.join(repr(float(v)) for v in row) for row in np.column_stack([motion.times_s, *columns]))
    old = write(tmp_path, 'old.mot', 'knee only\nversion=1\ninDegrees=yes\nendheader\ntime\t' + '\t'.join(names)
                + '\n' + rows + '\n')
    pair = PAIRS[0]
    assert np.allclose(motion_poses(old, model, pair)[1], motion_poses(source, model, pair)[1], atol=1e-12)


def test_channel_log_bag_reads_the_same_in_rosbags_and_mcap_ros2(tmp_path):
    bag = import_channel_log(write(tmp_path, 'log.csv', LOG), tmp_path / 'bag')
    for theirs in (with_rosbags(bag), with_mcap_ros2(bag)):
        assert theirs == ours(bag)
