"""knee-sim compare: metrics against values worked by hand on a made-up pair, and the shipped
seed-000 static test scored end to end."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from knee_wear_core.experiments.measured import measured_bag
from knee_wear_core.experiments.sources import START_NS
from knee_wear_core.geometry.transforms import pose_matrix
from knee_wear_core.run.frames import write_frames

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
MODEL_FORCE = [10.0, 20.0, 30.0, 40.0, 50.0]
MEASURED_FORCE = [12.0, 18.0, 33.0, 39.0, 52.0]


def made_up_pair(tmp_path):
    """Model: force 10..50 N, COP at the origin, identity pose. Measured: the forces above, COP
    at (3, 4, 0) mm (5 mm away), the opposing surface 1, 2, 2 mm off (3 mm) and turned 2 deg."""
    times = [5.0 + 0.1 * k for k in range(5)]   # the run's clock starts elsewhere: aligned from the first frame
    group = {'force_n': MODEL_FORCE, 'area_mm2': [100.0] * 5, 'cop_mm': [[0.0, 0.0, 0.0]] * 5}
    write_frames(tmp_path, {'patella': {'time_s': times, 'pose': [np.eye(4).tolist()] * 5,
                                        'groups': {'medial': group}}})
    frames = [(START_NS + k * 100_000_000, {'medial': {'force_n': f, 'area_mm2': 100.0 + k, 'cop_mm': (3.0, 4.0, 0.0)}})
              for k, f in enumerate(MEASURED_FORCE)]
    pose = pose_matrix([1e-3, 2e-3, 2e-3], [0.0, 0.0, math.radians(2.0)])
    measured = measured_bag(tmp_path / 'measured', {'subject': 'made up'}, 'patella', frames,
                            [(t, pose) for t, _ in frames])
    return tmp_path, measured


def t3_two_sided_p(t: float) -> float:
    """Student's t with 3 degrees of freedom, closed form: F(t) = 1/2 + (t/(sqrt3 (1 + t^2/3)) + atan(t/sqrt3))/pi."""
    cdf = 0.5 + (t / (math.sqrt(3) * (1 + t * t / 3)) + math.atan(t / math.sqrt(3))) / math.pi
    return 2 * (1 - cdf)


