"""Experiment files: the shipped DM and patellofemoral cases give the old code's results, a bad file
is refused naming the file and the key, and a joint of two pairs sharing one surface (a natural
knee's femur against tibia and patella) runs through simulate with both pressures and both wears."""
import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from knee_wear_core.bagio import BagWriter
from knee_wear_core.errors import InputError
from knee_wear_core.experiments.assemble import build_joint
from knee_wear_core.experiments.generate import shipped_experiment, write_pf_experiment
from knee_wear_core.experiments.schema import read_experiment
from knee_wear_core.geometry.surfaces import grid_mesh, orient_towards
from knee_wear_core.geometry.transforms import matrix_to_quaternion

REPO = Path(__file__).resolve().parents[1]
KNEE_SIM = [sys.executable, '-m', 'knee_sim_ros.cli']


def knee_sim(*args, cwd=REPO) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.run([*KNEE_SIM, *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


def assert_summaries_equal(got, want, rel=1e-12, path='summary'):
    if isinstance(want, dict):
        assert set(got) == set(want), path
        for key in want:
            assert_summaries_equal(got[key], want[key], rel, f'{path}.{key}')
    elif isinstance(want, (int, float)) and not isinstance(want, bool):
        assert got == pytest.approx(want, rel=rel, abs=1e-300), path
    else:
        assert got == want, path


@pytest.mark.parametrize('bag, experiment', [('dm_fluoro_gait', 'dm'), ('force5_patellofemoral', 'patellofemoral'),
                                             ('dm_simulator_gait', 'dm')])
def test_shipped_files_give_the_summaries_of_the_joints_built_in_code(bag, experiment):
    """The shipped experiment files against the joints the code built before them (studies.py, kept
    as the reference): `knee-sim simulate bags/<bag> --steps 2`, both ways, in one process."""
    from knee_sim_ros.commands import simulate
    from knee_sim_ros.commands.setup import prepare
    from knee_wear_core.experiments import studies
    from knee_wear_core.run import pipeline
    parser = argparse.ArgumentParser()
    simulate.configure(parser)
    job = prepare(parser.parse_args([str(REPO / 'bags' / bag), '--experiment', str(shipped_experiment(experiment)),
                                     '--steps', '2', '--set', 'contact_workers=0']))
    grid = job.config.grid_per_compartment
    in_code = studies.dm_joint(grid) if experiment == 'dm' else studies.pf_joint(per_compartment=grid)
    got, want = (pipeline.simulate_bag(job.bag, job.config, joint) for joint in (job.joint, in_code))
    assert_summaries_equal(pipeline.summary(job.config, job.joint, got.state, got.frames),
                           pipeline.summary(job.config, in_code, want.state, want.frames))


def test_the_shipped_patellofemoral_meshes_are_the_generators(tmp_path):
    write_pf_experiment(tmp_path)
    shipped = shipped_experiment('patellofemoral').parent
    for name in ('patellofemoral.yaml', 'patella.ply', 'patella_bone.ply', 'trochlea.ply', 'trochlea_bone.ply'):
        assert (tmp_path / name).read_bytes() == (shipped / name).read_bytes(), name


# ---------------------------------------------------------------- refusals


def _dm_copy(tmp_path, change) -> Path:
    """The shipped DM file, its meshes beside it, changed by change(data)."""
    source = shipped_experiment('dm')
    data = yaml.safe_load(source.read_text())
    for surface in data['surfaces'].values():
        surface['mesh'] = str((source.parent / surface['mesh']).resolve())
    change(data)
    path = tmp_path / 'experiment.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def _thickness_file(tmp_path, count):
    np.save(tmp_path / 'h.npy', np.full(count, 5.0))
    return {'file': 'h.npy', 'units': 'mm'}


@pytest.mark.parametrize('change, key, words', [
    (lambda d: d['surfaces']['tibial_insert'].update(mesh='missing.stl'), 'surfaces.tibial_insert.mesh',
     'no such file'),
    (lambda d: d['surfaces']['tibial_insert'].update(units='inch'), 'surfaces.tibial_insert.units',
     "'inch' is not one of m, mm"),
    (lambda d: d['pairs']['tibiofemoral'].update(target='femur'), 'pairs.tibiofemoral.target',
     "names no surface: 'femur'"),
    (lambda d: d['surfaces']['tibial_insert']['layer'].update(modulus=463), 'surfaces.tibial_insert.layer',
     "unknown key 'modulus'; did you mean modulus_mpa"),
    (lambda d: d.update(cycles_represnted=5), 'top level', 'did you mean cycles_represented'),
    (lambda d: d['contact'].update(free=['si', 'twist']), 'contact.free', 'distinct DOFs from si, vv, ml'),
    (lambda d: d.update(schema_version=2), 'schema_version', 'reads schema_version 1'),
    (lambda d: d['surfaces']['tibial_insert']['layer'].update(law='linaer'), 'surfaces.tibial_insert.layer.law',
     'did you mean linear'),
])
def test_a_bad_experiment_file_is_refused_naming_the_file_and_key(tmp_path, change, key, words):
    path = _dm_copy(tmp_path, change)
    with pytest.raises(InputError) as error:
        read_experiment(path)
    message = str(error.value)
    assert str(path) in message and f'{key}:' in message and words in message, message


def test_a_thickness_file_of_the_wrong_length_is_refused(tmp_path):
    def change(d):
        d['surfaces']['tibial_insert']['layer']['thickness'] = _thickness_file(tmp_path, 7)
    path = _dm_copy(tmp_path, change)
    with pytest.raises(InputError, match=r'surfaces\.tibial_insert\.layer\.thickness\.file: .*holds 7 values, '
                                         r'the mesh has \d+ triangles'):
        read_experiment(path)


def test_a_run_refuses_a_mesh_changed_since_the_bag_named_it(tmp_path):
    """The bag's metadata names its experiment with each mesh's sha256."""
    folder = tmp_path / 'lab'
    experiment = write_pf_experiment(folder)
    spec = read_experiment(experiment)
    bag = _bag(tmp_path / 'bag', {'/knee_sim/fluoroscopy/patella': lambda t: np.eye(4)},
               {'experiment': {'file': '../lab/patellofemoral.yaml', 'mesh_sha256': spec.mesh_sha256}})
    mesh = trimesh.load(folder / 'patella.ply', process=False)
    mesh.vertices[0] += 0.01
    from knee_wear_core.geometry.mesh_files import write_ply
    write_ply(folder / 'patella.ply', mesh)
    done = knee_sim('simulate', bag, '--out', tmp_path / 'out')
    assert done.returncode == 2 and 'mesh patella.ply has changed since the bag was recorded' in done.stderr


# ---------------------------------------------------------------- two pairs sharing the femur

RADIUS, DEPTH, H = 20.0, 0.2, 2.0   # femoral sphere radius, interpenetration, each layer's thickness (mm)


def _plate(normal_axis: int, sign: float) -> trimesh.Trimesh:
    """A 30 x 30 mm plate through the origin, normal along +-axis."""
    u = np.linspace(-15, 15, 31)

    def points(a, b):
        xyz = [a, b]
        xyz.insert(normal_axis, np.zeros_like(a))
        return np.stack(xyz, -1)
    direction = np.zeros(3)
    direction[normal_axis] = sign
    return orient_towards(grid_mesh(u, u, points), direction)


def _pose(translation) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, 3] = translation
    return pose


def _bag(path, streams: dict, metadata: dict, period=1.0, rate=50, cycles=3) -> Path:
    """TransformStamped streams (topic -> pose_mm(t)) sampled at rate over cycles periods."""
    with BagWriter(path, {'cycle_period_s': period, 'cycles_represented': 1000, **metadata}) as bag:
        for topic in streams:
            bag.add_channel(topic, 'geometry_msgs/msg/TransformStamped')
        for k in range(int(cycles * period * rate) + 1):
            t_ns = 1_700_000_000_000_000_000 + k * 1_000_000_000 // rate
            for topic, pose_of in streams.items():
                pose = pose_of(k / rate)
                x, y, z, w = matrix_to_quaternion(pose[:3, :3])
                tx, ty, tz = pose[:3, 3] / 1000.0
                stamp = {'sec': t_ns // 1_000_000_000, 'nanosec': t_ns % 1_000_000_000}
                bag.write(topic, t_ns, {'header': {'stamp': stamp, 'frame_id': 'casting'}, 'child_frame_id': 'femur',
                                        'transform': {'translation': {'x': tx, 'y': ty, 'z': tz},
                                                      'rotation': {'x': x, 'y': y, 'z': z, 'w': w}}})
    return Path(path)


def tf_pose(t):   # femur in the tibia frame: resting on the plate, sliding anteroposteriorly
    return _pose([3 * np.sin(2 * np.pi * t), RADIUS - DEPTH, 0])


def pf_pose(t):   # femur in the patella frame: the patella glides proximodistally over it
    return _pose([-(RADIUS - DEPTH), 3 * np.sin(2 * np.pi * t), 0])


@pytest.fixture(scope='module')
def natural(tmp_path_factory):
    """Tibia and patella plates on a spherical femur: two pairs, three deformable, wearing layers."""
    folder = tmp_path_factory.mktemp('natural')
    trimesh.creation.icosphere(5, RADIUS).export(folder / 'femur.stl')
    _plate(1, 1.0).export(folder / 'tibia.stl')
    _plate(0, -1.0).export(folder / 'patella.stl')
    layer = {'modulus_mpa': 5.0, 'poisson': 0.45, 'law': 'linear', 'thickness': {'uniform_mm': H}}
    surfaces = {name: {'mesh': f'{name}.stl', 'units': 'mm', 'body': name, 'layer': layer,
                       'elements': 'triangles', 'wear': {'wear_factor': 1e-4}} for name in ('femur', 'tibia', 'patella')}
    data = {'schema_version': 1, 'name': 'two pairs', 'surfaces': surfaces,
            'pairs': {'tibiofemoral': {'casting': 'tibia', 'target': 'femur', 'pose': {'topic': '/lab/femur_in_tibia'}},
                      'patellofemoral': {'casting': 'patella', 'target': 'femur',
                                         'pose': {'topic': '/lab/femur_in_patella'}}},
            'contact': {'mode': 'kinematic'}}
    experiment = folder / 'natural.yaml'
    experiment.write_text(yaml.safe_dump(data, sort_keys=False))
    bag = _bag(folder / 'bag', {'/lab/femur_in_tibia': tf_pose, '/lab/femur_in_patella': pf_pose}, {})
    return experiment, bag


def test_two_pairs_give_each_surface_its_pressure_at_one_frame(natural):
    """Closed form: the lumped linear law, p = E (1 - v) / ((1 + v)(1 - 2 v)) d / (h1 + h2), is
    greatest where the sphere dips deepest (the mesh's facets lie inside the sphere by up to
    0.005 mm of the 0.2, and the plate's elements sit off the deepest point: 5 %); the femur
    carries each pair's force back."""
    experiment, bag = natural
    done = knee_sim('contact', '--experiment', experiment, bag, '--time', 0.25, '--json')
    assert done.returncode == 0, done.stderr
    surfaces = json.loads(done.stdout)['surfaces']
    assert set(surfaces) == {'femur', 'tibia', 'patella'}
    modulus = (1 - 0.45) * 5.0 / ((1 + 0.45) * (1 - 2 * 0.45))
    for plate in ('tibia', 'patella'):
        assert surfaces[plate]['peak_pressure_mpa'] == pytest.approx(modulus * DEPTH / (2 * H), rel=0.05)
    plates = surfaces['tibia']['total_force_n'] + surfaces['patella']['total_force_n']
    # the femur's one pressure map holds both pairs': its resultant magnitude is the vector sum
    assert surfaces['femur']['elements_in_contact'] > 0
    assert surfaces['femur']['contact_area_mm2'] == pytest.approx(
        surfaces['tibia']['contact_area_mm2'] + surfaces['patella']['contact_area_mm2'], rel=0.15)
    assert surfaces['femur']['total_force_n'] == pytest.approx(plates / np.sqrt(2), rel=0.1)


def test_the_femur_wears_from_both_pairs(natural, tmp_path):
    experiment, bag = natural
    done = knee_sim('simulate', bag, '--experiment', experiment, '--steps', 1, '--out', tmp_path)
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / 'summary.json').read_text())
    assert set(summary['surfaces']) == {'femur', 'tibia', 'patella'}
    for name in ('tibia', 'patella'):
        assert summary['surfaces'][name]['max_wear_depth_mm'] > 0
    from knee_wear_core.bagio import open_bag
    from knee_wear_core.run import pipeline
    joint = build_joint(read_experiment(experiment))
    femur = next(s for s in joint.surfaces if s.name == 'femur')
    state = pipeline.simulate_bag(open_bag(bag), pipeline.PipelineConfig(experiment=str(experiment), steps=1,
                                                                          contact_workers=0), joint).state
    wear = state.surfaces['femur'].wear_depth_mm
    centres = femur.elements.centres_mm
    under_tibia = wear[centres[:, 1] < -RADIUS + 1].max()
    under_patella = wear[centres[:, 0] > RADIUS - 1].max()
    assert under_tibia > 0 and under_patella > 0
    assert summary['surfaces']['femur']['max_wear_depth_mm'] == pytest.approx(max(under_tibia, under_patella),
                                                                              rel=1e-9)


