"""Step schedules and convergence against closed forms: a flat pin on a plate with creep.

Under a constant force the flat pin presses the plate uniformly, so creep and wear are uniform
and the pressure stays F/A whatever the damage: Eqn 3.4 and Archard hold in closed form at any
schedule. Pressed a fixed depth D instead, the creep relieves its own pressure
p = K (D - delta)/(h - delta), and the progressive steps are Euler steps of
d delta / dc = h p(delta) in the creep coefficient c, whose exact solution is
delta + (h - D) ln(D / (D - delta)) = K h c(T): a known limit for --converge to reach.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rosgraph import _domain
from shapes import flat_layer

from knee_wear_core.contact.pair import ContactPair
from knee_wear_core.run.convergence import ConvergenceSettings, converge, judge, observed_order, richardson
from knee_wear_core.wear.creep import creep_coefficient
from knee_wear_core.wear.cycle import Cycle
from knee_wear_core.contact.elements import triangle_elements
from knee_wear_core.errors import InputError
from knee_wear_core.geometry.surfaces import orient_towards
from knee_wear_core.joint.model import Joint, WearSurface
from knee_wear_core.run.pipeline import PipelineConfig, summary
from knee_wear_core.contact.pressure import Material
from knee_wear_core.joint.schedule import step_cycles
from knee_wear_core.joint.simulation import simulate

MATERIAL = Material(100.0, 0.3)
K = 2.5e-5
H_MM, D_MM, FORCE_N, SPEED_MM_S, AREA_MM2 = 4.0, 0.05, 30.0, 12.0, 100.0
TIMES = np.linspace(0.0, 1.5, 10)
CYCLES = 1e6
LOADED_MIN = CYCLES * 1.5 / 60.0


def pin_joint(load: bool, wear_factor=K) -> Joint:
    plate = flat_layer(5.0, 1.0, 'plate')
    pin = flat_layer(30.0, 5.0, 'pin')
    pin.mesh = orient_towards(pin.mesh, [0, 0, -1])
    pair = ContactPair(plate, triangle_elements(plate, H_MM), pin, MATERIAL)
    return Joint(WearSurface(pair, wear_factor, creeps=True), free=('si',) if load else ())


def pin_cycle(load: bool) -> Cycle:
    poses = np.repeat(np.eye(4)[None], len(TIMES), axis=0)
    poses[:, 0, 3] = SPEED_MM_S * TIMES - 10.0
    poses[:, 2, 3] = -D_MM
    return Cycle(TIMES, poses, np.full(len(TIMES), FORCE_N) if load else None)


def pin_level(load: bool, wear_factor=K):
    """run_level for converge(): the pin simulated at the config's steps and schedule."""
    def run(config) -> dict:
        joint = pin_joint(load, wear_factor)
        sim = simulate(joint, pin_cycle(load), CYCLES, config.steps, schedule=config.step_schedule,
                       first_step_cycles=config.first_step_cycles)
        return summary(config, joint, sim.final, 0)
    return run


def relieved_creep_mm() -> float:
    """The exact limit of the fixed-depth pin: delta + (h - D) ln(D/(D - delta)) = K h c(T)."""
    target = MATERIAL.foundation_modulus_mpa * H_MM * float(creep_coefficient(LOADED_MIN))
    low, high = 0.0, D_MM * (1 - 1e-15)
    for _ in range(200):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if mid + (H_MM - D_MM) * np.log(D_MM / (D_MM - mid)) < target else (low, mid)
    return 0.5 * (low + high)


# ---------------------------------------------------------------- schedules


def test_schedules_add_up_and_log_steps_are_equal_in_log_cycles():
    equal = step_cycles(1e6, 4, 'equal')
    assert equal.tolist() == [2.5e5] * 4
    log = step_cycles(1e6, 5, 'log', first_step_cycles=100)
    assert log.sum() == pytest.approx(1e6, rel=1e-15) and log[0] == pytest.approx(100)
    ends = np.cumsum(log)
    assert np.diff(np.log10(ends)) == pytest.approx(np.full(4, 1.0))
    assert step_cycles(1e6, 1, 'log').tolist() == [1e6]
    assert step_cycles(1000, 20, 'log', first_step_cycles=100)[0] == pytest.approx(50)  # at most N/S


@pytest.mark.parametrize('values, message', [
    ({'step_schedule': 'geometric'}, "parameter step_schedule: 'geometric' is not one of ['equal', 'log']"),
    ({'step_schedule': 'Log'}, 'parameter step_schedule'),
    ({'first_step_cycles': 0.0}, 'parameter first_step_cycles'),
])
def test_a_bad_schedule_is_refused_naming_the_parameter(values, message):
    with pytest.raises(InputError, match=message.replace('[', r'\[').replace(']', r'\]')):
        PipelineConfig.from_mapping(values)


