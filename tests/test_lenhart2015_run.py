"""The natural knee through the graph and the engines with no flag but the output folder: the bag
names its experiment. Two steps here for speed (the full 10-step run is measured in the report and
bench/natural.py); the summaries agree to 1e-9, every wearing surface has its pictures, and the
per-step and per-frame VTP maps read back with our VTP reader."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from knee_wear_core.experiments.designs import data_file
from knee_wear_core.geometry.vtp import read_vtp

REPO = Path(__file__).resolve().parents[1]
BAG = REPO / 'bags' / 'lenhart2015_natural_gait'
SURFACES = ('tibia', 'femur', 'patella')


def knee_sim(*args) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    return subprocess.run([sys.executable, '-m', 'knee_sim_ros.cli', *map(str, args)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=1200)


def close(got, want, path='summary'):
    if isinstance(want, dict):
        assert set(got) == set(want), path
        for key in want:
            close(got[key], want[key], f'{path}.{key}')
    elif isinstance(want, float):
        assert got == pytest.approx(want, rel=1e-9, abs=1e-300), path
    else:
        assert got == want, path


@pytest.fixture(scope='module')
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp('natural')
    for command in ('simulate', 'run'):
        extra = ('--vtp', out / ('vtp' if command == 'simulate' else 'run_vtp'))
        done = knee_sim(command, BAG, '--steps', 2, '--out', out / command, *extra)
        assert done.returncode == 0, done.stderr
    return out


def test_run_equals_simulate_on_the_natural_knee(outputs):
    got, want = (json.loads((outputs / c / 'summary.json').read_text()) for c in ('run', 'simulate'))
    assert got['steps'] == want['steps'] == 2 and set(want['surfaces']) == set(SURFACES)
    assert all(want['surfaces'][s]['max_wear_depth_mm'] > 0 for s in SURFACES)   # every cartilage wears
    close(got['surfaces'], want['surfaces'])


def test_every_wearing_surface_has_its_pictures(outputs):
    for command in ('simulate', 'run'):
        for surface in SURFACES:
            for kind in ('damage', 'peak_pressure', 'cycle'):
                png = outputs / command / f'{kind}_{surface}.png'
                assert png.stat().st_size > 10_000, png


def test_step_maps_read_back_with_the_summary_wear(outputs):
    summary = json.loads((outputs / 'simulate' / 'summary.json').read_text())
    for surface in SURFACES:
        mesh = trimesh.load(data_file('lenhart2015', f'{surface}_cartilage.stl'), process=False)
        maps = read_vtp(outputs / 'vtp' / f'{surface}_step_0002.vtp')
        assert np.allclose(maps.points, mesh.vertices, atol=1e-9) and np.array_equal(maps.triangles, mesh.faces)
        wear = maps.cell_data['tri.wear']
        assert wear.max() * 1e3 == pytest.approx(summary['surfaces'][surface]['max_wear_depth_mm'], rel=1e-12)
        thickness = np.loadtxt(data_file('lenhart2015', f'{surface}_cartilage_thickness_m.txt'))
        assert np.allclose(maps.cell_data['tri.thickness'], thickness, rtol=1e-12)
        assert maps.cell_data['tri.pressure'].max() > 1e6   # the cycle's peak, Pa
        assert (outputs / 'vtp' / f'{surface}_step_0001.vtp').is_file()


def test_run_maps_the_peak_pressures_simulate_maps(outputs):
    """knee-sim run's last-cycle peak map comes from the element clouds it recorded (recorder), simulate's
    from the engines' arrays: the same per-triangle pressures, and the same wear."""
    for surface in SURFACES:
        run, simulate = (read_vtp(outputs / d / f'{surface}_step_0002.vtp') for d in ('run_vtp', 'vtp'))
        assert run.cell_data['tri.pressure'].max() > 1e6
        np.testing.assert_allclose(run.cell_data['tri.pressure'], simulate.cell_data['tri.pressure'], rtol=1e-9, atol=0)
        np.testing.assert_allclose(run.cell_data['tri.wear'], simulate.cell_data['tri.wear'], rtol=1e-9, atol=1e-300)


def test_contact_vtp_writes_the_frame_maps_jam_writes(tmp_path):
    done = knee_sim('contact', '--experiment', data_file('lenhart2015', 'lenhart2015_natural_knee.yaml'), BAG,
                    '--time', 0, '--json', '--vtp', tmp_path)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)['surfaces']
    jam = np.load(REPO / 'tests' / 'fixtures' / 'lenhart2015' / 'jam_pressure.npz')
    for surface in SURFACES:
        maps = read_vtp(tmp_path / f'{surface}_frame_0000.vtp')
        pressure = maps.cell_data['tri.pressure']
        assert pressure.max() / 1e6 == pytest.approx(report[surface]['peak_pressure_mpa'], rel=1e-12)
        assert set(maps.cell_data) == {'tri.pressure', 'tri.proximity', 'tri.thickness', 'tri.wear', 'tri.creep',
                                       'tri.damage'}
    tibia = read_vtp(tmp_path / 'tibia_frame_0000.vtp').cell_data
    loaded = jam['tibia_pressure_TF_pa'][0] > 0   # JAM keeps a proximity where it found no contact too
    assert np.allclose(tibia['tri.proximity'][loaded], jam['tibia_proximity_TF_m'][0][loaded], atol=1e-6)