def _relative_difference(got: dict, want: dict) -> float:
    worst = 0.0
    for name, surface in want['surfaces'].items():
        for key, value in surface.items():
            if isinstance(value, float) and value:
                worst = max(worst, abs(got['surfaces'][name][key] - value) / abs(value))
    return worst


def test_run_of_two_pairs_equals_simulate(natural, tmp_path):
    """The nodes publish each surface's element cloud and accumulate each surface's wear."""
    experiment, bag = natural
    for command in ('simulate', 'run'):
        extra = ('--rate', 4) if command == 'run' else ()
        done = knee_sim(command, bag, '--experiment', experiment, '--steps', 2, *extra, '--out', tmp_path / command)
        assert done.returncode == 0, done.stderr
    got, want = (json.loads((tmp_path / c / 'summary.json').read_text()) for c in ('run', 'simulate'))
    assert got['steps'] == want['steps'] == 2 and set(got['surfaces']) == {'femur', 'tibia', 'patella'}
    assert _relative_difference(got, want) <= 1e-9


def tutorial_commands() -> list[str]:
    text = (REPO / 'docs' / 'experiments.md').read_text()
    tutorial = text[text.index('## Tutorial'):]
    return [block.split('\n', 1)[1] for block in tutorial.split('```')[1::2] if block.startswith('sh\n')]


def test_the_tutorial_runs_as_written(tmp_path):
    """docs/experiments.md's commands, in a folder that has the repository's bags and src."""
    for name in ('bags', 'src'):
        (tmp_path / name).symlink_to(REPO / name)
    env = dict(os.environ, PATH=f'{Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}',
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    commands = tutorial_commands()
    assert len(commands) >= 4
    for block in commands:
        done = subprocess.run(['bash', '-e', '-c', block], cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=900)
        assert done.returncode == 0, f'{block}\n{done.stderr}'
    got, want = (json.loads((tmp_path / 'my_knee' / c / 'summary.json').read_text()) for c in ('run', 'simulate'))
    assert got['steps'] == 2 and _relative_difference(got, want) <= 1e-9
    assert want['surfaces']['insert']['max_wear_depth_mm'] > 0