@pytest.mark.parametrize('schedule, steps', [('equal', 1), ('equal', 3), ('log', 2), ('log', 5), ('log', 17)])
def test_loaded_pin_gives_eqn_3_4_and_archard_exactly_at_any_schedule(schedule, steps):
    """Constant pressure: the creep increments telescope to Eqn 3.4 of the total loaded time."""
    joint = pin_joint(load=True)
    state = simulate(joint, pin_cycle(True), CYCLES, steps, schedule=schedule).final.surfaces['plate']
    p = FORCE_N / AREA_MM2
    creep = (3.491e-3 + 7.996e-4 * (np.log10(LOADED_MIN) - 4)) * p * H_MM
    wear = CYCLES * K * p * SPEED_MM_S * 1.5 / 1000.0
    assert state.creep_mm == pytest.approx(np.full(len(state.creep_mm), creep), rel=1e-9)
    assert state.wear_depth_mm == pytest.approx(np.full(len(state.creep_mm), wear), rel=1e-9)


# ---------------------------------------------------------------- convergence


def test_order_and_richardson_recover_a_known_sequence():
    """f(S) = L + C S^-p at S, 2S, 4S: p and L come back exactly."""
    limit, scale, order = 0.4, 3.0, 1.5
    values = [limit + scale * s ** -order for s in (10, 20, 40)]
    assert observed_order(*values) == pytest.approx(order, rel=1e-12)
    assert richardson(values[1], values[2], order) == pytest.approx(limit, rel=1e-12)
    record = judge(values, 0.02)
    assert record['richardson'] == pytest.approx(limit) and not record['converged']
    assert judge([1.0, 2.0, 1.5], 0.02)['richardson'] is None   # not monotone: no estimate


def test_converge_on_the_loaded_pin_reaches_the_closed_form():
    record, finest, _ = converge(pin_level(True), PipelineConfig(steps=2, step_schedule='log'),
                                 ConvergenceSettings(tolerance=0.02, max_levels=4))
    p = FORCE_N / AREA_MM2
    creep = float(creep_coefficient(LOADED_MIN)) * p * H_MM
    data = record.as_dict()
    assert data['converged'] and len(data['levels']) == 3 and [lv['steps'] for lv in data['levels']] == [2, 4, 8]
    figure = data['figures']['plate/max_creep_mm']
    assert figure['values'] == pytest.approx([creep] * 3, rel=1e-9) and figure['converged']
    assert finest['surfaces']['plate']['max_wear_depth_mm'] == pytest.approx(CYCLES * K * p * 0.018, rel=1e-9)


def test_converge_on_the_pressed_pin_reaches_the_relieved_limit():
    """The log schedule converges to the exact relieved creep; equal steps, more slowly, towards
    the same limit, and are reported as not converged when the levels run out."""
    exact = relieved_creep_mm()
    settings = ConvergenceSettings(tolerance=0.01, max_levels=4)
    record, _, _ = converge(pin_level(False, 0.0), PipelineConfig(steps=4, step_schedule='log'), settings)
    log = record.as_dict()['figures']['plate/max_creep_mm']
    assert log['converged'] and abs(log['values'][-1] / exact - 1) < 0.01
    assert abs(log['richardson'] / exact - 1) < abs(log['values'][-1] / exact - 1)
    record, _, _ = converge(pin_level(False, 0.0), PipelineConfig(steps=1, step_schedule='equal'),
                            ConvergenceSettings(tolerance=0.001, max_levels=3))
    equal = record.as_dict()
    assert not equal['converged'] and 'plate/max_creep_mm' in equal['not_converged']
    assert equal['figures']['plate/max_creep_mm']['values'][-1] > exact   # early pressures over-count


# ---------------------------------------------------------------- every shipped experiment


def knee_sim(*argv, timeout=240):
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(_domain()), MPLBACKEND='Agg')
    done = subprocess.run([str(Path(sys.executable).with_name('knee-sim')), *argv], env=env, capture_output=True,
                          text=True, timeout=timeout)
    assert done.returncode == 0 and 'Traceback' not in done.stderr, done.stderr[-3000:]
    return done.stdout


FAST = ['--cycles', '2000', '--steps', '1', '--max-levels', '3', '--set', 'grid_per_compartment=8',
        '--set', 'frames_per_cycle=21', '--set', 'contact_workers=0']


@pytest.mark.parametrize('bag', ['dm_fluoro_gait', 'dm_simulator_gait', 'force5_patellofemoral',
                                 'lenhart2015_natural_gait'])
def test_simulate_converge_runs_on_each_shipped_experiment(tmp_path, bag):
    root = Path(__file__).resolve().parents[1]
    out = knee_sim('simulate', str(root / 'bags' / bag), '--converge', *FAST, '--out', str(tmp_path))
    result = json.loads((tmp_path / 'summary.json').read_text())['convergence']
    assert [lv['steps'] for lv in result['levels']] == [1, 2, 4] and result['figures']
    assert ('all figures converged' in out) == result['converged']
    assert result['converged'] or 'NOT CONVERGED' in out
    assert (tmp_path / 'levels' / 'S4_G8' / 'summary.json').is_file()


def test_run_converge_drives_the_node_graph(tmp_path):
    knee_sim('run', '--converge', *FAST, '--rate', '8', '--out', str(tmp_path))
    result = json.loads((tmp_path / 'summary.json').read_text())
    assert [lv['steps'] for lv in result['convergence']['levels']] == [1, 2, 4] and result['steps'] == 4
    assert (tmp_path / 'outputs.mcap').is_file()