def test_compare_reproduces_the_hand_computed_scores(tmp_path):
    run, measured = made_up_pair(tmp_path)
    done = subprocess.run([str(BIN / 'knee-sim'), 'compare', str(run), str(measured), '--out', str(tmp_path / 'c')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    result = json.loads((tmp_path / 'c' / 'comparison.json').read_text())
    scores = result['surfaces']['patella']['groups']['medial']
    force = scores['force_n']
    # differences -2, 2, -3, 1, -2: squares sum to 22
    assert force['rmse'] == pytest.approx(math.sqrt(22 / 5), rel=1e-12)
    assert force['nrmse'] == pytest.approx(math.sqrt(22 / 5) / 52, rel=1e-12)
    # deviations from the means 30 and 30.8: sum of products 1010, of squares 1000 and 1038.8
    r = 1010 / math.sqrt(1000 * 1038.8)
    assert force['pearson_r'] == pytest.approx(r, rel=1e-12)
    assert force['p_value'] == pytest.approx(t3_two_sided_p(r * math.sqrt(3) / math.sqrt(1 - r * r)), rel=1e-6)
    assert scores['area_mm2']['rmse'] == pytest.approx(math.sqrt((0 + 1 + 4 + 9 + 16) / 5), rel=1e-12)
    assert scores['cop_distance']['mean_mm'] == pytest.approx(5.0, rel=1e-12)
    kinematics = result['surfaces']['patella']['kinematics']
    assert kinematics['translation_rms_mm'] == pytest.approx(3.0, rel=1e-9)
    assert kinematics['rotation_rms_deg'] == pytest.approx(2.0, rel=1e-6)
    assert '| patella | medial | force (N) | 2.098 | 0.040 | 0.991 |' in done.stdout


def test_compare_names_what_a_measured_bag_lacks(tmp_path):
    run, _ = made_up_pair(tmp_path)
    done = subprocess.run([str(BIN / 'knee-sim'), 'compare', str(run), str(REPO / 'bags' / 'force5_patellofemoral')],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and '/knee_sim/measured/<surface>/summary' in done.stderr


def test_the_shipped_static_test_against_seed_000_table_1(tmp_path):
    """The model of seed 000's static test, simulated, scored against its Table 1."""
    simulate = subprocess.run([str(BIN / 'knee-sim'), 'simulate', str(REPO / 'bags' / 'pf_static_test'),
                               '--mode', 'non-progressive', '--set', 'frames_per_cycle=5',
                               '--set', 'grid_per_compartment=30', '--out', str(tmp_path / 'run')],
                              capture_output=True, text=True, timeout=300)
    assert simulate.returncode == 0, simulate.stderr
    done = subprocess.run([str(BIN / 'knee-sim'), 'compare', str(tmp_path / 'run'),
                           str(REPO / 'bags' / 'pf_static_measured')], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    groups = json.loads((tmp_path / 'run' / 'comparison' / 'comparison.json').read_text())['surfaces']['patella']['groups']
    assert groups['total']['force_n']['nrmse'] < 0.01          # the applied 423 N, balanced
    for side in ('medial', 'lateral'):
        assert groups[side]['force_n']['measured_mean'] == {'medial': 182.0, 'lateral': 241.0}[side]
        assert groups[side]['force_n']['nrmse'] < 0.3 and groups[side]['area_mm2']['nrmse'] < 0.4
        assert groups[side]['force_n']['pearson_r'] is None     # constant: r is undefined, not made up


def test_a_pressure_map_scores_as_its_per_compartment_summary(tmp_path):
    """The measurement as a sensor's per-cell map (PointCloud2) gives the same scores as the same
    measurement summed per compartment: two loaded medial cells at (3, 4, 0) mm, one unloaded lateral."""
    from knee_wear_core.studies import compare, series
    run, summarised = made_up_pair(tmp_path)
    maps = []
    for k, force in enumerate(MEASURED_FORCE):
        area_m2 = (100.0 + k) * 1e-6 / 2
        cells = [[3e-3, 4e-3, 0.0, force / (2 * area_m2), area_m2, 0.0]] * 2 + [[0.0, 0.0, 9e-3, 0.0, 1e-5, 1.0]]
        maps.append((START_NS + k * 100_000_000, np.array(cells)))
    mapped = measured_bag(tmp_path / 'mapped', {'subject': 'made up'}, 'patella', [], maps=maps)
    model = series.read_run(run)
    from_map = compare.compare(model, series.read_measured(mapped))['surfaces']['patella']['groups']['medial']
    from_summary = compare.compare(model, series.read_measured(summarised))['surfaces']['patella']['groups']['medial']
    for quantity in ('force_n', 'area_mm2'):
        for key in ('rmse', 'nrmse', 'pearson_r'):
            expected = from_summary[quantity][key]
            assert from_map[quantity][key] == (None if expected is None else pytest.approx(expected, rel=1e-9))
    assert from_map['cop_distance']['mean_mm'] == pytest.approx(5.0, rel=1e-9)


def test_a_pressure_map_of_float32_cells_and_an_integer_compartment_is_read_as_sent():
    """A sensor's own layout: big-endian, float32 cells, float64 pressure, a uint8 compartment, a gap."""
    from types import SimpleNamespace

    from knee_wear_core.errors import InputError
    from knee_wear_core.studies import series
    layout = {'x': ('>f4', 0, 7), 'y': ('>f4', 4, 7), 'z': ('>f4', 8, 7), 'pressure': ('>f8', 16, 8),
              'area': ('>f4', 24, 7), 'compartment': ('u1', 28, 2)}
    point = np.dtype({'names': list(layout), 'formats': [v[0] for v in layout.values()],
                      'offsets': [v[1] for v in layout.values()], 'itemsize': 32})
    cells = np.zeros(3, point)
    for name, values in {'x': [0.5, 1.0, -2.0], 'y': [0.25, 0, 0], 'z': [0, 0, 9e-3], 'pressure': [2e6, 3e6, 0.0],
                         'area': [1e-5, 2e-5, 4e-5], 'compartment': [0, 1, 1]}.items():
        cells[name] = values
    fields = [SimpleNamespace(name=n, offset=v[1], datatype=v[2], count=1) for n, v in layout.items()]
    msg = SimpleNamespace(fields=fields, width=3, height=1, point_step=32, is_bigendian=True, data=cells.tobytes())
    got = series.cloud_columns('/knee_sim/measured/patella/pressure', msg)
    for name in layout:
        assert got[name].dtype == np.float64
        np.testing.assert_array_equal(got[name], cells[name].astype(float), err_msg=name)
    fields[3].datatype = 11
    with pytest.raises(InputError, match="/knee_sim/measured/patella/pressure: field 'pressure' has datatype 11"):
        series.cloud_columns('/knee_sim/measured/patella/pressure', msg)
