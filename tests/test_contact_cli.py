"""`knee-sim contact`: the fixed interface, its JSON, and clear errors on bad input."""
import json
import subprocess
import sys

import numpy as np
import pytest
from shapes import flat_layer, sphere_cap, write_mesh

from knee_sim_ros.cli import main
from knee_wear_core.contact.pressure import Material


@pytest.fixture()
def meshes(tmp_path):
    R, d0 = 20.0, 0.05
    a = np.sqrt(2 * R * d0)
    layer = write_mesh(flat_layer(1.3 * a, a / 30), tmp_path / 'layer.stl')
    cap = write_mesh(sphere_cap(R, 1.5 * a, a / 40), tmp_path / 'cap.stl')
    return layer, cap


def run_cli(*args):
    return subprocess.run([sys.executable, '-m', 'knee_sim_ros.cli', 'contact', *args], capture_output=True, text=True)


BASE = ['--modulus-mpa', '10', '--poisson', '0.45', '--thickness-mm', '5']


def test_json_report_matches_closed_form_and_does_not_load_ros(meshes, tmp_path):
    layer, cap = meshes
    code = ('import sys, json; from knee_sim_ros.cli import main; '
            f'rc = main({["contact", layer, cap, *BASE, "--pose", "0", "0", "-0.05", "0", "0", "0", "--json", "--medial-axis", "none"]!r}); '
            'assert "rclpy" not in sys.modules, "contact imported rclpy"; sys.exit(rc)')
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    K = Material(10, 0.45).foundation_modulus_mpa / 5
    assert report['total_force_n'] == pytest.approx(np.pi * K * 20 * 0.05 ** 2, rel=0.02)
    for key in ('contact_area_mm2', 'peak_pressure_mpa', 'mean_pressure_mpa', 'cop_mm', 'elements_in_contact'):
        assert key in report


def test_load_mode_and_element_file(meshes, tmp_path, capsys):
    layer, cap = meshes
    out = tmp_path / 'elements.npz'
    assert main(['contact', layer, cap, *BASE, '--axial-force-n', '1.0', '--medial-axis', '+x', '--json', '--elements', str(out)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['axial_force_n'] == pytest.approx(1.0, rel=1e-3)
    assert set(report['compartments']) == {'medial', 'lateral'}
    with np.load(out) as data:
        assert data['pressure_mpa'].shape == data['areas_mm2'].shape
        assert float((data['pressure_mpa'] * data['areas_mm2']).sum()) == pytest.approx(1.0, rel=1e-3)


def test_thickness_file_and_bone_mesh(meshes, tmp_path, capsys):
    layer, cap = meshes
    faces = len(flat_layer(1.3 * np.sqrt(2), np.sqrt(2) / 30).mesh.faces)
    np.save(tmp_path / 'h.npy', np.full(faces, 5e-3))
    assert main(['contact', layer, cap, '--modulus-mpa', '10', '--poisson', '0.45', '--thickness-file', str(tmp_path / 'h.npy'),
                 '--pose', '0', '0', '-0.05', '0', '0', '0', '--json']) == 0
    from_file = json.loads(capsys.readouterr().out)['total_force_n']
    bone = flat_layer(3.0, 0.5)
    bone.mesh.vertices[:, 2] = -5.0
    bone_path = write_mesh(bone, tmp_path / 'bone.stl')
    for method in ('closest', 'normal'):
        assert main(['contact', layer, cap, '--modulus-mpa', '10', '--poisson', '0.45', '--thickness-from', bone_path,
                     '--thickness-method', method, '--pose', '0', '0', '-0.05', '0', '0', '0', '--json']) == 0
        assert json.loads(capsys.readouterr().out)['total_force_n'] == pytest.approx(from_file, rel=1e-6)


def test_no_contact_is_zero_force(meshes, capsys):
    layer, cap = meshes
    assert main(['contact', layer, cap, *BASE, '--pose', '0', '0', '2', '0', '0', '0', '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['total_force_n'] == 0 and report['contact_area_mm2'] == 0 and report['mean_pressure_mpa'] == 0


def _garbage(tmp_path):
    path = tmp_path / 'garbage.stl'
    path.write_bytes(b'\x00\x01not a mesh at all' * 3)
    return str(path)


def _empty(tmp_path):
    path = tmp_path / 'empty.stl'
    path.write_bytes(b'')
    return str(path)


def _degenerate(tmp_path):
    path = tmp_path / 'flat.obj'
    path.write_text('v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n')
    return str(path)


@pytest.mark.parametrize('case,expected', [
    (lambda t, m: ['missing.stl', m[1], *BASE], 'no such file'),
    (lambda t, m: [_garbage(t), m[1], *BASE], 'garbage.stl'),
    (lambda t, m: [_empty(t), m[1], *BASE], 'empty.stl'),
    (lambda t, m: [_degenerate(t), m[1], *BASE], 'degenerate'),
    (lambda t, m: [*m, *BASE, '--pose', 'nan', '0', '0', '0', '0', '0'], 'pose'),
    (lambda t, m: [*m, '--modulus-mpa', '10', '--poisson', '0.45', '--thickness-mm', '0'], 'thickness'),
    (lambda t, m: [*m, '--modulus-mpa', '10', '--poisson', '0.45', '--thickness-mm', '-2'], 'thickness'),
    (lambda t, m: [*m, '--modulus-mpa', '0', '--poisson', '0.45', '--thickness-mm', '5'], 'Young modulus'),
    (lambda t, m: [*m, '--modulus-mpa', '10', '--poisson', '0.5', '--thickness-mm', '5'], 'Poisson'),
    (lambda t, m: [*m, '--modulus-mpa', '10', '--poisson', '-1.2', '--thickness-mm', '5'], 'Poisson'),
])
def test_bad_input_is_a_clear_error_and_writes_nothing(tmp_path, meshes, case, expected):
    out = tmp_path / 'out.npz'
    done = run_cli(*case(tmp_path, meshes), '--elements', str(out))
    assert done.returncode == 2
    assert expected in done.stderr
    assert 'Traceback' not in done.stderr
    assert not out.exists() and not list(tmp_path.glob('*.partial'))
